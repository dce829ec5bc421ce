/*
 * test_voxelize.c — skinvdb voxelize (include/skin/voxelize.h) against a sphere, whose
 * distances and texture coordinates are known in closed form, read back through the
 * NanoVDB file the renderer maps (include/skin/nvdb.h) and the OpenVDB file
 * (include/skin/grid_file.h).
 *
 * Fixtures (written under $SKIN_TEST_TMP, removed at the end): a UV sphere OBJ written
 * the way exporters write it (seam and pole vertices repeated, one vt per vertex) with
 * the mapping of src/host/shapes.c — u = longitude / 2π from -z eastwards, v = 0 at the
 * south pole — and coefficient EXRs whose channels are smooth closed-form functions of
 * (u, v) that are neither symmetric in u nor in v, so a flipped axis cannot pass:
 *   melanin    = 0.5 + 0.3 sin(2πu + 0.5) sin(πv)
 *   blend      = 0.2 + 0.6 v
 *   hemoglobin = 0.2 + 0.1 sin(2πu) sin(πv) + 0.1 v
 *   oxygenation= 0.7 + 0.1 cos(2πu) sin(πv)
 * The sphere: radius 1 scene unit = 10 mm (unit_mm 10), 64 latitude bands, voxel 0.2 mm
 * (50 voxels per radius), t = 0.1 mm, D = 2 mm, dermis voxels 0.4 mm.
 *
 * Tolerances. sdf: the facets of the inscribed mesh sag at most R (1 - cos(δ/2)) with δ
 * the diagonal angle of a facet (≈ 6e-4 R = 0.03 voxel here); trilinear interpolation of
 * a distance of curvature 1/R adds V²/(8R) (0.001 voxel); the brief's 0.1 voxel covers
 * both 3×. Texture values: the closest point on a facet differs from the radial
 * projection by at most (depth × δ/2 + sag) along the surface, the barycentric UVs from
 * the spherical ones by O(δ²), and |∇f| ≤ 0.3·√2 / R; the bilinear texel error
 * h²|f''|/8 is 1e-5 at 256 × 128. That bounds the error by ~3e-3 in the shell and
 * ~4e-3 at the dermis depth (measured: 3.1e-3 and 2.8e-3 at most, 1e-4 on average);
 * the checks use 5e-3 and 8e-3. A flipped v would cost 0.6 in blend, a mirrored u 0.3
 * in melanin.
 *
 * Tattoo ink: the same texture plus ink_r, ink_g, ink_b = INK_MUA inside the UV square
 * INK_U × INK_V and 0 outside, with the depth band attributes 0.3 .. 0.9 mm. The ink
 * grids must exist on the sdf's voxel size, widen its band to reach the band bottom, read
 * exactly the square's values (active) or 0 (inactive) at voxels whose closest point lies
 * more than two texels from the square's edges, and carry the band in the metadata and
 * the sidecar.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "test_files.h"
#include "skin/grid_file.h"
#include "skin/image.h"
#include "skin/nvdb.h"
#include "skin/rng.h"
#include "skin/voxelize.h"

#define TEST_PI 3.14159265358979323846
#define SPHERE_R 1.0       /* scene units */
#define UNIT_MM 10.0       /* so the radius is 10 mm */
#define VOXEL_MM 0.2
#define THICKNESS_MM 0.1
#define DEPTH_MM 2.0
#define BANDS 64

/* ---------------------------------------------------------------- the sphere */

typedef enum sphere_kind {
    SPHERE_CLOSED = 0,
    SPHERE_NO_UVS,     /* faces without vt */
    SPHERE_HOLE        /* two facets near the equator left out */
} sphere_kind_t;

/* Vertex (i, j): θ = π i / bands from the north pole, φ = 2π j / lon (shapes.c). */
static void write_sphere_obj(const char *path, int bands, sphere_kind_t kind)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return;
    int lon = 2 * bands;
    for (int i = 0; i <= bands; ++i)
        for (int j = 0; j <= lon; ++j) {
            double theta = TEST_PI * i / bands, phi = 2.0 * TEST_PI * j / lon;
            fprintf(f, "v %.9f %.9f %.9f\n", SPHERE_R * sin(theta) * sin(phi), SPHERE_R * cos(theta),
                    -SPHERE_R * sin(theta) * cos(phi));
        }
    for (int i = 0; i <= bands && kind != SPHERE_NO_UVS; ++i)
        for (int j = 0; j <= lon; ++j)
            fprintf(f, "vt %.9f %.9f\n", (double)j / lon, 1.0 - (double)i / bands);
    for (int i = 0; i < bands; ++i)
        for (int j = 0; j < lon; ++j) {
            int a = i * (lon + 1) + j + 1, b = a + 1, c = a + lon + 1, d = c + 1; /* OBJ counts from 1 */
            int tris[2][3] = {{a, c, b}, {b, c, d}};
            for (int k = 0; k < 2; ++k) {
                if ((k == 0 && i == 0) || (k == 1 && i == bands - 1))
                    continue; /* zero-area triangles at the poles */
                if (kind == SPHERE_HOLE && i == bands / 2 && j == lon / 4)
                    continue;
                if (kind == SPHERE_NO_UVS)
                    fprintf(f, "f %d %d %d\n", tris[k][0], tris[k][1], tris[k][2]);
                else
                    fprintf(f, "f %d/%d %d/%d %d/%d\n", tris[k][0], tris[k][0], tris[k][1], tris[k][1], tris[k][2],
                            tris[k][2]);
            }
        }
    fclose(f);
}

/* The spherical (u, v) of a direction, as the mesh maps it. */
static void sphere_uv(double x, double y, double z, double *u, double *v)
{
    double r = sqrt(x * x + y * y + z * z);
    double theta = acos(fmax(-1.0, fmin(1.0, y / r)));
    double phi = atan2(x, -z);
    *u = phi / (2.0 * TEST_PI);
    if (*u < 0.0)
        *u += 1.0;
    *v = 1.0 - theta / TEST_PI;
}

/* ---------------------------------------------------------------- the textures */

static double f_melanin(double u, double v) { return 0.5 + 0.3 * sin(2.0 * TEST_PI * u + 0.5) * sin(TEST_PI * v); }
static double f_blend(double u, double v) { (void)u; return 0.2 + 0.6 * v; }
static double f_hemoglobin(double u, double v)
{
    return 0.2 + 0.1 * sin(2.0 * TEST_PI * u) * sin(TEST_PI * v) + 0.1 * v;
}
static double f_oxygenation(double u, double v) { return 0.7 + 0.1 * cos(2.0 * TEST_PI * u) * sin(TEST_PI * v); }
static double f_thickness(double u, double v) { (void)u; return 0.06 + 0.08 * v; }

