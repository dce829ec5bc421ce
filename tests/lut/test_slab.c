/*
 * test_slab.c — the slab simulator against independent values (SPEC §9).
 *
 *   - MCML's reference slab (van de Hulst 1980; the MCML manual): n = 1, mu_a = 1,
 *     mu_s = 9 mm⁻¹, g = 0.75, d = 0.2 mm → Rd = 0.09734, Tt = 0.66096;
 *   - Chandrasekhar's semi-infinite isotropic half-space, n = 1: the plane albedo for
 *     normal incidence is 1 - H(1) sqrt(1 - a), H his H-function (computed here by
 *     quadrature, independently of any Monte Carlo);
 *   - energy conservation of a finite non-absorbing slab under smooth interfaces;
 *   - spectral tracking and the per-channel estimator agree on a skin slab;
 *   - bit-identical results for one and two threads; bad parameters rejected.
 * Tolerances: 4 estimated standard errors plus the precision of the published value.
 */
#include <math.h>
#include <string.h>

#include "harness.h"
#include "skin/slab.h"

static skin_slab_params_t uniform_slab(double mua, double mus, double g, double t1, double t2)
{
    skin_slab_params_t p = skin_slab_params_default();
    p.thickness_mm = t1;
    p.dermis_thickness_mm = t2;
    p.g = g;
    for (int c = 0; c < 3; ++c) {
        p.mu_a_epidermis[c] = p.mu_a_dermis[c] = mua;
        p.mu_s_epidermis[c] = p.mu_s_dermis[c] = mus;
    }
    p.ior = 1.0;
    p.roughness = 0.0;
    p.threads = 2;
    return p;
}

static void test_mcml_reference(void)
{
    skin_context_t ctx = {0};
    /* The 0.2 mm slab as two identical, index-matched 0.1 mm layers. */
    skin_slab_params_t p = uniform_slab(1.0, 9.0, 0.75, 0.1, 0.1);
    p.paths = 200000;
    p.estimator = SKIN_SLAB_PER_CHANNEL;
    p.channel_mask = 1;
    skin_slab_result_t r;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
    SKIN_NOTE("MCML slab: Rd %.5f ± %.5f (0.09734), Tt %.5f ± %.5f (0.66096)", r.rd[0], r.rd_stderr[0], r.tt[0],
              r.tt_stderr[0]);
    SKIN_CHECK(r.rd_stderr[0] > 0.0 && r.rd_stderr[0] < 0.002);
    SKIN_CHECK_NEAR(r.rd[0], 0.09734, 4.0 * r.rd_stderr[0] + 1e-5);
    SKIN_CHECK_NEAR(r.tt[0], 0.66096, 4.0 * r.tt_stderr[0] + 1e-5);
    SKIN_CHECK(r.specular[0] == 0.0);

    /* Spectral tracking: the same answer on all three (identical) channels. */
    p.estimator = SKIN_SLAB_SPECTRAL;
    p.channel_mask = 7;
    p.paths = 100000;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
    for (int c = 0; c < 3; ++c) {
        SKIN_CHECK_NEAR(r.rd[c], 0.09734, 4.0 * r.rd_stderr[c] + 1e-5);
        SKIN_CHECK_NEAR(r.tt[c], 0.66096, 4.0 * r.tt_stderr[c] + 1e-5);
    }
}

/* Chandrasekhar's H(mu) for isotropic scattering of albedo a, on Gauss-Legendre nodes,
 * by iterating 1/H(mu) = sqrt(1 - a) + (a/2) ∫0^1 mu' H(mu') / (mu + mu') dmu'. */
