/*
 * test_trends.c — the colour trends of the paper's swatch figures (Figs. 5-7) on renders
 * of homogeneous skin (SPEC §5 homogeneous mode, §9).
 *
 * Each swatch is a flat patch: a 60 mm skin box seen straight down its top face by an
 * orthographic camera (12 × 12 px over 2 mm) under a uniform white sky, so every pixel
 * estimates the same reflectance and the patch mean is that reflectance (diffuse plus
 * the first-surface specular). The trends asserted, each over three parameter values:
 *   - Fig. 5: more eumelanin (blend 0.1 → 0.55 → 1.0) → darker: luminance falls;
 *   - Fig. 6: thicker epidermis (t 0.1 → 0.3 → 0.5 mm) → less red: R/G falls;
 *   - Fig. 7: more melanin (Cm 0.005 → 0.1 → 0.4) → darker: luminance falls;
 *             more hemoglobin (Ch 0.001 → 0.03 → 0.1) → redder: R/G rises.
 * Luminance is 0.2126 R + 0.7152 G + 0.0722 B (Rec. 709 weights on the renderer's
 * channels R 700, G 546.1, B 435.8 nm).
 *
 * Tolerances: the film keeps per-channel variances only, and the channels of one
 * spectral-tracking path are correlated, so the standard errors of luminance and of R/G
 * are bounded from above (the sum of the weighted channel errors; the first-order
 * relative errors of R and G added). Swatches use distinct seeds and are independent, so
 * the error of a difference is the root sum of squares, and each step must exceed 4 of
 * those errors. Fixed seeds make the outcome reproducible.
 */
#include <math.h>
#include <stdio.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/render.h"

#define TRENDS_SIZE 12    /* swatch resolution, pixels on a side */
#define TRENDS_SPP 384    /* samples per pixel (the thickness sweep takes more: its last step is small) */
#define TRENDS_SPP_THICKNESS 1024
#define TRENDS_THREADS 2
#define TRENDS_SIGMAS 4.0 /* a step must exceed this many standard errors */

#define TRENDS_SCENE                                                                                                \
    "{\"unit_mm\": 1, \"camera\": {\"type\": \"orthographic\", \"from\": [0, 10, 0], \"to\": [0, 0, 0],"             \
    " \"up\": [0, 0, -1], \"width\": 2, \"resolution\": [%d, %d]},"                                                  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"box\": {\"min\": [-30, -60, -30], \"max\": [30, 0, 30]},"                 \
    "   \"melanin\": %.6g, \"blend\": %.6g, \"hemoglobin\": %.6g, \"thickness_mm\": %.6g,"                          \
    "   \"ior\": 1.4, \"roughness\": 0.35}],"                                                                          \
    " \"integrator\": {\"spp\": %d, \"seed\": %d}}"

/* The skin parameters of one swatch (homogeneous mode). */
typedef struct trends_skin {
    double melanin;      /* Cm */
    double blend;        /* βm, the eumelanin share */
    double hemoglobin;   /* Ch */
    double thickness_mm; /* epidermis thickness t, mm */
} trends_skin_t;

/* What a swatch measured: the patch mean per channel and its standard error. */
typedef struct trends_patch {
    double mean[3];
    double err[3];
    double seconds; /* wall time of the render */
    int ok;         /* rendered */
} trends_patch_t;

/* A scalar read off a patch, with an upper bound on its standard error. */
typedef struct trends_value {
    double value;
    double err;
} trends_value_t;

/* Render one swatch and average its pixels. */
static trends_patch_t trends_render(const trends_skin_t *skin, int spp, int seed)
{
    trends_patch_t patch = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.0, 0};
    char json[2048];
    snprintf(json, sizeof json, TRENDS_SCENE, TRENDS_SIZE, TRENDS_SIZE, skin->melanin, skin->blend, skin->hemoglobin,
             skin->thickness_mm, spp, seed);
    skin_fixture_render_options_t how = {.name = "trends.json", .dir = ".", .threads = TRENDS_THREADS, .estimator = -1};
    skin_film_t *film = NULL;
    skin_render_summary_t summary;
    if (SKIN_CHECK(skin_fixture_render(json, &how, &film, &summary) == SKIN_OK)) {
        for (int c = 0; c < 3; ++c)
            skin_fixture_window_mean(film, 0, 0, TRENDS_SIZE, TRENDS_SIZE, c, SKIN_FIXTURE_BEAUTY, &patch.mean[c],
                                     &patch.err[c]);
        patch.seconds = summary.seconds;
        patch.ok = SKIN_CHECK(summary.spp == spp) && SKIN_CHECK(summary.stats.leaks == 0);
    }
    skin_film_destroy(&film);
    return patch;
}

/* Luminance; its error bounded by the weighted sum of the channel errors (any correlation). */
static trends_value_t trends_luminance(const trends_patch_t *p)
{
    const double w[3] = {0.2126, 0.7152, 0.0722};
    trends_value_t v = {0.0, 0.0};
    for (int c = 0; c < 3; ++c) {
        v.value += w[c] * p->mean[c];
        v.err += w[c] * p->err[c];
    }
    return v;
}

