/*
 * test_phase.c — the phase functions of phase.h: physics that cannot lie.
 *
 * For g in {0, 0.3, 0.75, -0.5, 0.9}: the function integrates to 1 over the sphere (MC
 * with uniform sphere directions), the mean sampled cos(theta) equals g, sampled
 * directions follow the pdf (chi-square on an equal-area (z, phi) grid of the world
 * sphere, for an oblique d_in so the frame is exercised too), and pdf == eval, also at
 * every sampled direction. g = 0 is the isotropic function to the last bit.
 * Fixed seeds; MC tolerances are 4 estimated standard errors; the chi-square statistic
 * is turned into a normal score (Wilson-Hilferty) and must stay below 4.
 */
#include <math.h>
#include <stdio.h>

#include "harness.h"
#include "stats.h"
#include "skin/phase.h"
#include "skin/rng.h"

#define PI_D 3.14159265358979323846
#define N_G 5
static const float test_g[N_G] = {0.0f, 0.3f, 0.75f, -0.5f, 0.9f};

static skin_vec3_t uniform_sphere(skin_rng_t *rng)
{
    float z = 1.0f - 2.0f * skin_rng_uniform(rng);
    float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 2.0f * SKIN_PI * skin_rng_uniform(rng);
    return skin_vec3(r * cosf(phi), r * sinf(phi), z);
}

static skin_vec3_t oblique_d_in(void) { return skin_vec3_normalize(skin_vec3(0.3f, -0.5f, 0.81f)); }

static void test_isotropic_exact(void)
{
    skin_phase_t iso = skin_phase_make(0.0f);
    skin_phase_t hg0 = {SKIN_PHASE_HG, 0.0f};
    skin_rng_t rng = skin_rng_make(11u, 0u, 0u);
    int exact = 1;
    SKIN_CHECK(iso.kind == SKIN_PHASE_ISOTROPIC);
    SKIN_CHECK(skin_phase_make(0.3f).kind == SKIN_PHASE_HG);
    for (int i = 0; i < 10000; i++) {
        skin_vec3_t a = uniform_sphere(&rng), b = uniform_sphere(&rng);
        exact &= skin_phase_eval(&iso, a, b) == SKIN_INV_4PI;
        exact &= skin_phase_eval(&hg0, a, b) == SKIN_INV_4PI;
        exact &= skin_phase_hg_eval(0.0f, skin_vec3_dot(a, b)) == SKIN_INV_4PI;
    }
    SKIN_CHECK(exact);
}

/* ∫ p dω = 1, estimated as the mean of 4π p(d_in, d) over uniform d. */
static void test_normalisation(void)
{
    const int n = 4000000;
    for (int k = 0; k < N_G; k++) {
        skin_phase_t phase = skin_phase_make(test_g[k]);
        skin_rng_t rng = skin_rng_make(21u, (uint64_t)k, 0u);
        skin_vec3_t d_in = oblique_d_in();
        double sum = 0.0, sum2 = 0.0;
        for (int i = 0; i < n; i++) {
            double v = 4.0 * PI_D * skin_phase_eval(&phase, d_in, uniform_sphere(&rng));
            sum += v;
            sum2 += v * v;
        }
        double mean = sum / n, se = sqrt((sum2 / n - mean * mean) / (n - 1));
        SKIN_NOTE("g = %5.2f: integral %.5f +- %.5f", test_g[k], mean, se);
        SKIN_CHECK_NEAR(mean, 1.0, 4.0 * se + 1e-6);
        SKIN_CHECK(se < 0.01); /* the check above has teeth */
    }
}

/* Mean sampled cos(theta) = g; directions unit; the returned pdf is the value of eval. */
static void test_mean_cosine(void)
{
    const int n = 1000000;
    for (int k = 0; k < N_G; k++) {
        skin_phase_t phase = skin_phase_make(test_g[k]);
        skin_rng_t rng = skin_rng_make(31u, (uint64_t)k, 0u);
        skin_vec3_t d_in = oblique_d_in();
        double sum = 0.0, sum2 = 0.0;
        int bad_length = 0, bad_pdf = 0;
        for (int i = 0; i < n; i++) {
            float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng);
            skin_phase_sample_t s = skin_phase_sample(&phase, d_in, u1, u2);
            double c = skin_vec3_dot(d_in, s.d_out);
            sum += c;
            sum2 += c * c;
            bad_length += fabsf(skin_vec3_length(s.d_out) - 1.0f) > 1e-5f;
            float e = skin_phase_eval(&phase, d_in, s.d_out);
            bad_pdf += !(fabsf(s.pdf - e) <= 1e-3f * e) || skin_phase_pdf(&phase, d_in, s.d_out) != e;
        }
        double mean = sum / n, se = sqrt((sum2 / n - mean * mean) / (n - 1));
        SKIN_NOTE("g = %5.2f: sampled mean cos %.5f +- %.5f", test_g[k], mean, se);
        SKIN_CHECK_NEAR(mean, test_g[k], 4.0 * se);
        SKIN_CHECK(bad_length == 0);
        SKIN_CHECK(bad_pdf == 0);
    }
}

