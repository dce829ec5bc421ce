/*
 * nvdb_load.c — reads .nvdb files and validates every byte the kernel's read accessor
 * can reach (see nvdb_load.h for the checks and the error convention).
 *
 * The file is read as a stream (from a FILE or from memory: the same code), so a grid
 * blob goes straight into its 32-byte aligned buffer and the file is never held twice.
 * Fields are decoded little-endian by hand from the raw records; inside a blob the
 * offsets are PNanoVDB's (PNANOVDB_*_OFF_*, the float grid type's node sizes), and every
 * address is checked against the blob size before it is read. The tree walk follows
 * exactly the links pnanovdb_readaccessor_get_value_address() follows — root tiles with a
 * child, then child-mask entries of upper and lower nodes — and requires each link to
 * land on a slot of the tree's node array for that level (NanoVDB stores the nodes of a
 * level contiguously), each slot reached at most once. Its cost is one pass over the
 * blob; nothing is recursive.
 */
#define _DEFAULT_SOURCE /* fileno, fstat, posix_memalign, madvise (MADV_HUGEPAGE) */
#include "skin/nvdb_load.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>

#define PNANOVDB_C
#include <nanovdb/PNanoVDB.h>

#define NVDB_HEADER_BYTES 16u
#define NVDB_RECORD_BYTES 176u
#define NVDB_ALIGN 32u
#define NVDB_HUGE_PAGE (2u << 20) /* bytes of a transparent huge page (x86-64, arm64 4K) */
#define NVDB_MAX_GRIDS 4096
#define NVDB_CHECKSUM_EMPTY 0xFFFFFFFFu

/* Node sizes and offsets of a float grid (PNanoVDB's table for PNANOVDB_GRID_TYPE_FLOAT). */
#define NVDB_ROOT_SIZE 64u
#define NVDB_ROOT_BACKGROUND 28u
#define NVDB_TILE_SIZE 32u
#define NVDB_TILE_VALUE 20u
#define NVDB_UPPER_SIZE 270400u
#define NVDB_UPPER_TABLE 8256u
#define NVDB_LOWER_SIZE 33856u
#define NVDB_LOWER_TABLE 1088u
#define NVDB_LEAF_SIZE 2144u
#define NVDB_LEAF_TABLE 96u

/* ---------------------------------------------------------------- byte decoding */

static uint32_t nvdb_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t nvdb_u64(const unsigned char *p) { return (uint64_t)nvdb_u32(p) | (uint64_t)nvdb_u32(p + 4) << 32; }

