/*
 * test_uv_ink.c — tattoo ink in uv mode (issue 7 item 4; skin/uv.h's ink paragraph).
 *
 * One UV sphere of radius 1 scene unit = 40 mm (48 bands, as test_voxel_ink_render) with a
 * 256 × 128 coefficient texture of constant melanin 0.02, blend 0.6, hemoglobin 0.01 and a
 * square of ink (±35° in longitude and latitude about u = 0.375; μa 1.5, 4, 6 mm⁻¹ in R, G,
 * B), epidermis t = 0.1 mm, dermis band D = 2 mm.
 *
 *   - lookups at points of known depth (under a triangle's centroid, along its face normal,
 *     so the perpendicular depth is exact): in the band [a, b] = [0.3, 0.9] mm under the
 *     square the dermis σa gains exactly μa_ink × unit_mm over the same texture without ink;
 *     above a, below b, in the epidermis and off the square it gains nothing; the lookup's
 *     depth is t + z. At random points with hashed directions: σt within the layer bounds,
 *     no ink deeper than b or in the epidermis or far off the square, and most points inside
 *     the band under the square inked; a lookup across the sphere's wrapping UV cut
 *     interpolates values, not UVs (uv.h step 4);
 *   - bad ink input refused with one message naming the file (band deeper than D, a > b,
 *     a < 0, two of three channels, negative μa); absent band attributes give edit.h's
 *     defaults; a thickness channel next to ink gives the note about the constant t;
 *   - renders (band 0.12 .. 0.9 mm as test_voxel_ink_render): uv with ink vs uv without
 *     (independent seeds, so the film variances add): every 8 × 8 block over the square
 *     darker beyond 4σ in red and green, blue not brighter, blocks far from it within 4σ;
 *     uv vs voxel with the same inked texture: the mean over the square within 4σ plus
 *     UV_VOXEL_INK_TOLERANCE (see there).
 *
 * SKIN_UV_INK_TEST_SPP overrides the renders' spp (the ASan build uses fewer).
 */
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/camera.h"
#include "skin/image.h"
#include "skin/render.h"
#include "skin/rng.h"
#include "skin/uv_volume.h"
#include "skin/voxelize.h"

#define BANDS 48
#define PI_D 3.14159265358979323846
#define UNIT_MM 40.0
#define THICKNESS_MM 0.1
#define RES 64
#define BLOCK 8

static const skin_fixture_uv_square_t INK = {{0.2778, 0.4722}, {0.3056, 0.6944}}; /* ±35° about u = 0.375 */
static const double INK_MUA[3] = {1.5, 4.0, 6.0};
static const double FAR_U = 0.0318, FAR_V = 0.0637; /* "far" in the renders: 8 mm outside the square */
static const float CAMERA_FROM[3] = {0.4357787f, 0.0f, 4.9809735f}; /* distance 5 toward u = 0.486, v = 0.5 */
#define CAMERA_FOV 24.5f

static int write_sphere_obj(const char *path)
{
    return skin_fixture_sphere_obj_write(path, BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA);
}

/*
 * The texture: constant fractions; `ink` 0: no ink channels, 1: the square with the band
 * attributes [a, b] (a < 0: none written), 2: only ink_r and ink_g. `thickness` adds a
 * thickness channel (0.1 mm). `negative` puts one negative ink value in.
 */
typedef struct texture_spec {
    int ink;
    double a, b;
    int thickness;
    int negative;
} texture_spec_t;

static int make_texture(const texture_spec_t *spec, skin_image_t *img)
{
    skin_context_t ctx = {0};
    const char *names[7] = {"melanin", "blend", "hemoglobin", "ink_r", "ink_g", "ink_b", "thickness"};
    int inks = spec->ink == 0 ? 0 : spec->ink == 2 ? 2 : 3;
    int channels = 3 + inks + (spec->thickness ? 1 : 0);
    const char *chosen[7] = {names[0], names[1], names[2], NULL, NULL, NULL, NULL};
    for (int k = 0; k < inks; ++k)
        chosen[3 + k] = names[3 + k];
    if (spec->thickness)
        chosen[3 + inks] = names[6];
    int w = 256, h = 128;
    if (skin_image_create(&ctx, img, w, h, channels, chosen) != SKIN_OK)
        return 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float *p = skin_image_pixel(img, x, y);
            p[0] = 0.02f, p[1] = 0.6f, p[2] = 0.01f;
            int inside = skin_fixture_uv_square_contains(&INK, (x + 0.5) / w, 1.0 - (y + 0.5) / h);
            for (int k = 0; k < inks; ++k)
                p[3 + k] = inside ? (float)INK_MUA[k] : 0.0f;
            if (spec->thickness)
                p[3 + inks] = (float)THICKNESS_MM;
        }
    if (spec->negative && inks > 0)
        skin_image_pixel(img, 7, 3)[4] = -0.5f;
    if (inks > 0 && spec->a >= -1.0 &&
        (skin_image_set_double(&ctx, img, "ink_depth_min_mm", spec->a) != SKIN_OK ||
         skin_image_set_double(&ctx, img, "ink_depth_max_mm", spec->b) != SKIN_OK))
        return 0;
    return 1;
}

