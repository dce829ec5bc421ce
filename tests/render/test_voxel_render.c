/*
 * test_voxel_render.c — voxel mode end to end (SPEC §5.3, §6; the voxel issue's tests).
 *
 * A UV sphere with a constant coefficient texture is voxelized (skin_voxelize_run) and
 * rendered in voxel mode and in homogeneous mode with the same fractions: the images
 * agree within 4σ per 4 × 4-pixel block (σ from both films' variance). Local and global
 * majorants give the same image within noise, and local ones do no more coefficient
 * lookups than global ones.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "skin/image.h"
#include "skin/render.h"
#include "skin/voxelize.h"

#define SPHERE_BANDS 32
#define PI_D 3.14159265358979323846

static const char *tmp_dir(void)
{
    const char *t = getenv("SKIN_TEST_TMP");
    return t && t[0] ? t : "/tmp";
}

/* A unit UV sphere as OBJ text, seams split as a file would have them. */
static int write_sphere_obj(const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return 0;
    int lon = 2 * SPHERE_BANDS;
    for (int i = 0; i <= SPHERE_BANDS; ++i)
        for (int j = 0; j <= lon; ++j) {
            double th = PI_D * i / SPHERE_BANDS, ph = 2.0 * PI_D * j / lon;
            fprintf(f, "v %.9f %.9f %.9f\nvt %.9f %.9f\n", sin(th) * sin(ph), cos(th), -sin(th) * cos(ph),
                    (double)j / lon, 1.0 - (double)i / SPHERE_BANDS);
        }
    for (int i = 0; i < SPHERE_BANDS; ++i)
        for (int j = 0; j < lon; ++j) {
            int a = i * (lon + 1) + j + 1, b = a + 1, c = a + lon + 1, d = c + 1;
            fprintf(f, "f %d/%d %d/%d %d/%d\nf %d/%d %d/%d %d/%d\n", a, a, c, c, b, b, b, b, c, c, d, d);
        }
    return fclose(f) == 0;
}

static int write_constant_coefficients(const char *path)
{
    skin_context_t ctx = {0};
    const char *names[3] = {"melanin", "blend", "hemoglobin"};
    skin_image_t img = {0};
    if (skin_image_create(&ctx, &img, 16, 8, 3, names) != SKIN_OK)
        return 0;
    for (int p = 0; p < 16 * 8; ++p) {
        img.pixels[3 * p] = 0.05f;
        img.pixels[3 * p + 1] = 0.6f;
        img.pixels[3 * p + 2] = 0.03f;
    }
    skin_result_t r = skin_image_write_exr(&ctx, &img, path, NULL);
    skin_image_destroy(&img);
    return r == SKIN_OK;
}

static skin_film_t *render(const char *json, skin_render_summary_t *summary)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_scene_desc_t scene;
    skin_film_t *film = NULL;
    if (!SKIN_CHECK(skin_scene_parse(&ctx, "voxel.json", tmp_dir(), json, &scene) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return NULL;
    }
    skin_render_options_t opt = skin_render_options_default();
    opt.threads = 2;
    skin_render_t *r = NULL;
    if (SKIN_CHECK(skin_render_create(&ctx, &scene, &opt, &r) == SKIN_OK) &&
        SKIN_CHECK(skin_film_create(&ctx, scene.camera.width_px, scene.camera.height_px, NULL, &film) == SKIN_OK))
        SKIN_CHECK(skin_render_run(&ctx, r, film, summary) == SKIN_OK);
    else
        SKIN_NOTE("%s", ctx.message);
    skin_render_destroy(&r);
    skin_scene_desc_destroy(&scene);
    return film;
}

/* Blocks of 4 × 4 pixels where |a - b| > 4σ (σ from both variances), out of those compared. */
static int compare_blocks(const skin_film_t *a, const skin_film_t *b, int *compared)
{
    int bad = 0;
    *compared = 0;
    for (int by = 0; by + 4 <= a->height; by += 4)
        for (int bx = 0; bx + 4 <= a->width; bx += 4)
            for (int c = 0; c < 3; ++c) {
                double sa = 0, sb = 0, va = 0, vb = 0;
                for (int y = by; y < by + 4; ++y)
                    for (int x = bx; x < bx + 4; ++x) {
                        skin_film_estimate_t ea, eb;
                        skin_film_estimate(a, x, y, &ea);
                        skin_film_estimate(b, x, y, &eb);
                        sa += ea.beauty[c], sb += eb.beauty[c], va += ea.variance[c], vb += eb.variance[c];
                    }
                double sigma = sqrt(va + vb);
                if (!(sigma > 0.0))
                    continue; /* background: both exactly the sky */
                ++*compared;
                bad += fabs(sa - sb) > 4.0 * sigma;
            }
    return bad;
}