typedef enum texture_kind {
    TEXTURE_GOOD = 0,
    TEXTURE_OXYGENATION, /* plus the oxygenation channel */
    TEXTURE_NO_BLEND,    /* melanin, hemoglobin only */
    TEXTURE_BAD_VALUES   /* NaN at texel (5, 3), 1.5 at (7, 9) */
} texture_kind_t;

/* Channel values at texel centres: u = (x + 0.5) / w, v = 1 - (y + 0.5) / h (row 0 on top). */
static int write_coefficients(const char *path, int w, int h, texture_kind_t kind)
{
    const char *names4[] = {"melanin", "blend", "hemoglobin", "oxygenation"};
    const char *names2[] = {"melanin", "hemoglobin"};
    int channels = kind == TEXTURE_OXYGENATION ? 4 : kind == TEXTURE_NO_BLEND ? 2 : 3;
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    if (skin_image_create(&ctx, &img, w, h, channels, kind == TEXTURE_NO_BLEND ? names2 : names4) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double u = (x + 0.5) / w, v = 1.0 - (y + 0.5) / h;
            float *p = skin_image_pixel(&img, x, y);
            if (kind == TEXTURE_NO_BLEND) {
                p[0] = (float)f_melanin(u, v);
                p[1] = (float)f_hemoglobin(u, v);
                continue;
            }
            p[0] = (float)f_melanin(u, v);
            p[1] = (float)f_blend(u, v);
            p[2] = (float)f_hemoglobin(u, v);
            if (channels == 4)
                p[3] = (float)f_oxygenation(u, v);
        }
    if (kind == TEXTURE_BAD_VALUES) {
        skin_image_pixel(&img, 5, 3)[0] = NAN;
        skin_image_pixel(&img, 7, 9)[1] = 1.5f;
    }
    int ok = skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

/* ---------------------------------------------------------------- tattoo ink */

static const double INK_U[2] = {0.25, 0.5}, INK_V[2] = {0.375, 0.625}; /* the square, in UV */
static const double INK_MUA[3] = {1.5, 4.0, 6.0};                     /* mm⁻¹ inside it */
#define INK_DEPTH_MIN_MM 0.3
#define INK_DEPTH_MAX_MM 0.9

typedef enum ink_kind {
    INK_GOOD = 0,
    INK_ONLY_R,     /* ink_r without ink_g, ink_b */
    INK_NO_DEPTH,   /* no depth attributes */
    INK_NEGATIVE    /* -1 at one texel */
} ink_kind_t;

/* 1 inside the square, 0 outside, -1 within `margin` texels of its edges (w × h texels). */
static int ink_inside(double u, double v, int w, int h, double margin)
{
    double mu = margin / w, mv = margin / h;
    if (u > INK_U[0] + mu && u < INK_U[1] - mu && v > INK_V[0] + mv && v < INK_V[1] - mv)
        return 1;
    if (u < INK_U[0] - mu || u > INK_U[1] + mu || v < INK_V[0] - mv || v > INK_V[1] + mv)
        return 0;
    return -1;
}

/* melanin, blend, hemoglobin as TEXTURE_GOOD, plus the ink channels of `kind`. */
static int write_ink_coefficients(const char *path, int w, int h, ink_kind_t kind)
{
    const char *names[] = {"melanin", "blend", "hemoglobin", "ink_r", "ink_g", "ink_b"};
    int channels = kind == INK_ONLY_R ? 4 : 6;
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    if (skin_image_create(&ctx, &img, w, h, channels, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double u = (x + 0.5) / w, v = 1.0 - (y + 0.5) / h;
            float *p = skin_image_pixel(&img, x, y);
            p[0] = (float)f_melanin(u, v);
            p[1] = (float)f_blend(u, v);
            p[2] = (float)f_hemoglobin(u, v);
            for (int c = 3; c < channels; ++c)
                p[c] = ink_inside(u, v, w, h, 0.0) == 1 ? (float)INK_MUA[c - 3] : 0.0f;
        }
    if (kind == INK_NEGATIVE)
        skin_image_pixel(&img, 3, 4)[4] = -1.0f;
    int ok = 1;
    if (kind != INK_NO_DEPTH)
        ok = skin_image_set_double(&ctx, &img, "ink_depth_min_mm", INK_DEPTH_MIN_MM) == SKIN_OK &&
             skin_image_set_double(&ctx, &img, "ink_depth_max_mm", INK_DEPTH_MAX_MM) == SKIN_OK;
    ok = ok && skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

/* A one-channel thickness map in mm: t = 0.06 + 0.08 v (or one texel out of range). */
static int write_thickness(const char *path, int w, int h, int bad)
{
    const char *names[] = {"thickness"};
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    if (skin_image_create(&ctx, &img, w, h, 1, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            skin_image_pixel(&img, x, y)[0] = (float)f_thickness(0.0, 1.0 - (y + 0.5) / h);
    if (bad)
        skin_image_pixel(&img, 2, 2)[0] = -1.0f;
    int ok = skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK;
    skin_image_destroy(&img);
    return ok;
}

/* Texture mean of a closed-form channel, over the texel centres (what the background must be). */
static double texel_mean(double (*fn)(double, double), int w, int h)
{
    double sum = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            sum += (double)(float)fn((x + 0.5) / w, 1.0 - (y + 0.5) / h);
    return sum / ((double)w * h);
}

/* ---------------------------------------------------------------- shared fixtures */

static char mesh_path_[2048], mesh_nouv_path_[2048], mesh_hole_path_[2048];
static char coef_path_[2048], coef_oxy_path_[2048], coef_small_path_[2048], coef_ink_path_[2048];

static void fixtures_write(void)
{
    char p[2048];
    write_sphere_obj(test_file("sphere.obj", mesh_path_, sizeof mesh_path_), BANDS, SPHERE_CLOSED);
    write_sphere_obj(test_file("sphere_nouv.obj", mesh_nouv_path_, sizeof mesh_nouv_path_), 16, SPHERE_NO_UVS);
    write_sphere_obj(test_file("sphere_hole.obj", mesh_hole_path_, sizeof mesh_hole_path_), BANDS, SPHERE_HOLE);
    SKIN_CHECK(write_coefficients(test_file("coef.exr", coef_path_, sizeof coef_path_), 256, 128, TEXTURE_GOOD));
    SKIN_CHECK(write_coefficients(test_file("coef_oxy.exr", coef_oxy_path_, sizeof coef_oxy_path_), 256, 128,
                                  TEXTURE_OXYGENATION));
    SKIN_CHECK(write_coefficients(test_file("coef_small.exr", coef_small_path_, sizeof coef_small_path_), 64, 32,
                                  TEXTURE_GOOD));
    SKIN_CHECK(write_coefficients(test_file("coef_noblend.exr", p, sizeof p), 16, 8, TEXTURE_NO_BLEND));
    SKIN_CHECK(write_coefficients(test_file("coef_bad.exr", p, sizeof p), 16, 16, TEXTURE_BAD_VALUES));
    SKIN_CHECK(write_ink_coefficients(test_file("coef_ink.exr", coef_ink_path_, sizeof coef_ink_path_), 256, 128,
                                      INK_GOOD));
    SKIN_CHECK(write_ink_coefficients(test_file("coef_ink_r.exr", p, sizeof p), 16, 8, INK_ONLY_R));
    SKIN_CHECK(write_ink_coefficients(test_file("coef_ink_nodepth.exr", p, sizeof p), 16, 8, INK_NO_DEPTH));
    SKIN_CHECK(write_ink_coefficients(test_file("coef_ink_negative.exr", p, sizeof p), 16, 8, INK_NEGATIVE));
}

/* Non-zero when the metadata has `key` (its value in *value when not NULL). */
static int meta_find(const skin_grid_meta_t *meta, int count, const char *key, double *value)
{
    for (int m = 0; m < count; ++m)
        if (strcmp(meta[m].key, key) == 0) {
            if (value)
                *value = atof(meta[m].value);
            return 1;
        }
    return 0;
}

static skin_voxelize_options_t sphere_options(const char *out_name, char *out, size_t size)
{
    skin_voxelize_options_t o = skin_voxelize_options_default();
    o.mesh_path = mesh_path_;
    o.coefficients_path = coef_path_;
    o.output_path = test_file(out_name, out, size);
    o.unit_mm = UNIT_MM;
    o.voxel_mm = VOXEL_MM;
    o.thickness_mm = THICKNESS_MM;
    o.dermis_depth_mm = DEPTH_MM;
    return o;
}

/* A direction uniform on the sphere, from a fixed-seed stream. */
static void random_direction(skin_rng_t *rng, double d[3])
{
    double z = 2.0 * skin_rng_uniform_double(rng) - 1.0, phi = 2.0 * TEST_PI * skin_rng_uniform_double(rng);
    double s = sqrt(fmax(0.0, 1.0 - z * z));
    d[0] = s * cos(phi);
    d[1] = s * sin(phi);
    d[2] = z;
}

/* ---------------------------------------------------------------- the grids of a good run */

static skin_nvdb_file_t main_nvdb_;
static skin_voxelize_summary_t main_summary_;
static char main_vdb_[2048];

static void test_run_writes_three_files(void)
{
    char out[2048];
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("sphere.vdb", out, sizeof out);
    o.mesh_path = mesh_path_;
    o.coefficients_path = coef_oxy_path_;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, &main_summary_);
    if (!SKIN_CHECK(rc == SKIN_OK))
        fprintf(stderr, "  voxelize: %s\n", ctx.message);
    snprintf(main_vdb_, sizeof main_vdb_, "%s", out);
    SKIN_CHECK(file_exists(main_summary_.vdb_path));
    SKIN_CHECK(file_exists(main_summary_.nvdb_path));
    SKIN_CHECK(file_exists(main_summary_.sidecar_path));
    SKIN_CHECK(strstr(main_summary_.nvdb_path, "sphere.nvdb") != NULL);
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
    SKIN_CHECK(main_summary_.grid_count == 5); /* sdf, melanin, blend, hemoglobin, oxygenation */
    rc = skin_nvdb_read(&ctx, main_summary_.nvdb_path, &main_nvdb_);
    if (!SKIN_CHECK(rc == SKIN_OK))
        fprintf(stderr, "  nvdb: %s\n", ctx.message);
    SKIN_CHECK(main_nvdb_.grid_count == 5);
    const char *names[] = {"sdf", "melanin", "blend", "hemoglobin", "oxygenation"};
    for (int i = 0; i < 5; ++i) {
        const skin_nvdb_grid_t *g = skin_nvdb_find(&main_nvdb_, names[i]);
        if (!SKIN_CHECK(g != NULL))
            continue;
        SKIN_CHECK(g->grid_type == SKIN_NVDB_TYPE_FLOAT);
        SKIN_CHECK(g->active_voxels == main_summary_.grids[i].active_voxels);
        SKIN_CHECK(g->active_voxels > 0);
    }
    const skin_nvdb_grid_t *sdf = skin_nvdb_find(&main_nvdb_, "sdf");
    const skin_nvdb_grid_t *hb = skin_nvdb_find(&main_nvdb_, "hemoglobin");
    if (sdf && hb) {
        SKIN_CHECK_REL(sdf->voxel_size[0], VOXEL_MM / UNIT_MM, 1e-9);
        SKIN_CHECK_REL(hb->voxel_size[0], 2.0 * VOXEL_MM / UNIT_MM, 1e-9);
        SKIN_CHECK(sdf->grid_class == 1); /* level set */
        /* The shell band: ~4πR² × (3 + t/V + 3) / V² voxels. */
        double expect = 4.0 * TEST_PI * (UNIT_MM * UNIT_MM) * (6.0 + THICKNESS_MM / VOXEL_MM) / (VOXEL_MM * VOXEL_MM);
        SKIN_CHECK_REL((double)sdf->active_voxels, expect, 0.15);
        SKIN_NOTE("sphere: %llu sdf voxels (expected ~%.0f), %llu hemoglobin voxels, %.2f s, nvdb %.2f MiB",
                  (unsigned long long)sdf->active_voxels, expect, (unsigned long long)hb->active_voxels,
                  main_summary_.seconds, (double)main_summary_.nvdb_file_bytes / 1048576.0);
    }
}

/* The sdf's zero set is the analytic sphere, its -t level set the sphere of radius R - t. */
static void test_sdf_matches_sphere(void)
{
    const skin_nvdb_grid_t *sdf = skin_nvdb_find(&main_nvdb_, "sdf");
    if (!SKIN_CHECK(sdf != NULL))
        return;
    const double voxel = VOXEL_MM / UNIT_MM, t = THICKNESS_MM / UNIT_MM;
    skin_rng_t rng = skin_rng_make(7, 0, 0);
    double worst0 = 0.0, worst_t = 0.0;
    int n = 2000;
    for (int i = 0; i < n; ++i) {
        double d[3];
        random_direction(&rng, d);
        double s0 = skin_nvdb_sample(sdf, SPHERE_R * d[0], SPHERE_R * d[1], SPHERE_R * d[2]);
        double r = SPHERE_R - t;
        double st = skin_nvdb_sample(sdf, r * d[0], r * d[1], r * d[2]);
        worst0 = fmax(worst0, fabs(s0));
        worst_t = fmax(worst_t, fabs(st + t));
    }
    SKIN_CHECK(worst0 < 0.1 * voxel);
    SKIN_CHECK(worst_t < 0.1 * voxel);
    SKIN_NOTE("sdf: max |sdf| on the sphere %.3f voxel, max |sdf + t| at R - t %.3f voxel", worst0 / voxel,
              worst_t / voxel);
    /* Backgrounds: +3 voxels far outside, -(t/V + 3) voxels deep inside (below -t: dermis). */
    double inside = skin_nvdb_sample(sdf, 0.0, 0.0, 0.0), outside = skin_nvdb_sample(sdf, 3.0, 0.5, -2.0);
    SKIN_CHECK_NEAR(outside, 3.0 * voxel, 1e-6);
    SKIN_CHECK_NEAR(inside, -(t + 3.0 * voxel), 1e-6);
    SKIN_CHECK(inside < -t);
    SKIN_CHECK_NEAR(main_summary_.sdf_background[1], -(t + 3.0 * voxel), 1e-9);
}

/*
 * Values at active voxels equal the closed-form texture at the voxel's radial projection.
 * Voxels within one texel row of a pole are skipped: the lookup wraps in v (as the
 * renderer's texture lookups do), so there it blends the top and bottom rows.
 */
static void check_voxels(const skin_nvdb_grid_t *g, double (*fn)(double, double), int texture_height, double r_lo,
                         double r_hi, int n, double tol, const char *label)
{
    skin_rng_t rng = skin_rng_make(11, (uint64_t)(r_lo * 1000.0), 0);
    double worst = 0.0, sum = 0.0;
    int active_count = 0, used = 0;
    for (int i = 0; i < n; ++i) {
        double d[3], ijk[3];
        random_direction(&rng, d);
        double r = r_lo + (r_hi - r_lo) * skin_rng_uniform_double(&rng);
        skin_nvdb_world_to_index(g, r * d[0], r * d[1], r * d[2], ijk);
        int32_t c[3] = {(int32_t)lround(ijk[0]), (int32_t)lround(ijk[1]), (int32_t)lround(ijk[2])};
        double u, v;
        sphere_uv(c[0] * g->voxel_size[0], c[1] * g->voxel_size[1], c[2] * g->voxel_size[2], &u, &v);
        if (v < 1.0 / texture_height || v > 1.0 - 1.0 / texture_height)
            continue;
        int active = 0;
        double value = skin_nvdb_value(g, c[0], c[1], c[2], &active);
        active_count += active;
        used++;
        double err = fabs(value - fn(u, v));
        worst = fmax(worst, err);
        sum += err;
    }
    SKIN_CHECK(used > n * 9 / 10);
    SKIN_CHECK(active_count == used);
    SKIN_CHECK(worst < tol);
    SKIN_NOTE("%s: %d voxels in r = [%.3f, %.3f], max |error| %.2e, mean %.2e (tolerance %.1e)", label, used, r_lo,
              r_hi, worst, sum / (used ? used : 1), tol);
}

static void test_shell_values_match_texture(void)
{
    const double voxel = VOXEL_MM / UNIT_MM, t = THICKNESS_MM / UNIT_MM;
    const skin_nvdb_grid_t *mel = skin_nvdb_find(&main_nvdb_, "melanin");
    const skin_nvdb_grid_t *blend = skin_nvdb_find(&main_nvdb_, "blend");
    if (!SKIN_CHECK(mel && blend))
        return;
    /* The whole shell band, outside voxels included (continuity for trilinear lookups). */
    check_voxels(mel, f_melanin, 128, SPHERE_R - t - 2.0 * voxel, SPHERE_R + 2.0 * voxel, 3000, 5e-3, "melanin");
    check_voxels(blend, f_blend, 128, SPHERE_R - t - 2.0 * voxel, SPHERE_R + 2.0 * voxel, 3000, 5e-3, "blend");
    /* Backgrounds: the texture means. */
    SKIN_CHECK_NEAR(mel->background, texel_mean(f_melanin, 256, 128), 1e-5);
    SKIN_CHECK_NEAR(blend->background, texel_mean(f_blend, 256, 128), 1e-5);
    SKIN_CHECK_NEAR(skin_nvdb_sample(mel, 0.0, 0.1, 0.0), mel->background, 1e-6);
}

static void test_dermis_band_reaches_depth(void)
{
    const double dvoxel = 2.0 * VOXEL_MM / UNIT_MM, depth = DEPTH_MM / UNIT_MM;
    const skin_nvdb_grid_t *hb = skin_nvdb_find(&main_nvdb_, "hemoglobin");
    const skin_nvdb_grid_t *oxy = skin_nvdb_find(&main_nvdb_, "oxygenation");
    if (!SKIN_CHECK(hb && oxy))
        return;
    /* Active, with the texture's value, from the surface down to depth D and a voxel beyond. */
    check_voxels(hb, f_hemoglobin, 128, SPHERE_R - depth - dvoxel, SPHERE_R, 3000, 8e-3, "hemoglobin");
    check_voxels(hb, f_hemoglobin, 128, SPHERE_R - depth - dvoxel, SPHERE_R - depth + dvoxel, 1000, 8e-3,
                 "hemoglobin at depth D");
    check_voxels(oxy, f_oxygenation, 128, SPHERE_R - depth, SPHERE_R, 1000, 8e-3, "oxygenation");
    /* Below the band every lookup reads the background, the texture mean. */
    double mean = texel_mean(f_hemoglobin, 256, 128);
    SKIN_CHECK_NEAR(hb->background, mean, 1e-5);
    skin_rng_t rng = skin_rng_make(13, 0, 0);
    int inactive = 0, n = 500;
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
        double d[3], ijk[3];
        random_direction(&rng, d);
        double r = SPHERE_R - depth - 4.0 * dvoxel;
        skin_nvdb_world_to_index(hb, r * d[0], r * d[1], r * d[2], ijk);
        int active = 1;
        double value = skin_nvdb_value(hb, (int32_t)lround(ijk[0]), (int32_t)lround(ijk[1]), (int32_t)lround(ijk[2]),
                                       &active);
        inactive += !active;
        worst = fmax(worst, fabs(value - mean));
    }
    SKIN_CHECK(inactive == n);
    SKIN_CHECK(worst < 1e-6);
}

/* The .vdb holds the same grids, with classes and metadata; the sidecar is read with the .nvdb. */
static void test_vdb_file_and_metadata(void)
{
    skin_context_t ctx = {0};
    skin_grid_file_t vdb, nvdb;
    skin_result_t rc = skin_grid_file_describe(&ctx, main_summary_.vdb_path, &vdb);
    if (!SKIN_CHECK(rc == SKIN_OK)) {
        fprintf(stderr, "  describe: %s\n", ctx.message);
        return;
    }
    SKIN_CHECK(vdb.format == SKIN_GRID_FORMAT_VDB);
    SKIN_CHECK(vdb.grid_count == 5);
    for (int i = 0; i < vdb.grid_count; ++i) {
        const skin_nvdb_grid_t *g = skin_nvdb_find(&main_nvdb_, vdb.grids[i].name);
        SKIN_CHECK(g != NULL && g->active_voxels == vdb.grids[i].active_voxels);
        SKIN_CHECK(strcmp(vdb.grids[i].value_type, "float") == 0);
        if (strcmp(vdb.grids[i].name, "sdf") == 0)
            SKIN_CHECK(strcmp(vdb.grids[i].grid_class, "level set") == 0);
    }
    const char *wanted[] = {"units", "unit_mm", "thickness_mm", "dermis_depth_mm", "voxel_mm", "dermis_voxel_mm",
                            "mesh", "coefficients", "skinvdb_version"};
    for (size_t k = 0; k < sizeof wanted / sizeof wanted[0]; ++k) {
        int found = 0;
        for (int m = 0; m < vdb.meta_count; ++m)
            found |= strcmp(vdb.meta[m].key, wanted[k]) == 0;
        if (!SKIN_CHECK(found))
            fprintf(stderr, "  missing file metadata %s\n", wanted[k]);
    }
    for (int m = 0; m < vdb.meta_count; ++m)
        if (strcmp(vdb.meta[m].key, "unit_mm") == 0)
            SKIN_CHECK_NEAR(atof(vdb.meta[m].value), UNIT_MM, 1e-9);
    /* Without ink channels: no ink grids, no ink keys (files as before ink existed). */
    SKIN_CHECK(!meta_find(vdb.meta, vdb.meta_count, "ink_depth_min_mm", NULL));
    SKIN_CHECK(skin_nvdb_find(&main_nvdb_, "ink_r") == NULL && main_summary_.has_ink == 0);
    skin_grid_file_destroy(&vdb);
    rc = skin_grid_file_describe(&ctx, main_summary_.nvdb_path, &nvdb);
    if (SKIN_CHECK(rc == SKIN_OK)) {
        SKIN_CHECK(nvdb.format == SKIN_GRID_FORMAT_NVDB);
        SKIN_CHECK(nvdb.sidecar[0] != '\0');
        int found = 0;
        for (int m = 0; m < nvdb.meta_count; ++m)
            found += strcmp(nvdb.meta[m].key, "thickness_mm") == 0 || strcmp(nvdb.meta[m].key, "grids.sdf.voxel_mm") == 0;
        SKIN_CHECK(found == 2);
        SKIN_CHECK(!meta_find(nvdb.meta, nvdb.meta_count, "ink_depth_max_mm", NULL));
    }
    skin_grid_file_destroy(&nvdb);
}

/* ---------------------------------------------------------------- tattoo ink */

static void test_ink_grids(void)
{
    const double voxel_mm = 0.4, voxel = voxel_mm / UNIT_MM;
    const double depth_max = INK_DEPTH_MAX_MM / UNIT_MM;
    char out[2048];
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("ink.vdb", out, sizeof out);
    o.coefficients_path = coef_ink_path_;
    o.voxel_mm = voxel_mm;
    skin_voxelize_summary_t s;
    if (!SKIN_CHECK(skin_voxelize_run(&ctx, &o, &s) == SKIN_OK)) {
        fprintf(stderr, "  voxelize: %s\n", ctx.message);
        return;
    }
    SKIN_CHECK(s.has_ink == 1 && s.grid_count == 7); /* sdf, melanin, blend, ink_r, ink_g, ink_b, hemoglobin */
    SKIN_CHECK_NEAR(s.ink_depth_min_mm, INK_DEPTH_MIN_MM, 1e-12);
    SKIN_CHECK_NEAR(s.ink_depth_max_mm, INK_DEPTH_MAX_MM, 1e-12);
    for (int c = 0; c < 3; ++c)
        SKIN_CHECK_NEAR(s.ink_mua_max[c], INK_MUA[c], 1e-6);
    /* The sdf band reaches the ink band's bottom plus 3 voxels (not t + 3 voxels). */
    SKIN_CHECK_NEAR(s.shell_band_voxels[1], INK_DEPTH_MAX_MM / voxel_mm + 3.0, 1e-9);
    SKIN_CHECK_NEAR(s.sdf_background[1], -(depth_max + 3.0 * voxel), 1e-9);
    skin_nvdb_file_t f;
    if (!SKIN_CHECK(skin_nvdb_read(&ctx, s.nvdb_path, &f) == SKIN_OK))
        return;
    const skin_nvdb_grid_t *sdf = skin_nvdb_find(&f, "sdf");
    const skin_nvdb_grid_t *ink[3] = {skin_nvdb_find(&f, "ink_r"), skin_nvdb_find(&f, "ink_g"),
                                      skin_nvdb_find(&f, "ink_b")};
    if (!SKIN_CHECK(sdf && ink[0] && ink[1] && ink[2])) {
        skin_nvdb_destroy(&f);
        return;
    }
    /* Deep inside the sphere the sdf reads deeper than the ink band. */
    SKIN_CHECK(skin_nvdb_sample(sdf, 0.0, 0.0, 0.0) < -depth_max);
    /* The exact distance still holds at the band bottom: |sdf + depth| small at R - b. */
    skin_rng_t rng = skin_rng_make(17, 0, 0);
    double worst_sdf = 0.0;
    for (int i = 0; i < 500; ++i) {
        double d[3];
        random_direction(&rng, d);
        double r = SPHERE_R - depth_max;
        worst_sdf = fmax(worst_sdf, fabs(skin_nvdb_sample(sdf, r * d[0], r * d[1], r * d[2]) + depth_max));
    }
    SKIN_CHECK(worst_sdf < 0.1 * voxel);
    /* Sparse: active only where inked; the square covers (1/4)(cos 67.5° - cos 112.5°)/2 = 9.6 %
     * of the sphere, plus the voxels its edges blur. */
    for (int c = 0; c < 3; ++c) {
        double share = (double)ink[c]->active_voxels / (double)sdf->active_voxels;
        SKIN_CHECK(share > 0.09 && share < 0.12);
        SKIN_CHECK_REL(ink[c]->voxel_size[0], voxel, 1e-9);
        SKIN_CHECK(ink[c]->background == 0.0f);
    }
    /* Values at active voxels from the surface + 2 voxels to the band bottom - 2 voxels. */
    int in = 0, out_count = 0, wrong = 0, inactive = 0;
    for (int i = 0; i < 6000; ++i) {
        double d[3], ijk[3];
        random_direction(&rng, d);
        /* Half the samples aimed at the square: u from the longitude, v from the height. */
        if (i % 2) {
            double u = INK_U[0] + (INK_U[1] - INK_U[0]) * skin_rng_uniform_double(&rng);
            double v = INK_V[0] + (INK_V[1] - INK_V[0]) * skin_rng_uniform_double(&rng);
            double theta = TEST_PI * (1.0 - v), phi = 2.0 * TEST_PI * u;
            d[0] = sin(theta) * sin(phi), d[1] = cos(theta), d[2] = -sin(theta) * cos(phi);
        }
        double r = SPHERE_R + 2.0 * voxel - (depth_max + 2.0 * voxel + 2.0 * voxel) * skin_rng_uniform_double(&rng);
        skin_nvdb_world_to_index(ink[0], r * d[0], r * d[1], r * d[2], ijk);
        int32_t q[3] = {(int32_t)lround(ijk[0]), (int32_t)lround(ijk[1]), (int32_t)lround(ijk[2])};
        double u, v;
        sphere_uv(q[0] * voxel, q[1] * voxel, q[2] * voxel, &u, &v);
        int where = ink_inside(u, v, 256, 128, 2.0);
        if (where < 0)
            continue;
        for (int c = 0; c < 3; ++c) {
            int active = 0;
            double value = skin_nvdb_value(ink[c], q[0], q[1], q[2], &active);
            inactive += active != (where == 1);
            wrong += value != (where ? (double)(float)INK_MUA[c] : 0.0);
        }
        in += where == 1;
        out_count += where == 0;
    }
    SKIN_CHECK(inactive == 0 && wrong == 0);
    SKIN_CHECK(in > 1000 && out_count > 1000);
    SKIN_NOTE("ink: %d voxels inside the square, %d outside, %d wrong, %d with the wrong state; %llu active ink "
              "voxels of %llu sdf voxels; |sdf + b| at R - b <= %.3f voxel",
              in, out_count, wrong, inactive, (unsigned long long)ink[0]->active_voxels,
              (unsigned long long)sdf->active_voxels, worst_sdf / voxel);
    skin_nvdb_destroy(&f);
    /* The band in the .vdb's metadata and in the sidecar (what `info` shows). */
    skin_grid_file_t desc;
    const char *files[2] = {s.vdb_path, s.nvdb_path};
    for (int k = 0; k < 2; ++k) {
        if (!SKIN_CHECK(skin_grid_file_describe(&ctx, files[k], &desc) == SKIN_OK))
            continue;
        double a = -1.0, b = -1.0;
        SKIN_CHECK(meta_find(desc.meta, desc.meta_count, "ink_depth_min_mm", &a) &&
                   meta_find(desc.meta, desc.meta_count, "ink_depth_max_mm", &b));
        SKIN_CHECK_NEAR(a, INK_DEPTH_MIN_MM, 1e-9);
        SKIN_CHECK_NEAR(b, INK_DEPTH_MAX_MM, 1e-9);
        SKIN_CHECK(desc.grid_count == 7);
        skin_grid_file_destroy(&desc);
    }
}

/* ---------------------------------------------------------------- options and sizes */

static void test_default_voxel_from_texels(void)
{
    char out[2048];
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("small.vdb", out, sizeof out);
    o.coefficients_path = coef_small_path_;
    o.voxel_mm = 0.0;
    /* A thick epidermis, so that the curvature cap sqrt(4 e t R) = 0.89 mm stays above the
     * footprint (0.78 mm). */
    o.thickness_mm = 0.4;
    skin_voxelize_summary_t s;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, &s);
    SKIN_CHECK(rc == SKIN_OK);
    /* The inscribed mesh's area is within 0.1 % of 4πR². */
    double area = 4.0 * TEST_PI * UNIT_MM * UNIT_MM;
    SKIN_CHECK_REL(s.surface_area_mm2, area, 2e-3);
    SKIN_CHECK_REL(s.voxel_mm, sqrt(area / (64.0 * 32.0)), 2e-3);
    SKIN_CHECK(s.voxel_from_texels == 1);
    SKIN_CHECK_REL(s.dermis_voxel_mm, 2.0 * s.voxel_mm, 1e-12);
    SKIN_NOTE("default voxel %.4f mm for 64x32 texels over %.1f mm²", s.voxel_mm, s.surface_area_mm2);
}

/* With t = 0.1 mm the 0.78 mm footprint would put the trilinear epidermis h² / 4R = 15 % of t
 * off on this 10 mm sphere: the default is capped at sqrt(4 e t R), R the mesh's median
 * radius of curvature (the UV sphere's, within 1 % of 10 mm). */
static void test_default_voxel_capped_by_curvature(void)
{
    char out[2048];
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("small_capped.vdb", out, sizeof out);
    o.coefficients_path = coef_small_path_;
    o.voxel_mm = 0.0;
    skin_voxelize_summary_t s;
    SKIN_CHECK(skin_voxelize_run(&ctx, &o, &s) == SKIN_OK);
    SKIN_CHECK(s.voxel_from_texels == 2);
    SKIN_CHECK_REL(s.curvature_radius_mm, UNIT_MM * SPHERE_R, 0.01);
    SKIN_CHECK_REL(s.voxel_mm, sqrt(4.0 * SKIN_VOXELIZE_THICKNESS_ERROR * THICKNESS_MM * s.curvature_radius_mm), 1e-9);
    SKIN_CHECK(s.voxel_mm < sqrt(s.surface_area_mm2 / (64.0 * 32.0)));
    SKIN_NOTE("default voxel %.4f mm (capped; median radius of curvature %.3f mm)", s.voxel_mm,
              s.curvature_radius_mm);
}

static void test_thickness_map_grid(void)
{
    char out[2048], map[2048];
    SKIN_CHECK(write_thickness(test_file("thickness.exr", map, sizeof map), 64, 32, 0));
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("thick.vdb", out, sizeof out);
    o.thickness_map_path = map;
    o.voxel_mm = 0.4;
    skin_voxelize_summary_t s;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, &s);
    if (!SKIN_CHECK(rc == SKIN_OK))
        fprintf(stderr, "  %s\n", ctx.message);
    SKIN_CHECK(s.grid_count == 5); /* sdf, melanin, blend, thickness, hemoglobin */
    SKIN_CHECK_NEAR(s.thickness_max_mm, 0.06 + 0.08 * (1.0 - 0.5 / 32), 1e-6);
    /* The interior band covers the thickest epidermis plus 3 voxels. */
    SKIN_CHECK_NEAR(s.shell_band_voxels[1], s.thickness_max_mm / 0.4 + 3.0, 1e-9);
    skin_nvdb_file_t f;
    if (SKIN_CHECK(skin_nvdb_read(&ctx, s.nvdb_path, &f) == SKIN_OK)) {
        const skin_nvdb_grid_t *g = skin_nvdb_find(&f, "thickness");
        SKIN_CHECK(g != NULL);
        /* Over the shell (0.4 mm voxels: the facet error scales with the voxel). */
        if (g)
            check_voxels(g, f_thickness, 32, SPHERE_R - 0.05, SPHERE_R + 0.06, 2000, 5e-3, "thickness");
        skin_nvdb_destroy(&f);
    }
}

/* ---------------------------------------------------------------- bad input: the right code, no files */

static void expect_failure(skin_voxelize_options_t o, skin_result_t code, const char *fragment, const char *label)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    char nvdb[4096], sidecar[4096];
    int paths = o.output_path && skin_voxelize_output_paths(&ctx, o.output_path, nvdb, sidecar, sizeof nvdb) == SKIN_OK;
    skin_voxelize_summary_t s;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, &s);
    if (!SKIN_CHECK(rc == code))
        fprintf(stderr, "  %s: code %d, expected %d: %s\n", label, (int)rc, (int)code, ctx.message);
    if (fragment && !SKIN_CHECK(strstr(ctx.message, fragment) != NULL))
        fprintf(stderr, "  %s: message '%s' lacks '%s'\n", label, ctx.message, fragment);
    if (paths) {
        SKIN_CHECK(!file_exists(o.output_path));
        SKIN_CHECK(!file_exists(nvdb));
        SKIN_CHECK(!file_exists(sidecar));
    }
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
}