/* ---------------------------------------------------------------- chi-square */

#define GRID_Z 24
#define GRID_PHI 48



/* ∫ p over the cell [z0, z1] x [phi0, phi1] (dω = dz dphi), 4 x 4 sub-cells of 5 x 5 nodes. */
static double integrate_cell(const skin_phase_t *phase, skin_vec3_t d_in, double z0, double z1, double phi0,
                             double phi1)
{
    const int sub = 4;
    double hz = (z1 - z0) / sub, hp = (phi1 - phi0) / sub, total = 0.0;
    for (int a = 0; a < sub; a++)
        for (int b = 0; b < sub; b++)
            for (int i = 0; i < 5; i++)
                for (int j = 0; j < 5; j++) {
                    double z = z0 + hz * (a + 0.5 + 0.5 * gl_x[i]);
                    double phi = phi0 + hp * (b + 0.5 + 0.5 * gl_x[j]);
                    double r = sqrt(fmax(0.0, 1.0 - z * z));
                    skin_vec3_t d = skin_vec3((float)(r * cos(phi)), (float)(r * sin(phi)), (float)z);
                    total += gl_w[i] * gl_w[j] * 0.25 * hz * hp * skin_phase_eval(phase, d_in, d);
                }
    return total;
}

static int grid_cell(skin_vec3_t d)
{
    int iz = (int)((d.z + 1.0f) * 0.5f * GRID_Z);
    double phi = atan2(d.y, d.x);
    if (phi < 0.0)
        phi += 2.0 * PI_D;
    int ip = (int)(phi / (2.0 * PI_D) * GRID_PHI);
    iz = iz < 0 ? 0 : (iz >= GRID_Z ? GRID_Z - 1 : iz);
    ip = ip < 0 ? 0 : (ip >= GRID_PHI ? GRID_PHI - 1 : ip);
    return iz * GRID_PHI + ip;
}



static void test_chi_square(void)
{
    double observed[GRID_Z * GRID_PHI], expected[GRID_Z * GRID_PHI];
    const int n = 1000000;
    for (int k = 0; k < N_G; k++) {
        skin_phase_t phase = skin_phase_make(test_g[k]);
        skin_rng_t rng = skin_rng_make(41u, (uint64_t)k, 0u);
        skin_vec3_t d_in = oblique_d_in();
        double total = 0.0;
        for (int c = 0; c < GRID_Z * GRID_PHI; c++)
            observed[c] = 0.0;
        for (int i = 0; i < n; i++) {
            float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng);
            observed[grid_cell(skin_phase_sample(&phase, d_in, u1, u2).d_out)] += 1.0;
        }
        for (int iz = 0; iz < GRID_Z; iz++)
            for (int ip = 0; ip < GRID_PHI; ip++) {
                double p = integrate_cell(&phase, d_in, -1.0 + 2.0 * iz / GRID_Z, -1.0 + 2.0 * (iz + 1) / GRID_Z,
                                          2.0 * PI_D * ip / GRID_PHI, 2.0 * PI_D * (ip + 1) / GRID_PHI);
                expected[iz * GRID_PHI + ip] = n * p;
                total += p;
            }
        int dof, impossible;
        double score = chi2_score(observed, expected, GRID_Z * GRID_PHI, &dof, &impossible);
        SKIN_NOTE("g = %5.2f: grid integral of pdf %.6f, chi-square score %.2f sigma (%d dof)", test_g[k], total,
                  score, dof);
        SKIN_CHECK_NEAR(total, 1.0, 1e-4);
        SKIN_CHECK(score < 4.0);
        SKIN_CHECK(impossible == 0);
    }
}

int main(void)
{
    SKIN_RUN(test_isotropic_exact);
    SKIN_RUN(test_normalisation);
    SKIN_RUN(test_mean_cosine);
    SKIN_RUN(test_chi_square);
    return skin_test_finish();
}