/* Mean over pixels and channels of the per-pixel variance of the estimate. */
static double mean_variance(const skin_film_t *f)
{
    double sum = 0.0;
    for (int y = 0; y < f->height; ++y)
        for (int x = 0; x < f->width; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(f, x, y, &e);
            sum += e.variance[0] + e.variance[1] + e.variance[2];
        }
    return sum / (3.0 * f->width * f->height);
}

#define VOXEL_SCENE                                                                                                 \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": 28, \"resolution\": [24, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]},"                                             \
    "   {\"type\": \"directional\", \"direction\": [-0.4, -0.5, -1], \"irradiance\": [1.5, 1.5, 1.5]}],"            \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"vr_sphere.obj\", \"mode\": \"%s\", \"volume\": \"vr_sphere.nvdb\"," \
    "   \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03, \"thickness_mm\": 0.1}],"                           \
    " \"integrator\": {\"spp\": %d, \"seed\": 4, \"majorant\": \"%s\", \"estimator\": \"%s\"}}"

static void test_voxel_matches_homogeneous(void)
{
    char obj[1024], coef[1024], vdb[1024];
    snprintf(obj, sizeof obj, "%s/vr_sphere.obj", tmp_dir());
    snprintf(coef, sizeof coef, "%s/vr_coef.exr", tmp_dir());
    snprintf(vdb, sizeof vdb, "%s/vr_sphere.vdb", tmp_dir());
    if (!SKIN_CHECK(write_sphere_obj(obj)) || !SKIN_CHECK(write_constant_coefficients(coef)))
        return;
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_voxelize_options_t vo = skin_voxelize_options_default();
    vo.mesh_path = obj;
    vo.coefficients_path = coef;
    vo.output_path = vdb;
    vo.unit_mm = 10.0;
    vo.voxel_mm = 0.1;
    vo.dermis_depth_mm = 2.0;
    if (!SKIN_CHECK(skin_voxelize_run(&ctx, &vo, NULL) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return;
    }
    char json[4096];
    skin_render_summary_t s_hom, s_local, s_global;
    snprintf(json, sizeof json, VOXEL_SCENE, "homogeneous", 48, "local", "spectral");
    skin_film_t *hom = render(json, &s_hom);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "local", "spectral");
    skin_film_t *local = render(json, &s_local);
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "global", "spectral");
    skin_film_t *global = render(json, &s_global);
    skin_render_summary_t s_hero;
    snprintf(json, sizeof json, VOXEL_SCENE, "voxel", 48, "local", "hero");
    skin_film_t *hero = render(json, &s_hero);
    if (hom && local && global && hero) {
        int compared = 0;
        int bad = compare_blocks(hom, local, &compared);
        SKIN_NOTE("voxel vs homogeneous: %d of %d block-channels beyond 4 sigma", bad, compared);
        SKIN_CHECK(compared > 20);
        SKIN_CHECK(bad <= compared / 50); /* 4σ: about 0.006 % by chance per block */
        bad = compare_blocks(local, global, &compared);
        SKIN_NOTE("local vs global majorants: %d of %d block-channels beyond 4 sigma", bad, compared);
        SKIN_CHECK(bad <= compared / 50);
        uint64_t lookups_local = s_local.stats.tracking.lookups, lookups_global = s_global.stats.tracking.lookups;
        SKIN_NOTE("lookups: local %llu, global %llu (%.2f x); null collisions local %llu, global %llu",
                  (unsigned long long)lookups_local, (unsigned long long)lookups_global,
                  (double)lookups_global / (double)(lookups_local ? lookups_local : 1),
                  (unsigned long long)s_local.stats.tracking.null_collisions,
                  (unsigned long long)s_global.stats.tracking.null_collisions);
        SKIN_CHECK(lookups_local <= lookups_global);
        SKIN_CHECK(s_local.stats.leaks == 0 && s_local.stats.volume_events > 0);
        /* The hero estimator's null-collision spectral MIS (integrator.c) is unbiased for
         * heterogeneous media too: same image as homogeneous mode within noise. */
        bad = compare_blocks(hom, hero, &compared);
        SKIN_NOTE("voxel hero vs homogeneous: %d of %d block-channels beyond 4 sigma", bad, compared);
        SKIN_CHECK(bad <= compared / 50);
        SKIN_NOTE("mean pixel variance, voxel spectral / voxel hero: %.2f", mean_variance(local) / mean_variance(hero));
    }
    skin_film_destroy(&hero);
    skin_film_destroy(&hom);
    skin_film_destroy(&local);
    skin_film_destroy(&global);
}

int main(void)
{
    SKIN_RUN(test_voxel_matches_homogeneous);
    return skin_test_finish();
}
