/*
 * test_light.c — the lights (include/skin/light.h, envmap.h, light_set.h).
 *
 * Checks: the equirectangular mapping is a bijection and matches its documented reference
 * directions (and the rotation convention); the environment distribution's pdf integrates
 * to 1 over the unit square and over the sphere (MC with uniform directions); sampled
 * directions follow the pdf (chi-square on a (cos theta, phi) grid whose cells do not line
 * up with the texels, expected counts integrated exactly from pdf_uv); irradiance at a
 * point by light sampling equals an independent uniform-sphere estimate of ∫ L cos, and
 * π L for a constant map and a background light; every sample's pdf and radiance equal
 * what eval_infinite returns for its direction, the selection frequencies follow the pmf,
 * and eval_infinite's pdf integrates to the infinite lights' share; power-based selection
 * follows the documented formulas; point lights fall off as 1/d², directional lights
 * return their irradiance; bad maps and descriptions give the right codes and name the
 * file. The studio environment is finite, positive and lit as documented.
 *
 * Fixed seeds; MC tolerances are 4 estimated standard errors (of a difference where two
 * estimates are compared); the chi-square statistic becomes a normal score
 * (Wilson-Hilferty) that must stay below 4. Files go to a private folder under
 * $SKIN_TEST_TMP (else /tmp), removed at the end.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "stats.h"
#include "skin/envmap.h"
#include "skin/light.h"
#include "skin/light_set.h"
#include "skin/rng.h"

#define PI_D 3.14159265358979323846

/* ---------------------------------------------------------------- helpers */

static char test_dir[1024];

static void test_dir_make(void)
{
    const char *base = getenv("SKIN_TEST_TMP");
    if (!base || !base[0])
        base = "/tmp";
    snprintf(test_dir, sizeof test_dir, "%s/test_light.%ld", base, (long)getpid());
    mkdir(base, 0755);
    mkdir(test_dir, 0755);
}

static void test_path(const char *name, char *out, size_t size) { snprintf(out, size, "%s/%s", test_dir, name); }

static const char *const test_files[] = {"spot.exr", "nan.exr", "negative.exr", "uv.exr", "grey.exr",
                                         "constant.exr", "studio.exr", "centre.exr"};

static void test_dir_remove(void)
{
    char path[1200];
    for (size_t i = 0; i < sizeof test_files / sizeof test_files[0]; i++) {
        test_path(test_files[i], path, sizeof path);
        remove(path);
    }
    rmdir(test_dir);
}

static skin_vec3_t uniform_sphere(skin_rng_t *rng)
{
    float z = 1.0f - 2.0f * skin_rng_uniform(rng);
    float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    float phi = 2.0f * SKIN_PI * skin_rng_uniform(rng);
    return skin_vec3(r * cosf(phi), r * sinf(phi), z);
}

/* Running mean and standard error. */
typedef struct stat_acc {
    double sum, sum2;
    long n;
} stat_acc_t;

static void stat_add(stat_acc_t *s, double v)
{
    s->sum += v;
    s->sum2 += v * v;
    s->n++;
}
static double stat_mean(const stat_acc_t *s) { return s->sum / (double)s->n; }
static double stat_se(const stat_acc_t *s)
{
    double m = stat_mean(s);
    return sqrt(fmax(0.0, s->sum2 / (double)s->n - m * m) / (double)(s->n - 1));
}

/* A map with structure: a bright Gaussian spot (map direction theta 50°, phi 40°, width
 * 6°) of a reddish colour, a bluish sky gradient above, a black lower-left quadrant and a
 * dim floor elsewhere below. */
static skin_result_t make_spot_image(skin_context_t *ctx, int w, int h, skin_image_t *img)
{
    skin_result_t rc = skin_image_create(ctx, img, w, h, 3, NULL);
    if (rc != SKIN_OK)
        return rc;
    double th0 = 50.0 * PI_D / 180.0, ph0 = 40.0 * PI_D / 180.0, width = 6.0 * PI_D / 180.0;
    double c[3] = {sin(th0) * sin(ph0), cos(th0), -sin(th0) * cos(ph0)};
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double theta = PI_D * (y + 0.5) / h, phi = 2.0 * PI_D * ((x + 0.5) / w - 0.5);
            double d[3] = {sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi)};
            double angle = acos(fmin(1.0, d[0] * c[0] + d[1] * c[1] + d[2] * c[2]));
            double spot = 300.0 * exp(-0.5 * angle * angle / (width * width));
            float *px = skin_image_pixel(img, x, y);
            if (d[1] > 0.0) {
                px[0] = (float)(0.3 + 0.2 * x / w + spot);
                px[1] = (float)(0.4 + 0.5 * spot);
                px[2] = (float)(0.8 + 0.2 * spot);
            } else if (x < w / 2) {
                px[0] = px[1] = px[2] = 0.0f;
            } else {
                px[0] = 0.05f;
                px[1] = 0.04f;
                px[2] = 0.03f;
            }
        }
    return SKIN_OK;
}

static skin_result_t make_constant_image(skin_context_t *ctx, int w, int h, const float rgb[3], skin_image_t *img)
{
    skin_result_t rc = skin_image_create(ctx, img, w, h, 3, NULL);
    if (rc != SKIN_OK)
        return rc;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            memcpy(skin_image_pixel(img, x, y), rgb, 3 * sizeof(float));
    return SKIN_OK;
}

/* Write `img` as a float EXR called `name` in the test folder; its path into `path`. */
static int write_map(skin_context_t *ctx, const skin_image_t *img, const char *name, char *path, size_t size)
{
    test_path(name, path, size);
    return skin_image_write_exr(ctx, img, path, NULL) == SKIN_OK;
}