static void test_bad_inputs(void)
{
    char out[2048], p[2048];
    skin_voxelize_options_t o = sphere_options("bad.vdb", out, sizeof out);
    o.voxel_mm = 0.5;

    skin_voxelize_options_t open = o;
    open.mesh_path = mesh_hole_path_;
    expect_failure(open, SKIN_ERR_BAD_INPUT, "not closed: 4 boundary edges", "open mesh");

    skin_voxelize_options_t nouv = o;
    nouv.mesh_path = mesh_nouv_path_;
    expect_failure(nouv, SKIN_ERR_BAD_INPUT, "texture coordinates", "no UVs");

    skin_voxelize_options_t missing = o;
    missing.mesh_path = test_file("nothere.obj", p, sizeof p);
    expect_failure(missing, SKIN_ERR_NOT_FOUND, "nothere.obj", "missing mesh");

    char noblend[2048], bad[2048];
    skin_voxelize_options_t channels = o;
    channels.coefficients_path = test_file("coef_noblend.exr", noblend, sizeof noblend);
    expect_failure(channels, SKIN_ERR_BAD_INPUT, "missing channel 'blend'", "no blend channel");

    skin_voxelize_options_t values = o;
    values.coefficients_path = test_file("coef_bad.exr", bad, sizeof bad);
    expect_failure(values, SKIN_ERR_BAD_INPUT, "1 of 256 texels of 'melanin'", "NaN texel");
    expect_failure(values, SKIN_ERR_BAD_INPUT, "(x 5, y 3)", "first bad texel");

    char tmap[2048];
    SKIN_CHECK(write_thickness(test_file("thickness_bad.exr", tmap, sizeof tmap), 8, 8, 1));
    skin_voxelize_options_t thick = o;
    thick.thickness_map_path = tmap;
    expect_failure(thick, SKIN_ERR_BAD_INPUT, "(x 2, y 2) = -1", "thickness out of range");

    skin_voxelize_options_t memory = o;
    memory.voxel_mm = 0.01;
    memory.max_memory_gb = 1.0;
    expect_failure(memory, SKIN_ERR_BAD_VALUE, "more than --max-memory-gb 1", "memory estimate");

    skin_voxelize_options_t ext = o;
    ext.output_path = test_file("bad.nvdb", p, sizeof p);
    expect_failure(ext, SKIN_ERR_USAGE, "ending in .vdb", "output name");

    char ink[2048];
    skin_voxelize_options_t inks = o;
    inks.coefficients_path = test_file("coef_ink_r.exr", ink, sizeof ink);
    expect_failure(inks, SKIN_ERR_BAD_INPUT, "not 'ink_g'", "ink_r alone");
    inks.coefficients_path = test_file("coef_ink_nodepth.exr", ink, sizeof ink);
    expect_failure(inks, SKIN_ERR_BAD_INPUT, "ink_depth_min_mm", "ink without its band");
    inks.coefficients_path = test_file("coef_ink_negative.exr", ink, sizeof ink);
    expect_failure(inks, SKIN_ERR_BAD_INPUT, "(x 3, y 4) = -1", "negative ink");

    skin_voxelize_options_t range = o;
    range.thickness_mm = 0.0;
    expect_failure(range, SKIN_ERR_BAD_VALUE, "--thickness-mm", "thickness 0");
    range = o;
    range.unit_mm = NAN;
    expect_failure(range, SKIN_ERR_BAD_VALUE, "--unit-mm", "unit NaN");
    range = o;
    range.dermis_depth_mm = 0.05;
    expect_failure(range, SKIN_ERR_BAD_VALUE, "--dermis-depth-mm", "D above t");
}

