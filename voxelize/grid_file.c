/*
 * grid_file.c — describe a .vdb or .nvdb for `skinvdb info` (see grid_file.h).
 *
 * The format comes from the magic number: OpenVDB files start with the 64-bit
 * 0x56444220 (" BDV"), NanoVDB files with "NanoVDB0", EXR with 76 2f 31 01. A .vdb is
 * described by the OpenVDB adapter; a .nvdb through skin/nvdb.h, which validates it,
 * plus its sidecar JSON ("<file>.json", written by voxelize), flattened to text keys
 * ("grids.sdf.voxel_mm" for nested objects).
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/grid_file.h"

#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/atomic_file.h"
#include "skin/nvdb.h"
#include "skin/nvdb_load.h"
#include "voxelize/vdb_adapter.h"

skin_grid_format_t skin_grid_file_sniff(const char *path)
{
    unsigned char magic[8] = {0};
    FILE *f = fopen(path, "rb");
    if (!f)
        return SKIN_GRID_FORMAT_UNKNOWN;
    size_t n = fread(magic, 1, sizeof magic, f);
    fclose(f);
    static const unsigned char vdb[8] = {0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0};
    static const unsigned char exr[4] = {0x76, 0x2f, 0x31, 0x01};
    if (n == 8 && memcmp(magic, vdb, 8) == 0)
        return SKIN_GRID_FORMAT_VDB;
    if (n == 8 && memcmp(magic, "NanoVDB0", 8) == 0)
        return SKIN_GRID_FORMAT_NVDB;
    if (n >= 4 && memcmp(magic, exr, 4) == 0)
        return SKIN_GRID_FORMAT_EXR;
    return SKIN_GRID_FORMAT_UNKNOWN;
}

skin_result_t skin_grid_meta_append(skin_context_t *ctx, skin_grid_meta_t **meta, int *count, const char *key,
                                    const char *type, const char *value)
{
    skin_grid_meta_t *grown = realloc(*meta, sizeof *grown * (size_t)(*count + 1));
    if (!grown)
        return skin_error(ctx, SKIN_ERR_NOMEM, "metadata: out of memory");
    *meta = grown;
    skin_grid_meta_t *m = &grown[(*count)++];
    memset(m, 0, sizeof *m);
    snprintf(m->key, sizeof m->key, "%s", key);
    snprintf(m->type, sizeof m->type, "%s", type);
    snprintf(m->value, sizeof m->value, "%s", value);
    return SKIN_OK;
}

void skin_grid_file_destroy(skin_grid_file_t *desc)
{
    if (!desc)
        return;
    for (int i = 0; i < desc->grid_count; ++i)
        free(desc->grids[i].meta);
    free(desc->grids);
    free(desc->meta);
    memset(desc, 0, sizeof *desc);
}

/* ---------------------------------------------------------------- .nvdb */

static const char *nvdb_class_name(uint32_t c)
{
    switch (c) {
    case 0: return "unknown";
    case 1: return "level set";
    case 2: return "fog volume";
    case 3: return "staggered";
    case 4: return "point index";
    case 5: return "point data";
    case 6: return "topology";
    case 7: return "voxel volume";
    case 8: return "index grid";
    default: return "invalid";
    }
}

static const char *nvdb_type_name(uint32_t t)
{
    static const char *const names[] = {"unknown", "float", "double", "int16", "int32", "int64", "vec3f", "vec3d",
                                        "mask", "half", "uint32", "bool", "rgba8", "fp4", "fp8", "fp16", "fpn",
                                        "vec4f", "vec4d", "index", "indexmask"};
    return t < sizeof names / sizeof names[0] ? names[t] : "invalid";
}

/* Flatten one JSON value under `key` into the file's metadata. */
static skin_result_t sidecar_flatten(skin_context_t *ctx, skin_grid_file_t *desc, const char *key, const json_t *v)
{
    char text[SKIN_GRID_META_VALUE_MAX];
    if (json_is_object(v)) {
        const char *k;
        json_t *child;
        json_object_foreach((json_t *)v, k, child) {
            char sub[SKIN_GRID_META_KEY_MAX];
            snprintf(sub, sizeof sub, "%s%s%s", key, key[0] ? "." : "", k);
            skin_result_t rc = sidecar_flatten(ctx, desc, sub, child);
            if (rc != SKIN_OK)
                return rc;
        }
        return SKIN_OK;
    }
    const char *type = "json";
    if (json_is_string(v)) {
        snprintf(text, sizeof text, "%s", json_string_value(v));
        type = "string";
    } else if (json_is_integer(v)) {
        snprintf(text, sizeof text, "%lld", (long long)json_integer_value(v));
        type = "int";
    } else if (json_is_real(v)) {
        snprintf(text, sizeof text, "%.10g", json_real_value(v));
        type = "double";
    } else if (json_is_boolean(v) || json_is_null(v)) {
        snprintf(text, sizeof text, "%s", json_is_null(v) ? "null" : json_is_true(v) ? "true" : "false");
        type = json_is_null(v) ? "null" : "bool";
    } else {
        char *dump = json_dumps(v, JSON_COMPACT);
        snprintf(text, sizeof text, "%s", dump ? dump : "?");
        free(dump);
    }
    return skin_grid_meta_append(ctx, &desc->meta, &desc->meta_count, key, type, text);
}