static double nvdb_f64(const unsigned char *p)
{
    uint64_t bits = nvdb_u64(p);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

/* Reads inside an aligned blob (the caller has checked offset + size <= blob size). */
static uint32_t blob_u32(const uint32_t *blob, uint64_t offset) { return nvdb_u32((const unsigned char *)blob + offset); }
static uint64_t blob_u64(const uint32_t *blob, uint64_t offset) { return nvdb_u64((const unsigned char *)blob + offset); }
static double blob_f64(const uint32_t *blob, uint64_t offset) { return nvdb_f64((const unsigned char *)blob + offset); }

static float blob_f32(const uint32_t *blob, uint64_t offset)
{
    uint32_t bits = blob_u32(blob, offset);
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

static const char *const nvdb_type_names[PNANOVDB_GRID_TYPE_END] = {
    "unknown", "float", "double", "int16", "int32", "int64", "vec3f", "vec3d", "mask", "half",
    "uint32",  "bool",  "rgba8",  "fp4",   "fp8",   "fp16",  "fpN",   "vec4f", "vec4d", "index"};

static const char *nvdb_type_name(uint32_t type)
{
    return type < PNANOVDB_GRID_TYPE_END ? nvdb_type_names[type] : "unknown";
}

/* Per tree level (0 leaves, 1 lower, 2 upper): the tree's offset and count fields, the node size. */
static const uint32_t nvdb_level_offset_field[3] = {PNANOVDB_TREE_OFF_NODE_OFFSET_LEAF,
                                                    PNANOVDB_TREE_OFF_NODE_OFFSET_LOWER,
                                                    PNANOVDB_TREE_OFF_NODE_OFFSET_UPPER};
static const uint32_t nvdb_level_count_field[3] = {PNANOVDB_TREE_OFF_NODE_COUNT_LEAF, PNANOVDB_TREE_OFF_NODE_COUNT_LOWER,
                                                   PNANOVDB_TREE_OFF_NODE_COUNT_UPPER};
static const uint32_t nvdb_level_node_size[3] = {NVDB_LEAF_SIZE, NVDB_LOWER_SIZE, NVDB_UPPER_SIZE};

/* ---------------------------------------------------------------- the byte source */

/* A file or a memory buffer, read front to back; `left` bytes remain. */
typedef struct nvdb_source {
    const char *name;           /* for messages */
    FILE *file;                 /* or NULL: read from bytes */
    const unsigned char *bytes; /* memory source */
    uint64_t offset, size;      /* position and total size */
} nvdb_source_t;

static uint64_t source_left(const nvdb_source_t *src) { return src->size - src->offset; }

/* Read n bytes (the caller has checked n <= source_left). */
static skin_result_t source_read(skin_context_t *ctx, nvdb_source_t *src, void *dst, uint64_t n)
{
    if (src->file) {
        if (n && fread(dst, 1, (size_t)n, src->file) != (size_t)n)
            return ferror(src->file) ? skin_error(ctx, SKIN_ERR_IO, "%s: read failed: %s", src->name, strerror(errno))
                                     : skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: file shrank while being read",
                                                  src->name);
    } else if (n) {
        memcpy(dst, src->bytes + src->offset, (size_t)n);
    }
    src->offset += n;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- records */

/* What the loader uses of a grid's 176-byte metadata record (NanoVDB io::MetaData). */
typedef struct nvdb_record {
    uint64_t grid_size, file_size;
    uint64_t voxel_count;    /* active voxels, as the tree records them */
    uint32_t grid_type, grid_class;
    double voxel_size[3];
    uint32_t name_size;
    uint32_t codec;
} nvdb_record_t;

static void nvdb_record_decode(const unsigned char *raw, nvdb_record_t *r)
{
    r->grid_size = nvdb_u64(raw + 0);
    r->file_size = nvdb_u64(raw + 8);
    r->voxel_count = nvdb_u64(raw + 24);
    r->grid_type = nvdb_u32(raw + 32);
    r->grid_class = nvdb_u32(raw + 36);
    for (int a = 0; a < 3; a++) {
        uint64_t bits = nvdb_u64(raw + 112 + 8 * a);
        memcpy(&r->voxel_size[a], &bits, sizeof bits);
    }
    r->name_size = nvdb_u32(raw + 136);
    r->codec = (uint32_t)raw[168] | (uint32_t)raw[169] << 8;
}

static skin_result_t grids_grow(skin_context_t *ctx, const char *name, skin_nvdb_grids_t *set, uint32_t more)
{
    if (set->count + (int64_t)more > NVDB_MAX_GRIDS)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: more than %d grids", name, NVDB_MAX_GRIDS);
    skin_nvdb_float_grid_t *grid = realloc(set->grid, sizeof *grid * (size_t)(set->count + (int)more));
    if (!grid)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", name);
    memset(grid + set->count, 0, sizeof *grid * more);
    set->grid = grid;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- CRC-32 (the grid's head checksum) */

/* NanoVDB's partial checksum: CRC-32 (IEEE, reflected) of grid + tree + root with its tiles, magic and
 * checksum excluded. The table is built per call: the head is about a kilobyte. */
static uint32_t nvdb_crc32(const unsigned char *bytes, uint64_t n)
{
    uint32_t table[256];
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ ((c & 1u) ? 0xEDB88320u : 0u);
        table[i] = c;
    }
    uint32_t crc = 0xFFFFFFFFu;
    for (uint64_t i = 0; i < n; i++)
        crc = table[(crc ^ bytes[i]) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

/* ---------------------------------------------------------------- one grid blob */

/* A node array of one tree level: `count` nodes of `node_size` bytes from `base`. */
typedef struct nvdb_level {
    uint64_t base;
    uint32_t count;
    uint32_t node_size;
    unsigned char *reached; /* one flag per node */
} nvdb_level_t;

/* The blob being validated and what the walk has found. */
typedef struct nvdb_blob {
    skin_context_t *ctx;
    const char *file;
    skin_nvdb_float_grid_t *grid;
    const uint32_t *data;
    uint64_t size;
    nvdb_level_t level[3]; /* 0 leaves, 1 lower, 2 upper */
} nvdb_blob_t;

static skin_result_t blob_error(nvdb_blob_t *b, const char *what)
{
    return skin_error(b->ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s': %s", b->file, b->grid->name, what);
}

/* Fold a stored value into the grid's range; 0 if it is not finite. */
static int blob_value(nvdb_blob_t *b, uint64_t offset)
{
    float v = blob_f32(b->data, offset);
    if (!isfinite(v))
        return 0;
    if (v < b->grid->value_min)
        b->grid->value_min = v;
    if (v > b->grid->value_max)
        b->grid->value_max = v;
    return 1;
}

/* Does [offset, offset + count × stride) fit in size bytes? (No overflow.) */
static int span_fits(uint64_t offset, uint64_t count, uint64_t stride, uint64_t size)
{
    return offset <= size && (count == 0 || stride <= (size - offset) / count);
}

/* The node of `level` that parent + child lands on: its index, or -1 if it is no unreached node slot. */
static int64_t blob_child(nvdb_blob_t *b, int level, uint64_t parent, int64_t child)
{
    nvdb_level_t *l = &b->level[level];
    if (child <= 0 || (uint64_t)child > b->size - parent)
        return -1;
    uint64_t at = parent + (uint64_t)child;
    if (at < l->base || (at - l->base) % l->node_size != 0)
        return -1;
    uint64_t index = (at - l->base) / l->node_size;
    if (index >= l->count || l->reached[index])
        return -1;
    l->reached[index] = 1;
    return (int64_t)index;
}

static skin_result_t blob_walk_leaf(nvdb_blob_t *b, uint64_t leaf)
{
    for (uint32_t n = 0; n < PNANOVDB_LEAF_TABLE_COUNT; n++) {
        if (!blob_value(b, leaf + NVDB_LEAF_TABLE + 4u * n))
            return blob_error(b, "a voxel value is not finite (NaN or infinity)");
    }
    return SKIN_OK;
}

/*
 * Entry n of an internal node (level 1 lower, 2 upper): a tile value (returns 0) or a child
 * that must be a node of the level below (returns 1, its offset in *child_at); -1 after an
 * error was recorded.
 */
static int blob_internal_entry(nvdb_blob_t *b, int level, uint64_t node, uint32_t n, uint64_t *child_at)
{
    uint64_t mask = node + (level == 2 ? PNANOVDB_UPPER_OFF_CHILD_MASK : PNANOVDB_LOWER_OFF_CHILD_MASK);
    uint64_t entry = node + (level == 2 ? NVDB_UPPER_TABLE : NVDB_LOWER_TABLE) + 8u * n;
    if (!((blob_u32(b->data, mask + 4u * (n >> 5)) >> (n & 31u)) & 1u)) {
        if (blob_value(b, entry))
            return 0;
        blob_error(b, "a tile value is not finite (NaN or infinity)");
        return -1;
    }
    int64_t child = blob_child(b, level - 1, node, (int64_t)blob_u64(b->data, entry));
    if (child < 0) {
        blob_error(b, level == 2 ? "an upper node's child offset does not lead to a lower node"
                                 : "a lower node's child offset does not lead to a leaf node");
        return -1;
    }
    *child_at = b->level[level - 1].base + (uint64_t)child * b->level[level - 1].node_size;
    return 1;
}

static skin_result_t blob_walk_lower(nvdb_blob_t *b, uint64_t lower)
{
    for (uint32_t n = 0; n < PNANOVDB_LOWER_TABLE_COUNT; n++) {
        uint64_t leaf = 0;
        int kind = blob_internal_entry(b, 1, lower, n, &leaf);
        skin_result_t rc = kind < 0 ? SKIN_ERR_BAD_INPUT : kind > 0 ? blob_walk_leaf(b, leaf) : SKIN_OK;
        if (rc != SKIN_OK)
            return rc;
    }
    return SKIN_OK;
}

static skin_result_t blob_walk_upper(nvdb_blob_t *b, uint64_t upper)
{
    for (uint32_t n = 0; n < PNANOVDB_UPPER_TABLE_COUNT; n++) {
        uint64_t lower = 0;
        int kind = blob_internal_entry(b, 2, upper, n, &lower);
        skin_result_t rc = kind < 0 ? SKIN_ERR_BAD_INPUT : kind > 0 ? blob_walk_lower(b, lower) : SKIN_OK;
        if (rc != SKIN_OK)
            return rc;
    }
    return SKIN_OK;
}

static skin_result_t blob_walk_root(nvdb_blob_t *b, uint64_t root, uint32_t tiles)
{
    if (!blob_value(b, root + NVDB_ROOT_BACKGROUND))
        return blob_error(b, "the background value is not finite");
    for (uint32_t i = 0; i < tiles; i++) {
        uint64_t tile = root + NVDB_ROOT_SIZE + (uint64_t)NVDB_TILE_SIZE * i;
        int64_t child = (int64_t)blob_u64(b->data, tile + PNANOVDB_ROOT_TILE_OFF_CHILD);
        if (child == 0) {
            if (!blob_value(b, tile + NVDB_TILE_VALUE))
                return blob_error(b, "a root tile value is not finite (NaN or infinity)");
            continue;
        }
        int64_t upper = blob_child(b, 2, root, child);
        if (upper < 0)
            return blob_error(b, "a root tile's child offset does not lead to an upper node");
        skin_result_t rc = blob_walk_upper(b, b->level[2].base + (uint64_t)upper * NVDB_UPPER_SIZE);
        if (rc != SKIN_OK)
            return rc;
    }
    return SKIN_OK;
}

/* The index-to-world map: finite, and the float inverse really inverts the float matrix. */
static int blob_map_valid(const uint32_t *data)
{
    float mat[9], inv[9];
    for (int i = 0; i < 9; i++) {
        mat[i] = blob_f32(data, PNANOVDB_GRID_OFF_MAP + PNANOVDB_MAP_OFF_MATF + 4u * (uint32_t)i);
        inv[i] = blob_f32(data, PNANOVDB_GRID_OFF_MAP + PNANOVDB_MAP_OFF_INVMATF + 4u * (uint32_t)i);
        if (!isfinite(mat[i]) || !isfinite(inv[i]))
            return 0;
    }
    for (int i = 0; i < 3; i++) {
        if (!isfinite(blob_f32(data, PNANOVDB_GRID_OFF_MAP + PNANOVDB_MAP_OFF_VECF + 4u * (uint32_t)i)))
            return 0;
        for (int j = 0; j < 3; j++) {
            double sum = 0.0, scale = 0.0;
            for (int k = 0; k < 3; k++) {
                sum += (double)mat[3 * i + k] * inv[3 * k + j];
                scale += fabs((double)mat[3 * i + k] * inv[3 * k + j]);
            }
            if (!(fabs(sum - (i == j ? 1.0 : 0.0)) <= 1e-4 * (scale > 1.0 ? scale : 1.0)))
                return 0;
        }
    }
    return 1;
}

/* The grid header against the record, the map, and the tree's node arrays; the root's offset in *root. */
static skin_result_t blob_check_header(nvdb_blob_t *b, uint32_t record_type, uint64_t *root, uint32_t *tiles)
{
    const uint32_t *d = b->data;
    if (b->size < PNANOVDB_GRID_SIZE + PNANOVDB_TREE_SIZE + NVDB_ROOT_SIZE)
        return blob_error(b, "too small to hold a grid");
    if (blob_u64(d, PNANOVDB_GRID_OFF_MAGIC) != PNANOVDB_MAGIC_NUMBER)
        return blob_error(b, "bad grid magic number");
    if (pnanovdb_version_get_major(blob_u32(d, PNANOVDB_GRID_OFF_VERSION)) != PNANOVDB_MAJOR_VERSION_NUMBER)
        return blob_error(b, "grid version is not NanoVDB 32.x");
    if (blob_u64(d, PNANOVDB_GRID_OFF_GRID_SIZE) != b->size)
        return blob_error(b, "the grid's own size differs from its file record");
    uint32_t type = blob_u32(d, PNANOVDB_GRID_OFF_GRID_TYPE);
    if (type != PNANOVDB_GRID_TYPE_FLOAT || type != record_type)
        return blob_error(b, "the grid's own type is not float or differs from its file record");
    for (uint32_t a = 0; a < 3; a++) {
        b->grid->voxel_size[a] = blob_f64(d, PNANOVDB_GRID_OFF_VOXEL_SIZE + 8u * a);
        if (!(b->grid->voxel_size[a] > 0.0) || !isfinite(b->grid->voxel_size[a]))
            return blob_error(b, "voxel size is not positive and finite");
    }
    if (!blob_map_valid(d))
        return blob_error(b, "the index-to-world map is not finite or not invertible");
    uint64_t tree = PNANOVDB_GRID_SIZE, room = b->size - tree;
    uint64_t root_offset = blob_u64(d, tree + PNANOVDB_TREE_OFF_NODE_OFFSET_ROOT);
    if (!span_fits(root_offset, 1, NVDB_ROOT_SIZE, room) || (tree + root_offset) % NVDB_ALIGN != 0)
        return blob_error(b, "the root node lies outside the grid");
    *root = tree + root_offset;
    *tiles = blob_u32(d, *root + PNANOVDB_ROOT_OFF_TABLE_SIZE);
    if (!span_fits(*root + NVDB_ROOT_SIZE, *tiles, NVDB_TILE_SIZE, b->size))
        return blob_error(b, "the root's tiles do not fit in the grid");
    for (int l = 0; l < 3; l++) {
        uint64_t offset = blob_u64(d, tree + nvdb_level_offset_field[l]);
        b->level[l].count = blob_u32(d, tree + nvdb_level_count_field[l]);
        b->level[l].node_size = nvdb_level_node_size[l];
        b->level[l].base = tree + (offset <= room ? offset : room);
        if (b->level[l].count && (!span_fits(offset, b->level[l].count, nvdb_level_node_size[l], room) ||
                                  b->level[l].base % NVDB_ALIGN != 0))
            return blob_error(b, "the tree's node arrays lie outside the grid");
    }
    return SKIN_OK;
}

static skin_result_t blob_check_checksum(nvdb_blob_t *b, uint64_t root, uint32_t tiles)
{
    uint32_t head = (uint32_t)blob_u64(b->data, PNANOVDB_GRID_OFF_CHECKSUM);
    if (head == NVDB_CHECKSUM_EMPTY)
        return SKIN_OK;
    uint64_t end = root + NVDB_ROOT_SIZE + (uint64_t)NVDB_TILE_SIZE * tiles;
    if (nvdb_crc32((const unsigned char *)b->data + PNANOVDB_GRID_OFF_VERSION, end - PNANOVDB_GRID_OFF_VERSION) != head)
        return blob_error(b, "checksum mismatch in the grid's header, tree or root (corrupt file)");
    return SKIN_OK;
}

static void blob_describe(nvdb_blob_t *b, uint64_t root)
{
    skin_nvdb_float_grid_t *g = b->grid;
    g->grid_class = blob_u32(b->data, PNANOVDB_GRID_OFF_GRID_CLASS);
    g->background = blob_f32(b->data, root + NVDB_ROOT_BACKGROUND);
    g->active_voxels = blob_u64(b->data, PNANOVDB_GRID_SIZE + PNANOVDB_TREE_OFF_VOXEL_COUNT);
    for (uint32_t a = 0; a < 3; a++) {
        g->index_min[a] = (int32_t)blob_u32(b->data, root + PNANOVDB_ROOT_OFF_BBOX_MIN + 4u * a);
        g->index_max[a] = (int32_t)blob_u32(b->data, root + PNANOVDB_ROOT_OFF_BBOX_MAX + 4u * a);
    }
}

static skin_result_t blob_validate(skin_context_t *ctx, const char *file, skin_nvdb_float_grid_t *grid,
                                   uint32_t record_type)
{
    nvdb_blob_t b = {ctx, file, grid, grid->data, grid->size, {{0, 0, 0, NULL}, {0, 0, 0, NULL}, {0, 0, 0, NULL}}};
    grid->value_min = INFINITY;
    grid->value_max = -INFINITY;
    uint64_t root = 0;
    uint32_t tiles = 0;
    skin_result_t rc = blob_check_header(&b, record_type, &root, &tiles);
    if (rc == SKIN_OK)
        rc = blob_check_checksum(&b, root, tiles);
    for (int l = 0; l < 3 && rc == SKIN_OK; l++) {
        b.level[l].reached = calloc(b.level[l].count ? b.level[l].count : 1, 1);
        if (!b.level[l].reached)
            rc = skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", file);
    }
    if (rc == SKIN_OK)
        rc = blob_walk_root(&b, root, tiles);
    if (rc == SKIN_OK)
        blob_describe(&b, root);
    for (int l = 0; l < 3; l++)
        free(b.level[l].reached);
    return rc;
}

/* ---------------------------------------------------------------- segments */

static skin_result_t segment_header(skin_context_t *ctx, nvdb_source_t *src, int first, uint32_t *count)
{
    unsigned char h[NVDB_HEADER_BYTES];
    if (source_left(src) < NVDB_HEADER_BYTES)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: truncated: %llu stray bytes where a segment header should be",
                          src->name, (unsigned long long)source_left(src));
    skin_result_t rc = source_read(ctx, src, h, NVDB_HEADER_BYTES);
    if (rc != SKIN_OK)
        return rc;
    uint64_t magic = nvdb_u64(h);
    if (magic != PNANOVDB_MAGIC_NUMBER) {
        unsigned char swapped[8];
        for (int i = 0; i < 8; i++)
            swapped[i] = h[7 - i];
        if (nvdb_u64(swapped) == PNANOVDB_MAGIC_NUMBER)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: byte-swapped NanoVDB file (big-endian), not supported",
                              src->name);
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, first ? "%s: not a NanoVDB file (bad magic number)"
                                                         : "%s: bad magic number in a later segment (corrupt file)",
                          src->name);
    }
    uint32_t version = nvdb_u32(h + 8);
    if (pnanovdb_version_get_major(version) != PNANOVDB_MAJOR_VERSION_NUMBER)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: NanoVDB version %u.%u.%u; this build reads %u.x", src->name,
                          pnanovdb_version_get_major(version), pnanovdb_version_get_minor(version),
                          pnanovdb_version_get_patch(version), PNANOVDB_MAJOR_VERSION_NUMBER);
    *count = (uint32_t)h[12] | (uint32_t)h[13] << 8;
    uint32_t codec = (uint32_t)h[14] | (uint32_t)h[15] << 8;
    if (codec == 1 || codec == 2)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grids are %s-compressed; write the .nvdb uncompressed",
                          src->name, codec == 1 ? "ZIP" : "BLOSC");
    if (codec != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: unknown codec %u in a segment header", src->name, codec);
    if (*count == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: a segment header announces no grids", src->name);
    return SKIN_OK;
}

/* Record i of a segment: fixed part and name, checked against the bytes left. */
static skin_result_t segment_record(skin_context_t *ctx, nvdb_source_t *src, skin_nvdb_float_grid_t *grid,
                                    nvdb_record_t *r)
{
    unsigned char raw[NVDB_RECORD_BYTES];
    if (source_left(src) < NVDB_RECORD_BYTES)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: truncated in a grid record", src->name);
    skin_result_t rc = source_read(ctx, src, raw, NVDB_RECORD_BYTES);
    if (rc != SKIN_OK)
        return rc;
    nvdb_record_decode(raw, r);
    if (r->name_size == 0 || r->name_size > SKIN_NVDB_GRID_NAME_MAX || r->name_size > source_left(src))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: a grid record's name of %u bytes is missing or too long",
                          src->name, r->name_size);
    if ((rc = source_read(ctx, src, grid->name, r->name_size)) != SKIN_OK)
        return rc;
    int printable = grid->name[r->name_size - 1] == '\0' && strlen(grid->name) + 1 == r->name_size;
    for (uint32_t i = 0; printable && i + 1 < r->name_size; i++)
        printable = (unsigned char)grid->name[i] >= 0x20 && grid->name[i] != 0x7f;
    if (!printable) {
        grid->name[0] = '\0';
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: a grid record's name is malformed", src->name);
    }
    if (r->grid_type != PNANOVDB_GRID_TYPE_FLOAT)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' holds %s values; only float grids can be rendered",
                          src->name, grid->name, nvdb_type_name(r->grid_type));
    if (r->codec != 0 || r->file_size != r->grid_size)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' is stored compressed; write the .nvdb uncompressed",
                          src->name, grid->name);
    if (r->grid_size % NVDB_ALIGN != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' declares %llu bytes, not a multiple of %u",
                          src->name, grid->name, (unsigned long long)r->grid_size, NVDB_ALIGN);
    return SKIN_OK;
}

