/*
 * nvdb.c — NanoVDB files read and validated in C; host-side voxel lookups (see nvdb.h).
 *
 * Nothing in a file is used before it is checked against what was actually read: the
 * segment header, each metadata record (sizes against the bytes left in the file), then
 * each grid blob's own header against its record. PNanoVDB is compiled with its bounds
 * check, so even a blob whose internal child offsets are corrupt cannot make a lookup
 * read outside its buffer; the root's tile count is checked against the blob size
 * because PNanoVDB searches root tiles linearly.
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/nvdb.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define PNANOVDB_C
#define PNANOVDB_BUF_BOUNDS_CHECK
#include <nanovdb/PNanoVDB.h>

#define NVDB_HEADER_BYTES 16u
#define NVDB_META_BYTES 176u
#define NVDB_CODEC_NONE 0u
#define NVDB_ALIGN 32u

/* The fixed-size part of a grid's metadata record in a file (NanoVDB io::MetaData). */
typedef struct nvdb_meta_record {
    uint64_t grid_size, file_size, name_key, voxel_count;
    uint32_t grid_type, grid_class;
    double world_bbox[6];
    int32_t index_bbox[6];
    double voxel_size[3];
    uint32_t name_size;
    uint32_t node_count[4];
    uint32_t tile_count[3];
    uint16_t codec, padding;
    uint32_t version;
} nvdb_meta_record_t;

/* Little-endian field readers over a byte buffer (the format is little-endian). */
static uint64_t read_u64(const unsigned char *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; --i)
        v = (v << 8) | p[i];
    return v;
}