static skin_light_desc_t desc_make(skin_light_type_t type, double r, double g, double b)
{
    skin_light_desc_t d;
    memset(&d, 0, sizeof d);
    d.type = type;
    d.color[0] = r;
    d.color[1] = g;
    d.color[2] = b;
    d.scale = 1.0;
    return d;
}

static skin_light_desc_t desc_env(const char *path, double scale, double rotation_deg)
{
    skin_light_desc_t d = desc_make(SKIN_LIGHT_ENVIRONMENT, 1.0, 1.0, 1.0);
    d.scale = scale;
    d.rotation_deg = rotation_deg;
    snprintf(d.file, sizeof d.file, "%s", path);
    return d;
}

static double vec_dist(skin_vec3_t a, skin_vec3_t b) { return skin_vec3_length(skin_vec3_sub(a, b)); }

/* ---------------------------------------------------------------- mapping */

static void check_reference(skin_vec3_t d, double u, double v, int u_wraps)
{
    skin_light_uv_t uv = skin_light_equirect_from_dir(d);
    double du = fabs(uv.u - u);
    if (u_wraps)
        du = fmin(du, fabs(fabs(uv.u - u) - 1.0));
    SKIN_CHECK(du <= 1e-6);
    SKIN_CHECK_NEAR(uv.v, v, 1e-6);
    skin_light_uv_t ref = {(float)u, (float)v};
    SKIN_CHECK(vec_dist(skin_light_equirect_to_dir(ref), d) <= 1e-6);
}

static void test_mapping_reference(void)
{
    skin_light_uv_t up = skin_light_equirect_from_dir(skin_vec3(0.0f, 1.0f, 0.0f));
    skin_light_uv_t down = skin_light_equirect_from_dir(skin_vec3(0.0f, -1.0f, 0.0f));
    SKIN_CHECK_NEAR(up.v, 0.0, 1e-7);   /* top row = straight up */
    SKIN_CHECK_NEAR(down.v, 1.0, 1e-7); /* bottom row = straight down */
    check_reference(skin_vec3(0.0f, 0.0f, -1.0f), 0.5, 0.5, 0);  /* the image centre looks along -z */
    check_reference(skin_vec3(1.0f, 0.0f, 0.0f), 0.75, 0.5, 0);  /* +x right of centre */
    check_reference(skin_vec3(-1.0f, 0.0f, 0.0f), 0.25, 0.5, 0); /* -x left of centre */
    check_reference(skin_vec3(0.0f, 0.0f, 1.0f), 1.0, 0.5, 1);   /* +z at the seam */
    check_reference(skin_vec3_normalize(skin_vec3(1.0f, 1.0f, -1.0f)), 0.625, acos(1.0 / sqrt(3.0)) / PI_D, 0);

    /* Rotation about +y: +90° moves the map centre from -z to -x; R(a) R(-a) = 1. */
    skin_vec3_t c = skin_light_rotate_y(skin_vec3(0.0f, 0.0f, -1.0f), 0.0f, 1.0f);
    SKIN_CHECK(vec_dist(c, skin_vec3(-1.0f, 0.0f, 0.0f)) <= 1e-7);
    skin_vec3_t d = skin_vec3_normalize(skin_vec3(0.3f, -0.4f, 0.8f));
    float ca = cosf(0.7f), sa = sinf(0.7f);
    SKIN_CHECK(vec_dist(skin_light_rotate_y(skin_light_rotate_y(d, ca, sa), ca, -sa), d) <= 1e-6);
}

static void test_mapping_round_trip(void)
{
    skin_rng_t rng = skin_rng_make(5u, 0u, 0u);
    double worst_dir = 0.0, worst_uv = 0.0;
    for (int i = 0; i < 200000; i++) {
        skin_vec3_t d = uniform_sphere(&rng);
        double e = vec_dist(skin_light_equirect_to_dir(skin_light_equirect_from_dir(d)), d);
        worst_dir = fmax(worst_dir, e);
        skin_light_uv_t uv = {0.001f + 0.998f * skin_rng_uniform(&rng), 0.001f + 0.998f * skin_rng_uniform(&rng)};
        skin_light_uv_t back = skin_light_equirect_from_dir(skin_light_equirect_to_dir(uv));
        worst_uv = fmax(worst_uv, fmax(fabs(back.u - uv.u), fabs(back.v - uv.v)));
        skin_light_uv_t f = skin_light_equirect_from_dir(d);
        if (!(f.u >= 0.0f && f.u <= 1.0f && f.v >= 0.0f && f.v <= 1.0f))
            worst_uv = 1.0;
    }
    SKIN_NOTE("round trip: worst direction error %.2e, worst (u, v) error %.2e", worst_dir, worst_uv);
    SKIN_CHECK(worst_dir < 2e-5);
    SKIN_CHECK(worst_uv < 1e-5);
}

/* ---------------------------------------------------------------- distribution */