#define H_NODES 48
static double chandrasekhar_h(double a, double mu)
{
    double x[H_NODES], w[H_NODES], h[H_NODES];
    /* Gauss-Legendre on [0, 1] by Newton iteration on P_n. */
    for (int i = 0; i < H_NODES; ++i) {
        double z = cos(3.14159265358979323846 * (i + 0.75) / (H_NODES + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = z;
            for (int k = 2; k <= H_NODES; ++k) {
                double pk = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = pk;
            }
            dp = H_NODES * (z * p1 - p0) / (z * z - 1.0);
            double dz = p1 / dp;
            z -= dz;
            if (fabs(dz) < 1e-15)
                break;
        }
        x[i] = 0.5 * (1.0 - z);
        w[i] = 1.0 / ((1.0 - z * z) * dp * dp);
        h[i] = 1.0;
    }
    for (int it = 0; it < 2000; ++it) {
        double change = 0.0;
        for (int i = 0; i < H_NODES; ++i) {
            double s = 0.0;
            for (int j = 0; j < H_NODES; ++j)
                s += w[j] * x[j] * h[j] / (x[i] + x[j]);
            double hn = 1.0 / (sqrt(1.0 - a) + 0.5 * a * s);
            change = fmax(change, fabs(hn - h[i]));
            h[i] = hn;
        }
        if (change < 1e-13)
            break;
    }
    double s = 0.0;
    for (int j = 0; j < H_NODES; ++j)
        s += w[j] * x[j] * h[j] / (mu + x[j]);
    return 1.0 / (sqrt(1.0 - a) + 0.5 * a * s);
}

static void test_chandrasekhar_half_space(void)
{
    /* Conservative limit: H(1) for a -> 1 is 2.9078 (Chandrasekhar's table). */
    SKIN_CHECK_NEAR(chandrasekhar_h(1.0 - 1e-12, 1.0), 2.9078, 2e-3);
    const double albedos[] = {0.5, 0.9, 0.99};
    for (int i = 0; i < 3; ++i) {
        double a = albedos[i];
        double expected = 1.0 - chandrasekhar_h(a, 1.0) * sqrt(1.0 - a);
        skin_context_t ctx = {0};
        skin_slab_params_t p = uniform_slab(1.0 - a, a, 0.0, 0.05, INFINITY);
        p.paths = 100000;
        p.estimator = SKIN_SLAB_PER_CHANNEL;
        p.channel_mask = 2;
        skin_slab_result_t r;
        SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
        SKIN_NOTE("half-space albedo %.2f: Rd %.5f ± %.5f, Chandrasekhar %.5f", a, r.rd[1], r.rd_stderr[1],
                  expected);
        SKIN_CHECK_NEAR(r.rd[1], expected, 4.0 * r.rd_stderr[1] + 1e-4);
        SKIN_CHECK(r.tt[1] == 0.0);
    }
}

static void test_energy_conservation(void)
{
    /* Non-absorbing finite slab under smooth dielectric faces: all light leaves. */
    skin_context_t ctx = {0};
    skin_slab_params_t p = uniform_slab(0.0, 5.0, 0.0, 0.1, 0.5);
    p.ior = 1.4;
    p.roughness = 0.0;
    p.paths = 50000;
    p.estimator = SKIN_SLAB_PER_CHANNEL;
    p.channel_mask = 4;
    skin_slab_result_t r;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
    double total = r.rd[2] + r.tt[2] + r.specular[2];
    double tol = 4.0 * (r.rd_stderr[2] + r.tt_stderr[2] + sqrt(r.specular[2] * (1.0 - r.specular[2]) / 50000.0));
    SKIN_NOTE("non-absorbing slab, smooth n = 1.4: Rd %.4f + Tt %.4f + specular %.4f = %.5f", r.rd[2], r.tt[2],
              r.specular[2], total);
    SKIN_CHECK_NEAR(total, 1.0, tol);
    SKIN_CHECK(r.lost_paths == 0);
    /* Specular at normal incidence: ((n - 1) / (n + 1))^2 = 0.02778, a Bernoulli estimate. */
    SKIN_CHECK_NEAR(r.specular[2], 0.027778, 4.0 * sqrt(0.027778 * 0.972222 / 50000.0));
}

static void test_semi_infinite_white(void)
{
    /* Non-absorbing half-space: everything not reflected specularly comes back out. With a
     * smooth surface every packet keeps weight 1, so the balance is exact per path once
     * the few paths given up (heavy-tailed return times) are counted. */
    skin_context_t ctx = {0};
    skin_slab_params_t p = uniform_slab(0.0, 5.0, 0.0, 0.1, INFINITY);
    p.ior = 1.4;
    p.roughness = 0.0;
    p.paths = 2000;
    p.estimator = SKIN_SLAB_PER_CHANNEL;
    p.channel_mask = 1;
    skin_slab_result_t r;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
    double lost = (double)r.lost_paths / 2000.0;
    SKIN_NOTE("white half-space, smooth: Rd %.5f + specular %.5f + lost %.5f", r.rd[0], r.specular[0], lost);
    SKIN_CHECK_NEAR(r.rd[0] + r.specular[0] + lost, 1.0, 1e-6);
    SKIN_CHECK(lost < 0.02);
    /* Rough interface (multiple-scattering compensated): the same balance on average. */
    p.roughness = 0.35;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_OK);
    lost = (double)r.lost_paths / 2000.0;
    double sigma = r.rd_stderr[0] + sqrt(r.specular[0] / 2000.0);
    SKIN_NOTE("white half-space, rough 0.35: Rd %.5f ± %.5f + specular %.5f + lost %.5f", r.rd[0], r.rd_stderr[0],
              r.specular[0], lost);
    SKIN_CHECK_NEAR(r.rd[0] + r.specular[0] + lost, 1.0, 4.0 * sigma + 1e-4);
}

