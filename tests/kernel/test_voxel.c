/*
 * test_voxel.c — the voxel medium: the validating .nvdb loader (nvdb_load.c), the volume
 * build (voxel_volume.c), sampling, majorant blocks and the DDA (voxel.c), and tracking
 * through it (medium.c + tracking.c).
 *
 * Fixtures come from make_nvdb (NanoVDB's GridBuilder; its path is compiled in as
 * SKIN_MAKE_NVDB): a sphere SDF narrow band with linear melanin, blend, thickness fields on
 * the shell and linear hemoglobin, oxygenation fields on a coarser, shifted dermis grid.
 * The analytic fields below repeat make_nvdb.cpp's.
 *
 * Physics and geometry that cannot lie: trilinear interpolation reproduces a linear field
 * exactly; the layer rule sdf > -t against the analytic sphere; coefficients against
 * skin_bio_compute (double, mm⁻¹, independent of the kernel's float mixing); every block's
 * bounds hold at random points; the DDA's segments tile every ray and their bounds hold
 * inside them; ratio, residual-ratio and delta tracking reproduce exp(-τ) of a fine
 * quadrature within 4 standard errors. Corrupt files (truncations, flipped header bits,
 * bad magic, sizes beyond the file, non-float grids, broken child offsets, a bad
 * checksum, NaN values, random bit flips) are refused with one line naming the file, or
 * accepted and then safe to sample.
 *
 * SKIN_VOXEL_TEST_SAMPLE_DIVISOR (an integer >= 1; memcheck_voxel's 10) divides the
 * transmittance estimates' samples: valgrind then watches the same code paths at a tenth
 * of their cost (they were 40 % of its run); agreement is still asserted, power is not
 * (the plain test_voxel and the sanitizer build assert it with every sample).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "stats.h"
#include "skin/bio.h"
#include "skin/medium.h"
#include "skin/nvdb_load.h"
#include "skin/rng.h"
#include "skin/tracking.h"
#include "skin/voxel.h"
#include "skin/voxel_volume.h"

#ifndef SKIN_MAKE_NVDB
#error "SKIN_MAKE_NVDB must name the fixture tool"
#endif

#define SEED 20250311u
#define UNIT_MM 0.1 /* one scene unit is 0.1 mm: the default 0.1 mm epidermis is 1 unit */

/* ---------------------------------------------------------------- the analytic fixture */

static const double CENTER[3] = {0.3, -0.2, 0.1};
static const double RADIUS = 8.0;
static const double SHELL_VOXEL = 0.5;
static const double SHELL_ORIGIN[3] = {-15.57, -16.27, -15.85};

static double dist(skin_vec3_t p)
{
    double x = p.x - CENTER[0], y = p.y - CENTER[1], z = p.z - CENTER[2];
    return sqrt(x * x + y * y + z * z) - RADIUS;
}

static double melanin_at(skin_vec3_t p)
{
    return 0.30 + 0.012 * (p.x - CENTER[0]) - 0.006 * (p.y - CENTER[1]) + 0.009 * (p.z - CENTER[2]);
}
static double blend_at(skin_vec3_t p)
{
    return 0.50 + 0.015 * (p.x - CENTER[0]) + 0.010 * (p.y - CENTER[1]) - 0.012 * (p.z - CENTER[2]);
}
static double thickness_mm_at(skin_vec3_t p) { return 0.10 + 0.002 * (p.z - CENTER[2]); }
static double hemoglobin_at(skin_vec3_t p)
{
    return 0.05 + 0.002 * (p.x - CENTER[0]) + 0.003 * (p.y - CENTER[1]) - 0.001 * (p.z - CENTER[2]);
}
static double oxygenation_at(skin_vec3_t p) { return 0.70 + 0.010 * (p.x - CENTER[0]); }

/* A point at signed distance d from the surface in direction u (unit). */
static skin_vec3_t at_depth(skin_vec3_t u, double d)
{
    double r = RADIUS + d;
    return skin_vec3((float)(CENTER[0] + r * u.x), (float)(CENTER[1] + r * u.y), (float)(CENTER[2] + r * u.z));
}

static skin_vec3_t random_unit(skin_rng_t *rng)
{
    float z = 2.0f * skin_rng_uniform(rng) - 1.0f, phi = 2.0f * SKIN_PI * skin_rng_uniform(rng);
    float s = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    return skin_vec3(s * cosf(phi), s * sinf(phi), z);
}

static float uniform_in(skin_rng_t *rng, double lo, double hi) { return (float)(lo + (hi - lo) * skin_rng_uniform(rng)); }

/* ---------------------------------------------------------------- fixture files */

static char fixture_dir[512];

static void fixture_path(char *out, size_t size, const char *file)
{
    snprintf(out, size, "%s/%s", fixture_dir, file);
}

static int make_fixtures(void)
{
    const char *tmp = getenv("SKIN_TEST_TMP");
    snprintf(fixture_dir, sizeof fixture_dir, "%s/voxel_fixture_%ld", tmp && *tmp ? tmp : "/tmp", (long)getpid());
    mkdir(fixture_dir, 0777);
    char command[1200];
    snprintf(command, sizeof command, "'%s' '%s'", SKIN_MAKE_NVDB, fixture_dir);
    return system(command) == 0;
}

static void remove_fixtures(void)
{
    const char *files[] = {"sphere.nvdb", "sphere_full.nvdb", "int_grid.nvdb", "bad_melanin.nvdb", "truncated.nvdb"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[700];
        fixture_path(path, sizeof path, files[i]);
        remove(path);
    }
    rmdir(fixture_dir);
}

static unsigned char *read_bytes(const char *file, size_t *size)
{
    char path[700];
    fixture_path(path, sizeof path, file);
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *bytes = malloc(n > 0 ? (size_t)n : 1);
    *size = bytes && n > 0 && fread(bytes, 1, (size_t)n, f) == (size_t)n ? (size_t)n : 0;
    fclose(f);
    return bytes;
}

/* Loaded grids and a volume built from them (the grids outlive the volume). */
typedef struct fixture {
    skin_nvdb_grids_t *grids;
    skin_voxel_volume_t *volume;
    skin_medium_t medium;
} fixture_t;

static int fixture_open(fixture_t *fx, const char *file, int block_size)
{
    char path[700];
    fixture_path(path, sizeof path, file);
    skin_context_t ctx = {0};
    memset(fx, 0, sizeof *fx);
    skin_voxel_params_t params = skin_voxel_params_default();
    params.unit_mm = UNIT_MM;
    params.block_size = block_size;
    if (skin_nvdb_load(&ctx, path, &fx->grids) != SKIN_OK ||
        skin_voxel_volume_create(&ctx, path, fx->grids, &params, &fx->volume) != SKIN_OK) {
        fprintf(stderr, "    cannot open fixture: %s\n", ctx.message);
        return 0;
    }
    skin_medium_init_voxel(&fx->medium, fx->volume);
    return skin_medium_commit(&fx->medium) == NULL;
}

static void fixture_close(fixture_t *fx)
{
    skin_voxel_volume_destroy(&fx->volume);
    skin_nvdb_grids_destroy(&fx->grids);
}