/* Memory for a blob: 32-byte aligned, and a large one in transparent huge pages where the
 * kernel offers them (madvise mode): the renderer reads the grids at random, and with
 * 4 KiB pages a head's 200 MiB of grids miss the TLB on most lookups; its copy from the
 * file also takes 512 times fewer page faults. free() releases either. */
static void *blob_alloc(uint64_t size)
{
    if (size < NVDB_HUGE_PAGE)
        return aligned_alloc(NVDB_ALIGN, (size_t)size);
    void *p = NULL;
    if (posix_memalign(&p, NVDB_HUGE_PAGE, (size_t)size) != 0)
        return NULL;
#ifdef MADV_HUGEPAGE /* Linux */
    madvise(p, (size_t)(size / NVDB_HUGE_PAGE * NVDB_HUGE_PAGE), MADV_HUGEPAGE); /* advice: failure is harmless */
#endif
    return p;
}

/* A grid's blob: fits in what is left, goes into aligned memory, passes validation. */
static skin_result_t segment_blob(skin_context_t *ctx, nvdb_source_t *src, skin_nvdb_float_grid_t *grid,
                                  const nvdb_record_t *r)
{
    if (r->grid_size > source_left(src))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: grid '%s' declares %llu bytes but only %llu remain in the file",
                          src->name, grid->name, (unsigned long long)r->grid_size,
                          (unsigned long long)source_left(src));
    uint32_t *data = r->grid_size ? blob_alloc(r->grid_size) : NULL;
    if (!data)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: grid '%s': cannot allocate %llu bytes", src->name, grid->name,
                          (unsigned long long)r->grid_size);
    grid->data = data;
    grid->size = r->grid_size;
    skin_result_t rc = source_read(ctx, src, data, r->grid_size);
    if (rc == SKIN_OK)
        rc = blob_validate(ctx, src->name, grid, r->grid_type);
    /* The record is written from the grid: any disagreement is corruption in one of them. */
    if (rc == SKIN_OK && (r->voxel_count != grid->active_voxels || r->grid_class != grid->grid_class ||
                          r->voxel_size[0] != grid->voxel_size[0] || r->voxel_size[1] != grid->voxel_size[1] ||
                          r->voxel_size[2] != grid->voxel_size[2]))
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT,
                        "%s: grid '%s': its file record disagrees with the grid (voxel count, class or voxel size; "
                        "corrupt file)", src->name, grid->name);
    return rc;
}

