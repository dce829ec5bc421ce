/*
 * test_voxel_ink.c — tattoo ink in the voxel medium (voxel.c, voxel_volume.c): the third
 * absorber of skin/edit.h's ink channel contract, on grids made by skinvdb voxelize.
 *
 * Fixture: a UV sphere of radius 1 scene unit = 10 mm (unit_mm 10; 64 latitude bands,
 * the mapping of src/host/shapes.c), a coefficient texture with constant melanin, blend,
 * hemoglobin and ink_r, ink_g, ink_b = INK_MUA mm⁻¹ inside the UV square INK_U × INK_V (0
 * outside), ink band 0.3 .. 0.9 mm, voxelized at 0.2 mm (so the sdf band reaches
 * 0.9 + 0.6 mm).
 *
 * What cannot lie: against the analytic sphere, a dermis point whose depth lies inside
 * [a, b] by more than the sdf's error and whose UV lies well inside the square gains
 * exactly INK_MUA × unit_mm per scene unit over Eq. 6; one outside the band (by the same
 * margin) or outside the square gains nothing; an epidermis point never does, even inside
 * the band (a thick epidermis, t = 0.5 mm > a). Against the volume's own fields, at every
 * point: the added μa is the trilinear ink × unit_mm exactly where -sdf ∈ [a, b], else 0.
 * Majorants: sigma_t <= the block majorant (and >= its minorant) at random points, and
 * along rays inside every DDA segment. The band comes from the sidecar or the parameters;
 * a missing sidecar, a band deeper than the sdf reaches and a file with two of the three
 * ink grids are refused with one line naming the file.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/bio.h"
#include "skin/medium.h"
#include "skin/nvdb_load.h"
#include "skin/rng.h"
#include "skin/voxel.h"
#include "skin/voxel_volume.h"
#include "skin/voxelize.h"

#define TEST_PI 3.14159265358979323846
#define UNIT_MM 10.0 /* radius 1 scene unit = 10 mm */
#define VOXEL_MM 0.2
#define BANDS 64
#define TEX_W 256
#define TEX_H 128
#define INK_A_MM 0.3
#define INK_B_MM 0.9

static const double INK_U[2] = {0.25, 0.5}, INK_V[2] = {0.375, 0.625};
static const double INK_MUA[3] = {1.5, 4.0, 6.0}; /* mm⁻¹ */
static const double MELANIN = 0.1, BLEND = 0.6, HEMOGLOBIN = 0.05;

static skin_nvdb_grids_t *grids_; /* the fixture's grids, loaded once */
static char dir_[1024], obj_[1200], coef_[1200], vdb_[1200], nvdb_[1200], sidecar_[1200];

/* ---------------------------------------------------------------- fixture */

/* 1 inside the square by `margin` (UV units), 0 outside it by the margin, -1 between. */
static int ink_square(double u, double v, double margin)
{
    if (u > INK_U[0] + margin && u < INK_U[1] - margin && v > INK_V[0] + margin && v < INK_V[1] - margin)
        return 1;
    if (u < INK_U[0] - margin || u > INK_U[1] + margin || v < INK_V[0] - margin || v > INK_V[1] + margin)
        return 0;
    return -1;
}

static int write_texture(const char *path)
{
    skin_fixture_coefficients_t spec = {.width = TEX_W, .height = TEX_H, .melanin = MELANIN, .blend = BLEND,
                                        .hemoglobin = HEMOGLOBIN, .ink = 1,
                                        .ink_square = {{INK_U[0], INK_U[1]}, {INK_V[0], INK_V[1]}},
                                        .ink_mua = {INK_MUA[0], INK_MUA[1], INK_MUA[2]},
                                        .ink_depth_mm = {INK_A_MM, INK_B_MM}};
    return skin_fixture_coefficients_write(path, &spec);
}

static int fixture_make(void)
{
    snprintf(dir_, sizeof dir_, "%s/voxel_ink.%ld", skin_fixture_tmp_dir(), (long)getpid());
    mkdir(dir_, 0777);
    snprintf(obj_, sizeof obj_, "%s/sphere.obj", dir_);
    snprintf(coef_, sizeof coef_, "%s/coef.exr", dir_);
    snprintf(vdb_, sizeof vdb_, "%s/sphere.vdb", dir_);
    snprintf(nvdb_, sizeof nvdb_, "%s/sphere.nvdb", dir_);
    snprintf(sidecar_, sizeof sidecar_, "%s/sphere.nvdb.json", dir_);
    if (!skin_fixture_sphere_obj_write(obj_, BANDS, 1.0, SKIN_FIXTURE_POLES_FANS) || !write_texture(coef_))
        return 0;
    skin_fixture_voxelize_options_t grid = {.unit_mm = UNIT_MM, .voxel_mm = VOXEL_MM, .dermis_voxel_mm = 0.4};
    return skin_fixture_voxelize(obj_, coef_, vdb_, &grid) == SKIN_OK;
}