/* ---------------------------------------------------------------- byte surgery on sphere.nvdb */

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--)
        v = v << 8 | p[i];
    return v;
}
static uint32_t get_u32(const unsigned char *p) { return (uint32_t)get_u64(p) & 0xFFFFFFFFu; }
static void put_u64(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

/* Where things are in the first segment of a file: record i at rec[i], blob i at blob[i]. */
typedef struct layout {
    size_t rec[8], blob[8];
    int count;
} layout_t;

static layout_t first_segment(const unsigned char *b)
{
    layout_t l;
    l.count = (int)(b[12] | b[13] << 8);
    size_t at = 16;
    for (int i = 0; i < l.count && i < 8; i++) {
        l.rec[i] = at;
        at += 176 + get_u32(b + at + 136);
    }
    for (int i = 0; i < l.count && i < 8; i++) {
        l.blob[i] = at;
        at += (size_t)get_u64(b + l.rec[i]);
    }
    return l;
}

/* Offset (in the file) of tree field `field` of blob i's tree, resolved to a node address. */
static size_t tree_node(const unsigned char *b, size_t blob, unsigned field)
{
    return blob + 672 + (size_t)get_u64(b + blob + 672 + field);
}

/* Table entry of the first child-mask bit of an internal node (mask and table offsets given). */
static size_t first_child_entry(const unsigned char *b, size_t node, size_t mask_off, size_t table_off, int entries)
{
    for (int n = 0; n < entries; n++) {
        if ((get_u32(b + node + mask_off + 4 * (size_t)(n >> 5)) >> (n & 31)) & 1u)
            return node + table_off + 8 * (size_t)n;
    }
    return 0;
}

static int one_line_naming(const char *message, const char *name)
{
    size_t n = strlen(name);
    return strncmp(message, name, n) == 0 && message[n] == ':' && message[n + 1] == ' ' && !strchr(message, '\n') &&
           strlen(message) > n + 3;
}

/* Parse must fail with one line that names the buffer (and contains `expect` when given). */
static void expect_reject(const char *what, const unsigned char *bytes, size_t size, const char *expect)
{
    skin_context_t ctx = {0};
    skin_nvdb_grids_t *grids = NULL;
    skin_result_t rc = skin_nvdb_parse(&ctx, "corrupt.nvdb", bytes, size, &grids);
    int ok = SKIN_CHECK(rc == SKIN_ERR_BAD_INPUT) & SKIN_CHECK(grids == NULL);
    ok &= SKIN_CHECK(one_line_naming(ctx.message, "corrupt.nvdb"));
    if (expect)
        ok &= SKIN_CHECK(strstr(ctx.message, expect) != NULL);
    if (!ok)
        fprintf(stderr, "    %s: rc %d, message \"%s\"\n", what, (int)rc, ctx.message);
    skin_nvdb_grids_destroy(&grids);
}

/* ---------------------------------------------------------------- loader */

static void test_loader_accepts_fixtures(void)
{
    static const char *names[6] = {"sdf", "melanin", "blend", "hemoglobin", "thickness", "oxygenation"};
    const char *files[2] = {"sphere.nvdb", "sphere_full.nvdb"};
    for (int k = 0; k < 2; k++) {
        char path[700];
        fixture_path(path, sizeof path, files[k]);
        skin_context_t ctx = {0};
        skin_nvdb_grids_t *grids = NULL;
        if (!SKIN_CHECK(skin_nvdb_load(&ctx, path, &grids) == SKIN_OK)) {
            fprintf(stderr, "    %s\n", ctx.message);
            continue;
        }
        SKIN_CHECK(grids->count == (k ? 6 : 4)); /* sphere.nvdb: two segments, 3 + 1 grids */
        for (int i = 0; i < grids->count; i++) {
            const skin_nvdb_float_grid_t *g = &grids->grid[i];
            SKIN_CHECK(strcmp(g->name, names[i]) == 0);
            SKIN_CHECK((uintptr_t)g->data % 32 == 0 && g->size % 32 == 0);
            SKIN_CHECK(g->value_min <= g->value_max && g->active_voxels > 0);
            SKIN_CHECK(skin_nvdb_grids_find(grids, names[i]) == g);
        }
        const skin_nvdb_float_grid_t *sdf = skin_nvdb_grids_find(grids, "sdf");
        SKIN_CHECK_NEAR(sdf->background, 1.5, 1e-6);
        SKIN_CHECK_NEAR(sdf->value_min, -1.5, 1e-6);
        SKIN_CHECK_NEAR(sdf->voxel_size[0], SHELL_VOXEL, 1e-12);
        SKIN_CHECK(sdf->grid_class == 1); /* level set */
        SKIN_CHECK(skin_nvdb_grids_find(grids, "nothing") == NULL);
        /* The same bytes from memory give the same grids. */
        size_t size = 0;
        unsigned char *bytes = read_bytes(files[k], &size);
        skin_nvdb_grids_t *again = NULL;
        SKIN_CHECK(bytes && skin_nvdb_parse(&ctx, "memory", bytes, size, &again) == SKIN_OK);
        if (again) {
            SKIN_CHECK(again->count == grids->count);
            for (int i = 0; i < again->count && i < grids->count; i++)
                SKIN_CHECK(again->grid[i].size == grids->grid[i].size &&
                           memcmp(again->grid[i].data, grids->grid[i].data, (size_t)again->grid[i].size) == 0);
        }
        skin_nvdb_grids_destroy(&again);
        skin_nvdb_grids_destroy(&grids);
        SKIN_CHECK(grids == NULL);
        free(bytes);
    }
    skin_nvdb_grids_destroy(NULL);
}

static void test_loader_rejects_corrupt_files(void)
{
    size_t size = 0;
    unsigned char *good = read_bytes("sphere.nvdb", &size);
    if (!SKIN_CHECK(good && size > 100000))
        return;
    unsigned char *b = malloc(size);
    layout_t l = first_segment(good);
    SKIN_CHECK(l.count == 3);
#define RESET() memcpy(b, good, size)

    /* Truncations: everywhere from the header to the last byte. */
    size_t cuts[] = {0, 8, 15, 16, 100, l.blob[0] - 3, l.blob[0] + 700, l.blob[1] + 5000, size / 2, size - 16,
                     size - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        RESET();
        expect_reject("truncated", b, cuts[i], NULL);
    }
    /* Wrong magic, and a byte-swapped one. */
    RESET();
    b[0] ^= 0x20;
    expect_reject("wrong magic", b, size, "not a NanoVDB file");
    RESET();
    for (int i = 0; i < 8; i++)
        b[i] = good[7 - i];
    expect_reject("byte-swapped magic", b, size, "byte-swapped");
    /* Flipped header bits: major version, grid count (both ways), codec. */
    RESET();
    b[11] ^= 0x04; /* version bit 26: major 32 -> 0 */
    expect_reject("version bit", b, size, "version");
    RESET();
    b[12] ^= 0x01; /* 3 grids -> 2: the third record is read as a blob */
    expect_reject("grid count down", b, size, NULL);
    RESET();
    b[12] ^= 0x04; /* 3 -> 7 */
    expect_reject("grid count up", b, size, NULL);
    RESET();
    b[14] = 1;
    expect_reject("zip codec", b, size, "ZIP-compressed");
    RESET();
    b[14] = 2;
    expect_reject("blosc codec", b, size, "BLOSC-compressed");
    RESET();
    b[15] = 0x80;
    expect_reject("unknown codec", b, size, "codec");
    /* A later segment's header (hemoglobin's) with a bad magic. */
    RESET();
    b[l.blob[2] + (size_t)get_u64(good + l.rec[2])] ^= 0x01;
    expect_reject("second segment magic", b, size, "later segment");
    /* Sizes beyond the file, and sizes that disagree with the blob. */
    RESET();
    put_u64(b + l.rec[0], (uint64_t)size * 4 & ~(uint64_t)31);
    put_u64(b + l.rec[0] + 8, (uint64_t)size * 4 & ~(uint64_t)31);
    expect_reject("grid size beyond the file", b, size, "remain in the file");
    RESET();
    put_u64(b + l.rec[0], get_u64(good + l.rec[0]) + 32);
    put_u64(b + l.rec[0] + 8, get_u64(good + l.rec[0]) + 32);
    expect_reject("grid size off by 32", b, size, NULL);
    RESET();
    put_u64(b + l.rec[1] + 8, get_u64(good + l.rec[1]) - 32);
    expect_reject("file size differs from grid size", b, size, "compressed");
    RESET();
    b[l.rec[0] + 136] = 200; /* name size past the records */
    expect_reject("name size", b, size, NULL);
    RESET();
    b[l.rec[0] + 176 + 1] = '\n'; /* "s\nf": messages stay one line */
    expect_reject("newline in a name", b, size, "name is malformed");
    /* Non-float grids: a record that says double, and a real int32 file. */
    RESET();
    b[l.rec[0] + 32] = 2;
    expect_reject("double record", b, size, "double values");
    {
        size_t int_size = 0;
        unsigned char *ints = read_bytes("int_grid.nvdb", &int_size);
        if (SKIN_CHECK(ints != NULL))
            expect_reject("int32 grid", ints, int_size, "int32 values");
        free(ints);
    }
    /* Inside the sdf blob: a child offset of an upper and of a lower node (not under the head checksum). */
    size_t blob = l.blob[0];
    size_t upper = tree_node(good, blob, 16), lower = tree_node(good, blob, 8), leaf = tree_node(good, blob, 0);
    size_t upper_entry = first_child_entry(good, upper, 4128, 8256, 32768);
    size_t lower_entry = first_child_entry(good, lower, 544, 1088, 4096);
    SKIN_CHECK(upper_entry && lower_entry);
    uint64_t deltas[4] = {8, 32, (uint64_t)1 << 40, (uint64_t)-1};
    for (int i = 0; i < 4; i++) {
        RESET();
        put_u64(b + upper_entry, get_u64(good + upper_entry) + deltas[i]);
        expect_reject("upper child offset", b, size, "lower node");
        RESET();
        put_u64(b + lower_entry, get_u64(good + lower_entry) + deltas[i]);
        expect_reject("lower child offset", b, size, "leaf node");
    }
    /* Two links to one leaf: a tile entry of the lower node turned into a copy of a child entry. */
    {
        RESET();
        size_t tile = 0;
        for (size_t n = 0; n < 4096 && !tile; n++) {
            if (!((get_u32(good + lower + 544 + 4 * (n >> 5)) >> (n & 31)) & 1u))
                tile = n;
        }
        b[lower + 544 + 4 * (tile >> 5) + ((tile & 31) >> 3)] |= (unsigned char)(1u << (tile & 7));
        put_u64(b + lower + 1088 + 8 * tile, get_u64(good + lower_entry));
        expect_reject("a leaf linked twice", b, size, "leaf node");
    }
    /* The root tile's child offset: caught by the head checksum, and by the walk when there is none. */
    size_t root = tree_node(good, blob, 24), tile_child = root + 64 + 8;
    RESET();
    put_u64(b + tile_child, get_u64(good + tile_child) + 32);
    expect_reject("root child offset", b, size, "checksum");
    put_u64(b + blob + 8, ~(uint64_t)0); /* no checksum */
    expect_reject("root child offset, no checksum", b, size, "upper node");
    /* A flipped bit in the grid header (voxel size): the head checksum. */
    RESET();
    b[blob + 608 + 3] ^= 0x10;
    expect_reject("voxel size bit", b, size, "checksum");
    /* A NaN voxel, and a node array pointing outside the blob (checksum off). */
    RESET();
    put_u64(b + leaf + 96, 0x7fc000007fc00000ull);
    expect_reject("NaN voxel", b, size, "not finite");
    RESET();
    put_u64(b + blob + 8, ~(uint64_t)0);
    put_u64(b + blob + 672 + 0, get_u64(good + blob + 672) + ((uint64_t)1 << 33));
    expect_reject("leaf array outside", b, size, "node arrays");
    /* The load path names the file too. */
    {
        char path[700];
        fixture_path(path, sizeof path, "truncated.nvdb");
        FILE *f = fopen(path, "wb");
        if (f) {
            fwrite(good, 1, size / 3, f);
            fclose(f);
        }
        skin_context_t ctx = {0};
        skin_nvdb_grids_t *grids = NULL;
        SKIN_CHECK(skin_nvdb_load(&ctx, path, &grids) == SKIN_ERR_BAD_INPUT && grids == NULL);
        SKIN_CHECK(one_line_naming(ctx.message, path));
        SKIN_CHECK(skin_nvdb_load(&ctx, "/nonexistent/x.nvdb", &grids) == SKIN_ERR_NOT_FOUND);
        SKIN_CHECK(one_line_naming(ctx.message, "/nonexistent/x.nvdb"));
        SKIN_CHECK(skin_nvdb_load(&ctx, fixture_dir, &grids) == SKIN_ERR_BAD_INPUT);
    }
#undef RESET
    free(b);
    free(good);
}

/* An accepted (possibly damaged) file must be safe to build and sample. */
static void exercise_accepted(const skin_nvdb_grids_t *grids, skin_rng_t *rng, long *built)
{
    skin_context_t ctx = {0};
    skin_voxel_params_t params = skin_voxel_params_default();
    params.unit_mm = UNIT_MM;
    skin_voxel_volume_t *v = NULL;
    if (skin_voxel_volume_create(&ctx, "fuzzed.nvdb", grids, &params, &v) != SKIN_OK) {
        SKIN_CHECK(one_line_naming(ctx.message, "fuzzed.nvdb"));
        return;
    }
    (*built)++;
    skin_medium_t m;
    skin_medium_init_voxel(&m, v);
    if (SKIN_CHECK(skin_medium_commit(&m) == NULL)) {
        skin_voxel_lookup_t lookup;
        skin_voxel_lookup_init(&lookup, v);
        for (int i = 0; i < 50; i++) {
            skin_vec3_t p = at_depth(random_unit(rng), uniform_in(rng, -4.0, 3.0));
            skin_rgb_t a, s;
            int region;
            skin_voxel_coefficients(v, &lookup, p, SKIN_VOXEL_MIXED, &a, &s, &region);
        }
        skin_majorant_iter_t it;
        skin_majorant_segment_t seg;
        skin_medium_majorants_init(&it, &m, at_depth(random_unit(rng), 2.0), random_unit(rng), 0.0f, 30.0f);
        while (skin_medium_majorants_next(&it, &seg)) {
        }
    }
    skin_voxel_volume_destroy(&v);
}

static void test_loader_survives_random_bit_flips(void)
{
    size_t size = 0;
    unsigned char *good = read_bytes("sphere.nvdb", &size);
    if (!SKIN_CHECK(good != NULL))
        return;
    unsigned char *b = malloc(size);
    layout_t l = first_segment(good);
    skin_rng_t rng = skin_rng_make(SEED, 7u, 0u);
    long rejected = 0, accepted = 0, built = 0, bad_messages = 0;
    const int trials = 400;
    for (int i = 0; i < trials; i++) {
        memcpy(b, good, size);
        /* Headers and records, a blob's head (grid, tree, root), or anywhere. */
        size_t at;
        int where = i % 4;
        if (where == 0)
            at = (size_t)(skin_rng_uniform(&rng) * (float)(l.blob[0] + 32));
        else if (where == 1)
            at = l.blob[i / 4 % l.count] + (size_t)(skin_rng_uniform(&rng) * 832.0f);
        else
            at = (size_t)(skin_rng_uniform_double(&rng) * (double)size);
        at = at < size ? at : size - 1;
        b[at] ^= (unsigned char)(1u << (skin_rng_next_u32(&rng) & 7u));
        skin_context_t ctx = {0};
        skin_nvdb_grids_t *grids = NULL;
        if (skin_nvdb_parse(&ctx, "fuzzed.nvdb", b, size, &grids) == SKIN_OK) {
            accepted++;
            exercise_accepted(grids, &rng, &built);
        } else {
            rejected++;
            bad_messages += !one_line_naming(ctx.message, "fuzzed.nvdb");
        }
        skin_nvdb_grids_destroy(&grids);
    }
    SKIN_CHECK(rejected + accepted == trials && bad_messages == 0);
    SKIN_CHECK(rejected > trials / 4); /* the header and head flips are caught */
    SKIN_NOTE("random bit flips: %ld rejected with one line, %ld accepted (%ld built and sampled)", rejected, accepted,
              built);
    free(b);
    free(good);
}

/* ---------------------------------------------------------------- volume build */

static void test_volume_rejects_bad_grids(void)
{
    char path[700];
    skin_context_t ctx = {0};
    skin_nvdb_grids_t *grids = NULL;
    skin_voxel_volume_t *v = NULL;
    skin_voxel_params_t params = skin_voxel_params_default();
    params.unit_mm = UNIT_MM;
    fixture_path(path, sizeof path, "bad_melanin.nvdb");
    if (SKIN_CHECK(skin_nvdb_load(&ctx, path, &grids) == SKIN_OK)) {
        SKIN_CHECK(skin_voxel_volume_create(&ctx, path, grids, &params, &v) == SKIN_ERR_BAD_INPUT && v == NULL);
        SKIN_CHECK(one_line_naming(ctx.message, path) && strstr(ctx.message, "'melanin'") &&
                   strstr(ctx.message, "outside [0, 1]"));
    }
    skin_nvdb_grids_destroy(&grids);
    /* A file without an sdf grid (its record renamed), and bad parameters. */
    size_t size = 0;
    unsigned char *b = read_bytes("sphere.nvdb", &size);
    if (SKIN_CHECK(b != NULL)) {
        layout_t l = first_segment(b);
        b[l.rec[0] + 176 + 2] = 'x'; /* "sdf" -> "sdx" */
        if (SKIN_CHECK(skin_nvdb_parse(&ctx, "renamed.nvdb", b, size, &grids) == SKIN_OK)) {
            SKIN_CHECK(skin_voxel_volume_create(&ctx, "renamed.nvdb", grids, &params, &v) == SKIN_ERR_BAD_INPUT);
            SKIN_CHECK(strcmp(ctx.message, "renamed.nvdb: no 'sdf' grid") == 0);
        }
        skin_nvdb_grids_destroy(&grids);
        free(b);
    }
    fixture_path(path, sizeof path, "sphere.nvdb");
    if (SKIN_CHECK(skin_nvdb_load(&ctx, path, &grids) == SKIN_OK)) {
        skin_voxel_params_t bad = params;
        bad.unit_mm = 0.0;
        SKIN_CHECK(skin_voxel_volume_create(&ctx, path, grids, &bad, &v) == SKIN_ERR_BAD_VALUE && v == NULL);
        bad = params;
        bad.block_size = 0;
        SKIN_CHECK(skin_voxel_volume_create(&ctx, path, grids, &bad, &v) == SKIN_ERR_BAD_VALUE);
        bad = params;
        bad.oxygenation = 1.5;
        SKIN_CHECK(skin_voxel_volume_create(&ctx, path, grids, &bad, &v) == SKIN_ERR_BAD_VALUE);
        SKIN_CHECK(one_line_naming(ctx.message, path));
    }
    skin_nvdb_grids_destroy(&grids);
    skin_voxel_volume_destroy(&v);
    skin_medium_t m;
    skin_medium_init_voxel(&m, NULL);
    SKIN_CHECK(skin_medium_commit(&m) != NULL);
}

/* ---------------------------------------------------------------- sampling */

static void test_trilinear_reproduces_linear_fields(void)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 8)))
        return;
    const skin_voxel_volume_t *v = fx.volume;
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, v);
    skin_rng_t rng = skin_rng_make(SEED, 11u, 0u);
    double err_shell = 0.0, err_dermis = 0.0, err_sdf = 0.0;
    for (int i = 0; i < 20000; i++) {
        skin_vec3_t u = random_unit(&rng);
        /* Shell fields are set within 2 units of the surface; stencils reach 0.87. */
        skin_vec3_t p = at_depth(u, uniform_in(&rng, -1.0, 1.0));
        err_shell = fmax(err_shell, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_MELANIN, p) - melanin_at(p)));
        err_shell = fmax(err_shell, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_BLEND, p) - blend_at(p)));
        err_shell =
            fmax(err_shell, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_THICKNESS, p) - thickness_mm_at(p)));
        err_sdf = fmax(err_sdf, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_SDF, p) - dist(p)));
        /* Dermis fields: depths -6..1 on unit voxels; stencils reach 1.74. */
        skin_vec3_t q = at_depth(u, uniform_in(&rng, -4.2, -0.8));
        err_dermis =
            fmax(err_dermis, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_HEMOGLOBIN, q) - hemoglobin_at(q)));
        err_dermis =
            fmax(err_dermis, fabs(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_OXYGENATION, q) - oxygenation_at(q)));
    }
    SKIN_CHECK(err_shell < 2e-6);
    SKIN_CHECK(err_dermis < 2e-6);
    SKIN_CHECK(err_sdf < 0.02); /* a sphere is not linear: O(h² / R) */
    SKIN_NOTE("trilinear vs linear fields: max error %.2g (shell), %.2g (dermis); sdf vs sphere %.3g", err_shell,
              err_dermis, err_sdf);
    /* Outside the bands: backgrounds (interior tiles for the sdf). */
    skin_vec3_t centre = skin_vec3((float)CENTER[0], (float)CENTER[1], (float)CENTER[2]);
    skin_vec3_t far = skin_vec3(100.0f, -50.0f, 30.0f);
    SKIN_CHECK_NEAR(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_SDF, centre), -1.5, 1e-6);
    SKIN_CHECK_NEAR(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_SDF, far), 1.5, 1e-6);
    SKIN_CHECK_NEAR(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_MELANIN, far), 0.3, 1e-6);
    SKIN_CHECK_NEAR(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_HEMOGLOBIN, centre), 0.05, 1e-6);
    SKIN_CHECK_NEAR(skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_SDF, skin_vec3(1e30f, -1e30f, NAN)), 1.5, 1e-6);
    fixture_close(&fx);
    /* Absent optional grids read the parameters. */
    if (SKIN_CHECK(fixture_open(&fx, "sphere.nvdb", 8))) {
        skin_voxel_lookup_init(&lookup, fx.volume);
        SKIN_CHECK(skin_voxel_sample_field(fx.volume, &lookup, SKIN_VOXEL_THICKNESS, centre) == 0.1f);
        SKIN_CHECK(skin_voxel_sample_field(fx.volume, &lookup, SKIN_VOXEL_OXYGENATION, centre) == 0.75f);
        fixture_close(&fx);
    }
}