static skin_result_t segment_read(skin_context_t *ctx, nvdb_source_t *src, skin_nvdb_grids_t *set)
{
    uint32_t count = 0;
    skin_result_t rc = segment_header(ctx, src, set->count == 0, &count);
    if (rc == SKIN_OK)
        rc = grids_grow(ctx, src->name, set, count);
    if (rc != SKIN_OK)
        return rc;
    nvdb_record_t *records = calloc(count, sizeof *records);
    if (!records)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", src->name);
    int first = set->count;
    set->count += (int)count; /* zeroed entries: destroy frees whatever got allocated */
    for (uint32_t i = 0; i < count && rc == SKIN_OK; i++)
        rc = segment_record(ctx, src, &set->grid[first + (int)i], &records[i]);
    for (uint32_t i = 0; i < count && rc == SKIN_OK; i++)
        rc = segment_blob(ctx, src, &set->grid[first + (int)i], &records[i]);
    free(records);
    return rc;
}

static skin_result_t nvdb_read_all(skin_context_t *ctx, nvdb_source_t *src, skin_nvdb_grids_t **out)
{
    *out = NULL;
    skin_nvdb_grids_t *set = calloc(1, sizeof *set);
    if (!set)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", src->name);
    skin_result_t rc = SKIN_OK;
    if (src->size < NVDB_HEADER_BYTES)
        rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a NanoVDB file (%llu bytes)", src->name,
                        (unsigned long long)src->size);
    while (rc == SKIN_OK && source_left(src) > 0)
        rc = segment_read(ctx, src, set);
    if (rc != SKIN_OK) {
        skin_nvdb_grids_destroy(&set);
        return rc;
    }
    *out = set;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- public */

