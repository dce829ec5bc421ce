/*
 * test_microfacet.c — the rough dielectric interface of microfacet.h.
 *
 * (a) smooth limit: exact Fresnel (against Walter's closed form), R + T = 1 per incident
 *     direction, 0.02778 at normal incidence for n = 1.4, TIR beyond the critical angle
 *     from inside, Snell directions, the 1/eta^2 radiance factor;
 * (b) rough, single scattering (multiscatter = 0, the figures of the model without
 *     compensation): the mean sampling weight (directional albedo) equals an independent
 *     estimate integrating eval |cos| over uniform sphere directions, for both
 *     distributions, several roughnesses and angles, from both sides; albedo <= 1; the
 *     sampler's success rate equals the integral of pdf; albedo -> 1 and the reflected
 *     share -> Fresnel as roughness -> 0;
 * (c) chi-square of sampled wi against pdf on a (cos theta, phi) grid of the sphere
 *     (reflection and transmission hemispheres together), Beckmann and GGX, for the
 *     single-scattering sampler and for the full mixture with the compensation lobes;
 * (d) reciprocity: f(wo, wi) = f(wi, wo) for reflection; for transmission in radiance
 *     mode f(wo, wi) / n_wo^2 = f(wi, wo) / n_wi^2 (n_w: index on w's side), and the
 *     importance-mode f is the radiance-mode f with its arguments swapped (to 1e-4, looser
 *     within float reach of the critical angle of the microfacet);
 *     per sample: weight = f |cos| / pdf and pdf = skin_interface_pdf (to 2e-3, 5e-2
 *     within 0.6 deg of grazing, where float half vectors lose digits); both for the
 *     single-scattering lobes and for the full BSDF;
 * (e) ∫ D(m) m.z dm = 1 and ∫ G1(wo) max(0, wo.m) D(m) dm = wo.z (which checks Λ);
 * (f) energy compensation: the lobe constants satisfy the energy and reciprocity
 *     equations of microfacet.c and split the outside's energy by 1 - Favg (Favg from an
 *     independent double-precision integral); the tables are deterministic; the full
 *     BSDF's directional albedo is 1 from both sides at 8 angles (beyond the critical
 *     angle from inside too), 4 roughnesses and both distributions, and the tabulated
 *     single-scattering albedo matches a Monte Carlo estimate of it; also with the denser
 *     medium outside.
 * (g) visible-normal sampling bounds the single-scattering weight by G / G1(wo) <= 1 (times
 *     the radiance factor 1/etap^2 of a refraction) at every angle, grazing included, for
 *     both distributions (sampling D(m) m.z instead lets Beckmann's weight grow like
 *     1 / |wo.z|: the fireflies of light leaving skin at grazing angles);
 * Fixed seeds; MC tolerances are 4 estimated standard errors.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "harness.h"
#include "stats.h"
#include "skin/microfacet.h"
#include "skin/rng.h"

#define PI_D 3.14159265358979323846
#define ETA 1.4f
#define ONE_MINUS_ULP 0.99999994f /* the largest float below 1 */

static const skin_microfacet_distribution_t dists[2] = {SKIN_MICROFACET_BECKMANN, SKIN_MICROFACET_GGX};
static const char *const dist_names[2] = {"Beckmann", "GGX"};

static skin_vec3_t uniform_sphere(skin_rng_t *rng)
{
    float z = 1.0f - 2.0f * skin_rng_uniform(rng);
    float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 2.0f * SKIN_PI * skin_rng_uniform(rng);
    return skin_vec3(r * cosf(phi), r * sinf(phi), z);
}

/* A direction at theta degrees from the normal on the given side (+1 outside, -1 inside). */
static skin_vec3_t direction_deg(double theta_deg, double phi, float side)
{
    double t = theta_deg * PI_D / 180.0;
    return skin_vec3((float)(sin(t) * cos(phi)), (float)(sin(t) * sin(phi)), side * (float)cos(t));
}

/* Walter et al. 2007 Eq. 22, double precision: an independent form of the Fresnel term. */
static double fresnel_reference(double cos_i, double eta)
{
    double c = fabs(cos_i), e = cos_i < 0.0 ? 1.0 / eta : eta;
    double g2 = e * e - 1.0 + c * c;
    if (g2 < 0.0)
        return 1.0;
    double g = sqrt(g2);
    double a = (g - c) / (g + c), b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
    return 0.5 * a * a * (1.0 + b * b);
}

typedef struct estimate {
    double mean; /* sample mean */
    double se;   /* its estimated standard error */
} estimate_t;

static estimate_t estimate_finish(double sum, double sum2, int n)
{
    estimate_t e;
    e.mean = sum / n;
    e.se = sqrt(fmax(0.0, sum2 / n - e.mean * e.mean) / (n - 1));
    return e;
}

/* An interface with the compensation switched off: the plain single-scattering model. */
static skin_interface_t single_scattering(skin_microfacet_distribution_t dist, float roughness,
                                          skin_interface_mode_t mode)
{
    skin_interface_t bsdf = skin_interface_make(dist, roughness, ETA, 1.0f, mode);
    bsdf.multiscatter = 0;
    return bsdf;
}

/* ---------------------------------------------------------------- (a) smooth limit */

static void test_fresnel(void)
{
    double worst = 0.0;
    float cos_t;
    SKIN_CHECK_NEAR(skin_fresnel_dielectric(1.0f, ETA), 0.0277777778, 1e-6);
    SKIN_CHECK_NEAR(skin_fresnel_dielectric(-1.0f, ETA), 0.0277777778, 1e-6);
    SKIN_CHECK(skin_fresnel_dielectric(0.5f, 1.0f) == 0.0f);
    for (int i = 0; i <= 2000; i++) {
        float c = -1.0f + (float)i / 1000.0f;
        double diff = fabs(skin_fresnel_dielectric(c, ETA) - fresnel_reference(c, ETA));
        worst = diff > worst ? diff : worst;
    }
    SKIN_NOTE("Fresnel vs Walter Eq. 22 over 2001 cosines, both sides: max |diff| %.2g", worst);
    SKIN_CHECK(worst < 2e-6);
    /* from inside: the critical angle is asin(1/1.4) = 45.58 deg */
    SKIN_CHECK(skin_fresnel_dielectric(-(float)cos(46.0 * PI_D / 180.0), ETA) == 1.0f);
    SKIN_CHECK(skin_fresnel_dielectric(-(float)cos(45.0 * PI_D / 180.0), ETA) < 1.0f);
    SKIN_CHECK(skin_fresnel_dielectric_cos_t(-0.5f, ETA, &cos_t) == 1.0f && cos_t == 0.0f);
    skin_fresnel_dielectric_cos_t(0.6f, ETA, &cos_t); /* Snell: sin_t = 0.8 / 1.4 */
    SKIN_CHECK_NEAR(cos_t, sqrt(1.0 - (0.8 / 1.4) * (0.8 / 1.4)), 1e-6);
}