static void layer_case(const char *file, int thickness_grid)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, file, 8)))
        return;
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, fx.volume);
    skin_rng_t rng = skin_rng_make(SEED, 12u, (uint64_t)thickness_grid);
    long counts[2] = {0, 0}, wrong = 0, medium_wrong = 0;
    for (int i = 0; i < 40000; i++) {
        skin_vec3_t p = at_depth(random_unit(&rng), uniform_in(&rng, -2.0, 0.5));
        double t = (thickness_grid ? thickness_mm_at(p) : 0.1) / UNIT_MM;
        double margin = dist(p) + t;
        if (fabs(margin) < 0.03) /* within the sdf's interpolation error of the boundary */
            continue;
        int expected = margin > 0.0 ? SKIN_VOXEL_EPIDERMIS : SKIN_VOXEL_DERMIS;
        int region = skin_voxel_region(fx.volume, &lookup, p);
        counts[expected]++;
        wrong += region != expected;
        medium_wrong += skin_medium_region(&fx.medium, p) != region;
    }
    SKIN_CHECK(wrong == 0 && medium_wrong == 0);
    SKIN_CHECK(counts[0] > 5000 && counts[1] > 5000);
    /* Deep inside is dermis, outside the surface epidermis. */
    SKIN_CHECK(skin_voxel_region(fx.volume, &lookup, skin_vec3(0.3f, -0.2f, 0.1f)) == SKIN_VOXEL_DERMIS);
    SKIN_CHECK(skin_voxel_region(fx.volume, &lookup, skin_vec3(0.3f, -0.2f, 20.0f)) == SKIN_VOXEL_EPIDERMIS);
    SKIN_NOTE("layer rule vs sphere (%s): %ld epidermis, %ld dermis points, %ld wrong", file, counts[0], counts[1],
              wrong);
    fixture_close(&fx);
}

