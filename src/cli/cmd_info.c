/*
 * cmd_info.c — `skinvdb info FILE`: what a .vdb, .nvdb or .exr holds.
 *
 * The format comes from the file's magic number (skin_grid_file_sniff), not its name.
 * Grid files go through skin/grid_file.h (a .nvdb is validated before it is read);
 * EXRs through skin/image.h, with per-channel minimum, maximum, mean and non-finite
 * counts so a coefficient texture can be checked at a glance.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli/cli.h"
#include "skin/grid_file.h"
#include "skin/image.h"
#include "skin/lut.h"

/* A metadata value as JSON: numbers as numbers, everything else as its text. */
static json_t *meta_json_value(const skin_grid_meta_t *m)
{
    char *end = NULL;
    if (strcmp(m->type, "double") == 0 || strcmp(m->type, "float") == 0) {
        double v = strtod(m->value, &end);
        if (end != m->value && *end == '\0' && isfinite(v))
            return json_real(v);
    }
    if (strncmp(m->type, "int", 3) == 0) {
        long long v = strtoll(m->value, &end, 10);
        if (end != m->value && *end == '\0')
            return json_integer(v);
    }
    return json_string(m->value);
}

static json_t *meta_json(const skin_grid_meta_t *meta, int count)
{
    json_t *o = json_object();
    for (int i = 0; i < count; ++i)
        json_object_set_new(o, meta[i].key, meta_json_value(&meta[i]));
    return o;
}

static json_t *ints3(const int32_t v[3])
{
    json_t *a = json_array();
    for (int i = 0; i < 3; ++i)
        json_array_append_new(a, json_integer(v[i]));
    return a;
}

static int grid_file_json(skin_cli_t *cli, const char *path, const skin_grid_file_t *d)
{
    json_t *o = json_object();
    json_object_set_new(o, "file", json_string(path));
    json_object_set_new(o, "format", json_string(d->format == SKIN_GRID_FORMAT_VDB ? "vdb" : "nvdb"));
    json_object_set_new(o, "version", json_string(d->version));
    json_object_set_new(o, "file_bytes", json_integer((json_int_t)d->file_bytes));
    json_object_set_new(o, "sidecar", d->sidecar[0] ? json_string(d->sidecar) : json_null());
    json_object_set_new(o, "metadata", meta_json(d->meta, d->meta_count));
    json_t *grids = json_array();
    for (int i = 0; i < d->grid_count; ++i) {
        const skin_grid_desc_t *g = &d->grids[i];
        json_t *j = json_object();
        json_object_set_new(j, "name", json_string(g->name));
        json_object_set_new(j, "type", json_string(g->value_type));
        json_object_set_new(j, "class", json_string(g->grid_class));
        json_object_set_new(j, "voxel_size", skin_json_array(g->voxel_size, 3));
        json_object_set_new(j, "active_voxels", json_integer((json_int_t)g->active_voxels));
        json_object_set_new(j, "index_min", g->has_bbox ? ints3(g->index_min) : json_null());
        json_object_set_new(j, "index_max", g->has_bbox ? ints3(g->index_max) : json_null());
        json_object_set_new(j, "world_min", g->has_bbox ? skin_json_array(g->world_min, 3) : json_null());
        json_object_set_new(j, "world_max", g->has_bbox ? skin_json_array(g->world_max, 3) : json_null());
        json_object_set_new(j, "min", g->has_range ? json_real(g->value_min) : json_null());
        json_object_set_new(j, "max", g->has_range ? json_real(g->value_max) : json_null());
        json_object_set_new(j, "background", g->has_background ? json_real(g->background) : json_null());
        json_object_set_new(j, "memory_bytes", json_integer((json_int_t)g->memory_bytes));
        if (g->meta_count)
            json_object_set_new(j, "metadata", meta_json(g->meta, g->meta_count));
        json_array_append_new(grids, j);
    }
    json_object_set_new(o, "grids", grids);
    return skin_json_emit(cli, o);
}

/* Print `meta`, leaving out entries that `except` (may be NULL) holds with the same value. */
static void print_meta(const char *indent, const skin_grid_meta_t *meta, int count, const skin_grid_meta_t *except,
                       int except_count)
{
    for (int i = 0; i < count; ++i) {
        int repeated = 0;
        for (int j = 0; j < except_count && !repeated; ++j)
            repeated = strcmp(meta[i].key, except[j].key) == 0 && strcmp(meta[i].value, except[j].value) == 0;
        if (!repeated)
            printf("%s%s = %s\n", indent, meta[i].key, meta[i].value);
    }
}