skin_result_t skin_nvdb_parse(skin_context_t *ctx, const char *name, const void *bytes, size_t size,
                              skin_nvdb_grids_t **out)
{
    nvdb_source_t src = {name, NULL, bytes, 0, size};
    return nvdb_read_all(ctx, &src, out);
}

skin_result_t skin_nvdb_load(skin_context_t *ctx, const char *path, skin_nvdb_grids_t **out)
{
    *out = NULL;
    FILE *f = fopen(path, "rb");
    if (!f)
        return skin_error(ctx, errno == ENOENT ? SKIN_ERR_NOT_FOUND : SKIN_ERR_IO, "%s: cannot open: %s", path,
                          strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: not a regular file", path);
    }
    nvdb_source_t src = {path, f, NULL, 0, (uint64_t)st.st_size};
    skin_result_t rc = nvdb_read_all(ctx, &src, out);
    fclose(f);
    return rc;
}

void skin_nvdb_grids_destroy(skin_nvdb_grids_t **grids)
{
    if (!grids || !*grids)
        return;
    for (int i = 0; i < (*grids)->count; i++)
        free((void *)(*grids)->grid[i].data);
    free((*grids)->grid);
    free(*grids);
    *grids = NULL;
}

const skin_nvdb_float_grid_t *skin_nvdb_grids_find(const skin_nvdb_grids_t *grids, const char *name)
{
    for (int i = 0; grids && i < grids->count; i++) {
        if (strcmp(grids->grid[i].name, name) == 0)
            return &grids->grid[i];
    }
    return NULL;
}