/* ---------------------------------------------------------------- lookups */

typedef struct sphere_fixture {
    RTCDevice device;
    skin_mesh_t outer, inner;
    skin_image_t plain_tex, ink_tex;
    skin_uv_volume_t *plain, *ink;
} sphere_fixture_t;

static int fixture_make(sphere_fixture_t *f, double a, double b)
{
    memset(f, 0, sizeof *f);
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    char obj[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "uv_ink_sphere.obj");
    f->device = rtcNewDevice(NULL);
    texture_spec_t plain = {0, 0, 0, 0, 0}, inked = {1, a, b, 0, 0};
    skin_uv_params_t p = skin_uv_params_default();
    p.unit_mm = UNIT_MM;
    p.dermis_depth_mm = 2.0;
    if (!SKIN_CHECK(f->device) || !SKIN_CHECK(write_sphere_obj(obj)) ||
        !SKIN_CHECK(skin_mesh_load(&ctx, obj, SKIN_MESH_DEFAULT, &f->outer, NULL) == SKIN_OK) ||
        !SKIN_CHECK(skin_mesh_offset(&ctx, &f->outer, (float)(THICKNESS_MM / UNIT_MM), &f->inner, NULL) == SKIN_OK) ||
        !SKIN_CHECK(make_texture(&plain, &f->plain_tex) && make_texture(&inked, &f->ink_tex)) ||
        !SKIN_CHECK(skin_uv_volume_create(&ctx, f->device, "plain.exr", &f->outer, &f->inner, &f->plain_tex, &p,
                                          &f->plain) == SKIN_OK) ||
        !SKIN_CHECK(skin_uv_volume_create(&ctx, f->device, "ink.exr", &f->outer, &f->inner, &f->ink_tex, &p,
                                          &f->ink) == SKIN_OK)) {
        SKIN_NOTE("%s", ctx.message);
        return 0;
    }
    return 1;
}

/* The lookup tests share one fixture (band 0.3 .. 0.9 mm), made once by main. */
static sphere_fixture_t shared_fixture;
static int shared_fixture_ok;

static void make_shared_fixture(void)
{
    shared_fixture_ok = fixture_make(&shared_fixture, 0.3, 0.9);
}

static void fixture_destroy(sphere_fixture_t *f)
{
    skin_uv_volume_destroy(&f->plain);
    skin_uv_volume_destroy(&f->ink);
    skin_mesh_destroy(&f->outer);
    skin_mesh_destroy(&f->inner);
    skin_image_destroy(&f->plain_tex);
    skin_image_destroy(&f->ink_tex);
    if (f->device)
        rtcReleaseDevice(f->device);
}

/* Outer triangle t's centroid, outward face normal and centroid UV. */
static void triangle_frame(const skin_mesh_t *m, uint32_t t, skin_vec3_t *centroid, skin_vec3_t *normal, double *u,
                           double *v)
{
    skin_vec3_t p0 = m->positions[m->triangles[3 * t]], p1 = m->positions[m->triangles[3 * t + 1]],
                p2 = m->positions[m->triangles[3 * t + 2]];
    *centroid = skin_vec3_scale(skin_vec3_add(skin_vec3_add(p0, p1), p2), 1.0f / 3.0f);
    *normal = skin_vec3_normalize(skin_vec3_cross(skin_vec3_sub(p1, p0), skin_vec3_sub(p2, p0)));
    *u = (m->uvs[3 * t].u + m->uvs[3 * t + 1].u + m->uvs[3 * t + 2].u) / 3.0;
    *v = (m->uvs[3 * t].v + m->uvs[3 * t + 1].v + m->uvs[3 * t + 2].v) / 3.0;
}