static void grid_file_print(const char *path, const skin_grid_file_t *d)
{
    printf("%s: %s, %d grid%s, %.2f MiB\n", path, d->version, d->grid_count, d->grid_count == 1 ? "" : "s",
           (double)d->file_bytes / 1048576.0);
    if (d->meta_count) {
        printf("  %s:\n", d->format == SKIN_GRID_FORMAT_VDB ? "file metadata" : "sidecar");
        if (d->sidecar[0])
            printf("    (from %s)\n", d->sidecar);
        print_meta("    ", d->meta, d->meta_count, NULL, 0);
    } else if (d->format == SKIN_GRID_FORMAT_NVDB) {
        printf("  no sidecar (%s.json)\n", path);
    }
    for (int i = 0; i < d->grid_count; ++i) {
        const skin_grid_desc_t *g = &d->grids[i];
        printf("  grid '%s': %s, %s, voxel %.6g", g->name, g->value_type, g->grid_class, g->voxel_size[0]);
        if (g->voxel_size[1] != g->voxel_size[0] || g->voxel_size[2] != g->voxel_size[0])
            printf(" x %.6g x %.6g", g->voxel_size[1], g->voxel_size[2]);
        printf(", %llu active voxels, %.2f MiB\n", (unsigned long long)g->active_voxels,
               (double)g->memory_bytes / 1048576.0);
        if (g->has_bbox)
            printf("    index [%d %d %d]..[%d %d %d], world (%.6g %.6g %.6g)..(%.6g %.6g %.6g)\n", g->index_min[0],
                   g->index_min[1], g->index_min[2], g->index_max[0], g->index_max[1], g->index_max[2],
                   g->world_min[0], g->world_min[1], g->world_min[2], g->world_max[0], g->world_max[1],
                   g->world_max[2]);
        if (g->has_range)
            printf("    values [%.6g, %.6g]", g->value_min, g->value_max);
        if (g->has_background)
            printf("%sbackground %.6g", g->has_range ? ", " : "    ", g->background);
        if (g->has_range || g->has_background)
            printf("\n");
        if (g->meta_count && d->format == SKIN_GRID_FORMAT_VDB) {
            printf("    metadata (besides the file's):\n");
            print_meta("      ", g->meta, g->meta_count, d->meta, d->meta_count);
        }
    }
}

/* ---------------------------------------------------------------- EXR */

typedef struct channel_stats {
    double min, max, mean;
    size_t nonfinite;
} channel_stats_t;

static channel_stats_t exr_channel_stats(const skin_image_t *img, int c)
{
    channel_stats_t s = {INFINITY, -INFINITY, 0.0, 0};
    size_t n = (size_t)img->width * (size_t)img->height, finite = 0;
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) {
        float v = img->pixels[i * (size_t)img->channels + (size_t)c];
        if (!isfinite(v)) {
            s.nonfinite++;
            continue;
        }
        finite++;
        sum += v;
        s.min = v < s.min ? v : s.min;
        s.max = v > s.max ? v : s.max;
    }
    s.mean = finite ? sum / (double)finite : NAN;
    return s;
}

static json_t *attribute_json(const skin_image_attribute_t *a)
{
    switch (a->type) {
    case SKIN_IMAGE_ATTRIBUTE_INT: return json_integer(a->value_int);
    case SKIN_IMAGE_ATTRIBUTE_DOUBLE: return json_real(a->value_double);
    case SKIN_IMAGE_ATTRIBUTE_STRING: return json_string(a->value_string);
    }
    return json_null();
}