static void test_distribution_normalised(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_envmap_t *env = NULL;
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_spot_image(&ctx, 96, 48, &img) == SKIN_OK))
        return;
    if (SKIN_CHECK(skin_envmap_build(&ctx, &img, "spot", &env) == SKIN_OK)) {
        const skin_light_envmap_t *m = &env->map;
        double sum = 0.0, min_pdf = 1e30;
        int monotone = 1;
        for (int i = 0; i < m->width * m->height; i++) {
            sum += m->pdf_uv[i];
            min_pdf = fmin(min_pdf, m->pdf_uv[i]);
        }
        for (int y = 0; y < m->height; y++) {
            const float *cdf = m->conditional_cdf + (size_t)y * (size_t)(m->width + 1);
            monotone &= cdf[0] == 0.0f && cdf[m->width] == 1.0f;
            for (int x = 0; x < m->width; x++)
                monotone &= cdf[x + 1] >= cdf[x];
            monotone &= m->marginal_cdf[y + 1] >= m->marginal_cdf[y];
        }
        monotone &= m->marginal_cdf[0] == 0.0f && m->marginal_cdf[m->height] == 1.0f;
        SKIN_CHECK_NEAR(sum / (m->width * m->height), 1.0, 1e-5); /* ∫ pdf_uv du dv */
        SKIN_CHECK(monotone);
        SKIN_CHECK(min_pdf > 0.0); /* the floor: the black quadrant keeps a non-zero pdf */

        /* ∫ pdf_dir dω = E[4π pdf_dir(d)] over uniform directions d. */
        skin_rng_t rng = skin_rng_make(7u, 0u, 0u);
        stat_acc_t acc = {0.0, 0.0, 0};
        for (int i = 0; i < 2000000; i++)
            stat_add(&acc, 4.0 * PI_D * skin_light_envmap_pdf_dir(m, uniform_sphere(&rng)));
        SKIN_NOTE("spot map: ∫ pdf dω = %.5f +- %.5f", stat_mean(&acc), stat_se(&acc));
        SKIN_CHECK_NEAR(stat_mean(&acc), 1.0, 4.0 * stat_se(&acc));
        SKIN_CHECK(stat_se(&acc) < 0.01);

        /* radiance_integral = ∫ L dω per channel, against E[4π L(d)] over uniform d. */
        stat_acc_t lum[3];
        memset(lum, 0, sizeof lum);
        for (int i = 0; i < 1000000; i++) {
            skin_rgb_t L = skin_light_envmap_lookup(m, skin_light_equirect_from_dir(uniform_sphere(&rng)));
            for (int k = 0; k < 3; k++)
                stat_add(&lum[k], 4.0 * PI_D * L.v[k]);
        }
        SKIN_NOTE("spot map: ∫ L_R dω = %.4f, MC %.4f +- %.4f", env->radiance_integral[0], stat_mean(&lum[0]),
                  stat_se(&lum[0]));
        for (int k = 0; k < 3; k++)
            SKIN_CHECK_NEAR(env->radiance_integral[k], stat_mean(&lum[k]), 4.0 * stat_se(&lum[k]));
    }
    skin_envmap_destroy(&env);
    SKIN_CHECK(env == NULL);
    skin_envmap_destroy(&env); /* safe twice */
    skin_envmap_destroy(NULL);
    skin_image_destroy(&img);
}

#define GRID_Z 16
#define GRID_PHI 32



/* ∫ pdf_uv over the rectangle [u0, u1] × [v0, v1], exactly (pdf_uv is constant per texel). */
static double integrate_rect(const skin_light_envmap_t *m, double u0, double u1, double v0, double v1)
{
    double total = 0.0;
    for (int y = 0; y < m->height; y++) {
        double a = fmax(v0, (double)y / m->height), b = fmin(v1, (double)(y + 1) / m->height);
        if (b <= a)
            continue;
        for (int x = 0; x < m->width; x++) {
            double c = fmax(u0, (double)x / m->width), d = fmin(u1, (double)(x + 1) / m->width);
            if (d > c)
                total += m->pdf_uv[(size_t)y * (size_t)m->width + (size_t)x] * (b - a) * (d - c);
        }
    }
    return total;
}

static void test_chi_square(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_envmap_t *env = NULL;
    double observed[GRID_Z * GRID_PHI], expected[GRID_Z * GRID_PHI];
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_spot_image(&ctx, 64, 32, &img) == SKIN_OK))
        return;
    if (SKIN_CHECK(skin_envmap_build(&ctx, &img, "spot", &env) == SKIN_OK)) {
        const skin_light_envmap_t *m = &env->map;
        const int n = 2000000;
        skin_rng_t rng = skin_rng_make(9u, 0u, 0u);
        int bad_pdf = 0, bad_length = 0;
        for (int c = 0; c < GRID_Z * GRID_PHI; c++)
            observed[c] = 0.0;
        for (int i = 0; i < n; i++) {
            float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), pdf_uv;
            skin_light_uv_t uv = skin_light_envmap_sample_uv(m, u1, u2, &pdf_uv);
            skin_vec3_t d = skin_light_equirect_to_dir(uv);
            bad_length += fabsf(skin_vec3_length(d) - 1.0f) > 1e-5f;
            bad_pdf += pdf_uv != skin_light_envmap_pdf_uv(m, uv);
            /* Bin by (cos theta, phi) computed independently of the code under test. */
            double phi = atan2((double)d.x, -(double)d.z); /* (-pi, pi], phi = 0 along -z */
            int iz = (int)((d.y + 1.0) * 0.5 * GRID_Z), ip = (int)((phi + PI_D) / (2.0 * PI_D) * GRID_PHI);
            iz = iz < 0 ? 0 : (iz >= GRID_Z ? GRID_Z - 1 : iz);
            ip = ip < 0 ? 0 : (ip >= GRID_PHI ? GRID_PHI - 1 : ip);
            observed[iz * GRID_PHI + ip] += 1.0;
        }
        double total = 0.0;
        for (int iz = 0; iz < GRID_Z; iz++)
            for (int ip = 0; ip < GRID_PHI; ip++) {
                double z0 = -1.0 + 2.0 * iz / GRID_Z, z1 = -1.0 + 2.0 * (iz + 1) / GRID_Z;
                double v0 = acos(z1) / PI_D, v1 = acos(z0) / PI_D; /* v grows as cos theta falls */
                double p = integrate_rect(m, (double)ip / GRID_PHI, (double)(ip + 1) / GRID_PHI, v0, v1);
                expected[iz * GRID_PHI + ip] = n * p;
                total += p;
            }
        int dof, impossible;
        double score = chi2_score(observed, expected, GRID_Z * GRID_PHI, &dof, &impossible);
        SKIN_NOTE("spot map: grid integral of pdf %.6f, chi-square score %.2f sigma (%d dof)", total, score, dof);
        SKIN_CHECK_NEAR(total, 1.0, 1e-5);
        SKIN_CHECK(score < 4.0);
        SKIN_CHECK(impossible == 0);
        SKIN_CHECK(bad_pdf == 0);
        SKIN_CHECK(bad_length == 0);
    }
    skin_envmap_destroy(&env);
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- irradiance */

