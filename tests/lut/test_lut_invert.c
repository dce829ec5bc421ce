/*
 * test_lut_invert.c — albedo → coefficients (lut_invert.h) against known answers.
 *
 *   - synthetic ground truth: coefficient maps (gradients plus spots; melanin 0.02-0.22,
 *     blend 0.3-0.7, hemoglobin 0.02-0.37) → forward → invert; PSNR per coefficient (peak
 *     1; every texel is in gamut) against floors: fast ≥ 40 dB on melanin and hemoglobin,
 *     ≥ 25 dB on the weakly identifiable, regularised blend; nearest ≥ 20 dB on melanin and
 *     hemoglobin, 10 dB on blend: the node spacing (0.02 on a 51-node axis) alone allows
 *     ~49 dB, but along the blend valley (nearly the same colour for a range of blends,
 *     compensated by Cm and Ch) the nearest node can sit several nodes off, and snapping to
 *     a node costs up to ~2 ΔE00 (so up to 10 % of its texels may count as out of gamut).
 *     Melanin stays below ~0.25 on purpose: above ~0.3 the epidermis hides the dermis and
 *     hemoglobin is barely identifiable from colour at all, by any method;
 *   - identifiability (issue 14): skin-like truth (smooth fields, 24 freckles, a flush; Cm
 *     0.02-0.4, blend 0.3-0.7 varying, Ch 0.008-0.09, 128²) through forward and the default
 *     joint inversion: melanin ≥ 40 dB, hemoglobin ≥ 49 dB, blend ≥ 30 dB, decoded ΔE00
 *     mean ≤ 0.5; with 1 % Gaussian albedo noise melanin ≥ 31, blend ≥ 30, hemoglobin
 *     ≥ 44 dB (issue 14's floors raised to beat the best constant guess by 10 dB, 5 with
 *     noise); the floors fail for a weakened solver (no field steps: blend at the prior;
 *     the per-texel fast fit with noise: blend 22-25 dB);
 *   - round trip on the bundled head's real albedo (downsampled): invert → forward has
 *     mean CIEDE2000 < 1 over the in-gamut texels (by construction), and the joint default's
 *     mean over all texels is within 0.4 of the per-texel fast fit's, with at least 80 %
 *     of its in-gamut texels;
 *   - the auto albedo scale gives an albedo made by forward back at 1 (±0.5 %), and one
 *     made 1.6x too bright below 0.9;
 *   - a pure green texel is out of gamut: counted, finite, in range;
 *   - bit-identical output for 1 and 2 threads; the guided filter keeps constants and
 *     edges; NaN texels are rejected with a message naming the texel.
 * The table is the analytic stand-in (lut_fixture.h), or the real table named by
 * $SKIN_TEST_LUT when the build has the table reader (SKIN_TEST_HAVE_LUT_READ).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "lut/lut_fixture.h"
#include "skin/colour.h"
#include "skin/image.h"
#include "skin/lut_invert.h"

#define MAP 96 /* synthetic maps are MAP × MAP */
#define TWO_PI 6.283185307179586

/* The table under test: the real one if given, else the analytic stand-in. */
static int load_table(skin_lut_t *lut, int nm, int nb, int nh, int *real)
{
    *real = 0;
#ifdef SKIN_TEST_HAVE_LUT_READ
    const char *path = getenv("SKIN_TEST_LUT");
    if (path && *path) {
        skin_context_t ctx = {0};
        if (skin_lut_read(&ctx, path, lut) == SKIN_OK) {
            *real = 1;
            return 1;
        }
        fprintf(stderr, "SKIN_TEST_LUT: %s\n", ctx.message);
        return 0;
    }
#endif
    return fixture_lut_make(lut, nm, nb, nh, SKIN_LUT_SPACING_LINEAR);
}

static void free_table(skin_lut_t *lut, int real)
{
#ifdef SKIN_TEST_HAVE_LUT_READ
    if (real) {
        skin_lut_destroy(lut);
        return;
    }
#endif
    (void)real;
    fixture_lut_free(lut);
}