static void test_layer_decision_matches_sphere(void)
{
    layer_case("sphere.nvdb", 0);
    layer_case("sphere_full.nvdb", 1);
}

static void test_coefficients_follow_bio_model(void)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 8)))
        return;
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, fx.volume);
    skin_rng_t rng = skin_rng_make(SEED, 13u, 0u);
    double worst = 0.0;
    long checked[2] = {0, 0}, hint_mismatch = 0;
    for (int i = 0; i < 4000; i++) {
        skin_vec3_t p = at_depth(random_unit(&rng), uniform_in(&rng, -3.0, 0.8));
        double margin = dist(p) + thickness_mm_at(p) / UNIT_MM;
        if (fabs(margin) < 0.03)
            continue;
        int layer = margin > 0.0 ? SKIN_VOXEL_EPIDERMIS : SKIN_VOXEL_DERMIS;
        skin_bio_params_t bp = skin_bio_params_default();
        bp.melanin = melanin_at(p);
        bp.blend = blend_at(p);
        bp.hemoglobin = hemoglobin_at(p);
        bp.oxygenation = oxygenation_at(p);
        skin_bio_optics_t optics;
        skin_context_t ctx = {0};
        if (!SKIN_CHECK(skin_bio_compute(&ctx, &bp, &optics) == SKIN_OK))
            break;
        skin_medium_coefficients_t coef;
        skin_medium_sample_point(&fx.medium, p, SKIN_MEDIUM_REGION_UNKNOWN, &coef);
        SKIN_CHECK(coef.region == layer && coef.g == 0.0f);
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            double mu_a = layer ? optics.mu_a_dermis[c] : optics.mu_a_epidermis[c];
            double mu_s = layer ? optics.mu_s_dermis[c] : optics.mu_s_epidermis[c];
            worst = fmax(worst, fabs(coef.sigma_a.v[c] - mu_a * UNIT_MM) / (mu_a * UNIT_MM));
            worst = fmax(worst, fabs(coef.sigma_s.v[c] - mu_s * UNIT_MM) / (mu_s * UNIT_MM));
        }
        checked[layer]++;
        /* A trusted hint gives that layer's coefficients without looking at the sdf. */
        skin_rgb_t a, s;
        int region;
        skin_voxel_coefficients(fx.volume, &lookup, p, layer, &a, &s, &region);
        hint_mismatch += region != layer || a.v[2] != coef.sigma_a.v[2] || s.v[0] != coef.sigma_s.v[0];
    }
    SKIN_CHECK(worst < 2e-5);
    SKIN_CHECK(checked[0] > 500 && checked[1] > 500 && hint_mismatch == 0);
    SKIN_NOTE("coefficients vs skin_bio_compute (double): worst relative error %.2g", worst);
    fixture_close(&fx);
}