/* Compare E = ∫ L max(0, n·ω) dω from light sampling with a uniform-sphere estimate using
 * eval_infinite, per channel; when `expected` is given, the light-sampled value must
 * also match it. */
static void check_irradiance(const skin_light_set_t *set, skin_vec3_t n_surf, const double *expected,
                             const char *label, uint64_t seed)
{
    const int count = 1000000;
    stat_acc_t ls_acc[3], un_acc[3];
    memset(ls_acc, 0, sizeof ls_acc);
    memset(un_acc, 0, sizeof un_acc);
    skin_rng_t rng = skin_rng_make(seed, 1u, 0u);
    skin_vec3_t p = skin_vec3(0.1f, 0.2f, -0.3f);
    for (int i = 0; i < count; i++) {
        skin_light_sample_t s;
        float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
        int ok = skin_light_sample(set, p, u1, u2, u3, &s);
        double cos_term = ok ? fmax(0.0, skin_vec3_dot(n_surf, s.wi)) : 0.0;
        skin_vec3_t d = uniform_sphere(&rng);
        skin_rgb_t L = skin_light_eval_infinite(set, d, NULL);
        double cos_u = fmax(0.0, skin_vec3_dot(n_surf, d));
        for (int k = 0; k < 3; k++) {
            stat_add(&ls_acc[k], ok ? s.Li.v[k] * cos_term / s.pdf : 0.0);
            stat_add(&un_acc[k], 4.0 * PI_D * L.v[k] * cos_u);
        }
    }
    for (int k = 0; k < 3; k++) {
        double a = stat_mean(&ls_acc[k]), b = stat_mean(&un_acc[k]);
        double sa = stat_se(&ls_acc[k]), sb = stat_se(&un_acc[k]);
        if (k == 1 && expected)
            SKIN_NOTE("%s, n = (%.2f, %.2f, %.2f), G: light sampling %.5f +- %.5f, uniform %.5f +- %.5f, exact %.5f",
                      label, n_surf.x, n_surf.y, n_surf.z, a, sa, b, sb, expected[k]);
        else if (k == 1)
            SKIN_NOTE("%s, n = (%.2f, %.2f, %.2f), G: light sampling %.5f +- %.5f, uniform %.5f +- %.5f", label,
                      n_surf.x, n_surf.y, n_surf.z, a, sa, b, sb);
        SKIN_CHECK_NEAR(a, b, 4.0 * sqrt(sa * sa + sb * sb));
        SKIN_CHECK(sqrt(sa * sa + sb * sb) < 0.03 * fmax(b, 1e-3)); /* the comparison has teeth */
        if (expected) {
            SKIN_CHECK_NEAR(a, expected[k], 4.0 * sa + 1e-6 * expected[k]);
            SKIN_CHECK(sa < 0.01 * expected[k]);
        }
    }
}

static void test_irradiance_spot(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_light_set_host_t *lights = NULL;
    char path[1200];
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_spot_image(&ctx, 128, 64, &img) == SKIN_OK &&
                    write_map(&ctx, &img, "spot.exr", path, sizeof path)))
        return;
    skin_light_desc_t desc = desc_env(path, 0.5, 30.0);
    if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
        const skin_vec3_t normals[4] = {
            skin_vec3(0.0f, 1.0f, 0.0f), skin_vec3_normalize(skin_vec3(0.2f, 0.7f, -0.6f)),
            skin_vec3(1.0f, 0.0f, 0.0f), skin_vec3_normalize(skin_vec3(-0.3f, -0.8f, 0.5f))};
        for (int i = 0; i < 4; i++)
            check_irradiance(&lights->set, normals[i], NULL, "spot map rotated 30°", 100u + (uint64_t)i);
    }
    skin_light_set_destroy(&lights);
    SKIN_CHECK(lights == NULL);
    skin_image_destroy(&img);
}

static void test_irradiance_constant(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_light_set_host_t *lights = NULL;
    char path[1200];
    const float rgb[3] = {0.7f, 0.5f, 0.3f};
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_constant_image(&ctx, 64, 32, rgb, &img) == SKIN_OK &&
                    write_map(&ctx, &img, "constant.exr", path, sizeof path)))
        return;
    /* Constant map times color (2, 1, 3) × scale 1.5: E = π L. */
    skin_light_desc_t desc = desc_env(path, 1.5, 75.0);
    desc.color[0] = 2.0;
    desc.color[2] = 3.0;
    if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
        double expected[3];
        for (int k = 0; k < 3; k++)
            expected[k] = PI_D * rgb[k] * desc.color[k] * 1.5;
        check_irradiance(&lights->set, skin_vec3_normalize(skin_vec3(0.4f, 0.5f, 0.3f)), expected, "constant map",
                         200u);
        check_irradiance(&lights->set, skin_vec3(0.0f, -1.0f, 0.0f), expected, "constant map", 201u);
    }
    skin_light_set_destroy(&lights);

    /* Background light: E = π L. */
    skin_light_desc_t bg = desc_make(SKIN_LIGHT_BACKGROUND, 0.3, 0.6, 0.9);
    bg.scale = 2.0;
    if (SKIN_CHECK(skin_light_set_build(&ctx, &bg, 1, NULL, &lights) == SKIN_OK)) {
        double expected[3] = {PI_D * 0.6, PI_D * 1.2, PI_D * 1.8};
        check_irradiance(&lights->set, skin_vec3_normalize(skin_vec3(-0.2f, 0.3f, 0.9f)), expected, "background",
                         202u);
    }
    skin_light_set_destroy(&lights);
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- the set */