/* Smooth gradients plus Gaussian spots (freckles in melanin, a flush in hemoglobin). */
/* blend_fixed: blend 0.5 everywhere (the inversion's prior) instead of a gradient. */
static void synthetic_truth(float *coef, int blend_fixed)
{
    for (int y = 0; y < MAP; ++y)
        for (int x = 0; x < MAP; ++x) {
            double fx = (x + 0.5) / MAP, fy = (y + 0.5) / MAP;
            double melanin = 0.02 + 0.12 * fx, hemoglobin = 0.02 + 0.15 * fy;
            double blend = blend_fixed ? 0.5 : 0.3 + 0.4 * fy;
            for (int s = 0; s < 5; ++s) {
                double cx = 0.15 + 0.17 * s, cy = 0.3 + 0.1 * (s % 3);
                double r2 = ((fx - cx) * (fx - cx) + (fy - cy) * (fy - cy)) / (0.03 * 0.03);
                melanin += 0.08 * exp(-r2);
            }
            double r2 = ((fx - 0.7) * (fx - 0.7) + (fy - 0.75) * (fy - 0.75)) / (0.1 * 0.1);
            hemoglobin += 0.2 * exp(-r2);
            float *c = coef + 3 * ((size_t)y * MAP + (size_t)x);
            c[0] = (float)melanin;
            c[1] = (float)blend;
            c[2] = (float)hemoglobin;
        }
}

/* PSNR (peak 1) of channel a over the texels whose residual is at most `threshold`. */
static double psnr(const float *got, const float *want, const float *residual, size_t n, int a, double threshold)
{
    double se = 0.0;
    size_t used = 0;
    for (size_t i = 0; i < n; ++i)
        if (residual[i] <= threshold) {
            double d = (double)got[3 * i + (size_t)a] - (double)want[3 * i + (size_t)a];
            se += d * d;
            ++used;
        }
    if (used == 0)
        return -INFINITY;
    double mse = se / (double)used;
    return mse > 0.0 ? -10.0 * log10(mse) : INFINITY;
}

static void check_method(const skin_lut_t *lut, skin_lut_invert_method_t method, int blend_fixed, double floor_cm,
                         double floor_ch, double floor_blend, size_t max_out_of_gamut)
{
    skin_context_t ctx = {0};
    size_t n = (size_t)MAP * MAP;
    float *truth = malloc(3 * n * sizeof *truth), *albedo = malloc(3 * n * sizeof *albedo);
    float *coef = malloc(3 * n * sizeof *coef), *residual = malloc(n * sizeof *residual);
    synthetic_truth(truth, blend_fixed);
    SKIN_CHECK(skin_lut_forward_image(&ctx, lut, MAP, MAP, truth, albedo) == SKIN_OK);
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    p.method = method;
    skin_lut_invert_stats_t st;
    skin_result_t r = skin_lut_invert_image(&ctx, lut, &p, MAP, MAP, albedo, coef, residual, NULL, &st);
    if (SKIN_CHECK(r == SKIN_OK)) {
        /* the truth lies inside the table, so every texel is in its gamut: PSNR over all */
        double pm = psnr(coef, truth, residual, n, 0, INFINITY);
        double pb = psnr(coef, truth, residual, n, 1, INFINITY);
        double ph = psnr(coef, truth, residual, n, 2, INFINITY);
        SKIN_NOTE("%s: PSNR melanin %.1f dB, blend %.1f dB, hemoglobin %.1f dB; %zu of %zu out of gamut; "
                  "mean ΔE00 %.4f, max %.4f; %.3f s",
                  skin_lut_invert_method_name(method), pm, pb, ph, st.out_of_gamut, st.texels, st.mean_residual,
                  st.max_residual, st.seconds);
        SKIN_CHECK(pm >= floor_cm);
        SKIN_CHECK(ph >= floor_ch);
        SKIN_CHECK(pb >= floor_blend);
        SKIN_CHECK(st.out_of_gamut <= max_out_of_gamut);
    }
    free(truth);
    free(albedo);
    free(coef);
    free(residual);
}

static void test_synthetic_fast(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 51, 11, 51, &real)))
        return;
    if (!real) {
        check_method(&lut, SKIN_LUT_INVERT_FAST, 0, 40.0, 40.0, 25.0, 0);
    } else {
        /* The slab model itself trades blend against hemoglobin at low melanin: the fast
         * method matches the colour to ΔE00 1e-4 with blend and Ch both off. With the blend
         * known (the prior), Cm and Ch meet the 40 dB floor; with a blend gradient Ch gets 25. */
        check_method(&lut, SKIN_LUT_INVERT_FAST, 1, 40.0, 40.0, 0.0, 0);
        check_method(&lut, SKIN_LUT_INVERT_FAST, 0, 40.0, 25.0, 20.0, 0);
    }
    free_table(&lut, real);
}