/* ---------------------------------------------------------------- majorant blocks */

static skin_rgb_t sigma_t_at(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p, int *region)
{
    skin_rgb_t a, s;
    skin_voxel_coefficients(v, lookup, p, SKIN_VOXEL_MIXED, &a, &s, region);
    return skin_rgb_add(a, s);
}

/* 1 if sigma_t (at a point of `region`) lies within the bounds b (and b's layer, if any, is right). */
static int within(skin_rgb_t sigma_t, int region, const skin_voxel_block_t *b)
{
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        if (!(sigma_t.v[c] <= b->sigma_maj.v[c] && sigma_t.v[c] >= b->sigma_min.v[c]))
            return 0;
    }
    return b->region < 0 || b->region == region;
}

static void majorant_case(const char *file, int block_size)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, file, block_size)))
        return;
    const skin_voxel_volume_t *v = fx.volume;
    const skin_voxel_majorants_t *m = &v->majorants;
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, v);
    skin_rng_t rng = skin_rng_make(SEED, 14u, (uint64_t)block_size);
    long violations = 0, exterior = 0, pure = 0;
    for (int i = 0; i < 100000; i++) {
        skin_vec3_t p;
        if (i % 10 == 0) /* anywhere in a box well beyond the domain */
            p = skin_vec3(uniform_in(&rng, -25, 25), uniform_in(&rng, -25, 25), uniform_in(&rng, -25, 25));
        else /* near the skin, where the layers and the fields change */
            p = at_depth(random_unit(&rng), uniform_in(&rng, -4.0, 2.0));
        int region;
        skin_rgb_t sigma_t = sigma_t_at(v, &lookup, p, &region);
        const skin_voxel_block_t *b = skin_voxel_block_at(v, p);
        exterior += b == &m->exterior;
        pure += b->region >= 0;
        if (!within(sigma_t, region, b)) {
            if (violations++ == 0)
                fprintf(stderr, "    bound fails at (%g %g %g): sigma_t %g %g %g, block %g %g %g\n", p.x, p.y, p.z,
                        sigma_t.v[0], sigma_t.v[1], sigma_t.v[2], b->sigma_maj.v[0], b->sigma_maj.v[1],
                        b->sigma_maj.v[2]);
        }
        if (!within(sigma_t, region, &m->exterior) || !(sigma_t.v[2] <= m->domain.sigma_maj.v[2] || b == &m->exterior))
            violations++;
    }
    SKIN_CHECK(violations == 0);
    SKIN_CHECK(exterior > 1000);
    SKIN_CHECK(pure > (block_size <= 4 ? 10000 : 1000)); /* smaller blocks: more of them hold one layer */
    /* Local bounds are tighter than the domain's: the mean block majorant is well below the max. */
    double sum = 0.0;
    long count = (long)m->dims[0] * m->dims[1] * m->dims[2];
    for (long i = 0; i < count; i++)
        sum += m->block[i].sigma_maj.v[2];
    SKIN_CHECK(sum / (double)count < 0.9 * m->domain.sigma_maj.v[2]);
    SKIN_NOTE("%s, blocks of %d^3: %d x %d x %d, one-layer at %ld of 90000 skin points; blue majorant mean %.3f, "
              "domain %.3f, exterior %.3f per unit",
              file, block_size, m->dims[0], m->dims[1], m->dims[2], pure, sum / (double)count,
              m->domain.sigma_maj.v[2], m->exterior.sigma_maj.v[2]);
    fixture_close(&fx);
}