/* The lookup at depth d_mm below triangle t's centroid along its normal: σa of both volumes. */
static void lookup_pair(const sphere_fixture_t *f, uint32_t t, double d_mm, skin_uv_locate_t *at_ink,
                        skin_rgb_t *sa_ink, skin_rgb_t *sa_plain)
{
    skin_vec3_t c, n;
    double u, v;
    triangle_frame(&f->outer, t, &c, &n, &u, &v);
    int layer = d_mm < THICKNESS_MM ? SKIN_UV_EPIDERMIS : SKIN_UV_DERMIS;
    skin_vec3_t p = skin_vec3_madd(c, n, (float)(-d_mm / UNIT_MM));
    skin_uv_locate_t at_plain;
    skin_rgb_t ss;
    skin_uv_locate(f->ink, layer, p, n, at_ink);
    skin_uv_mix(f->ink, layer, at_ink, sa_ink, &ss);
    skin_uv_locate(f->plain, layer, p, n, &at_plain);
    skin_uv_mix(f->plain, layer, &at_plain, sa_plain, &ss);
}

static void test_ink_at_known_depths(void)
{
    if (!SKIN_CHECK(shared_fixture_ok))
        return;
    const sphere_fixture_t *f = &shared_fixture;
    SKIN_CHECK_NEAR(f->ink->ink.depth_min * UNIT_MM, 0.3, 1e-6);
    SKIN_CHECK_NEAR(f->ink->ink.depth_max * UNIT_MM, 0.9, 1e-6);
    SKIN_CHECK_NEAR(f->ink->thickness * UNIT_MM, THICKNESS_MM, 1e-5); /* measured from the meshes */
    /* Depths (mm) and whether ink applies: epidermis, above a, in [a, b], below b, below D. */
    static const double depth[] = {0.05, 0.2, 0.31, 0.5, 0.75, 0.89, 0.95, 1.5, 2.5};
    static const int inked[] = {0, 0, 1, 1, 1, 1, 0, 0, 0};
    int under = 0, off = 0, bad_under = 0, bad_off = 0, bad_depth = 0, bad_plain = 0;
    double worst_rel = 0.0;
    for (uint32_t t = 0; t < f->outer.triangle_count; t += 7) {
        skin_vec3_t c, n;
        double u, v;
        triangle_frame(&f->outer, t, &c, &n, &u, &v);
        int square = u > INK.u[0] + 0.02 && u < INK.u[1] - 0.02 && v > INK.v[0] + 0.03 && v < INK.v[1] - 0.03;
        int far = skin_fixture_uv_square_beyond(&INK, u, v, 0.02, 0.03) && v > 0.2 && v < 0.8;
        if (!square && !far)
            continue;
        under += square, off += far;
        for (size_t k = 0; k < sizeof depth / sizeof depth[0]; ++k) {
            skin_uv_locate_t at;
            skin_rgb_t sa_ink, sa_plain;
            lookup_pair(f, t, depth[k], &at, &sa_ink, &sa_plain);
            if (depth[k] >= THICKNESS_MM && depth[k] < 2.0 &&
                !(at.hits == 1 && fabs(at.depth * UNIT_MM - depth[k]) < 1e-3))
                bad_depth++;
            for (int ch = 0; ch < 3; ++ch) {
                double added = (double)sa_ink.v[ch] - sa_plain.v[ch];
                double expect = square && inked[k] ? INK_MUA[ch] * UNIT_MM : 0.0;
                if (expect > 0.0) {
                    double rel = fabs(added - expect) / expect;
                    worst_rel = fmax(worst_rel, rel);
                    bad_under += rel > 1e-5 || fabs(at.ink.v[ch] - expect) > 1e-5 * expect;
                } else {
                    int *bad = square ? &bad_under : &bad_off;
                    *bad += added != 0.0 || at.ink.v[ch] != 0.0f;
                }
                bad_plain += fabs(added - at.ink.v[ch]) > 1e-6 * sa_ink.v[ch];
            }
        }
    }
    SKIN_NOTE("known depths: %d triangles under the square, %d off it, %zu depths each; worst relative error of the "
              "added ink %.2g; %d wrong depths",
              under, off, sizeof depth / sizeof depth[0], worst_rel, bad_depth);
    SKIN_CHECK(under >= 20 && off >= 100);
    SKIN_CHECK(bad_under == 0);
    SKIN_CHECK(bad_off == 0);
    SKIN_CHECK(bad_depth == 0);
    SKIN_CHECK(bad_plain == 0); /* ink is the only difference */
}