static uint32_t read_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static double read_f64(const unsigned char *p)
{
    uint64_t bits = read_u64(p);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

static void parse_meta(const unsigned char *b, nvdb_meta_record_t *m)
{
    m->grid_size = read_u64(b + 0);
    m->file_size = read_u64(b + 8);
    m->name_key = read_u64(b + 16);
    m->voxel_count = read_u64(b + 24);
    m->grid_type = read_u32(b + 32);
    m->grid_class = read_u32(b + 36);
    for (int i = 0; i < 6; ++i)
        m->world_bbox[i] = read_f64(b + 40 + 8 * i);
    for (int i = 0; i < 6; ++i)
        m->index_bbox[i] = (int32_t)read_u32(b + 88 + 4 * i);
    for (int i = 0; i < 3; ++i)
        m->voxel_size[i] = read_f64(b + 112 + 8 * i);
    m->name_size = read_u32(b + 136);
    for (int i = 0; i < 4; ++i)
        m->node_count[i] = read_u32(b + 140 + 4 * i);
    for (int i = 0; i < 3; ++i)
        m->tile_count[i] = read_u32(b + 156 + 4 * i);
    m->codec = (uint16_t)(b[168] | b[169] << 8);
    m->padding = (uint16_t)(b[170] | b[171] << 8);
    m->version = read_u32(b + 172);
}

static pnanovdb_buf_t grid_buf(const skin_nvdb_grid_t *g)
{
    return pnanovdb_make_buf((uint32_t *)g->data, g->size / 4u);
}

static pnanovdb_grid_handle_t grid_handle(void)
{
    pnanovdb_grid_handle_t h;
    h.address = pnanovdb_address_null();
    return h;
}

/* Does [offset, offset + count × stride) fit in `size` bytes? (No overflow.) */
static int span_fits(uint64_t offset, uint64_t count, uint64_t stride, uint64_t size)
{
    if (offset > size)
        return 0;
    if (count == 0)
        return 1;
    return stride <= (size - offset) / count;
}

/* ---------------------------------------------------------------- one grid blob */

static skin_result_t check_blob(skin_context_t *ctx, const char *path, const nvdb_meta_record_t *m,
                                skin_nvdb_grid_t *g)
{
    pnanovdb_buf_t buf = grid_buf(g);
    pnanovdb_grid_handle_t grid = grid_handle();
    const char *name = g->name;
    if (g->size < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': %llu bytes, too small for a grid", path, name,
                          (unsigned long long)g->size);
    if (pnanovdb_grid_get_magic(buf, grid) != PNANOVDB_MAGIC_NUMBER)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': bad grid magic number", path, name);
    uint32_t version = pnanovdb_grid_get_version(buf, grid);
    if (pnanovdb_version_get_major(version) != PNANOVDB_MAJOR_VERSION_NUMBER)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': version %u.x, expected %u.x", path, name,
                          pnanovdb_version_get_major(version), PNANOVDB_MAJOR_VERSION_NUMBER);
    if (pnanovdb_grid_get_grid_size(buf, grid) != g->size)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': size %llu differs from the file's %llu", path,
                          name, (unsigned long long)pnanovdb_grid_get_grid_size(buf, grid),
                          (unsigned long long)g->size);
    g->grid_type = pnanovdb_grid_get_grid_type(buf, grid);
    g->grid_class = pnanovdb_grid_get_grid_class(buf, grid);
    if (g->grid_type != m->grid_type || g->grid_type == 0 || g->grid_type >= PNANOVDB_GRID_TYPE_END)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': grid type %u (record says %u)", path, name,
                          g->grid_type, m->grid_type);
    char blob_name[SKIN_NVDB_NAME_MAX];
    for (uint32_t w = 0; w < SKIN_NVDB_NAME_MAX / 4; ++w) {
        uint32_t word = pnanovdb_grid_get_grid_name(buf, grid, w);
        memcpy(blob_name + 4 * w, &word, 4);
    }
    blob_name[SKIN_NVDB_NAME_MAX - 1] = '\0';
    if (strcmp(blob_name, g->name) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': the blob is named '%s'", path, name, blob_name);
    for (uint32_t a = 0; a < 3; ++a) {
        g->voxel_size[a] = pnanovdb_grid_get_voxel_size(buf, grid, a);
        if (!(g->voxel_size[a] > 0.0) || !isfinite(g->voxel_size[a]))
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': voxel size %g", path, name, g->voxel_size[a]);
        g->world_min[a] = pnanovdb_grid_get_world_bbox(buf, grid, a);
        g->world_max[a] = pnanovdb_grid_get_world_bbox(buf, grid, a + 3);
    }
    /* The tree's nodes must lie inside the blob. */
    pnanovdb_tree_handle_t tree = pnanovdb_grid_get_tree(buf, grid);
    uint64_t tree_at = PNANOVDB_GRID_SIZE, room = g->size - tree_at;
    uint64_t off_leaf = pnanovdb_tree_get_node_offset_leaf(buf, tree);
    uint64_t off_lower = pnanovdb_tree_get_node_offset_lower(buf, tree);
    uint64_t off_upper = pnanovdb_tree_get_node_offset_upper(buf, tree);
    uint64_t off_root = pnanovdb_tree_get_node_offset_root(buf, tree);
    g->leaf_count = pnanovdb_tree_get_node_count_leaf(buf, tree);
    g->lower_count = pnanovdb_tree_get_node_count_lower(buf, tree);
    g->upper_count = pnanovdb_tree_get_node_count_upper(buf, tree);
    pnanovdb_grid_type_t type = g->grid_type;
    if (!span_fits(off_root, 1, PNANOVDB_GRID_TYPE_GET(type, root_size), room) ||
        (g->leaf_count && !span_fits(off_leaf, g->leaf_count, PNANOVDB_GRID_TYPE_GET(type, leaf_size), room)) ||
        (g->lower_count && !span_fits(off_lower, g->lower_count, PNANOVDB_GRID_TYPE_GET(type, lower_size), room)) ||
        (g->upper_count && !span_fits(off_upper, g->upper_count, PNANOVDB_GRID_TYPE_GET(type, upper_size), room)))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': tree nodes lie outside the grid's %llu bytes",
                          path, name, (unsigned long long)g->size);
    pnanovdb_root_handle_t root = pnanovdb_tree_get_root(buf, tree);
    g->root_tiles = pnanovdb_root_get_tile_count(buf, root);
    if (!span_fits(off_root + PNANOVDB_GRID_TYPE_GET(type, root_size), g->root_tiles,
                   PNANOVDB_GRID_TYPE_GET(type, root_tile_size), room))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': %u root tiles do not fit in the grid", path, name,
                          g->root_tiles);
    g->active_voxels = pnanovdb_tree_get_voxel_count(buf, tree);
    pnanovdb_coord_t lo = pnanovdb_root_get_bbox_min(buf, root), hi = pnanovdb_root_get_bbox_max(buf, root);
    g->index_min[0] = lo.x;
    g->index_min[1] = lo.y;
    g->index_min[2] = lo.z;
    g->index_max[0] = hi.x;
    g->index_max[1] = hi.y;
    g->index_max[2] = hi.z;
    if (g->grid_type == SKIN_NVDB_TYPE_FLOAT) {
        g->background = pnanovdb_read_float(
            buf, pnanovdb_address_offset(root.address, PNANOVDB_GRID_TYPE_GET(type, root_off_background)));
        g->value_min = pnanovdb_read_float(buf, pnanovdb_root_get_min_address(type, buf, root));
        g->value_max = pnanovdb_read_float(buf, pnanovdb_root_get_max_address(type, buf, root));
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- the file */

static skin_result_t read_exact(skin_context_t *ctx, const char *path, FILE *f, void *dst, uint64_t n,
                                const char *what)
{
    if (n && fread(dst, 1, (size_t)n, f) != (size_t)n)
        return skin_error(ctx, ferror(f) ? SKIN_ERR_IO : SKIN_ERR_BAD_INPUT, "%s: truncated in %s", path, what);
    return SKIN_OK;
}

static skin_result_t grow_grids(skin_context_t *ctx, const char *path, skin_nvdb_file_t *file, int more)
{
    if (file->grid_count + more > SKIN_NVDB_MAX_GRIDS)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: more than %d grids", path, SKIN_NVDB_MAX_GRIDS);
    skin_nvdb_grid_t *grids = realloc(file->grids, sizeof *grids * (size_t)(file->grid_count + more));
    if (!grids)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
    memset(grids + file->grid_count, 0, sizeof *grids * (size_t)more);
    file->grids = grids;
    return SKIN_OK;
}

/* One segment: header, `count` records with names, then the blobs. `*left` = bytes still unread. */
static skin_result_t read_segment(skin_context_t *ctx, const char *path, FILE *f, uint64_t *left,
                                  skin_nvdb_file_t *file)
{
    unsigned char header[NVDB_HEADER_BYTES];
    if (*left < NVDB_HEADER_BYTES)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: truncated (%llu stray bytes at the end)", path,
                          (unsigned long long)*left);
    skin_result_t rc = read_exact(ctx, path, f, header, NVDB_HEADER_BYTES, "a segment header");
    if (rc != SKIN_OK)
        return rc;
    *left -= NVDB_HEADER_BYTES;
    if (read_u64(header) != PNANOVDB_MAGIC_NUMBER)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a NanoVDB file (bad magic number)", path);
    uint32_t version = read_u32(header + 8);
    uint32_t count = (uint32_t)(header[12] | header[13] << 8), codec = (uint32_t)(header[14] | header[15] << 8);
    if (pnanovdb_version_get_major(version) != PNANOVDB_MAJOR_VERSION_NUMBER)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: NanoVDB version %u.%u, expected %u.x", path,
                          pnanovdb_version_get_major(version), pnanovdb_version_get_minor(version),
                          PNANOVDB_MAJOR_VERSION_NUMBER);
    if (codec != NVDB_CODEC_NONE)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: compressed (codec %u); write it uncompressed", path, codec);
    if (count == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: a segment with no grids", path);
    if (file->grid_count == 0)
        file->version = version;
    int first = file->grid_count;
    if ((rc = grow_grids(ctx, path, file, (int)count)) != SKIN_OK)
        return rc;
    nvdb_meta_record_t *records = calloc(count, sizeof *records);
    if (!records)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", path);
    for (uint32_t i = 0; i < count && rc == SKIN_OK; ++i) {
        unsigned char raw[NVDB_META_BYTES];
        skin_nvdb_grid_t *g = &file->grids[first + (int)i];
        file->grid_count++;
        if (*left < NVDB_META_BYTES)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: truncated in grid record %u", path, i);
        if (rc == SKIN_OK)
            rc = read_exact(ctx, path, f, raw, NVDB_META_BYTES, "a grid record");
        if (rc != SKIN_OK)
            break;
        *left -= NVDB_META_BYTES;
        parse_meta(raw, &records[i]);
        uint32_t ns = records[i].name_size;
        if (ns == 0 || ns > SKIN_NVDB_NAME_MAX || ns > *left)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid record %u: name of %u bytes", path, i, ns);
        if (rc == SKIN_OK)
            rc = read_exact(ctx, path, f, g->name, ns, "a grid name");
        if (rc == SKIN_OK && g->name[ns - 1] != '\0')
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid record %u: name not terminated", path, i);
        if (rc == SKIN_OK)
            *left -= ns;
    }
    for (uint32_t i = 0; i < count && rc == SKIN_OK; ++i) {
        skin_nvdb_grid_t *g = &file->grids[first + (int)i];
        const nvdb_meta_record_t *m = &records[i];
        if (m->codec != NVDB_CODEC_NONE || m->file_size != m->grid_size)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': stored compressed or resized", path, g->name);
        else if (m->grid_size > *left)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': truncated (%llu bytes claimed, %llu left)",
                            path, g->name, (unsigned long long)m->grid_size, (unsigned long long)*left);
        else if (m->grid_size % NVDB_ALIGN != 0)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': size %llu is not a multiple of %u", path, g->name,
                            (unsigned long long)m->grid_size, NVDB_ALIGN);
        if (rc != SKIN_OK)
            break;
        g->size = m->grid_size;
        g->data = aligned_alloc(NVDB_ALIGN, (size_t)g->size);
        if (!g->data) {
            rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: grid '%s': cannot allocate %llu bytes", path, g->name,
                            (unsigned long long)g->size);
            break;
        }
        rc = read_exact(ctx, path, f, g->data, g->size, "a grid");
        if (rc == SKIN_OK) {
            *left -= g->size;
            rc = check_blob(ctx, path, m, g);
        }
    }
    free(records);
    return rc;
}