static void fixture_remove(void)
{
    const char *files[] = {obj_, coef_, vdb_, nvdb_, sidecar_};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i)
        remove(files[i]);
    char other[1300];
    snprintf(other, sizeof other, "%s/moved.nvdb", dir_);
    remove(other);
    rmdir(dir_);
}

/* A volume from the fixture's grids (the band from the sidecar unless the params set it). */
static skin_voxel_volume_t *volume_open(const skin_nvdb_grids_t *grids, const char *name,
                                        const skin_voxel_params_t *params, skin_context_t *ctx)
{
    skin_voxel_volume_t *v = NULL;
    if (skin_voxel_volume_create(ctx, name, grids, params, &v) != SKIN_OK)
        return NULL;
    return v;
}

static skin_voxel_params_t params_for(double thickness_mm)
{
    skin_voxel_params_t p = skin_voxel_params_default();
    p.unit_mm = UNIT_MM;
    p.thickness_mm = thickness_mm;
    return p;
}

/* ---------------------------------------------------------------- geometry */

static skin_vec3_t random_unit(skin_rng_t *rng)
{
    double z = 2.0 * skin_rng_uniform_double(rng) - 1.0, phi = 2.0 * TEST_PI * skin_rng_uniform_double(rng);
    double s = sqrt(fmax(0.0, 1.0 - z * z));
    return skin_vec3((float)(s * cos(phi)), (float)(s * sin(phi)), (float)z);
}

/* The direction of texture point (u, v) (shapes.c: u from -z eastwards, v = 0 at the south pole). */
static skin_vec3_t uv_direction(double u, double v)
{
    double th = TEST_PI * (1.0 - v), ph = 2.0 * TEST_PI * u;
    return skin_vec3((float)(sin(th) * sin(ph)), (float)cos(th), (float)(-sin(th) * cos(ph)));
}

static void direction_uv(skin_vec3_t d, double *u, double *v)
{
    double th = acos(fmax(-1.0, fmin(1.0, (double)d.y)));
    *u = atan2((double)d.x, -(double)d.z) / (2.0 * TEST_PI);
    if (*u < 0.0)
        *u += 1.0;
    *v = 1.0 - th / TEST_PI;
}

/* Half the directions aimed into the square, half anywhere. */
static skin_vec3_t sample_direction(skin_rng_t *rng, int i)
{
    if (i % 2)
        return random_unit(rng);
    double u = INK_U[0] - 0.02 + (INK_U[1] - INK_U[0] + 0.04) * skin_rng_uniform_double(rng);
    double v = INK_V[0] - 0.02 + (INK_V[1] - INK_V[0] + 0.04) * skin_rng_uniform_double(rng);
    return uv_direction(u, v);
}

static skin_vec3_t at_depth_mm(skin_vec3_t d, double depth_mm)
{
    return skin_vec3_scale(d, (float)(1.0 - depth_mm / UNIT_MM));
}

/* Eq. 4 / Eq. 6 at the fixture's constant fractions, per scene unit, without ink. */
static double mu_a_base(const skin_voxel_volume_t *v, int region, int c)
{
    return region == SKIN_VOXEL_EPIDERMIS
               ? skin_bio_mu_a_epidermis(&v->channels, c, (float)MELANIN, (float)BLEND)
               : skin_bio_mu_a_dermis(&v->channels, c, (float)HEMOGLOBIN, (float)SKIN_BIO_DEFAULT_OXYGENATION);
}

/* ---------------------------------------------------------------- coefficients */

