/*
 * scene_read.c — the table-driven key checker and value readers of the scene loader
 * (see scene_read.h for the table format and the message convention).
 *
 * Values are stored with memcpy through the key's offset, so one reader serves every
 * struct of the description without casts between unrelated pointer types; enum fields
 * are int-sized (checked in scene_load.c). A JSON real stands for an integer only when
 * it is integral ("spp": 64.0 is 64, 64.5 is an error). jansson never yields NaN or
 * infinity (1e400 is a parse error), so every number that arrives here is finite.
 */
#define _POSIX_C_SOURCE 200809L
#include "scene_read.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "skin/scene.h"

/* ---------------------------------------------------------------- messages */

skin_result_t scene_fail(const scene_reader_t *r, skin_result_t code, const char *keypath, const char *fmt, ...)
{
    char what[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (keypath && keypath[0])
        return skin_error(r->ctx, code, "%s: %s: %s", r->name, keypath, what);
    return skin_error(r->ctx, code, "%s: %s", r->name, what);
}

void scene_describe(const json_t *value, char *out, size_t size)
{
    const size_t keep = 40;
    char *text = json_dumps(value, JSON_ENCODE_ANY | JSON_COMPACT | JSON_REAL_PRECISION(10));
    if (!text) {
        snprintf(out, size, "a value");
        return;
    }
    if (strlen(text) > keep)
        snprintf(out, size, "%.*s...", (int)keep, text);
    else
        snprintf(out, size, "%s", text);
    free(text);
}

void scene_keypath(char out[SCENE_KEYPATH_MAX], const char *parent, const char *key)
{
    if (parent && parent[0])
        snprintf(out, SCENE_KEYPATH_MAX, "%s.%s", parent, key);
    else
        snprintf(out, SCENE_KEYPATH_MAX, "%s", key);
}

void scene_keypath_index(char out[SCENE_KEYPATH_MAX], const char *parent, size_t index)
{
    snprintf(out, SCENE_KEYPATH_MAX, "%s[%zu]", parent, index);
}

/* "a skin object", "an orthographic camera" */
static const char *scene_article(const char *word)
{
    return strchr("aeiou", word[0]) ? "an" : "a";
}

/* The range of a key as words: "in [0, 1]", "> 0", "in 1..16384", "" (any). */
static void scene_range_text(const scene_key_t *k, char *out, size_t size)
{
    const int lo_open = (k->flags & SCENE_OPEN_LO) != 0, hi_open = (k->flags & SCENE_OPEN_HI) != 0;
    const int has_lo = isfinite(k->lo), has_hi = isfinite(k->hi);
    const int integral = k->kind == SCENE_KIND_INT || k->kind == SCENE_KIND_U64;
    if (!integral && k->kind != SCENE_KIND_NUMBER && k->kind != SCENE_KIND_VEC3)
        out[0] = '\0';
    else if (has_lo && has_hi && integral)
        snprintf(out, size, " in %.17g..%.17g", k->lo, k->hi);
    else if (has_lo && has_hi)
        snprintf(out, size, " in %c%g, %g%c", lo_open ? '(' : '[', k->lo, k->hi, hi_open ? ')' : ']');
    else if (has_lo)
        snprintf(out, size, " %s %g", lo_open ? ">" : ">=", k->lo);
    else if (has_hi)
        snprintf(out, size, " %s %g", hi_open ? "<" : "<=", k->hi);
    else
        out[0] = '\0';
}

static int scene_in_range(const scene_key_t *k, double x)
{
    if (k->flags & SCENE_OPEN_LO ? !(x > k->lo) : !(x >= k->lo))
        return 0;
    if (k->flags & SCENE_OPEN_HI ? !(x < k->hi) : !(x <= k->hi))
        return 0;
    return 1;
}

static skin_result_t scene_expected(const scene_reader_t *r, const json_t *value, const scene_key_t *k,
                                    const char *what, const char *keypath)
{
    char range[96], got[64];
    scene_range_text(k, range, sizeof range);
    scene_describe(value, got, sizeof got);
    return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "expected %s%s, got %s", what, range, got);
}

/* ---------------------------------------------------------------- value readers */

static skin_result_t scene_read_number(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                       const char *keypath)
{
    if (!json_is_number(v) || !scene_in_range(k, json_number_value(v)))
        return scene_expected(r, v, k, "a number", keypath);
    double x = json_number_value(v);
    memcpy(field, &x, sizeof x);
    return SKIN_OK;
}