/* Random points, hashed directions: bounds hold, no ink where there must be none. */
static void test_ink_random_points(void)
{
    if (!SKIN_CHECK(shared_fixture_ok))
        return;
    const sphere_fixture_t *f = &shared_fixture;
    skin_rng_t rng = skin_rng_make(7, 0, 0);
    int out_of_bounds = 0, ink_epidermis = 0, ink_deep = 0, ink_far = 0, band = 0, band_inked = 0, points = 0;
    for (int i = 0; i < 6000; ++i) {
        /* 5000 points: a direction uniform on the sphere, a depth 0 .. 3 mm (epidermis t, then
         * dermis); 1000 more inside the band well inside the square. */
        double theta, phi, depth_mm;
        if (i < 5000) {
            theta = acos(1.0 - 2.0 * skin_rng_uniform_double(&rng));
            phi = 2.0 * PI_D * skin_rng_uniform_double(&rng);
            depth_mm = 3.0 * skin_rng_uniform_double(&rng);
        } else {
            double su = INK.u[0] + 0.04 + (INK.u[1] - INK.u[0] - 0.08) * skin_rng_uniform_double(&rng);
            double sv = INK.v[0] + 0.08 + (INK.v[1] - INK.v[0] - 0.16) * skin_rng_uniform_double(&rng);
            theta = PI_D * (1.0 - sv);
            phi = 2.0 * PI_D * su;
            depth_mm = 0.4 + 0.4 * skin_rng_uniform_double(&rng);
        }
        double r = 1.0 - depth_mm / UNIT_MM; /* the mesh's parametrisation: u = phi / 2 pi, v = 1 - theta / pi */
        skin_vec3_t p = skin_vec3((float)(r * sin(theta) * sin(phi)), (float)(r * cos(theta)),
                                  (float)(-r * sin(theta) * cos(phi)));
        double u, v;
        skin_fixture_sphere_uv(p, &u, &v);
        /* Within 0.05 mm of the inner surface (its triangles sag 0.04 mm) the layer is ambiguous. */
        if (fabs(depth_mm - THICKNESS_MM) < 0.05)
            continue;
        int layer = depth_mm < THICKNESS_MM ? SKIN_UV_EPIDERMIS : SKIN_UV_DERMIS;
        points++;
        skin_rgb_t sa, ss;
        skin_uv_locate_t at;
        skin_uv_locate(f->ink, layer, p, skin_uv_direction(p, layer), &at);
        skin_uv_mix(f->ink, layer, &at, &sa, &ss);
        skin_rgb_t sa2, ss2;
        skin_uv_coefficients(f->ink, layer, p, &sa2, &ss2); /* the medium's entry point: the same */
        const skin_uv_bounds_t *bd = &f->ink->bounds[layer];
        double ink = at.ink.v[0] + at.ink.v[1] + at.ink.v[2];
        for (int c = 0; c < 3; ++c) {
            float st = sa.v[c] + ss.v[c];
            out_of_bounds += !(st <= bd->sigma_maj.v[c] && st >= bd->sigma_min.v[c]);
            out_of_bounds += sa.v[c] != sa2.v[c] || ss.v[c] != ss2.v[c];
        }
        if (layer == SKIN_UV_EPIDERMIS) {
            ink_epidermis += ink != 0.0;
            continue;
        }
        /* Deeper than b (plus the triangles' 0.04 mm sag): convex skin only reads deeper. */
        ink_deep += depth_mm > 0.9 + 0.05 && ink != 0.0;
        /* Far off the square: grazing rays reach sqrt(2 R b) = 8.5 mm sideways within the band. */
        ink_far += skin_fixture_uv_square_beyond(&INK, u, v, 0.06, 0.1) && ink != 0.0;
        if (depth_mm > 0.4 && depth_mm < 0.8 && skin_fixture_uv_square_contains(&INK, u, v) &&
            !skin_fixture_uv_square_beyond(&INK, u, v, -0.04, -0.08)) { /* well inside both */
            band++;
            band_inked += ink > 0.0;
        }
    }
    SKIN_NOTE("random points: %d looked up; under the square inside the band %d of %d inked (%.1f %%); ink in the "
              "epidermis %d, below b %d, far off the square %d",
              points, band_inked, band, band ? 100.0 * band_inked / band : 0.0, ink_epidermis, ink_deep, ink_far);
    SKIN_CHECK(out_of_bounds == 0);
    SKIN_CHECK(ink_epidermis == 0 && ink_deep == 0 && ink_far == 0);
    SKIN_CHECK(band >= 1000);
    SKIN_CHECK(band_inked >= 0.8 * band); /* the curvature's spread of read depths loses a few */
    /* The dermis majorant carries the ink: above the plain volume's by the largest μa. */
    for (int c = 0; c < 3; ++c)
        SKIN_CHECK_REL(f->ink->bounds[SKIN_UV_DERMIS].sigma_maj.v[c] - f->plain->bounds[SKIN_UV_DERMIS].sigma_maj.v[c],
                       INK_MUA[c] * UNIT_MM, 1e-4);
}

