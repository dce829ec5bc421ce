/*
 * scene_read.h — the table-driven key checker behind skin_scene_load() (internal).
 *
 * Each JSON object of a scene file (the top level, camera, a light, an object, a sphere,
 * the integrator, the film) is described by a table of the keys it may hold. A key names
 * the kind of value it takes (number, integer, boolean, 3-vector, enum word, file path),
 * the allowed range, the object types that take it (a bit mask: "melanin" belongs to
 * skin objects only) and the offset of the field it fills in the description struct.
 * scene_read_keys() rejects keys that no entry names, or that belong to another type,
 * reports missing required keys, and stores every present value through its offset.
 * Keys marked SCENE_KIND_MANUAL are known to the checker but read by hand (the type
 * word, nested sections, shapes, the resolution pair).
 *
 * Every message is "<file>: <key path>: <what>", the key path like objects[1].roughness,
 * and a bad value reads "expected <what the key takes>, got <the JSON value>".
 * Paths are resolved against the scene file's directory (absolute ones stay) and must
 * name an existing file. Codes: SKIN_ERR_NOT_FOUND for a missing file, otherwise
 * SKIN_ERR_BAD_INPUT.
 */
#ifndef SKIN_HOST_SCENE_READ_H
#define SKIN_HOST_SCENE_READ_H

#include <jansson.h>
#include <stddef.h>

#include "skin/context.h"

#define SCENE_KEYPATH_MAX 256 /* longer key paths are cut short in messages */

typedef enum scene_kind {
    SCENE_KIND_MANUAL = 0, /* known key, read by the caller */
    SCENE_KIND_NUMBER,     /* double in [lo, hi] */
    SCENE_KIND_INT,        /* int in lo..hi; a real must be integral */
    SCENE_KIND_U64,        /* uint64_t in lo..hi; a real must be integral */
    SCENE_KIND_BOOL,       /* int 0 or 1 from true / false */
    SCENE_KIND_VEC3,       /* double[3], each component in [lo, hi] */
    SCENE_KIND_ENUM,       /* int: the index of the word in `names` */
    SCENE_KIND_PATH        /* char[SKIN_SCENE_PATH_MAX]: resolved, checked to exist */
} scene_kind_t;

enum {
    SCENE_REQUIRED = 1u << 0, /* the key must be present (for the types that take it) */
    SCENE_OPEN_LO = 1u << 1,  /* lo itself is excluded */
    SCENE_OPEN_HI = 1u << 2   /* hi itself is excluded */
};

#define SCENE_TYPES_ALL 0xffffffffu

typedef struct scene_key {
    const char *name;
    scene_kind_t kind;
    unsigned types;            /* bit (1 << type) for each type that takes the key */
    unsigned flags;            /* SCENE_REQUIRED, SCENE_OPEN_LO, SCENE_OPEN_HI */
    size_t offset;             /* of the field filled, in the struct passed as base */
    double lo, hi;             /* range of numbers, integers, vector components */
    const char *const *names;  /* SCENE_KIND_ENUM: the words, NULL-terminated */
} scene_key_t;

typedef struct scene_table {
    const scene_key_t *keys;
    int count;
    const char *what;               /* "object", "light", "camera", "sphere", ... */
    const char *const *type_names;  /* by type index, NULL-terminated; NULL if untyped */
} scene_table_t;

/* What every reader needs: where messages go and where relative paths start. */
typedef struct scene_reader {
    skin_context_t *ctx;
    const char *name; /* the scene file as named in messages */
    const char *dir;  /* its directory: "." for the working directory */
} scene_reader_t;

/* Record "<file>: <keypath>: <what>" and return `code`. */
skin_result_t scene_fail(const scene_reader_t *r, skin_result_t code, const char *keypath, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* A short rendering of a JSON value for messages: 1.5, "rough", [1,2], {...}. */
void scene_describe(const json_t *value, char *out, size_t size);

/* "parent.key" (or "key" at the top level) and "parent[index]". */
void scene_keypath(char out[SCENE_KEYPATH_MAX], const char *parent, const char *key);
void scene_keypath_index(char out[SCENE_KEYPATH_MAX], const char *parent, size_t index);

/* Check `object`'s keys against the table for type index `type` (0 for untyped tables):
 * no key the type does not take, every required key present. `keypath` names `object`. */
skin_result_t scene_check_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                               const char *keypath);

/* Store every present, non-manual value of `object` into `base` through its key's offset. */
skin_result_t scene_store_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                               void *base, const char *keypath);

/* scene_check_keys() then scene_store_keys(). */
skin_result_t scene_read_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                              void *base, const char *keypath);

/* Read one value by its key description into `field` (the target of key->offset). */
skin_result_t scene_read_value(const scene_reader_t *r, const json_t *value, const scene_key_t *key, void *field,
                               const char *keypath);

/* "expected an object, got ..." unless `value` is a JSON object. */
skin_result_t scene_expect_object(const scene_reader_t *r, const json_t *value, const char *keypath);

/* Resolve `file` against r->dir into out[SKIN_SCENE_PATH_MAX] and check it exists. */
skin_result_t scene_resolve_path(const scene_reader_t *r, const char *file, char *out, const char *keypath);

#endif