skin_result_t skin_nvdb_read(skin_context_t *ctx, const char *path, skin_nvdb_file_t *file)
{
    memset(file, 0, sizeof *file);
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
    FILE *f = fopen(path, "rb");
    if (!f)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: cannot open: %s", path, strerror(errno));
    file->file_bytes = (uint64_t)st.st_size;
    uint64_t left = file->file_bytes;
    skin_result_t rc = SKIN_OK;
    if (left < NVDB_HEADER_BYTES)
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a NanoVDB file (%llu bytes)", path,
                        (unsigned long long)left);
    while (rc == SKIN_OK && left > 0)
        rc = read_segment(ctx, path, f, &left, file);
    fclose(f);
    if (rc != SKIN_OK)
        skin_nvdb_destroy(file);
    return rc;
}

void skin_nvdb_destroy(skin_nvdb_file_t *file)
{
    if (!file)
        return;
    for (int i = 0; i < file->grid_count; ++i)
        free(file->grids[i].data);
    free(file->grids);
    memset(file, 0, sizeof *file);
}

const skin_nvdb_grid_t *skin_nvdb_find(const skin_nvdb_file_t *file, const char *name)
{
    for (int i = 0; file && i < file->grid_count; ++i)
        if (strcmp(file->grids[i].name, name) == 0)
            return &file->grids[i];
    return NULL;
}