/* One volume (epidermis thickness t): ink against the sphere and against the volume's fields. */
static void coefficient_case(const skin_nvdb_grids_t *grids, double thickness_mm)
{
    skin_context_t ctx = {0};
    skin_voxel_params_t params = params_for(thickness_mm);
    skin_voxel_volume_t *v = volume_open(grids, nvdb_, &params, &ctx);
    if (!SKIN_CHECK(v != NULL)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    SKIN_CHECK(v->has_ink && fabs(v->ink_depth_min - INK_A_MM / UNIT_MM) < 1e-7 &&
               fabs(v->ink_depth_max - INK_B_MM / UNIT_MM) < 1e-7 && v->ink_scale == (float)UNIT_MM);
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, v);
    skin_rng_t rng = skin_rng_make(31, (uint64_t)(thickness_mm * 1000.0), 0);
    /* The sdf's error against the sphere (facet sag, trilinear) stays far below this. */
    const double margin_mm = 0.03, uv_margin = 3.0 / TEX_H; /* 3 texels: bilinear texels + trilinear voxels */
    long inked = 0, clear_depth = 0, clear_square = 0, epidermis_in_band = 0, wrong_truth = 0, wrong_fields = 0,
         wrong_hint = 0;
    for (int i = 0; i < 20000; ++i) {
        skin_vec3_t d = sample_direction(&rng, i);
        double depth = -0.05 + 1.6 * skin_rng_uniform_double(&rng); /* mm */
        skin_vec3_t p = at_depth_mm(d, depth);
        skin_rgb_t sa, ss;
        int region;
        skin_voxel_coefficients(v, &lookup, p, SKIN_VOXEL_MIXED, &sa, &ss, &region);
        float sdf = skin_voxel_sample_field(v, &lookup, SKIN_VOXEL_SDF, p);
        int in_band = -sdf >= v->ink_depth_min && -sdf <= v->ink_depth_max;
        /* Against the volume's own fields: exact up to float rounding of the sum. */
        for (int c = 0; c < SKIN_CHANNELS; ++c) {
            skin_voxel_field_t field = (skin_voxel_field_t)(SKIN_VOXEL_INK_R + c);
            double ink = region == SKIN_VOXEL_DERMIS && in_band
                             ? (double)skin_voxel_sample_field(v, &lookup, field, p) * UNIT_MM
                             : 0.0;
            double expect = mu_a_base(v, region, c) + ink;
            wrong_fields += fabs(sa.v[c] - expect) > 1e-5 * fmax(1.0, expect);
        }
        /* A trusted dermis hint gives the same ink (the sdf is read for the depth anyway). */
        if (region == SKIN_VOXEL_DERMIS) {
            skin_rgb_t ha, hs;
            int hr;
            skin_voxel_coefficients(v, &lookup, p, SKIN_VOXEL_DERMIS, &ha, &hs, &hr);
            wrong_hint += ha.v[0] != sa.v[0] || ha.v[1] != sa.v[1] || ha.v[2] != sa.v[2];
        }
        /* Against the sphere: clear-cut cases only. */
        double u, vv;
        direction_uv(d, &u, &vv);
        int square = ink_square(u, vv, uv_margin);
        int dermis = depth > thickness_mm + margin_mm;
        int band = depth > INK_A_MM + margin_mm && depth < INK_B_MM - margin_mm;
        int off_band = depth < INK_A_MM - margin_mm || depth > INK_B_MM + margin_mm;
        if (depth > INK_A_MM + margin_mm && depth < thickness_mm - margin_mm) {
            epidermis_in_band++;
            wrong_truth += region != SKIN_VOXEL_EPIDERMIS;
            for (int c = 0; c < SKIN_CHANNELS; ++c)
                wrong_truth += fabs(sa.v[c] - mu_a_base(v, SKIN_VOXEL_EPIDERMIS, c)) > 1e-5 * sa.v[c];
            continue;
        }
        if (!dermis || square < 0 || !(band || off_band))
            continue;
        wrong_truth += region != SKIN_VOXEL_DERMIS;
        int expect_ink = band && square == 1;
        inked += expect_ink;
        clear_depth += off_band;
        clear_square += band && square == 0;
        for (int c = 0; c < SKIN_CHANNELS; ++c) {
            double expect = mu_a_base(v, SKIN_VOXEL_DERMIS, c) + (expect_ink ? INK_MUA[c] * UNIT_MM : 0.0);
            wrong_truth += fabs(sa.v[c] - expect) > 1e-5 * expect;
        }
    }
    SKIN_CHECK(wrong_fields == 0 && wrong_truth == 0 && wrong_hint == 0);
    SKIN_CHECK(inked > 500 && clear_depth > 2000 && clear_square > 300);
    SKIN_CHECK(thickness_mm <= INK_A_MM || epidermis_in_band > 300);
    SKIN_NOTE("ink, t = %.2f mm: %ld inked dermis points, %ld off the band, %ld in the band off the square, %ld "
              "epidermis points in the band; %ld wrong vs the sphere, %ld vs the fields, %ld with a hint",
              thickness_mm, inked, clear_depth, clear_square, epidermis_in_band, wrong_truth, wrong_fields, wrong_hint);
    skin_voxel_volume_destroy(&v);
}

static void test_ink_coefficients(void)
{
    coefficient_case(grids_, 0.1);
    coefficient_case(grids_, 0.5); /* the epidermis reaches into the band: no ink there */
}