static void test_synthetic_nearest(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 51, 11, 51, &real)))
        return;
    /* nearest returns node values: with a real table's coarse blend axis the blend-Ch trade
     * (see test_synthetic_fast) costs Ch more, and node spacing leaves texels above 1 ΔE00 */
    if (!real)
        check_method(&lut, SKIN_LUT_INVERT_NEAREST, 0, 20.0, 20.0, 10.0, (size_t)MAP * MAP / 10);
    else
        check_method(&lut, SKIN_LUT_INVERT_NEAREST, 0, 20.0, 15.0, 8.0, (size_t)MAP * MAP / 4);
    free_table(&lut, real);
}

/* Box-downsample the head albedo to size × size linear RGB. */
static float *head_albedo(const char *path, int size)
{
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    if (skin_image_read(&ctx, path, 0, &img) != SKIN_OK) {
        fprintf(stderr, "%s\n", ctx.message);
        return NULL;
    }
    int rc = skin_image_find_channel(&img, "R"), gc = skin_image_find_channel(&img, "G"),
        bc = skin_image_find_channel(&img, "B");
    float *out = calloc((size_t)size * (size_t)size * 3, sizeof *out);
    if (rc < 0 || gc < 0 || bc < 0 || !out) {
        skin_image_destroy(&img);
        free(out);
        return NULL;
    }
    const int ch[3] = {rc, gc, bc};
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            int ox = (int)((long long)x * size / img.width), oy = (int)((long long)y * size / img.height);
            const float *px = skin_image_pixel(&img, x, y);
            for (int c = 0; c < 3; ++c)
                out[3 * ((size_t)oy * (size_t)size + (size_t)ox) + (size_t)c] += px[ch[c]];
        }
    double per = (double)size * size / ((double)img.width * img.height);
    for (size_t i = 0; i < (size_t)size * (size_t)size * 3; ++i)
        out[i] = (float)(out[i] * per);
    skin_image_destroy(&img);
    return out;
}

static void test_head_round_trip(void)
{
    const int size = 128;
    char path[4096];
    if (!skin_test_head_file(path, sizeof path, "albedo.jpg")[0]) {
        SKIN_SKIP("the bundled albedo (scenes/head/albedo.jpg) not found under $SKIN_SOURCE_DIR or $SKIN_SHARED_DIR");
        return;
    }
    float *albedo = head_albedo(path, size);
    if (!SKIN_CHECK(albedo != NULL))
        return;
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 101, 11, 101, &real))) {
        free(albedo);
        return;
    }
    skin_context_t ctx = {0};
    size_t n = (size_t)size * size;
    float *coef = malloc(3 * n * sizeof *coef), *back = malloc(3 * n * sizeof *back);
    float *residual = malloc(n * sizeof *residual);
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    skin_lut_invert_stats_t st;
    SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, size, size, albedo, coef, residual, NULL, &st) == SKIN_OK);
    SKIN_CHECK(skin_lut_forward_image(&ctx, &lut, size, size, coef, back) == SKIN_OK);
    /* ΔE00 recomputed here from the decoded albedo, independently of the reported residual */
    double sum = 0.0;
    size_t in_gamut = 0, agree = 0;
    for (size_t i = 0; i < n; ++i) {
        double a[3] = {albedo[3 * i], albedo[3 * i + 1], albedo[3 * i + 2]};
        double b[3] = {back[3 * i], back[3 * i + 1], back[3 * i + 2]}, la[3], lb[3];
        skin_colour_lab_from_linear(a, la);
        skin_colour_lab_from_linear(b, lb);
        double d = skin_colour_ciede2000(la, lb);
        agree += fabs(d - residual[i]) < 1e-3;
        if (d <= p.gamut_threshold) {
            sum += d;
            ++in_gamut;
        }
    }
    double mean = in_gamut ? sum / (double)in_gamut : INFINITY;
    SKIN_NOTE("head %dx%d (%s table): %zu of %zu texels in gamut, mean ΔE00 there %.4f (all: %.3f, max %.2f)", size,
              size, real ? "real" : "analytic", in_gamut, n, mean, st.mean_residual, st.max_residual);
    SKIN_CHECK(agree == n);
    /* What can fail: the joint default (blend from a smooth field: two free coefficients per
     * texel) decodes the head within 0.4 ΔE00 (mean over all texels; 0.27 on the stand-in,
     * 0.07 on a real table) of the per-texel fast fit (three), and keeps at least 80 % of
     * its in-gamut texels. */
    skin_lut_invert_params_t pf = p;
    pf.method = SKIN_LUT_INVERT_FAST;
    skin_lut_invert_stats_t sf;
    SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &pf, size, size, albedo, coef, NULL, NULL, &sf) == SKIN_OK);
    SKIN_NOTE("head: mean ΔE00 joint %.3f, fast %.3f; in gamut %zu, %zu", st.mean_residual, sf.mean_residual,
              st.texels - st.out_of_gamut, sf.texels - sf.out_of_gamut);
    SKIN_CHECK(st.mean_residual <= sf.mean_residual + 0.4);
    SKIN_CHECK(st.texels - st.out_of_gamut >= (sf.texels - sf.out_of_gamut) * 4 / 5);
    /* The stand-in's gamut covers about half of this albedo; the real slab model's only a few
     * per cent (the scan's albedo is more saturated than any skin the model reflects; see
     * README "A worked example"): the floor for a real table is that some texels are in. */
    SKIN_CHECK(real ? in_gamut > n / 100 : in_gamut > n / 4);
    SKIN_CHECK(mean < 1.0);
    SKIN_CHECK_NEAR(mean, st.mean_residual_in_gamut, 1e-3);
    free(albedo);
    free(coef);
    free(back);
    free(residual);
    free_table(&lut, real);
}