static void test_estimators_agree_on_skin(void)
{
    skin_context_t ctx = {0};
    skin_slab_params_t p = skin_slab_params_default();
    /* Fair skin, Cm 0.02, blend 0.5, Ch 0.025 (skinvdb bio), smooth interface. */
    const double mua_e[3] = {0.336351, 0.841254, 2.05855}, mus_e[3] = {4.64838, 6.20137, 8.05839};
    const double mua_d[3] = {0.0348911, 0.718342, 3.30917}, mus_d[3] = {2.93292, 4.04214, 5.41014};
    memcpy(p.mu_a_epidermis, mua_e, sizeof mua_e);
    memcpy(p.mu_s_epidermis, mus_e, sizeof mus_e);
    memcpy(p.mu_a_dermis, mua_d, sizeof mua_d);
    memcpy(p.mu_s_dermis, mus_d, sizeof mus_d);
    p.roughness = 0.0;
    p.paths = 60000;
    p.threads = 2;
    skin_slab_result_t spectral, per_channel;
    p.estimator = SKIN_SLAB_SPECTRAL;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &spectral) == SKIN_OK);
    p.estimator = SKIN_SLAB_PER_CHANNEL;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &per_channel) == SKIN_OK);
    for (int c = 0; c < 3; ++c) {
        double sigma = sqrt(spectral.rd_stderr[c] * spectral.rd_stderr[c] +
                            per_channel.rd_stderr[c] * per_channel.rd_stderr[c]);
        SKIN_NOTE("skin slab channel %d: spectral %.5f ± %.5f, per-channel %.5f ± %.5f", c, spectral.rd[c],
                  spectral.rd_stderr[c], per_channel.rd[c], per_channel.rd_stderr[c]);
        SKIN_CHECK_NEAR(spectral.rd[c], per_channel.rd[c], 4.0 * sigma);
    }
    /* Skin is red: Rd falls from R to B. */
    SKIN_CHECK(spectral.rd[0] > spectral.rd[1] && spectral.rd[1] > spectral.rd[2]);
    SKIN_CHECK(spectral.null_events > 0 && per_channel.null_events == 0);
}

static void test_thread_count_invariance(void)
{
    skin_context_t ctx = {0};
    skin_slab_params_t p = skin_slab_params_default();
    for (int c = 0; c < 3; ++c) {
        p.mu_a_epidermis[c] = 0.3;
        p.mu_s_epidermis[c] = 5.0;
        p.mu_a_dermis[c] = 0.1;
        p.mu_s_dermis[c] = 3.0;
    }
    p.paths = 9000; /* not a multiple of the batch size */
    skin_slab_result_t one, two;
    p.threads = 1;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &one) == SKIN_OK);
    p.threads = 2;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &two) == SKIN_OK);
    SKIN_CHECK(memcmp(one.rd, two.rd, sizeof one.rd) == 0);
    SKIN_CHECK(memcmp(one.rd_stderr, two.rd_stderr, sizeof one.rd_stderr) == 0);
    SKIN_CHECK(memcmp(one.specular, two.specular, sizeof one.specular) == 0);
    SKIN_CHECK(one.scattering_events == two.scattering_events && one.paths == 9000);
    p.seed = 2;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &two) == SKIN_OK);
    SKIN_CHECK(memcmp(one.rd, two.rd, sizeof one.rd) != 0);
}

static void test_validation(void)
{
    skin_context_t ctx = {0};
    skin_slab_result_t r;
    skin_slab_params_t p = uniform_slab(1.0, 9.0, 0.0, 0.1, INFINITY);
    p.paths = 10;
    p.mu_a_dermis[1] = -1.0;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "--mua-dermis") != NULL);
    p = uniform_slab(1.0, 9.0, 0.0, 0.0, INFINITY);
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "--thickness-mm") != NULL);
    p = uniform_slab(1.0, 9.0, 0.0, 0.1, INFINITY);
    p.roughness = 1.5;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    p.roughness = NAN;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    p.roughness = 0.3;
    p.mu_s_epidermis[0] = NAN;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    p = uniform_slab(0.0, 0.0, 0.0, 0.1, INFINITY);
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    p = uniform_slab(1.0, 9.0, 0.0, 0.1, -1.0);
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
    p = uniform_slab(1.0, 9.0, 0.0, 0.1, INFINITY);
    p.ior = 0.5;
    SKIN_CHECK(skin_slab_run(&ctx, &p, &r) == SKIN_ERR_BAD_VALUE);
}

int main(void)
{
    SKIN_RUN(test_mcml_reference);
    SKIN_RUN(test_chandrasekhar_half_space);
    SKIN_RUN(test_energy_conservation);
    SKIN_RUN(test_semi_infinite_white);
    SKIN_RUN(test_estimators_agree_on_skin);
    SKIN_RUN(test_thread_count_invariance);
    SKIN_RUN(test_validation);
    return skin_test_finish();
}