/* ---------------------------------------------------------------- majorants */

static int within(skin_rgb_t sigma_t, int region, const skin_voxel_block_t *b)
{
    for (int c = 0; c < SKIN_CHANNELS; ++c)
        if (!(sigma_t.v[c] <= b->sigma_maj.v[c] && sigma_t.v[c] >= b->sigma_min.v[c]))
            return 0;
    return b->region < 0 || b->region == region;
}

static skin_rgb_t sigma_t_at(const skin_voxel_volume_t *v, skin_voxel_lookup_t *lookup, skin_vec3_t p, int *region)
{
    skin_rgb_t a, s;
    skin_voxel_coefficients(v, lookup, p, SKIN_VOXEL_MIXED, &a, &s, region);
    return skin_rgb_add(a, s);
}

static void majorant_case(const skin_nvdb_grids_t *grids, int block_size)
{
    skin_context_t ctx = {0};
    skin_voxel_params_t params = params_for(0.1);
    params.block_size = block_size;
    skin_voxel_volume_t *v = volume_open(grids, nvdb_, &params, &ctx);
    if (!SKIN_CHECK(v != NULL)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    skin_voxel_lookup_t lookup;
    skin_voxel_lookup_init(&lookup, v);
    skin_rng_t rng = skin_rng_make(37, (uint64_t)block_size, 0);
    long violations = 0, inked = 0, exterior_inked = 0;
    for (int i = 0; i < 40000; ++i) {
        skin_vec3_t p; /* anywhere in a box around the sphere, or near the skin */
        if (i % 10 == 0)
            p = skin_vec3((float)(2.4 * skin_rng_uniform_double(&rng) - 1.2),
                          (float)(2.4 * skin_rng_uniform_double(&rng) - 1.2),
                          (float)(2.4 * skin_rng_uniform_double(&rng) - 1.2));
        else
            p = at_depth_mm(sample_direction(&rng, i), -0.8 + 3.0 * skin_rng_uniform_double(&rng));
        int region;
        skin_rgb_t sigma_t = sigma_t_at(v, &lookup, p, &region);
        const skin_voxel_block_t *b = skin_voxel_block_at(v, p);
        inked += region == SKIN_VOXEL_DERMIS &&
                 sigma_t.v[2] > (mu_a_base(v, SKIN_VOXEL_DERMIS, 2) + v->channels.mu_s_dermis[2]) * 1.01;
        if (!within(sigma_t, region, b) || !within(sigma_t, region, &v->majorants.exterior) ||
            !(b == &v->majorants.exterior || sigma_t.v[2] <= v->majorants.domain.sigma_maj.v[2])) {
            if (violations++ == 0)
                fprintf(stderr, "    bound fails at (%g %g %g): sigma_t %g %g %g, block %g %g %g\n", p.x, p.y, p.z,
                        sigma_t.v[0], sigma_t.v[1], sigma_t.v[2], b->sigma_maj.v[0], b->sigma_maj.v[1],
                        b->sigma_maj.v[2]);
        }
    }
    exterior_inked = v->majorants.exterior.sigma_maj.v[2] >=
                     (float)((mu_a_base(v, SKIN_VOXEL_DERMIS, 2) + INK_MUA[2] * UNIT_MM + v->channels.mu_s_dermis[2]));
    /* Along rays through the inked band: bounds hold inside every DDA segment. */
    skin_medium_t m;
    skin_medium_init_voxel(&m, v);
    long segments = 0, segment_failures = 0;
    if (SKIN_CHECK(skin_medium_commit(&m) == NULL)) {
        for (int r = 0; r < 300; ++r) {
            skin_vec3_t o = at_depth_mm(sample_direction(&rng, 0), -1.0);
            skin_vec3_t d = skin_vec3_normalize(skin_vec3_sub(at_depth_mm(random_unit(&rng), 5.0), o));
            skin_majorant_iter_t it;
            skin_majorant_segment_t seg;
            skin_medium_majorants_init(&it, &m, o, d, 0.0f, 2.5f);
            while (skin_medium_majorants_next(&it, &seg) && segments < 10000000) {
                segments++;
                float t = seg.t0 + skin_rng_uniform(&rng) * (seg.t1 - seg.t0);
                int region;
                skin_rgb_t sigma_t = sigma_t_at(v, &lookup, skin_vec3_madd(o, d, t), &region);
                skin_voxel_block_t b = {seg.sigma_maj, seg.sigma_min, seg.region};
                segment_failures += !within(sigma_t, region, &b);
            }
        }
    }
    SKIN_CHECK(violations == 0 && segment_failures == 0);
    SKIN_CHECK(inked > 1000 && exterior_inked && segments > 1000);
    SKIN_NOTE("ink majorants, blocks of %d^3: %ld inked points, %ld violations; %ld DDA segments, %ld failures",
              block_size, inked, violations, segments, segment_failures);
    skin_voxel_volume_destroy(&v);
}

static void test_ink_majorants(void)
{
    majorant_case(grids_, 8);
    majorant_case(grids_, 3);
}

/* ---------------------------------------------------------------- the band's source */

static int names_file(const char *message, const char *name)
{
    size_t n = strlen(name);
    return strncmp(message, name, n) == 0 && message[n] == ':' && !strchr(message, '\n');
}

static void test_ink_band_source(void)
{
    const skin_nvdb_grids_t *grids = grids_;
    skin_context_t ctx = {0};
    skin_voxel_params_t params = params_for(0.1);
    /* The parameters beat the sidecar. */
    params.ink_depth_min_mm = 0.2;
    params.ink_depth_max_mm = 0.5;
    skin_voxel_volume_t *v = volume_open(grids, nvdb_, &params, &ctx);
    SKIN_CHECK(v && fabs(v->ink_depth_max - 0.5 / UNIT_MM) < 1e-7);
    skin_voxel_volume_destroy(&v);
    /* Without a sidecar and without parameters the band is unknown. */
    char moved[1300];
    snprintf(moved, sizeof moved, "%s/moved.nvdb", dir_);
    params = params_for(0.1);
    SKIN_CHECK(volume_open(grids, moved, &params, &ctx) == NULL);
    SKIN_CHECK(names_file(ctx.message, moved) && strstr(ctx.message, "sidecar"));
    /* A band deeper than the sdf reaches (0.9 + 3 × 0.2 mm). */
    params.ink_depth_min_mm = 0.3;
    params.ink_depth_max_mm = 1.8;
    SKIN_CHECK(volume_open(grids, nvdb_, &params, &ctx) == NULL);
    SKIN_CHECK(names_file(ctx.message, nvdb_) && strstr(ctx.message, "the sdf reaches 1.5 mm"));
    params.ink_depth_min_mm = 0.9;
    params.ink_depth_max_mm = 0.3;
    SKIN_CHECK(volume_open(grids, nvdb_, &params, &ctx) == NULL && strstr(ctx.message, "not 0 <= a < b"));
    /* Two of the three ink grids: the record name of ink_b renamed (its blob keeps its name). */
    FILE *f = fopen(nvdb_, "rb");
    unsigned char *bytes = NULL;
    long size = 0;
    if (SKIN_CHECK(f != NULL)) {
        fseek(f, 0, SEEK_END);
        size = ftell(f);
        fseek(f, 0, SEEK_SET);
        bytes = malloc((size_t)size);
        if (!(bytes && fread(bytes, 1, (size_t)size, f) == (size_t)size))
            size = 0;
        fclose(f);
    }
    unsigned char *name = NULL;
    for (long i = 0; i + 6 <= size && !name; ++i)
        if (memcmp(bytes + i, "ink_b", 6) == 0)
            name = bytes + i;
    if (SKIN_CHECK(name != NULL)) {
        name[4] = 'x';
        skin_nvdb_grids_t *renamed = NULL;
        if (SKIN_CHECK(skin_nvdb_parse(&ctx, "renamed.nvdb", bytes, (size_t)size, &renamed) == SKIN_OK)) {
            params = params_for(0.1);
            params.ink_depth_min_mm = INK_A_MM;
            params.ink_depth_max_mm = INK_B_MM;
            SKIN_CHECK(volume_open(renamed, "renamed.nvdb", &params, &ctx) == NULL);
            SKIN_CHECK(strcmp(ctx.message,
                              "renamed.nvdb: has 2 of the ink grids 'ink_r', 'ink_g', 'ink_b' (all or none)") == 0);
        }
        skin_nvdb_grids_destroy(&renamed);
    }
    free(bytes);
}

int main(void)
{
    skin_context_t ctx = {0};
    if (SKIN_CHECK(fixture_make()) && SKIN_CHECK(skin_nvdb_load(&ctx, nvdb_, &grids_) == SKIN_OK)) {
        SKIN_RUN(test_ink_coefficients);
        SKIN_RUN(test_ink_majorants);
        SKIN_RUN(test_ink_band_source);
    } else {
        SKIN_NOTE("%s", ctx.message);
    }
    skin_nvdb_grids_destroy(&grids_);
    fixture_remove();
    return skin_test_finish();
}