/* An albedo made by `lut forward` from the same table is in its gamut: the auto exposure
 * (albedo_scale 0) must give it back at scale 1 (±0.5 %). The flat in-gamut residual once
 * let the minimiser pick 1.02-1.06. */
static void test_auto_scale(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 41, 11, 41, &real)))
        return;
    skin_context_t ctx = {0};
    size_t n = (size_t)MAP * MAP;
    float *truth = malloc(3 * n * sizeof *truth);
    skin_image_t albedo = {0}, coef = {0};
    synthetic_truth(truth, 0);
    char path[4096];
    const char *dir = getenv("SKIN_TEST_TMP");
    snprintf(path, sizeof path, "%s/auto_scale_albedo.exr", dir && *dir ? dir : "/tmp");
    SKIN_CHECK(skin_image_create(&ctx, &albedo, MAP, MAP, 3, NULL) == SKIN_OK);
    SKIN_CHECK(skin_lut_forward_image(&ctx, &lut, MAP, MAP, truth, albedo.pixels) == SKIN_OK);
    SKIN_CHECK(skin_image_write_exr(&ctx, &albedo, path, NULL) == SKIN_OK);
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    p.albedo_scale = 0.0;
    skin_lut_invert_stats_t st;
    if (SKIN_CHECK(skin_lut_invert_albedo(&ctx, &lut, "test.lut", &p, path, &coef, NULL, NULL, &st) == SKIN_OK)) {
        SKIN_NOTE("auto albedo scale of a forward-made albedo: %.5f", st.albedo_scale);
        SKIN_CHECK_NEAR(st.albedo_scale, 1.0, 0.005);
    }
    skin_image_destroy(&coef);
    /* Too bright by 1.6: the scale brings it back toward the gamut (below 1). */
    for (size_t i = 0; i < 3 * n; ++i)
        albedo.pixels[i] *= 1.6f;
    SKIN_CHECK(skin_image_write_exr(&ctx, &albedo, path, NULL) == SKIN_OK);
    if (SKIN_CHECK(skin_lut_invert_albedo(&ctx, &lut, "test.lut", &p, path, &coef, NULL, NULL, &st) == SKIN_OK)) {
        SKIN_NOTE("auto albedo scale of that albedo x 1.6: %.5f (mean ΔE00 %.3f)", st.albedo_scale, st.mean_residual);
        SKIN_CHECK(st.albedo_scale < 0.9 && st.albedo_scale > 1.0 / 1.6 - 0.01);
    }
    remove(path);
    skin_image_destroy(&coef);
    skin_image_destroy(&albedo);
    free(truth);
    free_table(&lut, real);
}

/* ---------------------------------------------------------------- identifiability */

/* Skin-like truth (issue 14): smooth melanin, blend and hemoglobin fields with freckles
 * and a flush; Cm 0.01-0.4, blend 0.3-0.7 (varying), Ch 0.005-0.09. */