static void test_majorant_blocks_bound_sigma_t(void)
{
    majorant_case("sphere.nvdb", 8);
    majorant_case("sphere.nvdb", 4);
    majorant_case("sphere_full.nvdb", 8);
    majorant_case("sphere_full.nvdb", 3);
}

/* ---------------------------------------------------------------- the DDA */

typedef struct tiling {
    long rays, segments, failures, bound_failures, inside_segments;
} tiling_t;

/* Segments of one ray through the medium's iterator: tiling, bounds at points inside each. */
static void check_ray(const fixture_t *fx, skin_vec3_t o, skin_vec3_t d, float t_min, float t_max, skin_rng_t *rng,
                      tiling_t *acc)
{
    skin_majorant_iter_t it;
    skin_majorant_segment_t seg;
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, fx->volume);
    skin_medium_majorants_init(&it, &fx->medium, o, d, t_min, t_max);
    float expect = t_min;
    int count = 0, ok = 1;
    while (skin_medium_majorants_next(&it, &seg) && count < 100000) {
        ok &= seg.t0 == expect && seg.t1 > seg.t0;
        expect = seg.t1;
        count++;
        acc->inside_segments += seg.sigma_maj.v[0] != fx->volume->majorants.exterior.sigma_maj.v[0];
        for (int k = 0; k < 2; k++) {
            float u = skin_rng_uniform(rng);
            float t = isfinite(seg.t1) ? seg.t0 + u * (seg.t1 - seg.t0) : seg.t0 + 40.0f * u;
            int region;
            skin_rgb_t sigma_t = sigma_t_at(fx->volume, &lookup, skin_vec3_madd(o, d, t), &region);
            skin_voxel_block_t b = {seg.sigma_maj, seg.sigma_min, seg.region};
            acc->bound_failures += !within(sigma_t, region, &b);
        }
    }
    ok &= t_max > t_min ? expect == t_max : count == 0;
    if (!ok && acc->failures == 0)
        fprintf(stderr, "    tiling failed: o (%g %g %g) d (%g %g %g) t [%g, %g], %d segments, ended at %g\n", o.x, o.y,
                o.z, d.x, d.y, d.z, t_min, t_max, count, expect);
    acc->failures += !ok;
    acc->rays++;
    acc->segments += count;
}

/* World position of sdf index coordinate u along each axis (the fixture's map is scale + shift). */
static float index_to_world(int axis, double u) { return (float)(SHELL_ORIGIN[axis] + SHELL_VOXEL * u); }