/*
 * The sphere's one big chart wraps round: its cut at u = 0 | 1 joins two sides of one
 * connected triangle set. A dermis lookup 0.5 mm deep at u = 0.99 along the equator's
 * tangent meets the inner sphere on both sides of the cut (A near u 0.015, B near 0.965,
 * both within D), so one chart does not make the UV lerp meaningful (it read u 0.49); the
 * stretch test sends it to the value lerp. The same lookup at u = 0.5 lerps UVs.
 */
static void test_chart_wrap(void)
{
    if (!SKIN_CHECK(shared_fixture_ok))
        return;
    const sphere_fixture_t *f = &shared_fixture;
    static const double at_u[2] = {0.99, 0.5};
    for (int k = 0; k < 2; ++k) {
        double ph = 2.0 * PI_D * at_u[k], r = 1.0 - 0.6 / UNIT_MM;
        skin_vec3_t p = skin_vec3((float)(r * sin(ph)), 0.0f, (float)(-r * cos(ph)));
        skin_vec3_t east = skin_vec3((float)cos(ph), 0.0f, (float)sin(ph));
        skin_uv_locate_t at;
        skin_uv_locate(f->ink, SKIN_UV_DERMIS, p, east, &at);
        SKIN_NOTE("u %.2f: hits %d, A u %.4f, B u %.4f, same chart %d, u read %.4f", at_u[k], at.hits, at.uv_a.u,
                  at.uv_b.u, at.same_chart, at.uv.u);
        SKIN_CHECK(at.hits == 3);
        SKIN_CHECK(at.same_chart == (k == 1));
        if (k == 1)
            SKIN_CHECK_NEAR(at.uv.u, 0.5, 2e-3);
    }
}

/* ---------------------------------------------------------------- bad input */

/* Build a volume from spec; returns the result, the message in msg, stderr (notes) in err. */
static skin_result_t try_build(const sphere_fixture_t *f, const texture_spec_t *spec, double thickness_mm,
                               skin_uv_volume_t **out, char *msg, size_t msg_size, char *err, size_t err_size)
{
    skin_context_t ctx = {0};
    skin_image_t img = {0};
    *out = NULL;
    if (!make_texture(spec, &img))
        return SKIN_ERR_RUNTIME;
    skin_uv_params_t p = skin_uv_params_default();
    p.unit_mm = UNIT_MM;
    p.dermis_depth_mm = 2.0;
    p.thickness_mm = thickness_mm;
    char log[1024];
    skin_fixture_tmp_path(log, sizeof log, "uv_ink_notes.txt");
    fflush(stderr);
    int saved = dup(2), fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd >= 0)
        dup2(fd, 2);
    skin_result_t r = skin_uv_volume_create(&ctx, f->device, "tex.exr", &f->outer, &f->inner, &img, &p, out);
    fflush(stderr);
    if (saved >= 0) {
        dup2(saved, 2);
        close(saved);
    }
    if (fd >= 0)
        close(fd);
    err[0] = '\0';
    FILE *in = fopen(log, "r");
    if (in) {
        size_t n = fread(err, 1, err_size - 1, in);
        err[n] = '\0';
        fclose(in);
    }
    remove(log);
    snprintf(msg, msg_size, "%s", ctx.message);
    skin_image_destroy(&img);
    return r;
}