/* ---------------------------------------------------------------- lookups */

float skin_nvdb_value(const skin_nvdb_grid_t *grid, int32_t i, int32_t j, int32_t k, int *active)
{
    SKIN_ASSERT(grid->grid_type == SKIN_NVDB_TYPE_FLOAT);
    pnanovdb_buf_t buf = grid_buf(grid);
    pnanovdb_root_handle_t root = pnanovdb_tree_get_root(buf, pnanovdb_grid_get_tree(buf, grid_handle()));
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(&acc, root);
    pnanovdb_coord_t ijk = {i, j, k};
    pnanovdb_address_t address = pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_FLOAT, buf, &acc, &ijk);
    if (active)
        *active = (int)pnanovdb_readaccessor_is_active(PNANOVDB_GRID_TYPE_FLOAT, buf, &acc, &ijk);
    return pnanovdb_read_float(buf, address);
}

void skin_nvdb_world_to_index(const skin_nvdb_grid_t *grid, double x, double y, double z, double ijk[3])
{
    pnanovdb_buf_t buf = grid_buf(grid);
    pnanovdb_map_handle_t map = pnanovdb_grid_get_map(buf, grid_handle());
    double s[3] = {x - pnanovdb_map_get_vecd(buf, map, 0), y - pnanovdb_map_get_vecd(buf, map, 1),
                   z - pnanovdb_map_get_vecd(buf, map, 2)};
    for (uint32_t r = 0; r < 3; ++r)
        ijk[r] = s[0] * pnanovdb_map_get_invmatd(buf, map, 3 * r) + s[1] * pnanovdb_map_get_invmatd(buf, map, 3 * r + 1) +
                 s[2] * pnanovdb_map_get_invmatd(buf, map, 3 * r + 2);
}

float skin_nvdb_sample(const skin_nvdb_grid_t *grid, double x, double y, double z)
{
    SKIN_ASSERT(grid->grid_type == SKIN_NVDB_TYPE_FLOAT);
    double ijk[3];
    skin_nvdb_world_to_index(grid, x, y, z, ijk);
    pnanovdb_buf_t buf = grid_buf(grid);
    pnanovdb_root_handle_t root = pnanovdb_tree_get_root(buf, pnanovdb_grid_get_tree(buf, grid_handle()));
    pnanovdb_readaccessor_t acc;
    pnanovdb_readaccessor_init(&acc, root);
    int32_t base[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
        double fl = floor(ijk[a]);
        base[a] = (int32_t)fl;
        w[a] = ijk[a] - fl;
    }
    double sum = 0.0;
    for (int c = 0; c < 8; ++c) {
        pnanovdb_coord_t at = {base[0] + (c & 1), base[1] + ((c >> 1) & 1), base[2] + ((c >> 2) & 1)};
        double weight = ((c & 1) ? w[0] : 1.0 - w[0]) * (((c >> 1) & 1) ? w[1] : 1.0 - w[1]) *
                        (((c >> 2) & 1) ? w[2] : 1.0 - w[2]);
        pnanovdb_address_t address = pnanovdb_readaccessor_get_value_address(PNANOVDB_GRID_TYPE_FLOAT, buf, &acc, &at);
        sum += weight * (double)pnanovdb_read_float(buf, address);
    }
    return (float)sum;
}