skin_result_t skin_grid_file_read_sidecar(skin_context_t *ctx, const char *sidecar, skin_grid_file_t *desc)
{
    json_error_t err;
    json_t *root = json_load_file(sidecar, 0, &err);
    if (!root || !json_is_object(root)) {
        json_decref(root);
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s:%d: %s", sidecar, root ? 1 : err.line,
                          root ? "not an object" : err.text);
    }
    snprintf(desc->sidecar, sizeof desc->sidecar, "%s", sidecar);
    skin_result_t rc = sidecar_flatten(ctx, desc, "", root);
    json_decref(root);
    return rc;
}

static skin_result_t read_sidecar(skin_context_t *ctx, const char *path, skin_grid_file_t *desc)
{
    char sidecar[4096];
    if ((size_t)snprintf(sidecar, sizeof sidecar, "%s.json", path) >= sizeof sidecar || !skin_file_readable(sidecar))
        return SKIN_OK;
    return skin_grid_file_read_sidecar(ctx, sidecar, desc);
}

static skin_result_t describe_nvdb(skin_context_t *ctx, const char *path, skin_grid_file_t *desc)
{
    /* The renderer's strict loader first (record vs grid, checksums, every node offset):
     * `info` must not describe a file that `render` would refuse. */
    skin_nvdb_grids_t *strict = NULL;
    skin_result_t rc = skin_nvdb_load(ctx, path, &strict);
    skin_nvdb_grids_destroy(&strict);
    if (rc != SKIN_OK)
        return rc;
    skin_nvdb_file_t file;
    rc = skin_nvdb_read(ctx, path, &file);
    if (rc != SKIN_OK)
        return rc;
    desc->format = SKIN_GRID_FORMAT_NVDB;
    desc->file_bytes = file.file_bytes;
    snprintf(desc->version, sizeof desc->version, "NanoVDB %u.%u.%u", file.version >> 21, (file.version >> 10) & 2047u,
             file.version & 1023u);
    desc->grids = calloc((size_t)file.grid_count, sizeof *desc->grids);
    if (!desc->grids) {
        skin_nvdb_destroy(&file);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
    }
    desc->grid_count = file.grid_count;
    for (int i = 0; i < file.grid_count; ++i) {
        const skin_nvdb_grid_t *g = &file.grids[i];
        skin_grid_desc_t *d = &desc->grids[i];
        snprintf(d->name, sizeof d->name, "%s", g->name);
        snprintf(d->value_type, sizeof d->value_type, "%s", nvdb_type_name(g->grid_type));
        snprintf(d->grid_class, sizeof d->grid_class, "%s", nvdb_class_name(g->grid_class));
        d->active_voxels = g->active_voxels;
        d->memory_bytes = g->size;
        d->has_bbox = g->active_voxels > 0;
        for (int a = 0; a < 3; ++a) {
            d->voxel_size[a] = g->voxel_size[a];
            d->index_min[a] = g->index_min[a];
            d->index_max[a] = g->index_max[a];
            d->world_min[a] = g->world_min[a];
            d->world_max[a] = g->world_max[a];
        }
        if (g->grid_type == SKIN_NVDB_TYPE_FLOAT) {
            d->has_background = 1;
            d->background = g->background;
            d->has_range = g->active_voxels > 0;
            d->value_min = g->value_min;
            d->value_max = g->value_max;
        }
    }
    skin_nvdb_destroy(&file);
    return read_sidecar(ctx, path, desc);
}

skin_result_t skin_grid_file_describe(skin_context_t *ctx, const char *path, skin_grid_file_t *desc)
{
    memset(desc, 0, sizeof *desc);
    if (!skin_file_readable(path))
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
    skin_result_t rc;
    switch (skin_grid_file_sniff(path)) {
    case SKIN_GRID_FORMAT_VDB: rc = skin_vdb_describe(ctx, path, desc); break;
    case SKIN_GRID_FORMAT_NVDB: rc = describe_nvdb(ctx, path, desc); break;
    default: rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: neither an OpenVDB nor a NanoVDB file", path); break;
    }
    if (rc != SKIN_OK)
        skin_grid_file_destroy(desc);
    return rc;
}