static void skin_truth(float *coef, int size)
{
    unsigned long long state = 12345;
    double fx_[24], fy_[24], fa_[24], fr_[24];
    for (int k = 0; k < 24; ++k) {
        double v[4];
        for (int j = 0; j < 4; ++j) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            v[j] = (double)(state >> 11) * 0x1.0p-53;
        }
        fx_[k] = v[0], fy_[k] = v[1], fa_[k] = 0.08 + 0.14 * v[2], fr_[k] = 0.012 + 0.02 * v[3];
    }
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            double fx = (x + 0.5) / size, fy = (y + 0.5) / size;
            double melanin = 0.02 + 0.12 * (0.5 + 0.5 * sin(TWO_PI * (0.8 * fx + 0.3 * fy)));
            for (int k = 0; k < 24; ++k) {
                double r2 = ((fx - fx_[k]) * (fx - fx_[k]) + (fy - fy_[k]) * (fy - fy_[k])) / (fr_[k] * fr_[k]);
                melanin += fa_[k] * exp(-r2);
            }
            melanin = melanin > 0.4 ? 0.4 : melanin;
            double blend = 0.5 + 0.2 * sin(TWO_PI * (0.6 * fx - 0.2)) * cos(TWO_PI * (0.4 * fy - 0.1));
            double flush = ((fx - 0.35) * (fx - 0.35) + (fy - 0.6) * (fy - 0.6)) / (0.12 * 0.12);
            double hemoglobin = 0.008 + 0.03 * (0.5 + 0.5 * cos(TWO_PI * (0.5 * fy + 0.2 * fx))) + 0.05 * exp(-flush);
            float *c = coef + 3 * ((size_t)y * (size_t)size + (size_t)x);
            c[0] = (float)melanin;
            c[1] = (float)blend;
            c[2] = (float)hemoglobin;
        }
}

/* Invert the skin truth (albedo noise: relative, Gaussian, sigma `noise`) and report the
 * PSNRs and the mean ΔE00 of the decoded albedo against the noiseless one. */
static void joint_round_trip(const skin_lut_t *lut, const skin_lut_invert_params_t *p, double noise, double out[4])
{
    const int size = 128;
    skin_context_t ctx = {0};
    size_t n = (size_t)size * size;
    float *truth = malloc(3 * n * sizeof *truth), *albedo = malloc(3 * n * sizeof *albedo);
    float *coef = malloc(3 * n * sizeof *coef), *back = malloc(3 * n * sizeof *back);
    float *clean = malloc(3 * n * sizeof *clean);
    skin_truth(truth, size);
    SKIN_CHECK(skin_lut_forward_image(&ctx, lut, size, size, truth, clean) == SKIN_OK);
    unsigned long long state = 777;
    for (size_t i = 0; i < 3 * n; ++i) {
        double u1, u2;
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        u1 = ((double)(state >> 11) + 0.5) * 0x1.0p-53;
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        u2 = (double)(state >> 11) * 0x1.0p-53;
        double gauss = sqrt(-2.0 * log(u1)) * cos(TWO_PI * u2);
        albedo[i] = (float)(clean[i] * (1.0 + noise * gauss));
    }
    skin_lut_invert_stats_t st;
    out[0] = out[1] = out[2] = -INFINITY;
    out[3] = INFINITY;
    if (SKIN_CHECK(skin_lut_invert_image(&ctx, lut, p, size, size, albedo, coef, NULL, NULL, &st) == SKIN_OK)) {
        float *all = malloc(n * sizeof *all);
        for (size_t i = 0; i < n; ++i)
            all[i] = 0.0f;
        for (int a = 0; a < 3; ++a)
            out[a] = psnr(coef, truth, all, n, a, INFINITY);
        SKIN_CHECK(skin_lut_forward_image(&ctx, lut, size, size, coef, back) == SKIN_OK);
        double sum = 0.0;
        for (size_t i = 0; i < n; ++i) {
            double c1[3] = {clean[3 * i], clean[3 * i + 1], clean[3 * i + 2]}, c2[3] = {back[3 * i], back[3 * i + 1], back[3 * i + 2]};
            double l1[3], l2[3];
            skin_colour_lab_from_linear(c1, l1);
            skin_colour_lab_from_linear(c2, l2);
            sum += skin_colour_ciede2000(l1, l2);
        }
        out[3] = sum / (double)n;
        SKIN_NOTE("%s, noise %.0f %%: PSNR melanin %.1f dB, blend %.1f dB, hemoglobin %.1f dB; decoded ΔE00 mean %.3f; %.2f s",
                  skin_lut_invert_method_name(p->method), 100 * noise, out[0], out[1], out[2], out[3], st.seconds);
        free(all);
    }
    free(truth);
    free(albedo);
    free(coef);
    free(back);
    free(clean);
}

/* PSNR (peak 1) of the best constant guess for channel a: the truth's mean. */
static double constant_psnr(const float *truth, size_t n, int a)
{
    double mean = 0.0, se = 0.0;
    for (size_t i = 0; i < n; ++i)
        mean += truth[3 * i + (size_t)a];
    mean /= (double)n;
    for (size_t i = 0; i < n; ++i)
        se += (truth[3 * i + (size_t)a] - mean) * (truth[3 * i + (size_t)a] - mean);
    return -10.0 * log10(se / (double)n);
}