/* Atomic output: an interrupt or an unusable sidecar path leaves none of the three files. */
static void test_atomic_outputs(void)
{
    char out[2048], side[4096];
    skin_voxelize_options_t o = sphere_options("atomic.vdb", out, sizeof out);
    o.voxel_mm = 0.5;
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    volatile sig_atomic_t stop = 1;
    ctx.interrupted = &stop;
    skin_voxelize_summary_t s;
    SKIN_CHECK(skin_voxelize_run(&ctx, &o, &s) == SKIN_ERR_INTERRUPTED);
    SKIN_CHECK(!file_exists(out));
    SKIN_CHECK(count_files_with("atomic") == 0);

    /* The sidecar's name taken by a directory: refused before any grid is built. */
    snprintf(side, sizeof side, "%s/atomic.nvdb.json", test_dir_);
    mkdir(side, 0755);
    skin_context_t dir_ctx = {0};
    dir_ctx.quiet = 1;
    SKIN_CHECK(skin_voxelize_run(&dir_ctx, &o, &s) == SKIN_ERR_USAGE);
    SKIN_CHECK(strstr(dir_ctx.message, "is a directory") != NULL);
    SKIN_CHECK(!file_exists(out) && !file_exists(s.nvdb_path));
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
    rmdir(side);

    /* A failed run leaves an earlier result alone. */
    skin_context_t ok = {0};
    ok.quiet = 1;
    SKIN_CHECK(skin_voxelize_run(&ok, &o, &s) == SKIN_OK);
    struct stat before, after;
    stat(out, &before);
    skin_voxelize_options_t broken = o;
    broken.coefficients_path = test_file("coef_bad.exr", side, sizeof side);
    SKIN_CHECK(skin_voxelize_run(&ok, &broken, &s) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(stat(out, &after) == 0 && after.st_size == before.st_size);
    SKIN_CHECK(count_files_with("skinvdb-tmp") == 0);
}

/* --repair closes a sphere with a hole: the sdf stays on the sphere away from the hole,
 * the inside reads inside, and every shell voxel still has a closest triangle. */
static void test_repair_closes_hole(void)
{
    char out[2048];
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t o = sphere_options("repaired.vdb", out, sizeof out);
    o.mesh_path = mesh_hole_path_;
    o.repair = 1;
    skin_voxelize_summary_t s;
    skin_result_t rc = skin_voxelize_run(&ctx, &o, &s);
    if (!SKIN_CHECK(rc == SKIN_OK)) {
        fprintf(stderr, "  repair: %s\n", ctx.message);
        return;
    }
    SKIN_CHECK(s.repaired == 1);
    skin_nvdb_file_t f;
    if (!SKIN_CHECK(skin_nvdb_read(&ctx, s.nvdb_path, &f) == SKIN_OK))
        return;
    const skin_nvdb_grid_t *sdf = skin_nvdb_find(&f, "sdf"), *mel = skin_nvdb_find(&f, "melanin");
    const double voxel = VOXEL_MM / UNIT_MM;
    if (SKIN_CHECK(sdf && mel)) {
        skin_rng_t rng = skin_rng_make(17, 0, 0);
        double worst = 0.0;
        for (int i = 0; i < 1000; ++i) {
            double d[3];
            random_direction(&rng, d);
            worst = fmax(worst, fabs(skin_nvdb_sample(sdf, d[0], d[1], d[2])));
        }
        /* The round trip goes through a marching-cubes envelope: a fraction of a voxel. */
        SKIN_CHECK(worst < 0.5 * voxel);
        SKIN_CHECK(skin_nvdb_sample(sdf, 0.0, 0.0, 0.0) < -THICKNESS_MM / UNIT_MM);
        SKIN_CHECK_NEAR(skin_nvdb_sample(sdf, 3.0, 0.5, -2.0), 3.0 * voxel, 1e-6); /* as without repair */
        /* At the hole (the left-out facets lie at the equator, longitude 90°, i.e. +x). */
        const double hole[3] = {0.99940, -0.02454, 0.02454}; /* the centre of the missing quad, |hole| = 1 */
        double at_hole = skin_nvdb_sample(sdf, hole[0], hole[1], hole[2]);
        SKIN_CHECK(fabs(at_hole) < 0.5 * voxel);
        int active = 0;
        double ijk[3];
        skin_nvdb_world_to_index(mel, hole[0], hole[1], hole[2], ijk);
        double value = skin_nvdb_value(mel, (int32_t)lround(ijk[0]), (int32_t)lround(ijk[1]), (int32_t)lround(ijk[2]),
                                       &active);
        SKIN_CHECK(active);
        double u, v;
        sphere_uv(hole[0], hole[1], hole[2], &u, &v);
        SKIN_CHECK_NEAR(value, f_melanin(u, v), 0.02);
        SKIN_NOTE("repair: max |sdf| on the sphere %.3f voxel, at the hole %.3f voxel, %llu unmatched voxels",
                  worst / voxel, fabs(at_hole) / voxel, (unsigned long long)s.repair_unmatched);
    }
    skin_nvdb_destroy(&f);
}

/* ---------------------------------------------------------------- .nvdb validation */

static void write_bytes(const char *path, const unsigned char *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f) {
        fwrite(data, 1, n, f);
        fclose(f);
    }
}

