/*
 * test_guide.c — Dwivedi guiding's building blocks (guide.h) against independent values.
 *
 * The diffusion length nu: it solves the dispersion relation (alpha nu / 2)
 * ln((nu + 1) / (nu - 1)) = 1 to within nu's float rounding; it agrees with d'Eon & Křivánek's fitted
 * closed form (2020, Eq. 67: 1 / sqrt(1 - alpha^(2.44294 - 0.0215813 alpha + 0.578637 /
 * alpha)), a different route to the same number) within 2 %; it grows as alpha -> 1 and
 * the guide is off (nu = 0) at alpha 0 and 1. The cosine sampler follows its pdf: the mean
 * sampled mu equals the closed form nu - 2 / L within 4 standard errors, a chi-square over
 * 32 equal-probability bins stays below a normal score of 4, and 2 pi p integrates to 1
 * over [-1, 1]. Fixed seeds.
 */
#include <math.h>
#include <stdio.h>

#include "harness.h"
#include "stats.h"
#include "skin/guide.h"
#include "skin/rng.h"

static double dispersion(double alpha, double nu) { return 0.5 * alpha * nu * log((nu + 1.0) / (nu - 1.0)); }

static void test_diffusion_length(void)
{
    static const double alphas[] = {0.2, 0.5, 0.8, 0.9, 0.95, 0.99, 0.999};
    float previous = 1.0f;
    for (size_t i = 0; i < sizeof alphas / sizeof alphas[0]; ++i) {
        double a = alphas[i];
        skin_guide_t g = skin_guide_make(a);
        double fit = 1.0 / sqrt(1.0 - pow(a, 2.44294 - 0.0215813 * a + 0.578637 / a));
        SKIN_NOTE("alpha %.3f: nu %.5f (fit %.5f), L %.5f, relation %.7f", a, g.nu, fit, g.log_term,
                  dispersion(a, g.nu));
        SKIN_CHECK(g.nu > previous);
        SKIN_CHECK_NEAR(dispersion(a, g.nu), 1.0, 1e-4); /* nu is a float: near 1 its rounding shows */
        SKIN_CHECK_NEAR(g.nu, fit, 0.02 * fit);
        SKIN_CHECK_NEAR(g.log_term, log(((double)g.nu + 1.0) / ((double)g.nu - 1.0)), 1e-6 * g.log_term);
        previous = g.nu;
    }
    SKIN_CHECK(skin_guide_make(0.0).nu == 0.0f);
    SKIN_CHECK(skin_guide_make(1.0).nu == 0.0f);
    SKIN_CHECK(skin_guide_make(NAN).nu == 0.0f);
}

static void test_cosine_sampling(void)
{
    static const double alphas[] = {0.5, 0.9, 0.99};
    for (size_t i = 0; i < sizeof alphas / sizeof alphas[0]; ++i) {
        skin_guide_t g = skin_guide_make(alphas[i]);
        double nu = g.nu, L = g.log_term;
        /* pdf normalisation: midpoint rule of 2 pi p(mu) over [-1, 1] */
        double integral = 0.0;
        int steps = 200000;
        for (int s = 0; s < steps; ++s) {
            float mu = (float)(-1.0 + (s + 0.5) * 2.0 / steps);
            integral += 2.0 * 3.14159265358979 * skin_guide_pdf(&g, mu) * 2.0 / steps;
        }
        SKIN_CHECK_NEAR(integral, 1.0, 1e-3);
        /* mean and chi-square of the sampled cosines */
        enum { BINS = 32, N = 200000 };
        double counts[BINS] = {0}, expected_counts[BINS];
        double sum = 0.0, sum2 = 0.0;
        skin_rng_t rng = skin_rng_make(5u + (uint64_t)i, 1u, 0u);
        for (int n = 0; n < N; ++n) {
            float mu = skin_guide_sample_cos(&g, skin_rng_uniform(&rng));
            sum += mu;
            sum2 += (double)mu * mu;
            /* CDF F(mu) = ln((nu + 1) / (nu - mu)) / L: equal-probability bins */
            double F = log((nu + 1.0) / (nu - mu)) / L;
            int b = (int)(F * BINS);
            counts[b < 0 ? 0 : (b >= BINS ? BINS - 1 : b)]++;
        }
        double mean = sum / N, err = sqrt((sum2 / N - mean * mean) / N);
        double expected = nu - 2.0 / L;
        for (int b = 0; b < BINS; ++b)
            expected_counts[b] = (double)N / BINS;
        int dof, impossible;
        double z = chi2_score(counts, expected_counts, BINS, &dof, &impossible);
        SKIN_NOTE("alpha %.2f: mean mu %.5f ± %.5f (closed form %.5f), chi-square z %.2f", alphas[i], mean, err,
                  expected, z);
        SKIN_CHECK_NEAR(mean, expected, 4.0 * err);
        SKIN_CHECK(z < 4.0 && impossible == 0);
    }
}

static void test_fraction_and_stretch(void)
{
    SKIN_CHECK_NEAR(skin_guide_fraction(0.0f), 0.5, 1e-7);
    SKIN_CHECK(skin_guide_fraction(0.9f) < 0.05f && skin_guide_fraction(0.9f) >= 0.0f);
    SKIN_CHECK_NEAR(skin_guide_fraction(-0.5f), skin_guide_fraction(0.5f), 1e-7);
    skin_guide_t g = skin_guide_make(0.9);
    SKIN_CHECK_NEAR(skin_guide_stretch(&g, 1.0f), 1.0 - 1.0 / g.nu, 1e-6);
    SKIN_CHECK(skin_guide_stretch(&g, -1.0f) > 1.0f && skin_guide_stretch(&g, 1.0f) > 0.0f);
}

int main(void)
{
    SKIN_RUN(test_diffusion_length);
    SKIN_RUN(test_cosine_sampling);
    SKIN_RUN(test_fraction_and_stretch);
    return skin_test_finish();
}