static void test_dda_segments_tile_rays(void)
{
    double per_ray[2];
    for (int global = 0; global < 2; global++) {
        fixture_t fx;
        if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 4)))
            return;
        fx.medium.global_majorant = global;
        SKIN_CHECK(skin_medium_commit(&fx.medium) == NULL);
        const skin_voxel_majorants_t *m = &fx.volume->majorants;
        int B = m->block_size;
        float lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = index_to_world(a, (double)m->origin[a] * B);
            hi[a] = index_to_world(a, (double)(m->origin[a] + m->dims[a]) * B);
        }
        skin_rng_t rng = skin_rng_make(SEED, 15u, (uint64_t)global);
        tiling_t acc = {0, 0, 0, 0, 0};
        /* Axis-parallel rays through a row of block centres: every block of the row, in order. */
        for (int a = 0; a < 3; a++) {
            for (int sign = -1; sign <= 1; sign += 2) {
                float o[3];
                for (int k = 0; k < 3; k++)
                    o[k] = index_to_world(k, ((double)m->origin[k] + m->dims[k] / 2 + 0.5) * B);
                o[a] = sign > 0 ? lo[a] - 5.0f : hi[a] + 5.0f;
                skin_vec3_t d = skin_vec3(a == 0 ? (float)sign : 0.0f, a == 1 ? (float)sign : 0.0f,
                                          a == 2 ? (float)sign : 0.0f);
                long before = acc.inside_segments;
                check_ray(&fx, skin_vec3(o[0], o[1], o[2]), d, 0.0f, (hi[a] - lo[a]) + 10.0f, &rng, &acc);
                SKIN_CHECK(acc.inside_segments - before == (global ? 1 : m->dims[a]));
            }
        }
        /* Named rays: on block faces, along a face of the domain, grazing the sphere, missing it, empty. */
        skin_vec3_t on_face = skin_vec3(index_to_world(0, 8.0 * B), index_to_world(1, 7.0 * B), index_to_world(2, 9.0 * B));
        check_ray(&fx, on_face, skin_vec3(1.0f, 0.0f, 0.0f), 0.0f, 30.0f, &rng, &acc);
        check_ray(&fx, on_face, skin_vec3_normalize(skin_vec3(1.0f, 1.0f, 0.0f)), 0.0f, INFINITY, &rng, &acc);
        check_ray(&fx, skin_vec3(lo[0], 0.0f, -30.0f), skin_vec3(0.0f, 0.0f, 1.0f), 0.0f, 60.0f, &rng, &acc);
        check_ray(&fx, skin_vec3(lo[0], lo[1], lo[2]), skin_vec3_normalize(skin_vec3(1.0f, 1.0f, 1.0f)), 0.0f, 80.0f,
                  &rng, &acc);
        check_ray(&fx, skin_vec3(0.3f, -0.2f + 8.0f, -20.0f), skin_vec3(0.0f, 0.0f, 1.0f), 0.0f, 40.0f, &rng, &acc);
        check_ray(&fx, skin_vec3(40.0f, 40.0f, 40.0f), skin_vec3(1.0f, 0.0f, 0.0f), 0.0f, INFINITY, &rng, &acc);
        check_ray(&fx, skin_vec3(40.0f, 40.0f, 40.0f), skin_vec3(0.0f, -1.0f, 0.0f), 0.0f, 10.0f, &rng, &acc);
        check_ray(&fx, skin_vec3(0.0f, 0.0f, 0.0f), skin_vec3(0.0f, 0.0f, 1.0f), 2.0f, 2.0f, &rng, &acc);
        long named = acc.failures;
        /* Random rays: inside, outside, tangent to the sphere, axis-parallel, finite and infinite. */
        for (int i = 0; i < 3000; i++) {
            skin_vec3_t o, d = random_unit(&rng);
            switch (i % 4) {
            case 0:
                o = at_depth(random_unit(&rng), uniform_in(&rng, -6.0, 1.0));
                break;
            case 1:
                o = skin_vec3(uniform_in(&rng, -30, 30), uniform_in(&rng, -30, 30), uniform_in(&rng, -30, 30));
                break;
            case 2: { /* tangent to a sphere of radius R + 0..-1.5 */
                skin_vec3_t n = random_unit(&rng);
                skin_vec3_t t = skin_vec3_normalize(skin_vec3_cross(n, random_unit(&rng)));
                o = skin_vec3_madd(at_depth(n, uniform_in(&rng, -1.5, 0.0)), t, -10.0f);
                d = t;
                break;
            }
            default: {
                o = at_depth(random_unit(&rng), uniform_in(&rng, -3.0, 3.0));
                int axis = (int)(skin_rng_next_u32(&rng) % 3u);
                float sign = skin_rng_uniform(&rng) < 0.5f ? -1.0f : 1.0f;
                d = skin_vec3(axis == 0 ? sign : 0.0f, axis == 1 ? sign : 0.0f, axis == 2 ? sign : 0.0f);
                break;
            }
            }
            float t_min = uniform_in(&rng, 0.0, 1.0);
            float t_max = i % 5 == 0 ? INFINITY : t_min + uniform_in(&rng, 0.0, 40.0);
            check_ray(&fx, o, d, t_min, t_max, &rng, &acc);
        }
        if (!SKIN_CHECK(named == 0) || !SKIN_CHECK(acc.failures == 0) || !SKIN_CHECK(acc.bound_failures == 0))
            fprintf(stderr, "    global %d: %ld of %ld rays failed to tile, %ld bound failures\n", global, acc.failures,
                    acc.rays, acc.bound_failures);
        per_ray[global] = (double)acc.segments / (double)acc.rays;
        fixture_close(&fx);
    }
    SKIN_CHECK(per_ray[0] > 2.0 * per_ray[1]);
    SKIN_NOTE("majorant segments per ray (blocks of 4^3): local %.1f, global %.2f", per_ray[0], per_ray[1]);
}

/* ---------------------------------------------------------------- tracking through the volume */

/* ∫ sigma_t along the ray by the midpoint rule on n steps (double sums, fresh lookups). */
static void quadrature_tau(const skin_medium_t *m, const skin_tracking_ray_t *ray, int n, double tau[SKIN_CHANNELS])
{
    double h = ((double)ray->t_max - ray->t_min) / n;
    for (int c = 0; c < SKIN_CHANNELS; c++)
        tau[c] = 0.0;
    for (int i = 0; i < n; i++) {
        skin_vec3_t p = skin_vec3_madd(ray->origin, ray->dir, (float)(ray->t_min + (i + 0.5) * h));
        skin_medium_coefficients_t coef;
        skin_medium_sample_point(m, p, SKIN_MEDIUM_REGION_UNKNOWN, &coef);
        for (int c = 0; c < SKIN_CHANNELS; c++)
            tau[c] += ((double)coef.sigma_a.v[c] + coef.sigma_s.v[c]) * h;
    }
}

static skin_tracking_ray_t make_ray(skin_vec3_t o, skin_vec3_t d, float t_min, float t_max)
{
    skin_tracking_ray_t r = {o, skin_vec3_normalize(d), t_min, t_max};
    return r;
}

/* The test rays: into the skin through the shell, grazing the layer boundary, in the dermis. */
static void test_rays(skin_tracking_ray_t rays[3])
{
    skin_vec3_t n = skin_vec3_normalize(skin_vec3(1.0f, 0.4f, -0.2f));
    skin_vec3_t t = skin_vec3_normalize(skin_vec3_cross(n, skin_vec3(0.0f, 0.0f, 1.0f)));
    rays[0] = make_ray(at_depth(n, 0.05), skin_vec3_add(skin_vec3_neg(n), skin_vec3_scale(t, 0.3f)), 0.0f, 1.4f);
    rays[1] = make_ray(skin_vec3_madd(at_depth(n, -1.05), t, -1.0f), t, 0.0f, 2.0f);
    skin_vec3_t n2 = skin_vec3_normalize(skin_vec3(-0.3f, 0.8f, 0.5f));
    rays[2] = make_ray(at_depth(n2, -3.0), skin_vec3(0.6f, -0.2f, 0.7f), 0.1f, 3.1f);
}

static const char *const ray_name[3] = {"through the shell", "grazing the layer boundary", "in the dermis"};

static int sample_divisor(void)
{
    const char *s = getenv("SKIN_VOXEL_TEST_SAMPLE_DIVISOR");
    int d = s ? atoi(s) : 1;
    return d >= 1 ? d : 1;
}