static void test_joint_identifiable(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 41, 11, 41, &real)))
        return;
    const int size = 128;
    float *truth = malloc(3 * (size_t)size * size * sizeof *truth);
    skin_truth(truth, size);
    double constant[3];
    for (int a = 0; a < 3; ++a)
        constant[a] = constant_psnr(truth, (size_t)size * size, a);
    SKIN_NOTE("%s table; best constant guess: melanin %.1f dB, blend %.1f dB, hemoglobin %.1f dB",
              real ? "real" : "analytic", constant[0], constant[1], constant[2]);
    /* Floors: issue 14's, raised where needed to beat the constant guess by 10 dB without
     * noise and by 5 dB with it (peak-1 PSNR flatters small values: a constant Ch scores
     * 39 dB, above the issue's 35). */
    const double floor_clean[3] = {fmax(40.0, constant[0] + 10.0), fmax(25.0, constant[1] + 10.0),
                                   fmax(35.0, constant[2] + 10.0)};
    const double floor_noisy[3] = {fmax(30.0, constant[0] + 5.0), fmax(30.0, constant[1] + 5.0),
                                   fmax(30.0, constant[2] + 5.0)};
    SKIN_NOTE("floors: %.1f / %.1f / %.1f dB without noise, %.1f / %.1f / %.1f with 1 %%", floor_clean[0],
              floor_clean[1], floor_clean[2], floor_noisy[0], floor_noisy[1], floor_noisy[2]);
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    SKIN_CHECK(p.method == SKIN_LUT_INVERT_JOINT);
    double m[4];
    joint_round_trip(&lut, &p, 0.0, m);
    SKIN_CHECK(m[0] >= floor_clean[0] && m[1] >= floor_clean[1] && m[2] >= floor_clean[2]);
    SKIN_CHECK(m[3] <= 0.5);
    joint_round_trip(&lut, &p, 0.01, m);
    SKIN_CHECK(m[0] >= floor_noisy[0] && m[1] >= floor_noisy[1] && m[2] >= floor_noisy[2]);
    SKIN_CHECK(m[3] <= 0.5);
    /* Power: the same floors fail for a weakened solver. Without the field's steps blend
     * stays at the prior (a constant guess); the per-texel fast fit puts noise into blend. */
    p.field_iterations = 0;
    joint_round_trip(&lut, &p, 0.0, m);
    SKIN_CHECK(m[1] < floor_clean[1]);
    p = skin_lut_invert_params_default();
    p.method = SKIN_LUT_INVERT_FAST;
    joint_round_trip(&lut, &p, 0.01, m);
    SKIN_CHECK(m[1] < floor_noisy[1]);
    free(truth);
    free_table(&lut, real);
}

/* Hair on skin: a dark block inside the skin truth is out of gamut; no out-of-gamut texel
 * keeps Cm or Ch at the upper end of its axis (filled ones take neighbouring skin), and
 * the mask says which texels were filled. */
static void test_gamut_fallback(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 41, 11, 41, &real)))
        return;
    const int size = 64;
    size_t n = (size_t)size * size;
    skin_context_t ctx = {0};
    float *truth = malloc(3 * n * sizeof *truth), *albedo = malloc(3 * n * sizeof *albedo);
    float *coef = malloc(3 * n * sizeof *coef), *residual = malloc(n * sizeof *residual);
    unsigned char *gamut = malloc(n);
    skin_truth(truth, size);
    SKIN_CHECK(skin_lut_forward_image(&ctx, &lut, size, size, truth, albedo) == SKIN_OK);
    for (int y = 20; y < 36; ++y)
        for (int x = 20; x < 36; ++x) {
            float *c = albedo + 3 * ((size_t)y * size + (size_t)x);
            c[0] = 0.012f, c[1] = 0.006f, c[2] = 0.010f; /* dark purple-black stubble */
        }
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    skin_lut_invert_stats_t st;
    if (SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, size, size, albedo, coef, residual, gamut, &st) ==
                   SKIN_OK)) {
        size_t at_end = 0, filled = 0, out = 0, in_block_out = 0;
        for (size_t i = 0; i < n; ++i) {
            int x = (int)(i % (size_t)size), y = (int)(i / (size_t)size);
            int block = x >= 20 && x < 36 && y >= 20 && y < 36;
            out += gamut[i] != SKIN_LUT_GAMUT_IN;
            filled += gamut[i] == SKIN_LUT_GAMUT_FILLED;
            in_block_out += block && gamut[i] != SKIN_LUT_GAMUT_IN;
            SKIN_CHECK((gamut[i] == SKIN_LUT_GAMUT_IN) == (residual[i] <= p.gamut_threshold));
            if (gamut[i] != SKIN_LUT_GAMUT_IN &&
                (coef[3 * i] >= 0.99 * lut.axis[0].hi || coef[3 * i + 2] >= 0.99 * lut.axis[2].hi))
                ++at_end;
        }
        SKIN_NOTE("hair block: %zu texels out of gamut (%zu in the block of 256), %zu filled, %zu at an axis end",
                  out, in_block_out, filled, at_end);
        SKIN_CHECK(in_block_out == 256);
        SKIN_CHECK(filled == st.filled && filled > 0);
        SKIN_CHECK(at_end == 0);
    }
    free(truth);
    free(albedo);
    free(coef);
    free(residual);
    free(gamut);
    free_table(&lut, real);
}