static void test_defaults(void)
{
    skin_interface_t d = skin_interface_default();
    SKIN_CHECK(d.distribution == SKIN_MICROFACET_BECKMANN);
    SKIN_CHECK(d.alpha == 0.35f && d.eta == 1.4f && d.mode == SKIN_INTERFACE_RADIANCE);
    SKIN_CHECK(d.multiscatter == 1);
    SKIN_CHECK(!skin_interface_is_specular(&d));
    skin_interface_t s0 = skin_interface_make(SKIN_MICROFACET_GGX, 0.0f, ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    skin_interface_t s1 = skin_interface_make(SKIN_MICROFACET_GGX, 5e-4f, ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    skin_interface_t matched = skin_interface_make(SKIN_MICROFACET_GGX, 0.35f, 1.4f, 1.4f, SKIN_INTERFACE_RADIANCE);
    SKIN_CHECK(skin_interface_is_specular(&s0) && skin_interface_is_specular(&s1));
    SKIN_CHECK(skin_interface_is_specular(&matched));
    skin_vec3_t wo = direction_deg(30.0, 0.2, 1.0f), wi = skin_vec3(-wo.x, -wo.y, wo.z);
    SKIN_CHECK(skin_interface_eval(&s0, wo, wi) == 0.0f && skin_interface_pdf(&s0, wo, wi) == 0.0f);
    /* index-matched: the light passes straight through */
    skin_interface_sample_t s = skin_interface_sample(&matched, wo, 0.3f, 0.6f, 0.5f);
    SKIN_CHECK(s.flags == (SKIN_INTERFACE_TRANSMISSION | SKIN_INTERFACE_SPECULAR) && s.weight == 1.0f);
    SKIN_CHECK_NEAR(s.wi.x, -wo.x, 1e-7);
    SKIN_CHECK_NEAR(s.wi.z, -wo.z, 1e-7);
}

/* Per incident direction: lobe probabilities times weights sum to R + T = 1 (importance),
 * R + T / etap^2 (radiance); directions obey the mirror law and Snell's law. */
static void test_smooth_energy(void)
{
    skin_rng_t rng = skin_rng_make(101u, 0u, 0u);
    int bad_energy = 0, bad_geometry = 0, bad_radiance = 0, bad_tir = 0, tir = 0, n = 0;
    skin_interface_t smooth[2][2];
    for (int d = 0; d < 2; d++)
        for (int mode = 0; mode < 2; mode++)
            smooth[d][mode] = skin_interface_make(dists[d], 0.0f, ETA, 1.0f, (skin_interface_mode_t)mode);
    for (int i = 0; i < 4000; i++) {
        skin_vec3_t wo = uniform_sphere(&rng);
        if (fabsf(wo.z) < 1e-3f)
            continue;
        n++;
        for (int mode = 0; mode < 2; mode++) {
            const skin_interface_t *bsdf = &smooth[i & 1][mode];
            skin_interface_sample_t r = skin_interface_sample(bsdf, wo, 0.5f, 0.5f, 0.0f);
            skin_interface_sample_t t = skin_interface_sample(bsdf, wo, 0.5f, 0.5f, ONE_MINUS_ULP);
            float fresnel = skin_fresnel_dielectric(wo.z, ETA);
            float n_o = wo.z > 0.0f ? 1.0f : ETA, n_i = wo.z > 0.0f ? ETA : 1.0f;
            bad_geometry += r.flags != (SKIN_INTERFACE_REFLECTION | SKIN_INTERFACE_SPECULAR);
            bad_geometry += r.wi.x != -wo.x || r.wi.y != -wo.y || r.wi.z != wo.z;
            if (fresnel == 1.0f) { /* total internal reflection */
                tir += mode == 0;
                bad_tir += wo.z > 0.0f || t.flags != r.flags || t.weight != 1.0f || t.pdf != 1.0f;
                continue;
            }
            bad_geometry += t.flags != (SKIN_INTERFACE_TRANSMISSION | SKIN_INTERFACE_SPECULAR);
            bad_geometry += t.wi.z * wo.z >= 0.0f || fabsf(skin_vec3_length(t.wi) - 1.0f) > 1e-5f;
            bad_geometry += fabsf(n_i * t.wi.x + n_o * wo.x) > 1e-5f || fabsf(n_i * t.wi.y + n_o * wo.y) > 1e-5f;
            bad_geometry += fabsf(t.eta - n_i / n_o) > 1e-6f;
            if (mode == SKIN_INTERFACE_IMPORTANCE)
                bad_energy += fabsf(r.pdf * r.weight + t.pdf * t.weight - 1.0f) > 1e-6f;
            else
                bad_radiance += fabsf(t.weight - (n_o * n_o) / (n_i * n_i)) > 1e-6f || r.weight != 1.0f ||
                                fabsf(r.pdf + t.pdf - 1.0f) > 1e-6f || fabsf(r.pdf - fresnel) > 1e-7f;
        }
    }
    SKIN_NOTE("smooth: %d incident directions, %d with total internal reflection", n, tir);
    SKIN_CHECK(bad_energy == 0);
    SKIN_CHECK(bad_geometry == 0);
    SKIN_CHECK(bad_radiance == 0);
    SKIN_CHECK(bad_tir == 0);
    SKIN_CHECK(tir > n / 10); /* the inside half beyond 45.6 deg: about 35 % of the sphere */
}

/* ---------------------------------------------------------------- (b) albedo */

/* Directional albedo from the sampler: the mean weight (0 for absorbed samples). Also
 * the success rate (flags != 0) and the reflected part of the albedo. */
static estimate_t albedo_sampled(const skin_interface_t *bsdf, skin_vec3_t wo, int n, uint64_t seed,
                                 estimate_t *success, estimate_t *reflected)
{
    skin_rng_t rng = skin_rng_make(seed, 1u, 0u);
    double sum = 0.0, sum2 = 0.0, ok = 0.0, rsum = 0.0, rsum2 = 0.0;
    for (int i = 0; i < n; i++) {
        float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
        skin_interface_sample_t s = skin_interface_sample(bsdf, wo, u1, u2, u3);
        sum += s.weight;
        sum2 += (double)s.weight * s.weight;
        ok += s.flags != 0u;
        if (s.flags & SKIN_INTERFACE_REFLECTION) {
            rsum += s.weight;
            rsum2 += (double)s.weight * s.weight;
        }
    }
    *success = estimate_finish(ok, ok, n);
    *reflected = estimate_finish(rsum, rsum2, n);
    return estimate_finish(sum, sum2, n);
}

/* The same albedo integrated independently: 4 pi f(wo, wi) |wi.z| over uniform wi,
 * stratified on an equal-area (z, phi) grid with one jittered point per cell; 16
 * independent replicas give the standard error. The grid's pole is on the x axis so the
 * narrow lobes around the normal fall on many cells. Also the integral of the pdf. */
static estimate_t albedo_integrated(const skin_interface_t *bsdf, skin_vec3_t wo, int n, uint64_t seed,
                                    estimate_t *pdf_integral)
{
    const int replicas = 16;
    int side = (int)sqrt((double)n / (2 * replicas)), per = 2 * side * side; /* grid 2 side x side */
    skin_rng_t rng = skin_rng_make(seed, 2u, 0u);
    double sum = 0.0, sum2 = 0.0, psum = 0.0, psum2 = 0.0;
    for (int r = 0; r < replicas; r++) {
        double f_total = 0.0, p_total = 0.0;
        for (int iz = 0; iz < 2 * side; iz++)
            for (int ip = 0; ip < side; ip++) {
                float z = -1.0f + 2.0f * ((float)iz + skin_rng_uniform(&rng)) / (float)(2 * side);
                float phi = 2.0f * SKIN_PI * ((float)ip + skin_rng_uniform(&rng)) / (float)side;
                float rho = sqrtf(fmaxf(0.0f, 1.0f - z * z));
                skin_vec3_t wi = skin_vec3(z, rho * cosf(phi), rho * sinf(phi)); /* grid pole on x */
                float pdf;
                f_total += skin_interface_eval_pdf(bsdf, wo, wi, &pdf) * fabsf(wi.z);
                p_total += pdf;
            }
        double f = 4.0 * PI_D * f_total / per, p = 4.0 * PI_D * p_total / per;
        sum += f;
        sum2 += f * f;
        psum += p;
        psum2 += p * p;
    }
    *pdf_integral = estimate_finish(psum, psum2, replicas);
    return estimate_finish(sum, sum2, replicas);
}

static void check_albedo(const skin_interface_t *bsdf, double theta_deg, float side, uint64_t seed)
{
    const int n_sampled = 200000, n_integrated = 800000;
    skin_microfacet_distribution_t dist = bsdf->distribution;
    float roughness = bsdf->alpha;
    skin_interface_mode_t mode = bsdf->mode;
    skin_vec3_t wo = direction_deg(theta_deg, 0.7, side);
    estimate_t success, reflected, pdf_integral;
    estimate_t a = albedo_sampled(bsdf, wo, n_sampled, seed, &success, &reflected);
    estimate_t b = albedo_integrated(bsdf, wo, n_integrated, seed, &pdf_integral);
    double sigma = sqrt(a.se * a.se + b.se * b.se), sigma_p = sqrt(success.se * success.se + pdf_integral.se * pdf_integral.se);
    SKIN_NOTE("%-8s r %.2f %s %2.0f deg %s: albedo sampled %.4f +- %.4f, integrated %.4f +- %.4f; success %.4f, "
              "integral of pdf %.4f +- %.4f",
              dist == SKIN_MICROFACET_GGX ? "GGX" : "Beckmann", roughness, side > 0 ? "out" : "in ", theta_deg,
              mode == SKIN_INTERFACE_RADIANCE ? "rad" : "imp", a.mean, a.se, b.mean, b.se, success.mean,
              pdf_integral.mean, pdf_integral.se);
    SKIN_CHECK_NEAR(a.mean, b.mean, 4.0 * sigma);
    SKIN_CHECK_NEAR(success.mean, pdf_integral.mean, 4.0 * sigma_p);
    SKIN_CHECK(sigma < 0.02); /* the comparison has teeth */
    if (mode == SKIN_INTERFACE_IMPORTANCE)
        SKIN_CHECK(a.mean <= 1.0 + 4.0 * a.se);
}

/* Single scattering (multiscatter = 0): the sampler's mean weight against eval. */
static void test_albedo_consistency(void)
{
    static const float roughness[3] = {0.2f, 0.35f, 0.7f};
    static const double theta[4] = {0.0, 30.0, 60.0, 80.0};
    for (int d = 0; d < 2; d++)
        for (int r = 0; r < 3; r++) {
            skin_interface_t bsdf = single_scattering(dists[d], roughness[r], SKIN_INTERFACE_IMPORTANCE);
            for (int t = 0; t < 4; t++)
                for (int side = 0; side < 2; side++)
                    check_albedo(&bsdf, theta[t], side ? -1.0f : 1.0f,
                                 200u + (uint64_t)(((d * 3 + r) * 4 + t) * 2 + side));
            if (r != 1)
                continue;
            /* radiance mode: the transmission weight carries 1/etap^2 in sample and eval alike */
            bsdf.mode = SKIN_INTERFACE_RADIANCE;
            for (int t = 1; t < 3; t++)
                for (int side = 0; side < 2; side++)
                    check_albedo(&bsdf, theta[t], side ? -1.0f : 1.0f, 248u + (uint64_t)((d * 2 + t - 1) * 2 + side));
        }
}

/* As roughness -> 0 the albedo -> 1 and its reflected part -> the smooth Fresnel term. */
static void test_albedo_smooth_limit(void)
{
    static const float roughness[5] = {0.35f, 0.1f, 0.03f, 0.01f, 0.002f};
    static const double theta[3] = {30.0, 30.0, 60.0};
    static const float side[3] = {1.0f, -1.0f, -1.0f};
    const int n = 200000;
    for (int d = 0; d < 2; d++) {
        skin_interface_t bsdf[5];
        for (int r = 0; r < 5; r++)
            bsdf[r] = single_scattering(dists[d], roughness[r], SKIN_INTERFACE_IMPORTANCE);
        for (int k = 0; k < 3; k++) {
            skin_vec3_t wo = direction_deg(theta[k], 0.3, side[k]);
            double fresnel = fresnel_reference(wo.z, ETA), previous = 0.0, previous_se = 0.0;
            for (int r = 0; r < 5; r++) {
                estimate_t success, reflected;
                estimate_t a = albedo_sampled(&bsdf[r], wo, n, 300u + (uint64_t)(10 * k + r), &success, &reflected);
                SKIN_NOTE("%-8s %s %2.0f deg r %.3f: albedo %.5f +- %.5f, reflected %.5f (smooth Fresnel %.5f)",
                          dist_names[d], side[k] > 0 ? "out" : "in ", theta[k], roughness[r], a.mean, a.se,
                          reflected.mean, fresnel);
                SKIN_CHECK(a.mean >= previous - 4.0 * sqrt(a.se * a.se + previous_se * previous_se));
                SKIN_CHECK(a.mean <= 1.0 + 4.0 * a.se);
                if (r == 4) {
                    SKIN_CHECK(a.mean > 0.995);
                    SKIN_CHECK_NEAR(reflected.mean, fresnel, 4.0 * reflected.se + 0.005);
                }
                previous = a.mean;
                previous_se = a.se;
            }
        }
    }
}

/* ---------------------------------------------------------------- (c) chi-square */

#define GRID_Z 40
#define GRID_PHI 60



/* ∫ pdf(wo, wi) dwi over one (z, phi) cell (dω = dz dphi): 3 x 3 sub-cells, 5 x 5 nodes. */
static double integrate_pdf_cell(const skin_interface_t *bsdf, skin_vec3_t wo, double z0, double z1, double phi0,
                                 double phi1)
{
    const int sub = 3;
    double hz = (z1 - z0) / sub, hp = (phi1 - phi0) / sub, total = 0.0;
    for (int a = 0; a < sub; a++)
        for (int b = 0; b < sub; b++)
            for (int i = 0; i < 5; i++)
                for (int j = 0; j < 5; j++) {
                    double z = z0 + hz * (a + 0.5 + 0.5 * gl_x[i]);
                    double phi = phi0 + hp * (b + 0.5 + 0.5 * gl_x[j]);
                    double r = sqrt(fmax(0.0, 1.0 - z * z));
                    skin_vec3_t wi = skin_vec3((float)(r * cos(phi)), (float)(r * sin(phi)), (float)z);
                    total += gl_w[i] * gl_w[j] * 0.25 * hz * hp * skin_interface_pdf(bsdf, wo, wi);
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



static void check_chi_square(const skin_interface_t *bsdf, double theta_deg, float side, uint64_t seed)
{
    double observed[GRID_Z * GRID_PHI], expected[GRID_Z * GRID_PHI];
    const int n = 1000000;
    skin_vec3_t wo = direction_deg(theta_deg, 1.1, side);
    skin_rng_t rng = skin_rng_make(seed, 3u, 0u);
    double accepted = 0.0, total = 0.0, reflected = 0.0;
    for (int c = 0; c < GRID_Z * GRID_PHI; c++)
        observed[c] = 0.0;
    for (int i = 0; i < n; i++) {
        float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
        skin_interface_sample_t s = skin_interface_sample(bsdf, wo, u1, u2, u3);
        if (s.flags == 0u)
            continue;
        observed[grid_cell(s.wi)] += 1.0;
        accepted += 1.0;
        reflected += (s.flags & SKIN_INTERFACE_REFLECTION) != 0u;
    }
    for (int iz = 0; iz < GRID_Z; iz++)
        for (int ip = 0; ip < GRID_PHI; ip++) {
            double p = integrate_pdf_cell(bsdf, wo, -1.0 + 2.0 * iz / GRID_Z, -1.0 + 2.0 * (iz + 1) / GRID_Z,
                                          2.0 * PI_D * ip / GRID_PHI, 2.0 * PI_D * (ip + 1) / GRID_PHI);
            expected[iz * GRID_PHI + ip] = n * p;
            total += p;
        }
    int dof, impossible;
    double score = chi2_score(observed, expected, GRID_Z * GRID_PHI, &dof, &impossible);
    SKIN_NOTE("%-8s r %.2f %s %2.0f deg %s: chi-square score %.2f sigma (%d dof), reflected %.3f, "
              "success %.4f, grid integral of pdf %.4f",
              dist_names[bsdf->distribution == SKIN_MICROFACET_GGX], bsdf->alpha, side > 0 ? "out" : "in ", theta_deg,
              bsdf->multiscatter ? "full  " : "single", score, dof, reflected / n, accepted / n, total);
    SKIN_CHECK(score < 4.0);
    SKIN_CHECK(impossible == 0);
    SKIN_CHECK_NEAR(total, accepted / n, 4.0 * sqrt(accepted / n * (1.0 - accepted / n) / n) + 2e-4);
    SKIN_CHECK(reflected > 0.01 * n && accepted - reflected > 0.01 * n); /* both hemispheres are tested */
}

/* The single-scattering sampler (multiscatter = 0), and the full mixture (compensation
 * on: cosine-weighted lobes on both sides added to the microfacet lobes). */
static void test_chi_square(void)
{
    for (int d = 0; d < 2; d++) {
        uint64_t seed = 400u + 5u * (uint64_t)d, seed_full = 420u + 4u * (uint64_t)d;
        skin_interface_t r035 = single_scattering(dists[d], 0.35f, SKIN_INTERFACE_IMPORTANCE);
        skin_interface_t r07 = single_scattering(dists[d], 0.7f, SKIN_INTERFACE_IMPORTANCE);
        skin_interface_t r02 = single_scattering(dists[d], 0.2f, SKIN_INTERFACE_IMPORTANCE);
        check_chi_square(&r035, 40.0, 1.0f, seed++);
        check_chi_square(&r035, 30.0, -1.0f, seed++);
        check_chi_square(&r035, 60.0, -1.0f, seed++);
        check_chi_square(&r07, 70.0, 1.0f, seed++);
        check_chi_square(&r02, 20.0, -1.0f, seed++);
        r035.multiscatter = r07.multiscatter = 1;
        check_chi_square(&r035, 40.0, 1.0f, seed_full++);
        check_chi_square(&r035, 60.0, -1.0f, seed_full++);
        check_chi_square(&r07, 70.0, 1.0f, seed_full++);
        check_chi_square(&r07, 50.0, -1.0f, seed_full++);
    }
}

/* ---------------------------------------------------------------- (d) reciprocity */

static int mismatch(double a, double b, double rel) { return !(fabs(a - b) <= rel * fmax(fabs(a), fabs(b)) + 1e-30); }

/* The smaller of |wo.m|, |wi.m| for the refraction half vector m of a transmission pair
 * (double precision). f goes as its square near the critical angle of m, where float
 * cosines (good to ~1e-7 absolute) leave f good to ~1e-7 / cos only. */
static double refraction_min_cos(skin_vec3_t wo, skin_vec3_t wi)
{
    double etap = wo.z > 0.0f ? ETA : 1.0 / ETA;
    double m[3] = {wo.x + etap * wi.x, wo.y + etap * wi.y, wo.z + etap * wi.z};
    double len = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    double c_o = fabs(wo.x * m[0] + wo.y * m[1] + wo.z * m[2]) / len;
    double c_i = fabs(wi.x * m[0] + wi.y * m[1] + wi.z * m[2]) / len;
    return fmin(c_o, c_i);
}

/* Over radiance-mode interfaces made[0..5]; multiscatter 0: the microfacet lobes alone,
 * 1: the full BSDF with the compensation. */
static void check_reciprocity(const skin_interface_t *made, int multiscatter)
{
    skin_rng_t rng = skin_rng_make(501u + (uint64_t)multiscatter, 0u, 0u);
    int reflection_pairs = 0, transmission_pairs = 0, bad_reflection = 0, bad_transmission = 0, bad_adjoint = 0,
        symmetric = 0, tails = 0;
    for (int k = 0; k < 6; k++) {
        skin_interface_t rad = made[k];
        rad.multiscatter = multiscatter;
        skin_interface_t imp = rad;
        imp.mode = SKIN_INTERFACE_IMPORTANCE;
        for (int i = 0; i < 60000; i++) {
            skin_vec3_t wo = uniform_sphere(&rng), wi = uniform_sphere(&rng);
            double f_oi = skin_interface_eval(&rad, wo, wi), f_io = skin_interface_eval(&rad, wi, wo);
            if (!(f_oi > 0.0 || f_io > 0.0))
                continue;
            if (!(f_oi > 1e-12 || f_io > 1e-12)) {
                tails += (f_oi > 0.0) != (f_io > 0.0); /* far tails: float D has ~1e-4 there */
                continue;
            }
            if (wo.z * wi.z > 0.0f) {
                reflection_pairs++;
                bad_reflection += mismatch(f_oi, f_io, 1e-4);
                bad_reflection += mismatch(skin_interface_eval(&imp, wo, wi), f_oi, 1e-6);
                continue;
            }
            transmission_pairs++;
            double n_o = wo.z > 0.0f ? 1.0 : ETA, n_i = wi.z > 0.0f ? 1.0 : ETA;
            double rel = 1e-4 + 1e-6 / refraction_min_cos(wo, wi);
            bad_transmission += mismatch(f_oi / (n_o * n_o), f_io / (n_i * n_i), rel);
            bad_adjoint += mismatch(skin_interface_eval(&imp, wo, wi), f_io, rel);
            symmetric += !mismatch(f_oi, f_io, 1e-2);
        }
    }
    SKIN_NOTE("reciprocity (%s): %d reflection pairs, %d transmission pairs with f > 1e-12",
              multiscatter ? "full BSDF" : "single scattering", reflection_pairs, transmission_pairs);
    SKIN_CHECK(reflection_pairs > 10000 && transmission_pairs > 10000);
    SKIN_CHECK(bad_reflection == 0);
    SKIN_CHECK(bad_transmission == 0);
    SKIN_CHECK(bad_adjoint == 0);
    SKIN_CHECK(tails == 0);
    SKIN_CHECK(symmetric == 0); /* radiance-mode transmission is not symmetric: the eta^2 is there */
}

static void test_reciprocity(void)
{
    static const float roughness[3] = {0.1f, 0.35f, 0.8f};
    skin_interface_t made[6];
    for (int k = 0; k < 6; k++)
        made[k] = skin_interface_make(dists[k / 3], roughness[k % 3], ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    check_reciprocity(made, 0);
    check_reciprocity(made, 1);
}

/* Every sample: pdf equals skin_interface_pdf(wo, wi), weight equals f |wi.z| / pdf, the
 * flags name the side wi is on, and nothing is negative or NaN; for the single-scattering
 * sampler and for the full mixture. */
static void check_sample_consistency(const skin_interface_t *made, int multiscatter)
{
    skin_rng_t rng = skin_rng_make(601u + (uint64_t)multiscatter, 0u, 0u);
    int samples = 0, bad_pdf = 0, bad_weight = 0, bad_flags = 0, bad_value = 0;
    for (int k = 0; k < 8; k++)
        for (int mode = 0; mode < 2; mode++) {
            skin_interface_t bsdf = made[k];
            bsdf.mode = (skin_interface_mode_t)mode;
            bsdf.multiscatter = multiscatter;
            for (int i = 0; i < 25000; i++) {
                skin_vec3_t wo = uniform_sphere(&rng);
                float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
                skin_interface_sample_t s = skin_interface_sample(&bsdf, wo, u1, u2, u3);
                bad_value += !(s.weight >= 0.0f && s.weight < 1e30f && s.pdf >= 0.0f && s.pdf < 1e30f);
                if (s.flags == 0u) {
                    bad_value += s.weight != 0.0f || s.pdf != 0.0f;
                    continue;
                }
                samples++;
                float pdf;
                float f = skin_interface_eval_pdf(&bsdf, wo, s.wi, &pdf);
                int reflect = (s.flags & SKIN_INTERFACE_REFLECTION) != 0u;
                bad_flags += reflect != (s.wi.z * wo.z > 0.0f) || !(s.flags & SKIN_INTERFACE_GLOSSY);
                /* near grazing, wo + wi cancels and a float half vector is good to ~1e-4 rad,
                 * which a lobe of alpha 0.01 turns into ~1 %; within 0.06 deg of grazing
                 * (|z| < 1e-3, 0.2 % of the pairs) to ~1e-3 rad, tens of per cent */
                float grazing = fminf(fabsf(wo.z), fabsf(s.wi.z));
                double rel = grazing < 1e-3f ? 0.5 : (grazing < 0.01f ? 5e-2 : 2e-3);
                bad_pdf += mismatch(s.pdf, pdf, rel) || mismatch(pdf, skin_interface_pdf(&bsdf, wo, s.wi), 0.0);
                bad_weight += mismatch(s.weight, f * fabsf(s.wi.z) / s.pdf, rel);
            }
        }
    SKIN_NOTE("sample consistency (%s): %d samples, %d pdf and %d weight mismatches",
              multiscatter ? "full BSDF" : "single scattering", samples, bad_pdf, bad_weight);
    SKIN_CHECK(samples > 300000);
    SKIN_CHECK(bad_pdf == 0);
    SKIN_CHECK(bad_weight == 0);
    SKIN_CHECK(bad_flags == 0);
    SKIN_CHECK(bad_value == 0);
}

static void test_sample_consistency(void)
{
    static const float roughness[4] = {0.01f, 0.1f, 0.35f, 1.0f};
    skin_interface_t made[8];
    for (int k = 0; k < 8; k++)
        made[k] = skin_interface_make(dists[k / 4], roughness[k % 4], ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    check_sample_consistency(made, 0);
    check_sample_consistency(made, 1);
}

/* ---------------------------------------------------------------- (g) bounded weights */

static void test_weights_bounded(void)
{
    static const float roughness[3] = {0.1f, 0.35f, 1.0f};
    static const double cos_theta[5] = {0.01, 0.05, 0.2, 0.6, 1.0};
    skin_rng_t rng = skin_rng_make(77u, 7u, 0u);
    for (int d = 0; d < 2; d++)
        for (int r = 0; r < 3; r++) {
            skin_interface_t bsdf = skin_interface_make(dists[d], roughness[r], ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
            bsdf.multiscatter = 0;
            double worst = 0.0;
            int samples = 0;
            for (int a = 0; a < 5; a++)
                for (int side = -1; side <= 1; side += 2) {
                    skin_vec3_t wo = direction_deg(acos(cos_theta[a]) * 180.0 / PI_D, 0.3 + a, (float)side);
                    for (int i = 0; i < 20000; i++) {
                        skin_interface_sample_t s = skin_interface_sample(&bsdf, wo, skin_rng_uniform(&rng),
                                                                          skin_rng_uniform(&rng), skin_rng_uniform(&rng));
                        if (!s.flags)
                            continue;
                        /* the radiance factor of a refraction: 1/eta^2 going in, eta^2 coming out */
                        double bound = (s.flags & SKIN_INTERFACE_TRANSMISSION) ? 1.0 / (s.eta * s.eta) : 1.0;
                        worst = fmax(worst, s.weight / bound);
                        samples++;
                    }
                }
            SKIN_NOTE("%s r %.2f: largest weight / bound %.4f over %d samples", dist_names[d], roughness[r], worst,
                      samples);
            SKIN_CHECK(samples > 100000);
            SKIN_CHECK(worst <= 1.0 + 1e-4);
        }
}

/* ---------------------------------------------------------------- (e) distributions */

/* ∫ D(m) m.z dω = 2 pi ∫ D(theta) cos sin dtheta = 1 (midpoint rule, 200,000 steps). */
static void test_d_normalisation(void)
{
    static const float alpha[6] = {0.02f, 0.05f, 0.1f, 0.35f, 0.7f, 1.0f};
    const int steps = 200000;
    for (int d = 0; d < 2; d++)
        for (int a = 0; a < 6; a++) {
            double h = 0.5 * PI_D / steps, total = 0.0;
            for (int i = 0; i < steps; i++) {
                double t = (i + 0.5) * h;
                skin_vec3_t m = skin_vec3((float)sin(t), 0.0f, (float)cos(t));
                total += skin_microfacet_d(dists[d], alpha[a], m) * cos(t) * sin(t) * h;
            }
            total *= 2.0 * PI_D;
            SKIN_NOTE("%-8s alpha %.2f: integral of D(m) m.z = %.6f", dist_names[d], alpha[a], total);
            SKIN_CHECK_NEAR(total, 1.0, 1e-4);
        }
}

/* The projected area of the visible microfacets is that of the macro surface:
 * ∫ G1(wo) max(0, wo.m) D(m) dm = wo.z. This is what makes Λ exact (and GGX's visible
 * normal pdf integrate to 1). Midpoint rule in (theta_m, phi_m). */
static void test_projected_area(void)
{
    static const float alpha[3] = {0.1f, 0.35f, 1.0f};
    static const double theta[4] = {0.0, 45.0, 75.0, 87.0};
    const int nt = 3000, np = 720;
    double worst = 0.0;
    for (int d = 0; d < 2; d++)
        for (int a = 0; a < 3; a++)
            for (int k = 0; k < 4; k++) {
                skin_vec3_t wo = direction_deg(theta[k], 0.4, 1.0f);
                double ht = 0.5 * PI_D / nt, hp = 2.0 * PI_D / np, total = 0.0;
                for (int i = 0; i < nt; i++) {
                    double t = (i + 0.5) * ht;
                    for (int j = 0; j < np; j++) {
                        double p = (j + 0.5) * hp;
                        skin_vec3_t m = skin_vec3((float)(sin(t) * cos(p)), (float)(sin(t) * sin(p)), (float)cos(t));
                        double c = skin_vec3_dot(wo, m);
                        if (c > 0.0)
                            total += c * skin_microfacet_d(dists[d], alpha[a], m) * sin(t) * ht * hp;
                    }
                }
                total *= skin_microfacet_g1(dists[d], alpha[a], wo);
                double rel = fabs(total - wo.z) / wo.z;
                worst = rel > worst ? rel : worst;
                SKIN_CHECK_REL(total, wo.z, 2e-3);
            }
    SKIN_NOTE("projected area: worst relative error %.2g over 24 cases", worst);
}

/* ---------------------------------------------------------------- (f) energy compensation */

/* Directional albedos of `target` from `proposal`'s sampler, (u1, u2, u3) on a jittered
 * grid^3 with one point per cell: the full BSDF's ∫ f |cos| as the mean of
 * f_target |wi.z| / pdf_proposal, and its single-scattering part's (multiscatter off).
 * With proposal = target the first is the mean sampling weight. Independent replicas of
 * the grid give the standard errors. */
static void albedo_importance(const skin_interface_t *target, const skin_interface_t *proposal, skin_vec3_t wo,
                              int grid, int replicas, uint64_t seed, estimate_t *full, estimate_t *single)
{
    skin_interface_t target_single = *target;
    target_single.multiscatter = 0;
    skin_rng_t rng = skin_rng_make(seed, 4u, 0u);
    double sum = 0.0, sum2 = 0.0, single_sum = 0.0, single_sum2 = 0.0, cells = (double)grid * grid * grid;
    for (int r = 0; r < replicas; r++) {
        double total = 0.0, single_total = 0.0;
        for (int i = 0; i < grid; i++)
            for (int j = 0; j < grid; j++)
                for (int k = 0; k < grid; k++) {
                    float u1 = fminf(((float)i + skin_rng_uniform(&rng)) / (float)grid, ONE_MINUS_ULP);
                    float u2 = fminf(((float)j + skin_rng_uniform(&rng)) / (float)grid, ONE_MINUS_ULP);
                    float u3 = fminf(((float)k + skin_rng_uniform(&rng)) / (float)grid, ONE_MINUS_ULP);
                    skin_interface_sample_t s = skin_interface_sample(proposal, wo, u1, u2, u3);
                    if (s.flags == 0u)
                        continue;
                    double cos_pdf = fabsf(s.wi.z) / s.pdf;
                    total += proposal == target ? s.weight : skin_interface_eval(target, wo, s.wi) * cos_pdf;
                    single_total += skin_interface_eval(&target_single, wo, s.wi) * cos_pdf;
                }
        sum += total / cells;
        sum2 += (total / cells) * (total / cells);
        single_sum += single_total / cells;
        single_sum2 += (single_total / cells) * (single_total / cells);
    }
    *full = estimate_finish(sum, sum2, replicas);
    *single = estimate_finish(single_sum, single_sum2, replicas);
}

/* Favg = 2 ∫ F(mu) mu dmu from outside, double precision, midpoint rule. */
static double fresnel_average_reference(double eta)
{
    const int steps = 200000;
    double sum = 0.0;
    for (int i = 0; i < steps; i++) {
        double mu = (i + 0.5) / steps;
        sum += 2.0 * fresnel_reference(mu, eta) * mu / steps;
    }
    return sum;
}

/* The lobe constants against the derivation in microfacet.c: energy on both sides,
 * c_T[in] = c_T[out] / eta^2, the outside split 1 - Favg, all constants >= 0; the smooth
 * interface has no compensation; the tables are deterministic. */
static void test_energy_constants(void)
{
    static const float roughness[4] = {0.1f, 0.35f, 0.7f, 1.0f};
    double favg = fresnel_average_reference(ETA);
    for (int d = 0; d < 2; d++)
        for (int r = 0; r < 4; r++) {
            skin_interface_t b = skin_interface_make(dists[d], roughness[r], ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
            const skin_interface_energy_t *e = &b.energy;
            double loss_out = 1.0 - e->albedo_average[0], loss_in = 1.0 - e->albedo_average[1];
            SKIN_NOTE("%-8s r %.2f: Eavg out %.4f in %.4f, Favg %.5f; c_R %.4f %.4f, c_T %.4f %.4f, t %.4f %.4f",
                      dist_names[d], roughness[r], e->albedo_average[0], e->albedo_average[1], e->fresnel_average,
                      e->reflect[0], e->reflect[1], e->transmit[0], e->transmit[1], e->transmit_share[0],
                      e->transmit_share[1]);
            SKIN_CHECK(b.multiscatter == 1);
            SKIN_CHECK(loss_in > loss_out && loss_out > 0.0); /* TIR: the inside loses more */
            SKIN_CHECK_NEAR(SKIN_PI * (e->reflect[0] * loss_out + e->transmit[0] * loss_in), 1.0, 1e-5);
            SKIN_CHECK_NEAR(SKIN_PI * (e->reflect[1] * loss_in + e->transmit[1] * loss_out), 1.0, 1e-5);
            SKIN_CHECK_REL(e->transmit[1], e->transmit[0] / (ETA * ETA), 1e-6);
            SKIN_CHECK_NEAR(e->transmit_share[0], 1.0 - favg, 1e-5);
            SKIN_CHECK_REL(e->transmit_share[1], SKIN_PI * e->transmit[1] * loss_out, 1e-5);
            SKIN_CHECK(e->reflect[0] > 0.0f && e->reflect[1] > 0.0f && e->transmit[1] > 0.0f);
            /* the table really is E: 1 at no loss, falling to its minimum inside */
            SKIN_CHECK(skin_interface_single_albedo(&b, 1.0f) > 0.8f && skin_interface_single_albedo(&b, 1.0f) <= 1.0f);
            if (r == 1) {
                skin_interface_t again =
                    skin_interface_make(dists[d], roughness[r], ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
                SKIN_CHECK(memcmp(&again.energy, &b.energy, sizeof b.energy) == 0);
            }
        }
    SKIN_NOTE("Favg for n = 1.4 from outside: %.6f (double-precision reference)", favg);
    clock_t start = clock();
    for (int d = 0; d < 2; d++)
        skin_interface_make(dists[d], 0.35f, ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    SKIN_NOTE("skin_interface_make with its tables: %.1f ms (mean of Beckmann and GGX)",
              1e3 * (double)(clock() - start) / CLOCKS_PER_SEC / 2.0);
    skin_interface_t smooth = skin_interface_make(SKIN_MICROFACET_GGX, 0.0f, ETA, 1.0f, SKIN_INTERFACE_RADIANCE);
    SKIN_CHECK(smooth.energy.reflect[0] == 0.0f && smooth.energy.reflect[1] == 0.0f);
    SKIN_CHECK(smooth.energy.transmit[0] == 0.0f && smooth.energy.transmit[1] == 0.0f);
    SKIN_CHECK(skin_interface_single_albedo(&smooth, -0.5f) == 1.0f);
}

/* Directional albedo of the full BSDF in importance mode: 1 for every wo on both sides,
 * within 4 sigma of a stratified Monte Carlo estimate, where the single-scattering model
 * alone loses up to half of it; and the tabulated E(wo) against the same estimate of the
 * single-scattering albedo. GGX: the sampler's own weights. Beckmann: eval, importance-
 * sampled with the GGX sampler of the same alpha — Beckmann's sampler draws D(m) m.z, not
 * the visible normals, and its weights spread with sd ~1 at grazing (sample and eval are
 * tied together by the consistency and chi-square tests). */
static void test_energy_conservation(void)
{
    static const float roughness[4] = {0.1f, 0.35f, 0.7f, 1.0f};
    static const double theta[8] = {0.0, 25.0, 45.0, 50.0, 60.0, 70.0, 80.0, 87.0};
    uint64_t seed = 700u;
    double worst_sigma = 0.0, worst_table = 0.0, worst_table_sigma = 0.0, largest_se = 0.0, lowest_single = 1.0;
    for (int r = 0; r < 4; r++) {
        skin_interface_t ggx =
            skin_interface_make(SKIN_MICROFACET_GGX, roughness[r], ETA, 1.0f, SKIN_INTERFACE_IMPORTANCE);
        skin_interface_t beckmann = skin_interface_make(SKIN_MICROFACET_BECKMANN, roughness[r], ETA, 1.0f,
                                                        SKIN_INTERFACE_IMPORTANCE);
        for (int d = 0; d < 2; d++)
            for (int side = 0; side < 2; side++)
                for (int t = 0; t < 8; t++) {
                    const skin_interface_t *target = d ? &ggx : &beckmann;
                    skin_vec3_t wo = direction_deg(theta[t], 0.4, side ? -1.0f : 1.0f);
                    estimate_t full, single;
                    albedo_importance(target, &ggx, wo, 14, 48, seed++, &full, &single);
                    double table = skin_interface_single_albedo(target, wo.z);
                    double z = (full.mean - 1.0) / full.se, z_table = (single.mean - table) / single.se;
                    worst_sigma = fabs(z) > fabs(worst_sigma) ? z : worst_sigma;
                    worst_table_sigma = fabs(z_table) > fabs(worst_table_sigma) ? z_table : worst_table_sigma;
                    worst_table = fmax(worst_table, fabs(single.mean - table));
                    largest_se = fmax(largest_se, fmax(full.se, single.se));
                    lowest_single = fmin(lowest_single, table);
                    SKIN_CHECK_NEAR(full.mean, 1.0, 4.0 * full.se);
                    SKIN_CHECK_NEAR(single.mean, table, 4.0 * single.se);
                    SKIN_CHECK(full.se < 1.5e-3 && single.se < 1.5e-3); /* the checks have teeth */
                    if (t == 4 || t == 7)
                        SKIN_NOTE("%-8s r %.2f %s %2.0f deg: full albedo %.5f +- %.5f; single scattering %.5f +- %.5f, "
                                  "table %.5f",
                                  dist_names[d], roughness[r], side ? "in " : "out", theta[t], full.mean, full.se,
                                  single.mean, single.se, table);
                }
    }
    SKIN_NOTE("full albedo over 128 directions: worst deviation from 1 %.2f sigma, largest sigma %.1e", worst_sigma,
              largest_se);
    SKIN_NOTE("table of E: worst deviation from the estimate %.1e (%.2f sigma)", worst_table, worst_table_sigma);
    SKIN_CHECK(lowest_single < 0.6); /* what the compensation puts back is not small */

    /* the denser medium outside (eta = 1 / 1.4: total internal reflection from outside) */
    skin_interface_t bubble = skin_interface_make(SKIN_MICROFACET_GGX, 0.5f, 1.0f, ETA, SKIN_INTERFACE_IMPORTANCE);
    for (int side = 0; side < 2; side++)
        for (int t = 0; t < 8; t += 3) {
            skin_vec3_t wo = direction_deg(theta[t], 0.4, side ? -1.0f : 1.0f);
            estimate_t full, single;
            albedo_importance(&bubble, &bubble, wo, 14, 48, seed++, &full, &single);
            SKIN_CHECK_NEAR(full.mean, 1.0, 4.0 * full.se);
            SKIN_CHECK_NEAR(single.mean, skin_interface_single_albedo(&bubble, wo.z), 4.0 * single.se);
            SKIN_CHECK(full.se < 1.5e-3);
            if (t == 6)
                SKIN_NOTE("GGX r 0.50 eta 1/1.4 %s 80 deg: full albedo %.5f +- %.5f, single scattering %.4f",
                          side ? "in " : "out", full.mean, full.se, single.mean);
        }
}

int main(void)
{

    SKIN_RUN(test_fresnel);
    SKIN_RUN(test_defaults);
    SKIN_RUN(test_smooth_energy);
    SKIN_RUN(test_d_normalisation);
    SKIN_RUN(test_projected_area);
    SKIN_RUN(test_reciprocity);
    SKIN_RUN(test_sample_consistency);
    SKIN_RUN(test_weights_bounded);
    SKIN_RUN(test_albedo_consistency);
    SKIN_RUN(test_albedo_smooth_limit);
    SKIN_RUN(test_chi_square);
    SKIN_RUN(test_energy_constants);
    SKIN_RUN(test_energy_conservation);
    return skin_test_finish();
}