static int info_exr(skin_cli_t *cli, const char *path)
{
    skin_image_t img = {0};
    skin_result_t rc = skin_image_read(&cli->ctx, path, SKIN_IMAGE_READ_LINEAR, &img);
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    struct stat st;
    double bytes = stat(path, &st) == 0 ? (double)st.st_size : 0.0;
    int is_coef = skin_image_find_channel(&img, SKIN_IMAGE_CHANNEL_MELANIN) >= 0 &&
                  skin_image_find_channel(&img, SKIN_IMAGE_CHANNEL_BLEND) >= 0 &&
                  skin_image_find_channel(&img, SKIN_IMAGE_CHANNEL_HEMOGLOBIN) >= 0;
    if (cli->json) {
        json_t *o = json_object(), *chans = json_array(), *attrs = json_object();
        json_object_set_new(o, "file", json_string(path));
        json_object_set_new(o, "format", json_string("exr"));
        json_object_set_new(o, "file_bytes", json_integer((json_int_t)bytes));
        json_object_set_new(o, "width", json_integer(img.width));
        json_object_set_new(o, "height", json_integer(img.height));
        json_object_set_new(o, "coefficient_texture", json_boolean(is_coef));
        for (int c = 0; c < img.channels; ++c) {
            channel_stats_t s = exr_channel_stats(&img, c);
            json_t *j = json_object();
            json_object_set_new(j, "name", json_string(img.channel_names[c]));
            json_object_set_new(j, "min", isfinite(s.min) ? json_real(s.min) : json_null());
            json_object_set_new(j, "max", isfinite(s.max) ? json_real(s.max) : json_null());
            json_object_set_new(j, "mean", isfinite(s.mean) ? json_real(s.mean) : json_null());
            json_object_set_new(j, "nonfinite", json_integer((json_int_t)s.nonfinite));
            json_array_append_new(chans, j);
        }
        for (int i = 0; i < img.attribute_count; ++i)
            json_object_set_new(attrs, img.attributes[i].name, attribute_json(&img.attributes[i]));
        json_object_set_new(o, "channels", chans);
        json_object_set_new(o, "attributes", attrs);
        skin_image_destroy(&img);
        return skin_json_emit(cli, o);
    }
    printf("%s: EXR, %d x %d, %d channels, %.2f MiB%s\n", path, img.width, img.height, img.channels,
           bytes / 1048576.0, is_coef ? " (a coefficient texture)" : "");
    for (int c = 0; c < img.channels; ++c) {
        channel_stats_t s = exr_channel_stats(&img, c);
        printf("  channel %-14s min %.6g, max %.6g, mean %.6g", img.channel_names[c], s.min, s.max, s.mean);
        if (s.nonfinite)
            printf(", %zu not finite", s.nonfinite);
        printf("\n");
    }
    for (int i = 0; i < img.attribute_count; ++i) {
        const skin_image_attribute_t *a = &img.attributes[i];
        if (a->type == SKIN_IMAGE_ATTRIBUTE_STRING)
            printf("  %s = %s\n", a->name, a->value_string);
        else if (a->type == SKIN_IMAGE_ATTRIBUTE_INT)
            printf("  %s = %d\n", a->name, a->value_int);
        else
            printf("  %s = %.10g\n", a->name, a->value_double);
    }
    skin_image_destroy(&img);
    return 0;
}

static int run_info(skin_cli_t *cli, int argc, char **argv)
{
    const skin_option_t options[] = {{NULL, SKIN_OPT_FLAG, NULL, NULL}};
    const char *positional[1];
    int npos = 0;
    skin_result_t rc = skin_cli_parse(cli, options, argc, argv, positional, 1, &npos);
    if (rc == SKIN_OK && npos != 1)
        rc = skin_error(&cli->ctx, SKIN_ERR_USAGE, "info: expected one file (see 'skinvdb help info')");
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    const char *path = positional[0];
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path));
    if (skin_lut_file_sniff(path))
        return skin_cli_lut_describe(cli, path);
    skin_grid_format_t format = skin_grid_file_sniff(path);
    if (format == SKIN_GRID_FORMAT_EXR)
        return info_exr(cli, path);
    if (format == SKIN_GRID_FORMAT_UNKNOWN)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_BAD_INPUT,
                                             "%s: not a .vdb, .nvdb or .exr file, nor a .lut (unknown magic number)",
                                             path));
    skin_grid_file_t desc;
    rc = skin_grid_file_describe(&cli->ctx, path, &desc);
    if (rc != SKIN_OK)
        return skin_cli_fail(cli, rc);
    int code = 0;
    if (cli->json)
        code = grid_file_json(cli, path, &desc);
    else
        grid_file_print(path, &desc);
    skin_grid_file_destroy(&desc);
    return code;
}

const skin_command_t skin_cmd_info = {
    "info",
    "describe a .vdb, .nvdb, .lut or .exr (grids, voxel sizes, active voxels, ranges, metadata)",
    "usage: skinvdb info FILE [--json]\n"
    "\n"
    "Recognises the file by its first bytes:\n"
    "  .vdb   OpenVDB: every grid's type, class, voxel size, active voxels, value range,\n"
    "         background, bounding boxes (index and world), memory, and the metadata;\n"
    "         the whole file is checked first (formats 222-224; float, double, int32,\n"
    "         int64, vec3i/s/d, bool and mask grids; no point grids)\n"
    "  .nvdb  NanoVDB: validated before use (header, sizes, node offsets), then the same\n"
    "         per grid; plus the sidecar FILE.json that `skinvdb voxelize` writes\n"
    "  .exr   size, channels (min, max, mean, non-finite count) and header attributes\n"
    "  .lut   a lookup table (validated): what `skinvdb lut info` prints\n"
    "\n"
    "  --json   the same as one JSON object on stdout\n"
    "\n"
    "example: skinvdb info head.nvdb\n",
    run_info,
};