/* An integral number within the key's range, as a double (exact below 2^53). */
static int scene_integral(const json_t *v, const scene_key_t *k, double *out)
{
    if (!json_is_number(v))
        return 0;
    double x = json_is_integer(v) ? (double)json_integer_value(v) : json_real_value(v);
    if (x != floor(x) || !scene_in_range(k, x))
        return 0;
    *out = x;
    return 1;
}

static skin_result_t scene_read_int(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                    const char *keypath)
{
    double x;
    if (!scene_integral(v, k, &x))
        return scene_expected(r, v, k, "an integer", keypath);
    if (k->kind == SCENE_KIND_U64) {
        if (!(x < 18446744073709551616.0)) /* 2^64: beyond uint64_t */
            return scene_expected(r, v, k, "an integer", keypath);
        uint64_t u = json_is_integer(v) ? (uint64_t)json_integer_value(v) : (uint64_t)x;
        memcpy(field, &u, sizeof u);
    } else {
        int i = (int)x;
        memcpy(field, &i, sizeof i);
    }
    return SKIN_OK;
}

static skin_result_t scene_read_bool(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                     const char *keypath)
{
    if (!json_is_boolean(v))
        return scene_expected(r, v, k, "true or false", keypath);
    int b = json_is_true(v);
    memcpy(field, &b, sizeof b);
    return SKIN_OK;
}

static skin_result_t scene_read_vec3(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                     const char *keypath)
{
    double x[3];
    int ok = json_is_array(v) && json_array_size(v) == 3;
    for (size_t i = 0; ok && i < 3; ++i) {
        const json_t *c = json_array_get(v, i);
        ok = json_is_number(c) && scene_in_range(k, json_number_value(c));
        x[i] = ok ? json_number_value(c) : 0.0;
    }
    if (!ok)
        return scene_expected(r, v, k, "an array of 3 numbers", keypath);
    memcpy(field, x, sizeof x);
    return SKIN_OK;
}

static skin_result_t scene_read_enum(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                     const char *keypath)
{
    for (int i = 0; json_is_string(v) && k->names[i]; ++i) {
        if (strcmp(json_string_value(v), k->names[i]) == 0) {
            memcpy(field, &i, sizeof i);
            return SKIN_OK;
        }
    }
    char words[256] = "", got[64];
    size_t used = 0;
    for (int i = 0; k->names[i] && used < sizeof words; ++i)
        used += (size_t)snprintf(words + used, sizeof words - used, "%s\"%s\"", i ? ", " : "", k->names[i]);
    scene_describe(v, got, sizeof got);
    return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "expected one of %s, got %s", words, got);
}

static skin_result_t scene_read_path(const scene_reader_t *r, const json_t *v, const scene_key_t *k, void *field,
                                     const char *keypath)
{
    if (!json_is_string(v) || json_string_length(v) == 0)
        return scene_expected(r, v, k, "a file name", keypath);
    return scene_resolve_path(r, json_string_value(v), field, keypath);
}

skin_result_t scene_read_value(const scene_reader_t *r, const json_t *value, const scene_key_t *key, void *field,
                               const char *keypath)
{
    switch (key->kind) {
    case SCENE_KIND_MANUAL: return SKIN_OK;
    case SCENE_KIND_NUMBER: return scene_read_number(r, value, key, field, keypath);
    case SCENE_KIND_INT:
    case SCENE_KIND_U64: return scene_read_int(r, value, key, field, keypath);
    case SCENE_KIND_BOOL: return scene_read_bool(r, value, key, field, keypath);
    case SCENE_KIND_VEC3: return scene_read_vec3(r, value, key, field, keypath);
    case SCENE_KIND_ENUM: return scene_read_enum(r, value, key, field, keypath);
    case SCENE_KIND_PATH: return scene_read_path(r, value, key, field, keypath);
    }
    return scene_fail(r, SKIN_ERR_RUNTIME, keypath, "internal error: unknown key kind %d", (int)key->kind);
}

skin_result_t scene_expect_object(const scene_reader_t *r, const json_t *value, const char *keypath)
{
    if (json_is_object(value))
        return SKIN_OK;
    char got[64];
    scene_describe(value, got, sizeof got);
    return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "expected an object, got %s", got);
}

/* ---------------------------------------------------------------- paths */