static void test_ink_bad_input(void)
{
    if (!SKIN_CHECK(shared_fixture_ok))
        return;
    const sphere_fixture_t *f = &shared_fixture;
    char msg[1024], err[4096];
    skin_uv_volume_t *v = NULL;
    static const double bands[3][2] = {{0.5, 2.5}, {0.9, 0.3}, {-0.1, 0.5}}; /* deeper than D, a > b, a < 0 */
    for (int k = 0; k < 3; ++k) {
        texture_spec_t s = {1, bands[k][0], bands[k][1], 0, 0};
        SKIN_CHECK(try_build(f, &s, NAN, &v, msg, sizeof msg, err, sizeof err) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(v == NULL && strstr(msg, "tex.exr: ink depth band") && !strchr(msg, '\n'));
    }
    SKIN_NOTE("last bad band: %s", msg);
    texture_spec_t two = {2, 0.3, 0.9, 0, 0}, negative = {1, 0.3, 0.9, 0, 1};
    SKIN_CHECK(try_build(f, &two, NAN, &v, msg, sizeof msg, err, sizeof err) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(v == NULL && strstr(msg, "tex.exr") && strstr(msg, "ink_b"));
    SKIN_CHECK(try_build(f, &negative, NAN, &v, msg, sizeof msg, err, sizeof err) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(v == NULL && strstr(msg, "tex.exr") && strstr(msg, "ink_g"));
    /* No band attributes: edit.h's defaults, with a note. */
    texture_spec_t none = {1, -2.0, 0.0, 0, 0};
    if (SKIN_CHECK(try_build(f, &none, NAN, &v, msg, sizeof msg, err, sizeof err) == SKIN_OK)) {
        SKIN_CHECK_NEAR(v->ink.depth_min * UNIT_MM, 0.3, 1e-6);
        SKIN_CHECK_NEAR(v->ink.depth_max * UNIT_MM, 0.9, 1e-6);
        SKIN_CHECK(strstr(err, "tex.exr") && strstr(err, "0.3..0.9 mm"));
    }
    skin_uv_volume_destroy(&v);
    /* A thickness channel with ink: one note that the constant t (here given) is used. */
    texture_spec_t thick = {1, 0.3, 0.9, 1, 0};
    if (SKIN_CHECK(try_build(f, &thick, 0.1, &v, msg, sizeof msg, err, sizeof err) == SKIN_OK)) {
        SKIN_CHECK_NEAR(v->thickness * UNIT_MM, 0.1, 1e-6);
        SKIN_CHECK(strstr(err, "'thickness'") && strstr(err, "ink"));
        const char *first = strstr(err, "thickness' channel");
        SKIN_CHECK(first && !strstr(first + 1, "thickness' channel")); /* once */
        SKIN_NOTE("%.*s", (int)strcspn(err, "\n"), err);
    }
    skin_uv_volume_destroy(&v);
    /* A thickness that is neither positive nor NaN (measure) is refused. */
    texture_spec_t ok = {1, 0.3, 0.9, 0, 0};
    SKIN_CHECK(try_build(f, &ok, -1.0, &v, msg, sizeof msg, err, sizeof err) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(v == NULL && strstr(msg, "tex.exr"));
}

/* ---------------------------------------------------------------- renders */

static int render_spp(void)
{
    const char *e = getenv("SKIN_UV_INK_TEST_SPP");
    int n = e && e[0] ? atoi(e) : 0;
    return n > 0 ? n : 16;
}

#define INK_SCENE                                                                                                   \
    "{\"unit_mm\": 40, \"camera\": {\"from\": [%.7f, %.7f, %.7f], \"to\": [0, 0, 0], \"fov\": %g, "                \
    "\"resolution\": [%d, %d]},"                                                                                    \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]}],"                                            \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"uv_ink_sphere.obj\", \"mode\": \"%s\", %s"                   \
    "   \"thickness_mm\": 0.1, \"dermis_depth_mm\": 2}],"                                                           \
    " \"integrator\": {\"spp\": %d, \"seed\": %d}}"

static skin_film_t *render(const char *mode, const char *media, int seed)
{
    char json[4096];
    snprintf(json, sizeof json, INK_SCENE, CAMERA_FROM[0], CAMERA_FROM[1], CAMERA_FROM[2], CAMERA_FOV, RES, RES,
             mode, media, render_spp(), seed);
    skin_fixture_render_options_t how = {.name = "uv_ink.json", .threads = 2, .estimator = -1};
    skin_film_t *film = NULL;
    skin_render_summary_t summary;
    if (SKIN_CHECK(skin_fixture_render(json, &how, &film, &summary) == SKIN_OK))
        SKIN_CHECK(summary.stats.leaks == 0);
    return film;
}

/*
 * uv vs voxel over the square, relative: the plain modes differ by up to 2 % per block
 * (test_uv's bound), and the ink band differs: uv reads depth from the tangent plane of the
 * hit, which on this 40 mm sphere reads about 9 % deep at 0.5 mm (uv.h), so its band sits a
 * little shallower and thinner (less ink, brighter), while voxel mode's trilinear sdf and ink
 * grids soften the band's edges over a voxel (0.5 mm of the 0.78 mm band). Measured at 128
 * spp: uv / voxel = 1.007, 1.002, 1.006 (± 0.011, 0.011, 0.014) in R, G, B. 3 % bounds the
 * two modes' known difference; at the test's 16 spp 4σ (about 12 %) dominates.
 */
#define UV_VOXEL_INK_TOLERANCE 0.03

static void test_ink_renders(void)
{
    char obj[1024], plain[1024], inked[1024], vdb[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "uv_ink_sphere.obj");
    skin_fixture_tmp_path(plain, sizeof plain, "uv_ink_plain.exr");
    skin_fixture_tmp_path(inked, sizeof inked, "uv_ink_tattoo.exr");
    skin_fixture_tmp_path(vdb, sizeof vdb, "uv_ink_tattoo.vdb");
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    skin_image_t a = {0}, b = {0};
    texture_spec_t sa = {0, 0, 0, 0, 0}, sb = {1, 0.12, 0.9, 0, 0};
    int ok = SKIN_CHECK(write_sphere_obj(obj)) && SKIN_CHECK(make_texture(&sa, &a) && make_texture(&sb, &b)) &&
             SKIN_CHECK(skin_image_write_exr(&ctx, &a, plain, NULL) == SKIN_OK &&
                        skin_image_write_exr(&ctx, &b, inked, NULL) == SKIN_OK);
    skin_image_destroy(&a);
    skin_image_destroy(&b);
    if (!ok)
        return;
    skin_fixture_voxelize_options_t grid = {.unit_mm = UNIT_MM, .voxel_mm = 0.5, .dermis_depth_mm = 2.0};
    if (!SKIN_CHECK(skin_fixture_voxelize(obj, inked, vdb, &grid) == SKIN_OK))
        return;
    /* Different seeds: independent images, so the variances of block sums add. */
    skin_film_t *uv_plain = render("uv", "\"coefficients\": \"uv_ink_plain.exr\",", 9);
    skin_film_t *uv_ink = render("uv", "\"coefficients\": \"uv_ink_tattoo.exr\",", 10);
    skin_film_t *vox_ink = render("voxel", "\"volume\": \"uv_ink_tattoo.nvdb\",", 11);
    if (uv_plain && uv_ink && vox_ink) {
        skin_camera_t cam = skin_camera_make(0, skin_vec3(CAMERA_FROM[0], CAMERA_FROM[1], CAMERA_FROM[2]),
                                             skin_vec3(0.0f, 0.0f, 0.0f), skin_vec3(0.0f, 1.0f, 0.0f), CAMERA_FOV,
                                             0.0f, RES, RES);
        int ink_blocks = 0, darker = 0, far_compared = 0, far_bad = 0;
        double sq[3][3] = {{0}}, sq_var[3][3] = {{0}}; /* [plain, ink, voxel][channel] */
        for (int by = 0; by + BLOCK <= RES; by += BLOCK)
            for (int bx = 0; bx + BLOCK <= RES; bx += BLOCK) {
                skin_fixture_block_class_t cls =
                    skin_fixture_sphere_block_class(&cam, &INK, FAR_U, FAR_V, bx, by, BLOCK);
                if (cls == SKIN_FIXTURE_BLOCK_MIXED)
                    continue;
                ink_blocks += cls == SKIN_FIXTURE_BLOCK_INSIDE;
                for (int c = 0; c < 3; ++c) {
                    double s[3], var[3];
                    skin_fixture_block_sum(uv_plain, bx, by, BLOCK, c, &s[0], &var[0]);
                    skin_fixture_block_sum(uv_ink, bx, by, BLOCK, c, &s[1], &var[1]);
                    skin_fixture_block_sum(vox_ink, bx, by, BLOCK, c, &s[2], &var[2]);
                    double sigma = sqrt(var[0] + var[1]);
                    if (cls == SKIN_FIXTURE_BLOCK_INSIDE) {
                        darker += c < 2 && s[0] - s[1] > 4.0 * sigma;
                        for (int k = 0; k < 3; ++k)
                            sq[k][c] += s[k], sq_var[k][c] += var[k];
                    } else if (sigma > 0.0) {
                        far_compared++;
                        far_bad += fabs(s[0] - s[1]) > 4.0 * sigma;
                    }
                }
            }
        double contrast_sigma[3], ratio[3], ratio_sigma[3];
        int voxel_bad = 0;
        for (int c = 0; c < 3; ++c) {
            contrast_sigma[c] = (sq[0][c] - sq[1][c]) / sqrt(sq_var[0][c] + sq_var[1][c] + 1e-300);
            ratio[c] = sq[1][c] / sq[2][c];
            ratio_sigma[c] = ratio[c] * sqrt(sq_var[1][c] / (sq[1][c] * sq[1][c]) + sq_var[2][c] / (sq[2][c] * sq[2][c]));
            double diff = fabs(sq[1][c] - sq[2][c]), sigma = sqrt(sq_var[1][c] + sq_var[2][c]);
            voxel_bad += !(diff <= 4.0 * sigma + UV_VOXEL_INK_TOLERANCE * sq[2][c]);
        }
        SKIN_NOTE("%d spp: %d blocks over the square, %d of %d darker beyond 4 sigma in red and green; inked / plain = "
                  "R %.3f, G %.3f, B %.3f (%.1f, %.1f, %.1f sigma); far: %d of %d block-channels beyond 4 sigma",
                  render_spp(), ink_blocks, darker, 2 * ink_blocks, sq[1][0] / sq[0][0], sq[1][1] / sq[0][1],
                  sq[1][2] / sq[0][2], contrast_sigma[0], contrast_sigma[1], contrast_sigma[2], far_bad, far_compared);
        SKIN_NOTE("over the square uv / voxel (same inked texture) = R %.3f +- %.3f, G %.3f +- %.3f, B %.3f +- %.3f "
                  "(tolerance %.0f %% + 4 sigma); voxel inked / uv plain = R %.3f, G %.3f, B %.3f",
                  ratio[0], ratio_sigma[0], ratio[1], ratio_sigma[1], ratio[2], ratio_sigma[2],
                  100.0 * UV_VOXEL_INK_TOLERANCE, sq[2][0] / sq[0][0], sq[2][1] / sq[0][1], sq[2][2] / sq[0][2]);
        SKIN_CHECK(ink_blocks >= 2 && darker == 2 * ink_blocks);
        SKIN_CHECK(contrast_sigma[2] > -4.0); /* ink only absorbs: blue not brighter */
        SKIN_CHECK(far_compared >= 24 && far_bad <= far_compared / 50);
        SKIN_CHECK(voxel_bad == 0);
    }
    skin_film_destroy(&uv_plain);
    skin_film_destroy(&uv_ink);
    skin_film_destroy(&vox_ink);
}

static void remove_fixtures(void)
{
    static const char *const files[] = {"uv_ink_sphere.obj", "uv_ink_plain.exr", "uv_ink_tattoo.exr",
                                        "uv_ink_tattoo.vdb", "uv_ink_tattoo.nvdb", "uv_ink_tattoo.nvdb.json"};
    skin_fixture_tmp_remove(files, sizeof files / sizeof files[0]);
}

int main(void)
{
    SKIN_RUN(make_shared_fixture);
    SKIN_RUN(test_ink_at_known_depths);
    SKIN_RUN(test_ink_random_points);
    SKIN_RUN(test_chart_wrap);
    SKIN_RUN(test_ink_bad_input);
    fixture_destroy(&shared_fixture);
    SKIN_RUN(test_ink_renders);
    remove_fixtures();
    return skin_test_finish();
}