/* Background + rotated spot map + point + directional, selected by power. */
static void test_sample_matches_eval(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_light_set_host_t *lights = NULL;
    char path[1200];
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_spot_image(&ctx, 64, 32, &img) == SKIN_OK &&
                    write_map(&ctx, &img, "spot.exr", path, sizeof path)))
        return;
    skin_light_desc_t descs[4];
    descs[0] = desc_make(SKIN_LIGHT_BACKGROUND, 0.2, 0.2, 0.3);
    descs[1] = desc_env(path, 0.05, -30.0);
    descs[2] = desc_make(SKIN_LIGHT_POINT, 2.0, 2.0, 2.0);
    descs[2].position[0] = 3.0;
    descs[3] = desc_make(SKIN_LIGHT_DIRECTIONAL, 1.0, 1.0, 1.0);
    descs[3].direction[1] = -1.0;
    skin_light_set_options_t opt = {SKIN_LIGHT_SELECT_POWER, {0.0f, 0.0f, 0.0f}, 1.0f};
    if (SKIN_CHECK(skin_light_set_build(&ctx, descs, 4, &opt, &lights) == SKIN_OK)) {
        const skin_light_set_t *set = &lights->set;
        const int n = 400000;
        long picked[4] = {0, 0, 0, 0};
        int mismatch = 0, bad_delta = 0, failed = 0;
        skin_rng_t rng = skin_rng_make(13u, 0u, 0u);
        skin_vec3_t p = skin_vec3(0.2f, -0.1f, 0.3f);
        for (int i = 0; i < n; i++) {
            skin_light_sample_t s;
            float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
            if (!skin_light_sample(set, p, u1, u2, u3, &s)) {
                failed++;
                continue;
            }
            picked[s.light_index]++;
            if (s.is_delta) {
                bad_delta += s.pdf != set->select_pmf[s.light_index] || s.light_index < 2;
            } else {
                float pdf;
                skin_rgb_t L = skin_light_eval_infinite(set, s.wi, &pdf);
                mismatch += pdf != s.pdf || L.v[0] != s.Li.v[0] || L.v[1] != s.Li.v[1] || L.v[2] != s.Li.v[2];
                mismatch += !isinf(s.distance) || s.light_index > 1;
            }
        }
        SKIN_NOTE("pmf: background %.4f, environment %.4f, point %.4f, directional %.4f", set->select_pmf[0],
                  set->select_pmf[1], set->select_pmf[2], set->select_pmf[3]);
        SKIN_CHECK(mismatch == 0);
        SKIN_CHECK(bad_delta == 0);
        SKIN_CHECK(failed <= 2);
        for (int i = 0; i < 4; i++) {
            double pmf = set->select_pmf[i], se = sqrt(pmf * (1.0 - pmf) / n);
            SKIN_CHECK_NEAR((double)picked[i] / n, pmf, 4.0 * se + 1e-9);
        }

        /* ∫ pdf_eval dω over the sphere = the infinite lights' share of the selection. */
        stat_acc_t acc = {0.0, 0.0, 0};
        for (int i = 0; i < 1000000; i++) {
            float pdf;
            skin_light_eval_infinite(set, uniform_sphere(&rng), &pdf);
            stat_add(&acc, 4.0 * PI_D * pdf);
        }
        double share = set->select_pmf[0] + set->select_pmf[1];
        SKIN_NOTE("∫ eval pdf dω = %.5f +- %.5f, infinite share %.5f", stat_mean(&acc), stat_se(&acc), share);
        SKIN_CHECK_NEAR(stat_mean(&acc), share, 4.0 * stat_se(&acc));
        SKIN_CHECK(stat_se(&acc) < 0.01 * share);
    }
    skin_light_set_destroy(&lights);
    skin_image_destroy(&img);
}