skin_result_t scene_resolve_path(const scene_reader_t *r, const char *file, char *out, const char *keypath)
{
    int n;
    if (file[0] == '/' || !r->dir[0] || strcmp(r->dir, ".") == 0)
        n = snprintf(out, SKIN_SCENE_PATH_MAX, "%s", file);
    else if (r->dir[strlen(r->dir) - 1] == '/')
        n = snprintf(out, SKIN_SCENE_PATH_MAX, "%s%s", r->dir, file);
    else
        n = snprintf(out, SKIN_SCENE_PATH_MAX, "%s/%s", r->dir, file);
    if (n < 0 || n >= SKIN_SCENE_PATH_MAX) {
        out[0] = '\0';
        return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "path longer than %d bytes", SKIN_SCENE_PATH_MAX - 1);
    }
    struct stat st;
    if (stat(out, &st) != 0) {
        if (errno == ENOENT || errno == ENOTDIR)
            return scene_fail(r, SKIN_ERR_NOT_FOUND, keypath, "%s: no such file", out);
        return scene_fail(r, SKIN_ERR_NOT_FOUND, keypath, "%s: %s", out, strerror(errno));
    }
    if (S_ISDIR(st.st_mode))
        return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "%s: is a directory, not a file", out);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- the key checker */

static const scene_key_t *scene_find_key(const scene_table_t *t, const char *name)
{
    for (int i = 0; i < t->count; ++i)
        if (strcmp(t->keys[i].name, name) == 0)
            return &t->keys[i];
    return NULL;
}

/* "type, mesh, sphere, ..." : the keys type index `type` takes. */
static void scene_key_list(const scene_table_t *t, int type, char *out, size_t size)
{
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < t->count && used < size; ++i)
        if (t->keys[i].types & (1u << type))
            used += (size_t)snprintf(out + used, size - used, "%s%s", used ? ", " : "", t->keys[i].name);
}

/* "skin objects" or "skin and dielectric objects": the types whose bit is in `mask`. */
static void scene_type_list(const scene_table_t *t, unsigned mask, char *out, size_t size)
{
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; t->type_names[i] && used < size; ++i)
        if (mask & (1u << i))
            used += (size_t)snprintf(out + used, size - used, "%s%s", used ? " and " : "", t->type_names[i]);
    if (used < size)
        snprintf(out + used, size - used, " %ss", t->what);
}

static skin_result_t scene_unknown_key(const scene_reader_t *r, const scene_table_t *t, int type,
                                       const scene_key_t *found, const char *keypath)
{
    char kind[64], list[512];
    if (t->type_names)
        snprintf(kind, sizeof kind, "%s %s %s", scene_article(t->type_names[type]), t->type_names[type], t->what);
    else
        snprintf(kind, sizeof kind, "%s", t->what);
    if (found) {
        scene_type_list(t, found->types, list, sizeof list);
        return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "not a key of %s (only of %s)", kind, list);
    }
    scene_key_list(t, type, list, sizeof list);
    return scene_fail(r, SKIN_ERR_BAD_INPUT, keypath, "unknown key (%s takes: %s)", kind, list);
}

skin_result_t scene_check_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                               const char *keypath)
{
    char child[SCENE_KEYPATH_MAX];
    const char *name;
    json_t *value;
    json_object_foreach ((json_t *)object, name, value) {
        const scene_key_t *k = scene_find_key(table, name);
        if (!k || !(k->types & (1u << type))) {
            scene_keypath(child, keypath, name);
            return scene_unknown_key(r, table, type, k, child);
        }
    }
    for (int i = 0; i < table->count; ++i) {
        const scene_key_t *k = &table->keys[i];
        if ((k->types & (1u << type)) && (k->flags & SCENE_REQUIRED) && !json_object_get(object, k->name)) {
            scene_keypath(child, keypath, k->name);
            return scene_fail(r, SKIN_ERR_BAD_INPUT, child, "required key is missing");
        }
    }
    return SKIN_OK;
}

skin_result_t scene_store_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                               void *base, const char *keypath)
{
    char child[SCENE_KEYPATH_MAX];
    for (int i = 0; i < table->count; ++i) {
        const scene_key_t *k = &table->keys[i];
        const json_t *value = json_object_get(object, k->name);
        if (!(k->types & (1u << type)) || !value || k->kind == SCENE_KIND_MANUAL)
            continue;
        scene_keypath(child, keypath, k->name);
        skin_result_t rc = scene_read_value(r, value, k, (char *)base + k->offset, child);
        if (rc != SKIN_OK)
            return rc;
    }
    return SKIN_OK;
}

skin_result_t scene_read_keys(const scene_reader_t *r, const json_t *object, const scene_table_t *table, int type,
                              void *base, const char *keypath)
{
    skin_result_t rc = scene_check_keys(r, object, table, type, keypath);
    return rc != SKIN_OK ? rc : scene_store_keys(r, object, table, type, base, keypath);
}