static void test_transmittance_matches_quadrature(void)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 4)))
        return;
    skin_tracking_ray_t rays[3];
    test_rays(rays);
    const int divisor = sample_divisor();
    const int samples = 20000 / divisor;
    for (int r = 0; r < 3; r++) {
        double tau[SKIN_CHANNELS], tau_half[SKIN_CHANNELS];
        quadrature_tau(&fx.medium, &rays[r], 40000, tau);
        quadrature_tau(&fx.medium, &rays[r], 20000, tau_half);
        static const skin_tracking_transmittance_estimator_t estimators[3] = {
            SKIN_TRACKING_RATIO, SKIN_TRACKING_RESIDUAL_RATIO, SKIN_TRACKING_DELTA_BINARY};
        for (int global = 0; global < 2; global++) {
            fx.medium.global_majorant = global;
            SKIN_CHECK(skin_medium_commit(&fx.medium) == NULL);
            for (int e = 0; e < 3; e++) {
                if (global && e == 2)
                    continue;
                accumulator_t acc = {{0}, {0}, 0};
                skin_tracking_stats_t stats = {0};
                skin_rng_t rng = skin_rng_make(SEED, 100u + (uint64_t)(r * 8 + e), (uint64_t)global);
                for (int i = 0; i < samples; i++)
                    acc_add(&acc, skin_tracking_transmittance(&fx.medium, &rays[r], estimators[e],
                                                              SKIN_TRACKING_MAJORANT_MAX, &rng, &stats));
                SKIN_CHECK(stats.truncated == 0);
                for (int c = 0; c < SKIN_CHANNELS; c++) {
                    double expected = exp(-tau[c]), se = acc_se(&acc, c);
                    double quad = expected * 2.0 * fabs(tau[c] - tau_half[c]);
                    int ok = SKIN_CHECK_NEAR(acc_mean(&acc, c), expected, 4.0 * se + quad + 1e-6);
                    if (divisor == 1)
                        ok &= SKIN_CHECK(se <= 0.1 * expected); /* the check has power */
                    if (!ok)
                        fprintf(stderr, "    ray %s, estimator %d, global %d, channel %d: tau %.4f, se %.3g\n",
                                ray_name[r], e, global, c, tau[c], se);
                }
            }
        }
        SKIN_NOTE("ray %s: tau = %.3f %.3f %.3f (quadrature change on halving %.1g)", ray_name[r], tau[0], tau[1],
                  tau[2], fabs(tau[2] - tau_half[2]));
    }
    fixture_close(&fx);
}

static void test_local_majorants_do_fewer_lookups(void)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 4)))
        return;
    skin_tracking_ray_t rays[3];
    test_rays(rays);
    /* The named rays, then a batch of random chords starting in the skin. */
    uint64_t lookups[2][4] = {{0}};
    for (int global = 0; global < 2; global++) {
        fx.medium.global_majorant = global;
        SKIN_CHECK(skin_medium_commit(&fx.medium) == NULL);
        for (int r = 0; r < 3; r++) {
            skin_tracking_stats_t stats = {0};
            skin_rng_t rng = skin_rng_make(SEED, 200u + (uint64_t)r, 0u);
            for (int i = 0; i < 5000; i++)
                skin_tracking_transmittance(&fx.medium, &rays[r], SKIN_TRACKING_RATIO, SKIN_TRACKING_MAJORANT_MAX, &rng,
                                            &stats);
            lookups[global][r] = stats.lookups;
        }
        skin_tracking_stats_t stats = {0};
        skin_rng_t rays_rng = skin_rng_make(SEED, 210u, 0u), rng = skin_rng_make(SEED, 211u, 0u);
        for (int i = 0; i < 5000; i++) {
            skin_tracking_ray_t ray =
                make_ray(at_depth(random_unit(&rays_rng), uniform_in(&rays_rng, -5.0, 0.0)), random_unit(&rays_rng),
                         0.0f, uniform_in(&rays_rng, 0.5, 3.0));
            skin_tracking_transmittance(&fx.medium, &ray, SKIN_TRACKING_RATIO, SKIN_TRACKING_MAJORANT_MAX, &rng,
                                        &stats);
        }
        lookups[global][3] = stats.lookups;
    }
    static const char *const what[4] = {"through the shell", "grazing", "in the dermis", "random chords"};
    for (int r = 0; r < 4; r++) {
        SKIN_CHECK(lookups[0][r] <= lookups[1][r]);
        SKIN_NOTE("ratio tracking %s: %.2f lookups/ray local, %.2f global (%.2fx)", what[r], lookups[0][r] / 5000.0,
                  lookups[1][r] / 5000.0, (double)lookups[1][r] / (double)(lookups[0][r] ? lookups[0][r] : 1));
    }
    SKIN_CHECK(lookups[0][2] < lookups[1][2] && lookups[0][3] < lookups[1][3]);
    fixture_close(&fx);
}

/* ---------------------------------------------------------------- accessor cache */

static void test_accessor_cache(void)
{
    fixture_t fx;
    if (!SKIN_CHECK(fixture_open(&fx, "sphere_full.nvdb", 8)))
        return;
    enum { POINTS = 100000 };
    skin_vec3_t *points = malloc(POINTS * sizeof *points);
    skin_rng_t rng = skin_rng_make(SEED, 16u, 0u);
    /* Coherent points: short steps along random rays through the skin, as tracking visits them. */
    for (int i = 0; i < POINTS; i += 100) {
        skin_vec3_t o = at_depth(random_unit(&rng), uniform_in(&rng, -3.0, 0.5)), d = random_unit(&rng);
        for (int k = 0; k < 100; k++)
            points[i + k] = skin_vec3_madd(o, d, 0.03f * (float)k);
    }
    double seconds[2], checksum[2] = {0.0, 0.0};
    long differ = 0;
    for (int cached = 0; cached < 2; cached++) {
        skin_voxel_lookup_t lookup;
        skin_voxel_lookup_init(&lookup, fx.volume);
        double start = skin_seconds();
        for (int i = 0; i < POINTS; i++) {
            if (!cached)
                skin_voxel_lookup_init(&lookup, fx.volume);
            int region;
            skin_rgb_t sigma_t = sigma_t_at(fx.volume, &lookup, points[i], &region);
            checksum[cached] += sigma_t.v[0] + sigma_t.v[1] + sigma_t.v[2];
        }
        seconds[cached] = skin_seconds() - start;
    }
    differ = checksum[0] != checksum[1];
    SKIN_CHECK(differ == 0); /* the cache changes the speed, never a value */
    SKIN_NOTE("coefficient lookups along rays: %.0f ns fresh accessor, %.0f ns cached across points (%.2fx)",
              seconds[0] / POINTS * 1e9, seconds[1] / POINTS * 1e9, seconds[0] / (seconds[1] > 0 ? seconds[1] : 1e-9));
    free(points);
    fixture_close(&fx);
}

int main(void)
{
    if (!make_fixtures()) {
        fprintf(stderr, "make_nvdb failed (%s)\n", SKIN_MAKE_NVDB);
        return 1;
    }
    SKIN_RUN(test_loader_accepts_fixtures);
    SKIN_RUN(test_loader_rejects_corrupt_files);
    SKIN_RUN(test_loader_survives_random_bit_flips);
    SKIN_RUN(test_volume_rejects_bad_grids);
    SKIN_RUN(test_trilinear_reproduces_linear_fields);
    SKIN_RUN(test_layer_decision_matches_sphere);
    SKIN_RUN(test_coefficients_follow_bio_model);
    SKIN_RUN(test_majorant_blocks_bound_sigma_t);
    SKIN_RUN(test_dda_segments_tile_rays);
    SKIN_RUN(test_transmittance_matches_quadrature);
    SKIN_RUN(test_local_majorants_do_fewer_lookups);
    SKIN_RUN(test_accessor_cache);
    remove_fixtures();
    return skin_test_finish();
}