static void test_power_selection(void)
{
    skin_context_t ctx;
    skin_light_set_host_t *lights = NULL;
    memset(&ctx, 0, sizeof ctx);
    skin_light_desc_t descs[4];
    descs[0] = desc_make(SKIN_LIGHT_BACKGROUND, 1.0, 1.0, 1.0);
    descs[1] = desc_make(SKIN_LIGHT_DIRECTIONAL, 2.0, 2.0, 2.0);
    descs[1].direction[2] = 1.0;
    descs[2] = desc_make(SKIN_LIGHT_POINT, 3.0, 3.0, 3.0);
    descs[2].position[0] = 1.0;
    descs[2].position[1] = 5.0; /* 5 from the centre (1, 0, 0) */
    descs[3] = desc_make(SKIN_LIGHT_POINT, 1.0, 1.0, 1.0);
    descs[3].scale = 0.0; /* black: never picked */
    skin_light_set_options_t opt = {SKIN_LIGHT_SELECT_POWER, {1.0f, 0.0f, 0.0f}, 2.0f};
    if (SKIN_CHECK(skin_light_set_build(&ctx, descs, 4, &opt, &lights) == SKIN_OK)) {
        double r = 2.0, power[3];
        power[0] = 4.0 * PI_D * PI_D * r * r;
        power[1] = PI_D * r * r * 2.0;
        power[2] = 3.0 * 2.0 * PI_D * (1.0 - sqrt(1.0 - r * r / 25.0));
        double total = power[0] + power[1] + power[2];
        for (int i = 0; i < 3; i++)
            SKIN_CHECK_REL(lights->set.select_pmf[i], power[i] / total, 1e-5);
        SKIN_CHECK(lights->set.select_pmf[3] == 0.0f);
        int black_picked = 0;
        for (int i = 0; i < 4096; i++) {
            skin_light_sample_t s;
            skin_light_sample(&lights->set, skin_vec3(0.0f, 0.0f, 0.0f), (float)i / 4096.0f, 0.5f, 0.5f, &s);
            black_picked += s.light_index == 3;
        }
        SKIN_CHECK(black_picked == 0);
    }
    skin_light_set_destroy(&lights);

    if (SKIN_CHECK(skin_light_set_build(&ctx, descs, 4, NULL, &lights) == SKIN_OK)) /* uniform */
        for (int i = 0; i < 4; i++)
            SKIN_CHECK(lights->set.select_pmf[i] == 0.25f);
    skin_light_set_destroy(&lights);

    /* An empty set: no samples, black escapes. */
    if (SKIN_CHECK(skin_light_set_build(&ctx, NULL, 0, NULL, &lights) == SKIN_OK)) {
        skin_light_sample_t s;
        float pdf = -1.0f;
        SKIN_CHECK(skin_light_sample(&lights->set, skin_vec3(0.0f, 0.0f, 0.0f), 0.3f, 0.3f, 0.3f, &s) == 0);
        SKIN_CHECK(s.pdf == 0.0f);
        skin_rgb_t L = skin_light_eval_infinite(&lights->set, skin_vec3(0.0f, 1.0f, 0.0f), &pdf);
        SKIN_CHECK(L.v[0] == 0.0f && L.v[1] == 0.0f && L.v[2] == 0.0f && pdf == 0.0f);
    }
    skin_light_set_destroy(&lights);
}

static void test_point_light(void)
{
    skin_context_t ctx;
    skin_light_set_host_t *lights = NULL;
    memset(&ctx, 0, sizeof ctx);
    skin_light_desc_t desc = desc_make(SKIN_LIGHT_POINT, 4.0, 8.0, 12.0);
    desc.scale = 0.5;
    desc.position[0] = 1.0;
    desc.position[1] = 2.0;
    desc.position[2] = 3.0;
    if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
        const float dist[5] = {0.25f, 0.5f, 1.0f, 2.0f, 8.0f};
        skin_vec3_t dir = skin_vec3_normalize(skin_vec3(0.3f, -0.6f, 0.2f));
        for (int i = 0; i < 5; i++) {
            skin_vec3_t p = skin_vec3_madd(skin_vec3(1.0f, 2.0f, 3.0f), dir, -dist[i]);
            skin_light_sample_t s;
            SKIN_CHECK(skin_light_sample(&lights->set, p, 0.5f, 0.1f, 0.9f, &s) == 1);
            SKIN_CHECK(s.is_delta == 1 && s.pdf == 1.0f && s.light_index == 0);
            SKIN_CHECK_REL(s.distance, dist[i], 1e-5);
            SKIN_CHECK(vec_dist(s.wi, dir) < 1e-5);
            for (int k = 0; k < 3; k++) /* inverse square: Li d² = I */
                SKIN_CHECK_REL(s.Li.v[k] * dist[i] * dist[i], 0.5 * desc.color[k], 1e-5);
        }
        float pdf = -1.0f;
        skin_rgb_t L = skin_light_eval_infinite(&lights->set, dir, &pdf);
        SKIN_CHECK(L.v[1] == 0.0f && pdf == 0.0f); /* a point light is never hit by escaping rays */
    }
    skin_light_set_destroy(&lights);
}

static void test_directional_light(void)
{
    skin_context_t ctx;
    skin_light_set_host_t *lights = NULL;
    memset(&ctx, 0, sizeof ctx);
    skin_light_desc_t desc = desc_make(SKIN_LIGHT_DIRECTIONAL, 1.0, 2.0, 3.0);
    desc.scale = 2.0;
    desc.direction[0] = 0.0;
    desc.direction[1] = -2.0; /* travels down, not normalised */
    desc.direction[2] = 0.0;
    if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
        skin_light_sample_t s;
        SKIN_CHECK(skin_light_sample(&lights->set, skin_vec3(5.0f, -3.0f, 1.0f), 0.7f, 0.2f, 0.4f, &s) == 1);
        SKIN_CHECK(s.is_delta == 1 && s.pdf == 1.0f && isinf(s.distance));
        SKIN_CHECK(vec_dist(s.wi, skin_vec3(0.0f, 1.0f, 0.0f)) < 1e-7);
        SKIN_CHECK(s.Li.v[0] == 2.0f && s.Li.v[1] == 4.0f && s.Li.v[2] == 6.0f);
    }
    skin_light_set_destroy(&lights);
}