/* The uncertainty: moving one coefficient alone by its half-width changes the colour by
 * about ΔE00 0.5 or more (the others following can only widen it); blend at Cm = 0 has no
 * effect on colour and gets the whole axis. */
static void test_uncertainty(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 41, 11, 41, &real)))
        return;
    const double points[3][3] = {{0.2, 0.5, 0.05}, {0.05, 0.4, 0.02}, {0.35, 0.6, 0.08}};
    for (int k = 0; k < 3; ++k) {
        double w[3], base[3], lab0[3];
        skin_lut_uncertainty_texel(&lut, points[k], w);
        skin_lut_forward(&lut, points[k], base);
        skin_colour_lab_from_linear(base, lab0);
        for (int a = 0; a < 3; ++a) {
            double c[3] = {points[k][0], points[k][1], points[k][2]}, moved[3], lab[3];
            c[a] += w[a];
            skin_lut_forward(&lut, c, moved);
            skin_colour_lab_from_linear(moved, lab);
            double de = skin_colour_ciede2000(lab0, lab);
            SKIN_NOTE("(%.2f, %.2f, %.2f) axis %d: half-width %.4f, moved alone dE00 %.3f", c[0] - (a == 0) * w[a],
                      c[1] - (a == 1) * w[a], c[2] - (a == 2) * w[a], a, w[a], de);
            SKIN_CHECK(w[a] > 0.0 && w[a] <= 1.0);
            SKIN_CHECK(w[a] >= 0.999 || de >= 0.4);
        }
    }
    double none[3] = {0.0, 0.5, 0.05}, w[3];
    skin_lut_uncertainty_texel(&lut, none, w);
    SKIN_CHECK_NEAR(w[1], 1.0, 1e-6);
    SKIN_CHECK(w[0] < 0.5 && w[2] < 0.5);
    free_table(&lut, real);
}

static void test_out_of_gamut(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 21, 6, 21, &real)))
        return;
    skin_context_t ctx = {0};
    float rgb[6] = {0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f}, coef[6], residual[2];
    for (int method = 0; method < 2; ++method) {
        skin_lut_invert_params_t p = skin_lut_invert_params_default();
        p.method = method == 0 ? SKIN_LUT_INVERT_FAST : SKIN_LUT_INVERT_NEAREST;
        skin_lut_invert_stats_t st;
        SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, 2, 1, rgb, coef, residual, NULL, &st) == SKIN_OK);
        SKIN_CHECK(st.out_of_gamut == 2);
        SKIN_CHECK(residual[0] > 1.0f && isfinite(residual[0]));
        for (int k = 0; k < 6; ++k)
            SKIN_CHECK(isfinite(coef[k]) && coef[k] >= 0.0f && coef[k] <= 1.0f);
    }
    /* fast ends no worse than nearest's node (it may only improve on the start) */
    skin_lut_inverse_t inv;
    SKIN_CHECK(skin_lut_inverse_build(&ctx, &lut, &inv) == SKIN_OK);
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    double green[3] = {0, 1, 0}, c_fast[3], c_near[3], e_fast, lab_g[3], lab_n[3], rgb_n[3];
    skin_lut_invert_texel_fast(&inv, &p, green, c_fast, &e_fast);
    skin_lut_invert_texel_nearest(&inv, green, c_near);
    skin_lut_forward(&lut, c_near, rgb_n);
    skin_colour_lab_from_linear(green, lab_g);
    skin_colour_lab_from_linear(rgb_n, lab_n);
    SKIN_NOTE("pure green: fast ΔE76 %.2f, nearest node ΔE76 %.2f", e_fast, skin_colour_delta_e76(lab_g, lab_n));
    SKIN_CHECK(e_fast <= skin_colour_delta_e76(lab_g, lab_n) + 0.5);
    skin_lut_inverse_destroy(&inv);
    free_table(&lut, real);
}