/* Truncated, corrupt or foreign .nvdb files are refused with BAD_INPUT, never read. */
static void test_nvdb_validation(void)
{
    FILE *f = fopen(main_summary_.nvdb_path, "rb");
    if (!SKIN_CHECK(f != NULL))
        return;
    size_t n = (size_t)main_summary_.nvdb_file_bytes;
    unsigned char *bytes = malloc(n);
    size_t got = bytes ? fread(bytes, 1, n, f) : 0;
    fclose(f);
    if (!SKIN_CHECK(bytes && got == n)) {
        free(bytes);
        return;
    }
    char p[2048];
    skin_context_t ctx = {0};
    skin_nvdb_file_t file;
    test_file("broken.nvdb", p, sizeof p);
    struct {
        size_t offset;
        unsigned char value;
        size_t length;
        const char *fragment;
    } cases[] = {
        {0, 'X', n, "not a NanoVDB file"},        /* magic */
        {14, 1, n, "compressed"},                 /* codec */
        {16 + 136, 0, n, "name of 0 bytes"},      /* name size of the first record */
        {0, 0, n / 2, "truncated"},               /* half the file */
        {16 + 176 + 4 + 0, 'Y', n, "grid magic"}, /* first blob's magic ("sdf\0" name is 4 bytes) */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        unsigned char saved = bytes[cases[i].offset];
        if (cases[i].length == n)
            bytes[cases[i].offset] = cases[i].value;
        write_bytes(p, bytes, cases[i].length);
        bytes[cases[i].offset] = saved;
        skin_result_t rc = skin_nvdb_read(&ctx, p, &file);
        SKIN_CHECK(rc == SKIN_ERR_BAD_INPUT);
        if (!SKIN_CHECK(strstr(ctx.message, cases[i].fragment) != NULL))
            fprintf(stderr, "  case %zu: '%s' lacks '%s'\n", i, ctx.message, cases[i].fragment);
        SKIN_CHECK(file.grid_count == 0 && file.grids == NULL);
    }
    free(bytes);
}

int main(void)
{
    test_dir_init("test_voxelize");
    fixtures_write();
    SKIN_RUN(test_run_writes_three_files);
    SKIN_RUN(test_sdf_matches_sphere);
    SKIN_RUN(test_shell_values_match_texture);
    SKIN_RUN(test_dermis_band_reaches_depth);
    SKIN_RUN(test_vdb_file_and_metadata);
    SKIN_RUN(test_nvdb_validation);
    SKIN_RUN(test_default_voxel_from_texels);
    SKIN_RUN(test_default_voxel_capped_by_curvature);
    SKIN_RUN(test_thickness_map_grid);
    SKIN_RUN(test_ink_grids);
    SKIN_RUN(test_bad_inputs);
    SKIN_RUN(test_atomic_outputs);
    SKIN_RUN(test_repair_closes_hole);
    skin_nvdb_destroy(&main_nvdb_);
    test_dir_remove();
    return skin_test_finish();
}