/* A map bright only in the texel at the image centre, rotated 90°, is bright from -x. */
static void test_rotation(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_light_set_host_t *lights = NULL;
    char path[1200];
    const float dim[3] = {0.01f, 0.01f, 0.01f};
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(make_constant_image(&ctx, 64, 32, dim, &img) == SKIN_OK))
        return;
    float *centre = skin_image_pixel(&img, 32, 16); /* u in [0.5, 0.516), v in [0.5, 0.531) */
    centre[0] = 100.0f;
    centre[1] = 50.0f;
    centre[2] = 25.0f;
    skin_light_desc_t desc = desc_env("", 1.0, 90.0);
    if (SKIN_CHECK(write_map(&ctx, &img, "centre.exr", path, sizeof path))) {
        snprintf(desc.file, sizeof desc.file, "%s", path);
        if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
            skin_light_uv_t uv = {0.5f + 0.5f / 64.0f, 0.5f + 0.5f / 32.0f};
            skin_vec3_t d_map = skin_light_equirect_to_dir(uv);
            skin_vec3_t world = skin_light_rotate_y(d_map, 0.0f, 1.0f); /* near -x */
            skin_rgb_t L = skin_light_eval_infinite(&lights->set, world, NULL);
            SKIN_CHECK(world.x < -0.99f);
            SKIN_CHECK(L.v[0] == 100.0f && L.v[1] == 50.0f && L.v[2] == 25.0f);
            L = skin_light_eval_infinite(&lights->set, d_map, NULL); /* unrotated: dim */
            SKIN_CHECK(L.v[0] == 0.01f);
            /* Samples concentrate there: most samples lie within 10° of -x. */
            skin_rng_t rng = skin_rng_make(17u, 0u, 0u);
            int near = 0;
            for (int i = 0; i < 10000; i++) {
                skin_light_sample_t s;
                float u1 = skin_rng_uniform(&rng), u2 = skin_rng_uniform(&rng), u3 = skin_rng_uniform(&rng);
                if (skin_light_sample(&lights->set, skin_vec3(0.0f, 0.0f, 0.0f), u1, u2, u3, &s))
                    near += s.wi.x < -0.985f;
            }
            SKIN_NOTE("rotated centre texel: %d of 10000 samples within 10 degrees of -x", near);
            SKIN_CHECK(near > 5000);
        }
    }
    skin_light_set_destroy(&lights);
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- errors */

static void check_error(skin_context_t *ctx, const skin_light_desc_t *desc, skin_result_t code, const char *a,
                        const char *b)
{
    skin_light_set_host_t *lights = NULL;
    skin_result_t rc = skin_light_set_build(ctx, desc, 1, NULL, &lights);
    SKIN_CHECK(rc == code);
    SKIN_CHECK(lights == NULL);
    SKIN_CHECK(strstr(ctx->message, a) != NULL);
    if (b)
        SKIN_CHECK(strstr(ctx->message, b) != NULL);
    SKIN_NOTE("%s", ctx->message);
    skin_light_set_destroy(&lights);
}

static void test_bad_maps(void)
{
    skin_context_t ctx;
    skin_image_t img;
    char path[1200];
    const float one[3] = {1.0f, 1.0f, 1.0f};
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);

    test_path("missing.exr", path, sizeof path);
    skin_light_desc_t desc = desc_env(path, 1.0, 0.0);
    check_error(&ctx, &desc, SKIN_ERR_NOT_FOUND, path, NULL);

    if (SKIN_CHECK(make_constant_image(&ctx, 8, 4, one, &img) == SKIN_OK)) {
        skin_image_pixel(&img, 3, 2)[1] = NAN;
        skin_image_pixel(&img, 5, 3)[0] = -1.0f; /* later: the first bad texel is named */
        if (SKIN_CHECK(write_map(&ctx, &img, "nan.exr", path, sizeof path))) {
            desc = desc_env(path, 1.0, 0.0);
            check_error(&ctx, &desc, SKIN_ERR_BAD_INPUT, path, "texel (3, 2) channel G is NaN");
        }
        skin_image_pixel(&img, 3, 2)[1] = 1.0f;
        if (SKIN_CHECK(write_map(&ctx, &img, "negative.exr", path, sizeof path))) {
            desc = desc_env(path, 1.0, 0.0);
            check_error(&ctx, &desc, SKIN_ERR_BAD_INPUT, path, "texel (5, 3) channel R is negative");
        }
        /* The same check on an in-memory image names the label. */
        skin_envmap_t *env = NULL;
        SKIN_CHECK(skin_envmap_build(&ctx, &img, "studio (generated)", &env) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(env == NULL && strstr(ctx.message, "studio (generated): texel (5, 3)") == ctx.message);
        skin_image_pixel(&img, 5, 3)[0] = INFINITY;
        SKIN_CHECK(skin_envmap_build(&ctx, &img, "inf", &env) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(strstr(ctx.message, "infinite") != NULL);
    }
    skin_image_destroy(&img);

    /* Channels: U, V is unusable; Y alone is grey. */
    const char *uv_names[2] = {"U", "V"};
    if (SKIN_CHECK(skin_image_create(&ctx, &img, 4, 2, 2, uv_names) == SKIN_OK) &&
        SKIN_CHECK(write_map(&ctx, &img, "uv.exr", path, sizeof path))) {
        desc = desc_env(path, 1.0, 0.0);
        check_error(&ctx, &desc, SKIN_ERR_BAD_INPUT, path, "R, G, B or Y (has: U, V)");
    }
    skin_image_destroy(&img);
    if (SKIN_CHECK(skin_image_create(&ctx, &img, 4, 2, 1, NULL) == SKIN_OK)) {
        skin_light_set_host_t *lights = NULL;
        for (int i = 0; i < 8; i++)
            img.pixels[i] = 0.25f * (float)i;
        if (SKIN_CHECK(write_map(&ctx, &img, "grey.exr", path, sizeof path))) {
            desc = desc_env(path, 1.0, 0.0);
            if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK)) {
                skin_light_uv_t uv = {0.9f, 0.9f}; /* texel (3, 1): value 1.75 */
                skin_rgb_t L = skin_light_eval_infinite(&lights->set, skin_light_equirect_to_dir(uv), NULL);
                SKIN_CHECK(L.v[0] == 1.75f && L.v[1] == 1.75f && L.v[2] == 1.75f);
            }
        }
        skin_light_set_destroy(&lights);
    }
    skin_image_destroy(&img);

    /* Descriptions. */
    skin_light_desc_t bad = desc_make(SKIN_LIGHT_BACKGROUND, 1.0, -0.5, 1.0);
    check_error(&ctx, &bad, SKIN_ERR_BAD_VALUE, "lights[0].color", NULL);
    bad = desc_make(SKIN_LIGHT_DIRECTIONAL, 1.0, 1.0, 1.0);
    check_error(&ctx, &bad, SKIN_ERR_BAD_VALUE, "lights[0].direction", NULL);
    bad = desc_make(SKIN_LIGHT_POINT, 1.0, 1.0, 1.0);
    bad.position[1] = NAN;
    check_error(&ctx, &bad, SKIN_ERR_BAD_VALUE, "lights[0].position", NULL);
    bad = desc_make(SKIN_LIGHT_BACKGROUND, 1.0, 1.0, 1.0);
    bad.scale = INFINITY;
    check_error(&ctx, &bad, SKIN_ERR_BAD_VALUE, "lights[0].scale", NULL);
    skin_light_set_host_t *lights = NULL;
    skin_light_set_options_t opt = {SKIN_LIGHT_SELECT_POWER, {0.0f, 0.0f, 0.0f}, 0.0f};
    SKIN_CHECK(skin_light_set_build(&ctx, &bad, 1, &opt, &lights) == SKIN_ERR_BAD_VALUE && lights == NULL);
}