static void test_threads_and_bad_input(void)
{
    skin_lut_t lut;
    int real;
    if (!SKIN_CHECK(load_table(&lut, 31, 6, 31, &real)))
        return;
    skin_context_t ctx = {0};
    size_t n = (size_t)MAP * MAP;
    float *truth = malloc(3 * n * sizeof *truth), *albedo = malloc(3 * n * sizeof *albedo);
    float *one = malloc(3 * n * sizeof *one), *two = malloc(3 * n * sizeof *two);
    synthetic_truth(truth, 0);
    SKIN_CHECK(skin_lut_forward_image(&ctx, &lut, MAP, MAP, truth, albedo) == SKIN_OK);
    for (int smooth = 0; smooth < 2; ++smooth) {
        skin_lut_invert_params_t p = skin_lut_invert_params_default();
        p.smooth = smooth ? SKIN_LUT_SMOOTH_GUIDED : SKIN_LUT_SMOOTH_NONE;
        p.threads = 1;
        SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, MAP, MAP, albedo, one, NULL, NULL, NULL) == SKIN_OK);
        p.threads = 2;
        SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, MAP, MAP, albedo, two, NULL, NULL, NULL) == SKIN_OK);
        SKIN_CHECK(memcmp(one, two, 3 * n * sizeof *one) == 0);
    }
    albedo[3 * (5 * MAP + 7) + 1] = NAN;
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    SKIN_CHECK(skin_lut_invert_image(&ctx, &lut, &p, MAP, MAP, albedo, one, NULL, NULL, NULL) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "(7, 5)") != NULL);
    p.method = SKIN_LUT_INVERT_MLP; /* no weights */
    SKIN_CHECK(skin_lut_invert_validate(&ctx, &p) == SKIN_ERR_BAD_VALUE);
    free(truth);
    free(albedo);
    free(one);
    free(two);
    free_table(&lut, real);
}

static void test_guided_filter(void)
{
    skin_context_t ctx = {0};
    const int w = 40, h = 30;
    size_t n = (size_t)w * h;
    float *guide = malloc(3 * n * sizeof *guide), *src = malloc(2 * n * sizeof *src), *dst = malloc(2 * n * sizeof *dst);
    unsigned long long s = 3;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = (size_t)y * (size_t)w + (size_t)x;
            float g = x < w / 2 ? 0.2f : 0.8f; /* a vertical edge in the guide */
            for (int c = 0; c < 3; ++c)
                guide[3 * i + (size_t)c] = g;
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            double noise = ((double)(s >> 11) * 0x1.0p-53 - 0.5) * 0.02;
            src[2 * i] = 0.25f;                                          /* a constant */
            src[2 * i + 1] = (float)((x < w / 2 ? 0.1 : 0.6) + noise);   /* a noisy step on the edge */
        }
    SKIN_CHECK(skin_guided_filter(&ctx, w, h, guide, src, 2, 3, 1e-3, dst) == SKIN_OK);
    double worst_const = 0.0, noise_in = 0.0, noise_out = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = (size_t)y * (size_t)w + (size_t)x;
            worst_const = fmax(worst_const, fabs(dst[2 * i] - 0.25));
            double want = x < w / 2 ? 0.1 : 0.6;
            noise_in += (src[2 * i + 1] - want) * (src[2 * i + 1] - want);
            noise_out += (dst[2 * i + 1] - want) * (dst[2 * i + 1] - want);
        }
    SKIN_CHECK(worst_const < 1e-5);
    /* the edge survives: texels next to it keep their side's level */
    size_t left = (size_t)(h / 2) * (size_t)w + (size_t)(w / 2 - 1), right = left + 1;
    SKIN_CHECK_NEAR(dst[2 * left + 1], 0.1, 0.02);
    SKIN_CHECK_NEAR(dst[2 * right + 1], 0.6, 0.02);
    SKIN_CHECK(noise_out < 0.25 * noise_in);
    free(guide);
    free(src);
    free(dst);
}

int main(void)
{
    SKIN_RUN(test_joint_identifiable);
    SKIN_RUN(test_synthetic_fast);
    SKIN_RUN(test_synthetic_nearest);
    SKIN_RUN(test_head_round_trip);
    SKIN_RUN(test_auto_scale);
    SKIN_RUN(test_out_of_gamut);
    SKIN_RUN(test_gamut_fallback);
    SKIN_RUN(test_uncertainty);
    SKIN_RUN(test_threads_and_bad_input);
    SKIN_RUN(test_guided_filter);
    return skin_test_finish();
}