/* R/G; to first order its relative error is at most the sum of those of R and G. */
static trends_value_t trends_red_green(const trends_patch_t *p)
{
    trends_value_t v = {0.0, 0.0};
    if (p->mean[1] > 0.0 && p->mean[0] > 0.0) {
        v.value = p->mean[0] / p->mean[1];
        v.err = v.value * (p->err[0] / p->mean[0] + p->err[1] / p->mean[1]);
    }
    return v;
}

typedef enum trends_measure { TRENDS_LUMINANCE = 0, TRENDS_RED_GREEN } trends_measure_t;
typedef enum trends_direction { TRENDS_FALLS = -1, TRENDS_RISES = 1 } trends_direction_t;

/*
 * Render the three swatches skins[0..2] at spp samples per pixel and check that the measure moves in `direction`
 * at each step by more than TRENDS_SIGMAS standard errors of the difference.
 */
static void trends_check(const char *name, const char *parameter, const double values[3],
                         const trends_skin_t skins[3], trends_measure_t measure, trends_direction_t direction,
                         int spp, int seed)
{
    trends_value_t v[3];
    int ok = 1;
    for (int i = 0; i < 3; ++i) {
        trends_patch_t p = trends_render(&skins[i], spp, seed + i);
        ok &= p.ok;
        v[i] = measure == TRENDS_LUMINANCE ? trends_luminance(&p) : trends_red_green(&p);
        SKIN_NOTE("%s: %s %.3g: RGB %.4f %.4f %.4f (± %.4f %.4f %.4f), %s %.4f ± %.4f (%.1f s)", name, parameter, values[i],
                  p.mean[0], p.mean[1], p.mean[2], p.err[0], p.err[1], p.err[2],
                  measure == TRENDS_LUMINANCE ? "luminance" : "R/G", v[i].value, v[i].err, p.seconds);
    }
    if (!ok)
        return;
    for (int i = 0; i < 2; ++i) {
        double step = direction * (v[i + 1].value - v[i].value);
        double sigma = sqrt(v[i].err * v[i].err + v[i + 1].err * v[i + 1].err);
        SKIN_NOTE("%s: %s %.3g -> %.3g: step %+.4f = %.1f sigma", name, parameter, values[i], values[i + 1],
                  direction * step, step / sigma);
        SKIN_CHECK(step > TRENDS_SIGMAS * sigma);
    }
}

/* Fig. 5: Cm 0.02, Ch 0.025, t 0.2 mm; more eumelanin darkens. */
static void test_blend_darkens(void)
{
    const double blend[3] = {0.1, 0.55, 1.0};
    trends_skin_t s[3];
    for (int i = 0; i < 3; ++i)
        s[i] = (trends_skin_t){0.02, blend[i], 0.025, 0.2};
    trends_check("fig5", "blend", blend, s, TRENDS_LUMINANCE, TRENDS_FALLS, TRENDS_SPP, 501);
}

/* Fig. 6: Cm 0.025, Ch 0.02, blend 0.5; a thicker epidermis hides the blood. */
static void test_thickness_less_red(void)
{
    const double thickness[3] = {0.1, 0.3, 0.5};
    trends_skin_t s[3];
    for (int i = 0; i < 3; ++i)
        s[i] = (trends_skin_t){0.025, 0.5, 0.02, thickness[i]};
    trends_check("fig6", "t_mm", thickness, s, TRENDS_RED_GREEN, TRENDS_FALLS, TRENDS_SPP_THICKNESS, 601);
}

/* Fig. 7 across: Ch 0.02, blend 0.5, t 0.1 mm; more melanin darkens. */
static void test_melanin_darkens(void)
{
    const double melanin[3] = {0.005, 0.1, 0.4};
    trends_skin_t s[3];
    for (int i = 0; i < 3; ++i)
        s[i] = (trends_skin_t){melanin[i], 0.5, 0.02, 0.1};
    trends_check("fig7", "Cm", melanin, s, TRENDS_LUMINANCE, TRENDS_FALLS, TRENDS_SPP, 701);
}

/* Fig. 7 down: Cm 0.05, blend 0.5, t 0.1 mm; more hemoglobin reddens. */
static void test_hemoglobin_reddens(void)
{
    const double hemoglobin[3] = {0.001, 0.03, 0.1};
    trends_skin_t s[3];
    for (int i = 0; i < 3; ++i)
        s[i] = (trends_skin_t){0.05, 0.5, hemoglobin[i], 0.1};
    trends_check("fig7", "Ch", hemoglobin, s, TRENDS_RED_GREEN, TRENDS_RISES, TRENDS_SPP, 711);
}

int main(void)
{
    SKIN_RUN(test_blend_darkens);
    SKIN_RUN(test_thickness_less_red);
    SKIN_RUN(test_melanin_darkens);
    SKIN_RUN(test_hemoglobin_reddens);
    return skin_test_finish();
}