/* ---------------------------------------------------------------- studio */

static float studio_luminance(const skin_light_envmap_t *m, double el_deg, double az_deg)
{
    double el = el_deg * PI_D / 180.0, az = az_deg * PI_D / 180.0;
    skin_vec3_t d = skin_vec3((float)(cos(el) * sin(az)), (float)sin(el), (float)(cos(el) * cos(az)));
    return skin_light_luminance(skin_light_envmap_lookup(m, skin_light_equirect_from_dir(d)));
}

static void test_studio(void)
{
    skin_context_t ctx;
    skin_image_t img;
    skin_envmap_t *env = NULL;
    skin_light_set_host_t *lights = NULL;
    char path[1200];
    memset(&ctx, 0, sizeof ctx);
    memset(&img, 0, sizeof img);
    if (!SKIN_CHECK(skin_envmap_make_studio(&ctx, 256, 128, &img) == SKIN_OK))
        return;
    SKIN_CHECK(img.channels == 3 && skin_image_find_channel(&img, "G") == 1);
    SKIN_CHECK(skin_image_count_nonfinite(&img, NULL) == 0);
    if (SKIN_CHECK(skin_envmap_build(&ctx, &img, "studio", &env) == SKIN_OK)) {
        const skin_light_envmap_t *m = &env->map;
        float key = studio_luminance(m, 35.0, -40.0), fill = studio_luminance(m, 10.0, 55.0);
        float rim = studio_luminance(m, 25.0, 180.0), zenith = studio_luminance(m, 89.0, 0.0);
        float ground = studio_luminance(m, -45.0, 0.0);
        SKIN_NOTE("studio luminance: key %.3f, rim %.3f, fill %.3f, zenith %.3f, ground %.3f", key, rim, fill,
                  zenith, ground);
        SKIN_CHECK(key > rim && rim > fill && fill > zenith && zenith > ground && ground > 0.0f);
        skin_rgb_t warm = skin_light_envmap_lookup(m, skin_light_equirect_from_dir(skin_vec3_normalize(
                                                          skin_vec3(-0.527f, 0.574f, 0.628f))));
        SKIN_CHECK(warm.v[0] > warm.v[2]); /* the key is warm */
    }
    skin_envmap_destroy(&env);
    /* Through a file, as the demo uses it: light sampling agrees with the uniform estimate. */
    if (SKIN_CHECK(write_map(&ctx, &img, "studio.exr", path, sizeof path))) {
        skin_light_desc_t desc = desc_env(path, 1.0, 0.0);
        if (SKIN_CHECK(skin_light_set_build(&ctx, &desc, 1, NULL, &lights) == SKIN_OK))
            check_irradiance(&lights->set, skin_vec3(0.0f, 1.0f, 0.0f), NULL, "studio", 300u);
    }
    skin_light_set_destroy(&lights);
    skin_image_destroy(&img);
    SKIN_CHECK(skin_envmap_make_studio(&ctx, 0, 10, &img) == SKIN_ERR_BAD_VALUE);
}

int main(void)
{
    test_dir_make();
    SKIN_RUN(test_mapping_reference);
    SKIN_RUN(test_mapping_round_trip);
    SKIN_RUN(test_distribution_normalised);
    SKIN_RUN(test_chi_square);
    SKIN_RUN(test_irradiance_spot);
    SKIN_RUN(test_irradiance_constant);
    SKIN_RUN(test_sample_matches_eval);
    SKIN_RUN(test_power_selection);
    SKIN_RUN(test_point_light);
    SKIN_RUN(test_directional_light);
    SKIN_RUN(test_rotation);
    SKIN_RUN(test_bad_maps);
    SKIN_RUN(test_studio);
    test_dir_remove();
    return skin_test_finish();
}
