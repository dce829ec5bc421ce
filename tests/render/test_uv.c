/*
 * test_uv.c — uv mode (SPEC §5.2; the UV issue's tests): the Eq. 8 interpolation on its
 * own, then end to end.
 *
 *   - the lerp: UV_A weighted by |BC| / |AB| (not the printed Eq. 8's |AC| / |AB|);
 *   - a flat slab (two parallel quads with known, different UV maps) through Embree: a point
 *     midway gets the mean of A's and B's UVs, a point at A gets A's UV, and along a tilted
 *     direction the lerp returns the UV of the point's perpendicular foot (the printed
 *     weights do not); across a UV seam the looked-up values are interpolated instead; the
 *     dermis band counts perpendicular depth;
 *   - a constant coefficient texture: uv mode equals homogeneous mode within 4σ per 4 × 4
 *     block;
 *   - a sphere with freckle-like melanin spots and smooth gradients: voxel and uv renders
 *     agree per 8 × 8 block within 4σ of the noise plus a stated bias bound, and the same
 *     test FAILS when the uv render reads the texture with v flipped.
 *
 * SKIN_UV_TEST_SPP (an integer) overrides the spp of the sphere comparison (the ASan build
 * uses fewer; the tests still assert, with the noise they then have).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"
#include "harness.h"
#include "skin/image.h"
#include "skin/render.h"
#include "skin/uv_volume.h"
#include "skin/voxelize.h"

#define SPHERE_BANDS 32

/* ---------------------------------------------------------------- the lerp */

static void test_lerp_weights(void)
{
    skin_uv_t a = {0.2f, 0.4f}, b = {0.6f, 0.0f};
    skin_uv_t mid = skin_uv_lerp(a, 1.0f, b, 1.0f);
    SKIN_CHECK_NEAR(mid.u, 0.4, 1e-6);
    SKIN_CHECK_NEAR(mid.v, 0.2, 1e-6);
    skin_uv_t at_a = skin_uv_lerp(a, 0.0f, b, 2.0f);
    SKIN_CHECK_NEAR(at_a.u, 0.2, 1e-7);
    SKIN_CHECK_NEAR(at_a.v, 0.4, 1e-7);
    /* |AC| = 1, |BC| = 3: C is a quarter of the way from A, so UV_A weighs 3/4. */
    skin_uv_t q = skin_uv_lerp(a, 1.0f, b, 3.0f);
    SKIN_CHECK_NEAR(q.u, 0.75 * 0.2 + 0.25 * 0.6, 1e-6);
    SKIN_CHECK_NEAR(q.v, 0.75 * 0.4 + 0.25 * 0.0, 1e-6);
    double printed_u = 0.25 * 0.2 + 0.75 * 0.6; /* Eq. 8 as printed: UV_A weighted by |AC| */
    SKIN_CHECK(fabs(q.u - printed_u) > 0.1);
}

/* ---------------------------------------------------------------- a flat slab */

/* A square [-2, 3]² at height z as two triangles facing +z; u = x + du, v = y. With
 * `seam`, the second triangle's UVs are shifted by 0.5 in u (a chart boundary on the diagonal). */
static int make_quad(skin_context_t *ctx, float z, float du, int seam, skin_mesh_t *mesh)
{
    const float pos[12] = {-2, -2, z, 3, -2, z, 3, 3, z, -2, 3, z};
    const uint32_t corners[6] = {0, 1, 2, 0, 2, 3};
    float uvs[12];
    for (int c = 0; c < 6; ++c) {
        uint32_t v = corners[c];
        uvs[2 * c] = pos[3 * v] + du + (seam && c >= 3 ? 0.5f : 0.0f);
        uvs[2 * c + 1] = pos[3 * v + 1];
    }
    return skin_mesh_build(ctx, "quad", pos, 4, corners, uvs, 2, SKIN_MESH_DEFAULT, mesh, NULL) == SKIN_OK;
}

/* A 64 × 64 texture whose melanin is u (the texel centre's u), blend v, hemoglobin 0.5. */
static int make_ramp_texture(skin_context_t *ctx, skin_image_t *img)
{
    const char *names[3] = {"melanin", "blend", "hemoglobin"};
    if (skin_image_create(ctx, img, 64, 64, 3, names) != SKIN_OK)
        return 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            float *p = skin_image_pixel(img, x, y);
            p[0] = (x + 0.5f) / 64.0f;
            p[1] = 1.0f - (y + 0.5f) / 64.0f;
            p[2] = 0.5f;
        }
    return 1;
}

static void test_slab_interpolation(void)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    RTCDevice device = rtcNewDevice(NULL);
    skin_mesh_t top = {0}, bottom = {0}, seam_top = {0}, seam_bottom = {0};
    skin_image_t tex = {0};
    skin_uv_volume_t *v = NULL, *seam = NULL;
    skin_uv_params_t p = skin_uv_params_default();
    p.dermis_depth_mm = 2.0;
    /* Outer surface z = 0 with u = x; inner surface z = -0.1 with u = x + 0.2. */
    if (!SKIN_CHECK(device) || !SKIN_CHECK(make_quad(&ctx, 0.0f, 0.0f, 0, &top)) ||
        !SKIN_CHECK(make_quad(&ctx, -0.1f, 0.2f, 0, &bottom)) || !SKIN_CHECK(make_ramp_texture(&ctx, &tex)) ||
        !SKIN_CHECK(skin_uv_volume_create(&ctx, device, "slab", &top, &bottom, &tex, &p, &v) == SKIN_OK))
        goto done;
    skin_uv_locate_t at;
    /* Midway, straight up: A = (0.3, 0.4, 0), B = (0.3, 0.4, -0.1). */
    skin_uv_locate(v, SKIN_UV_EPIDERMIS, skin_vec3(0.3f, 0.4f, -0.05f), skin_vec3(0, 0, 1), &at);
    SKIN_CHECK(at.hits == 3 && at.same_chart);
    SKIN_CHECK_NEAR(at.dist_a, 0.05, 1e-6);
    SKIN_CHECK_NEAR(at.dist_b, 0.05, 1e-6);
    SKIN_CHECK_NEAR(at.uv.u, 0.5 * (at.uv_a.u + at.uv_b.u), 1e-6);
    SKIN_CHECK_NEAR(at.uv.u, 0.4, 1e-5);
    SKIN_CHECK_NEAR(at.uv.v, 0.4, 1e-5);
    SKIN_CHECK_NEAR(at.values.v[SKIN_UV_MELANIN], 0.4, 1e-4); /* the ramp is linear inside */
    /* At A: A's UV. */
    skin_uv_locate(v, SKIN_UV_EPIDERMIS, skin_vec3(0.3f, 0.4f, -1e-6f), skin_vec3(0, 0, 1), &at);
    SKIN_CHECK_NEAR(at.uv.u, at.uv_a.u, 1e-4);
    SKIN_CHECK_NEAR(at.uv.u, 0.3, 1e-4);
    /* A fifth of the way down, tilted 37° off the normal: A and B move sideways by
     * ±0.6 × distance, yet the correct lerp gives the foot's UV, 0.3 + 0.2 × 0.2 = 0.34. */
    skin_vec3_t tilted = skin_vec3(0.6f, 0.0f, 0.8f);
    skin_uv_locate(v, SKIN_UV_EPIDERMIS, skin_vec3(0.3f, 0.4f, -0.02f), tilted, &at);
    SKIN_CHECK(at.hits == 3);
    SKIN_CHECK_NEAR(at.dist_a, 0.025, 1e-6);
    SKIN_CHECK_NEAR(at.dist_b, 0.1, 1e-6);
    SKIN_CHECK_NEAR(at.uv_a.u, 0.315, 1e-5);
    SKIN_CHECK_NEAR(at.uv_b.u, 0.44, 1e-5);
    SKIN_CHECK_NEAR(at.uv.u, 0.34, 1e-5);
    double printed = (at.dist_a * at.uv_a.u + at.dist_b * at.uv_b.u) / (at.dist_a + at.dist_b);
    SKIN_NOTE("tilted lookup: correct lerp u = %.4f (foot 0.34), printed Eq. 8 u = %.4f", at.uv.u, printed);
    SKIN_CHECK(fabs(printed - 0.34) > 0.05);
    /* The hashed direction: unit, repeatable, different per point. */
    skin_vec3_t d1 = skin_uv_direction(skin_vec3(0.3f, 0.4f, -0.02f), 0);
    skin_vec3_t d2 = skin_uv_direction(skin_vec3(0.3f, 0.4f, -0.02f), 0);
    skin_vec3_t d3 = skin_uv_direction(skin_vec3(0.3f, 0.4000001f, -0.02f), 0);
    SKIN_CHECK_NEAR(skin_vec3_length(d1), 1.0, 1e-5);
    SKIN_CHECK(d1.x == d2.x && d1.y == d2.y && d1.z == d2.z);
    SKIN_CHECK(d1.x != d3.x);

    /* Dermis (below z = -0.1, D = 2): the band counts perpendicular depth, not ray length. */
    skin_uv_locate(v, SKIN_UV_DERMIS, skin_vec3(0.5f, 0.5f, -1.6f), skin_vec3(0.0f, 0.6f, 0.8f), &at);
    SKIN_CHECK(at.hits == 1); /* 1.5 deep, 1.875 along the ray: in the band; -d meets nothing */
    SKIN_CHECK_NEAR(at.uv.u, 0.7, 1e-5);
    SKIN_CHECK_NEAR(at.uv.v, 0.5 + 1.5 * 0.75, 1e-5);
    skin_uv_locate(v, SKIN_UV_DERMIS, skin_vec3(0.5f, 0.5f, -1.6f), skin_vec3(0.0f, 0.8f, 0.6f), &at);
    SKIN_CHECK(at.hits == 1); /* 2.5 along the ray, still 1.5 deep */
    skin_uv_locate(v, SKIN_UV_DERMIS, skin_vec3(0.5f, 0.5f, -2.2f), skin_vec3(0.0f, 0.0f, 1.0f), &at);
    SKIN_CHECK(at.hits == 0); /* 2.1 deep: the background, the texel means */
    SKIN_CHECK_NEAR(at.values.v[SKIN_UV_MELANIN], 0.5, 1e-5);
    SKIN_CHECK_NEAR(at.values.v[SKIN_UV_OXYGENATION], 0.75, 1e-6);

    /* Across a seam (the top's second triangle shifted by 0.5 in u): values, not UVs, lerp. */
    if (SKIN_CHECK(make_quad(&ctx, 0.0f, 0.0f, 1, &seam_top)) &&
        SKIN_CHECK(make_quad(&ctx, -0.1f, 0.0f, 1, &seam_bottom)) &&
        SKIN_CHECK(skin_uv_volume_create(&ctx, device, "seam", &seam_top, &seam_bottom, &tex, &p, &seam) == SKIN_OK)) {
        /* From (0.52, 0.5, -0.05) along (-0.6, 0, 0.8) A lands at x = 0.4825 in triangle 1
         * (above the diagonal), along the opposite ray B at x = 0.5575 in triangle 0. */
        skin_uv_locate(seam, SKIN_UV_EPIDERMIS, skin_vec3(0.52f, 0.5f, -0.05f), skin_vec3(-0.6f, 0.0f, 0.8f), &at);
        SKIN_CHECK(at.hits == 3 && !at.same_chart);
        SKIN_CHECK_NEAR(at.uv_a.u, 0.9825, 1e-5);
        SKIN_CHECK_NEAR(at.uv_b.u, 0.5575, 1e-5);
        double expect = 0.5 * (0.9825 + 0.5575); /* melanin = u on the ramp, equal weights */
        SKIN_CHECK_NEAR(at.values.v[SKIN_UV_MELANIN], expect, 1e-4);
    }
done:
    skin_uv_volume_destroy(&v);
    skin_uv_volume_destroy(&seam);
    SKIN_CHECK(v == NULL);
    skin_mesh_destroy(&top);
    skin_mesh_destroy(&bottom);
    skin_mesh_destroy(&seam_top);
    skin_mesh_destroy(&seam_bottom);
    skin_image_destroy(&tex);
    if (device)
        rtcReleaseDevice(device);
}

/* Bad textures are refused with one message naming the file. */
static void test_bad_texture(void)
{
    skin_context_t ctx = {0};
    ctx.quiet = 1;
    RTCDevice device = rtcNewDevice(NULL);
    skin_mesh_t top = {0}, bottom = {0};
    skin_image_t tex = {0};
    skin_uv_volume_t *v = NULL;
    if (SKIN_CHECK(make_quad(&ctx, 0.0f, 0.0f, 0, &top)) && SKIN_CHECK(make_quad(&ctx, -0.1f, 0.0f, 0, &bottom)) &&
        SKIN_CHECK(make_ramp_texture(&ctx, &tex))) {
        skin_image_pixel(&tex, 5, 2)[1] = 1.5f;
        SKIN_CHECK(skin_uv_volume_create(&ctx, device, "bad.exr", &top, &bottom, &tex, NULL, &v) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(strstr(ctx.message, "bad.exr") && strstr(ctx.message, "blend"));
        SKIN_CHECK(v == NULL);
        skin_image_pixel(&tex, 5, 2)[1] = 0.5f;
        SKIN_CHECK(skin_image_set_channel_name(&ctx, &tex, 0, "R") == SKIN_OK);
        SKIN_CHECK(skin_uv_volume_create(&ctx, device, "bad.exr", &top, &bottom, &tex, NULL, &v) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(strstr(ctx.message, "melanin") != NULL);
    }
    skin_mesh_destroy(&top);
    skin_mesh_destroy(&bottom);
    skin_image_destroy(&tex);
    rtcReleaseDevice(device);
}

/* ---------------------------------------------------------------- renders */

/*
 * Freckles on a 128 × 64 texture (texel centre (u, v), v up): melanin 0.03 rising to 0.08
 * along u, plus spots of melanin 0.35 (Gaussian, radius ~0.03 in u) in the upper half of
 * the camera-facing side, blend 0.4 → 0.8 along v, hemoglobin 0.02 → 0.07 along v. With
 * *flipped set, the same with v flipped (the deliberately wrong texture).
 */
static void freckles(double u, double v, const void *flipped, float p[3])
{
    static const double spots[5][2] = {{0.42, 0.70}, {0.55, 0.76}, {0.50, 0.62}, {0.62, 0.66}, {0.36, 0.60}};
    if (*(const int *)flipped)
        v = 1.0 - v;
    double melanin = 0.03 + 0.05 * u;
    for (int s = 0; s < 5; ++s) {
        double du = (u - spots[s][0]) / 0.03, dv = (v - spots[s][1]) / 0.05;
        melanin += 0.32 * exp(-0.5 * (du * du + dv * dv));
    }
    p[0] = (float)fmin(melanin, 1.0);
    p[1] = (float)(0.4 + 0.4 * v);
    p[2] = (float)(0.02 + 0.05 * v);
}

static int write_freckles(const char *path, int flipped)
{
    return skin_fixture_coefficients_write_procedural(path, 128, 64, freckles, &flipped);
}

/* The homogeneous scene's fractions in every texel. */
static const skin_fixture_coefficients_t CONSTANT_COEFFICIENTS = {
    .width = 128, .height = 64, .melanin = 0.05, .blend = 0.6, .hemoglobin = 0.03};

static skin_film_t *render(const char *json, skin_render_summary_t *summary)
{
    skin_fixture_render_options_t how = {.name = "uv.json", .threads = 2, .estimator = -1};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_fixture_render(json, &how, &film, summary) == SKIN_OK);
    return film;
}

/* The agreement test: every block within 4σ + bias, and the mean relative difference within
 * 4 of its standard errors + bias. */
static int agrees(const skin_fixture_agreement_t *g, double bias)
{
    return g->compared > 0 && g->bad == 0 && fabs(g->mean_rel) <= 4.0 * g->mean_sigma + bias;
}

static void note_agreement(const char *what, const skin_fixture_agreement_t *g)
{
    SKIN_NOTE("%s: %d of %d block-channels beyond 4 sigma + bias; mean rel %+.4f (sigma %.4f), mean |rel| %.4f, "
              "block sigma %.4f", what, g->bad, g->compared, g->mean_rel, g->mean_sigma, g->mean_abs, g->block_sigma);
}

/* Scene: fov, directional irradiance, mode, coefficients, the optional volume key, spp. Spectral
 * tracking in every mode (the default, chromatic, samples homogeneous layers without null
 * collisions), so that the null-collision counts of the modes compare. */
#define UV_SCENE                                                                                                     \
    "{\"unit_mm\": 10, \"camera\": {\"from\": [0, 0, 5], \"to\": [0, 0, 0], \"fov\": %s, \"resolution\": [24, 24]},"  \
    " \"lights\": [{\"type\": \"background\", \"radiance\": [1, 1, 1]},"                                             \
    "   {\"type\": \"directional\", \"direction\": [-0.4, -0.5, -1], \"irradiance\": [%s]}],"                        \
    " \"objects\": [{\"type\": \"skin\", \"mesh\": \"uv_sphere.obj\", \"mode\": \"%s\", \"coefficients\": \"%s\", %s" \
    "   \"melanin\": 0.05, \"blend\": 0.6, \"hemoglobin\": 0.03, \"thickness_mm\": 0.1, \"dermis_depth_mm\": 2}],"   \
    " \"integrator\": {\"spp\": %d, \"seed\": 4, \"estimator\": \"spectral\"}}"

#define UV_VOLUME "\"volume\": \"uv_sphere.nvdb\","

static void test_uv_matches_homogeneous(void)
{
    char obj[1024], coef[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "uv_sphere.obj");
    skin_fixture_tmp_path(coef, sizeof coef, "uv_constant.exr");
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, SPHERE_BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA)) ||
        !SKIN_CHECK(skin_fixture_coefficients_write(coef, &CONSTANT_COEFFICIENTS)))
        return;
    char json[4096];
    skin_render_summary_t s_hom, s_uv;
    snprintf(json, sizeof json, UV_SCENE, "28", "1.5, 1.5, 1.5", "homogeneous", "uv_constant.exr", "", 48);
    skin_film_t *hom = render(json, &s_hom);
    snprintf(json, sizeof json, UV_SCENE, "28", "1.5, 1.5, 1.5", "uv", "uv_constant.exr", "", 48);
    skin_film_t *uv = render(json, &s_uv);
    if (hom && uv) {
        skin_fixture_agreement_t g = skin_fixture_compare_blocks(uv, hom, 4, 0.0);
        note_agreement("uv vs homogeneous (constant texture)", &g);
        SKIN_CHECK(g.compared > 20);
        SKIN_CHECK(g.bad <= g.compared / 50);
        SKIN_CHECK(fabs(g.mean_rel) <= 4.0 * g.mean_sigma);
        /* Constant texture: the layer majorants are σt (+1e-5 rounding margin), so the walks make
         * the homogeneous layers' null collisions (spectral tracking's max-channel rate) and no more. */
        SKIN_NOTE("null collisions: uv %llu, homogeneous %llu", (unsigned long long)s_uv.stats.tracking.null_collisions,
                  (unsigned long long)s_hom.stats.tracking.null_collisions);
        SKIN_CHECK((double)s_uv.stats.tracking.null_collisions <= 1.01 * (double)s_hom.stats.tracking.null_collisions);
        SKIN_CHECK(s_uv.stats.tracking.lookups > 0);
        SKIN_CHECK(s_uv.stats.tracking.casts == 2 * s_uv.stats.tracking.lookups);
        SKIN_CHECK(s_uv.stats.leaks == 0 && s_uv.stats.volume_events > 0);
    }
    skin_film_destroy(&hom);
    skin_film_destroy(&uv);
}

static int test_spp(int fallback)
{
    const char *e = getenv("SKIN_UV_TEST_SPP");
    int n = e && e[0] ? atoi(e) : 0;
    return n > 0 ? n : fallback;
}

/*
 * Bias bound of the voxel-vs-uv comparison, relative per 8 × 8 block: voxel mode samples the
 * texture at voxel centres' closest points and interpolates trilinearly (0.2 mm shell voxels,
 * 0.4 mm in the dermis band against 0.5 mm texels and spots 2 mm across), uv mode blurs the
 * dermis texture by about the depth of each lookup, and the trilinear sdf moves the layer
 * boundary by a fraction of a voxel. Each of these moves a block's mean by well under 1 %
 * here; 2 % bounds their sum.
 */
#define UV_VOXEL_BIAS 0.02

static void test_uv_matches_voxel(void)
{
    char obj[1024], coef[1024], flipped[1024], vdb[1024];
    skin_fixture_tmp_path(obj, sizeof obj, "uv_sphere.obj");
    skin_fixture_tmp_path(coef, sizeof coef, "uv_freckles.exr");
    skin_fixture_tmp_path(flipped, sizeof flipped, "uv_freckles_flipped.exr");
    skin_fixture_tmp_path(vdb, sizeof vdb, "uv_sphere.vdb");
    if (!SKIN_CHECK(skin_fixture_sphere_obj_write(obj, SPHERE_BANDS, 1.0, SKIN_FIXTURE_POLES_ZERO_AREA)) ||
        !SKIN_CHECK(write_freckles(coef, 0)) || !SKIN_CHECK(write_freckles(flipped, 1)))
        return;
    skin_fixture_voxelize_options_t grid = {.unit_mm = 10.0, .voxel_mm = 0.2, .dermis_depth_mm = 2.0};
    if (!SKIN_CHECK(skin_fixture_voxelize(obj, coef, vdb, &grid) == SKIN_OK))
        return;
    int spp = test_spp(256);
    char json[4096];
    skin_render_summary_t s_vox, s_uv, s_wrong;
    /* A 16° field of view: the sphere fills the frame, every block sees skin. Lit by the sky
     * alone (the directional light is off): half the noise, the spots still plain. */
    snprintf(json, sizeof json, UV_SCENE, "16", "0, 0, 0", "voxel", "uv_freckles.exr", UV_VOLUME, spp);
    skin_film_t *vox = render(json, &s_vox);
    snprintf(json, sizeof json, UV_SCENE, "16", "0, 0, 0", "uv", "uv_freckles.exr", UV_VOLUME, spp);
    skin_film_t *uv = render(json, &s_uv);
    snprintf(json, sizeof json, UV_SCENE, "16", "0, 0, 0", "uv", "uv_freckles_flipped.exr", UV_VOLUME, spp);
    skin_film_t *wrong = render(json, &s_wrong);
    if (vox && uv && wrong) {
        skin_fixture_agreement_t g = skin_fixture_compare_blocks(uv, vox, 8, UV_VOXEL_BIAS);
        skin_fixture_agreement_t gw = skin_fixture_compare_blocks(wrong, vox, 8, UV_VOXEL_BIAS);
        SKIN_NOTE("%d spp, bias bound %.1f %%", spp, 100.0 * UV_VOXEL_BIAS);
        note_agreement("uv vs voxel", &g);
        note_agreement("uv (texture v flipped) vs voxel", &gw);
        SKIN_NOTE("uv: %llu lookups, %llu casts, %llu null collisions; voxel: %llu lookups",
                  (unsigned long long)s_uv.stats.tracking.lookups, (unsigned long long)s_uv.stats.tracking.casts,
                  (unsigned long long)s_uv.stats.tracking.null_collisions,
                  (unsigned long long)s_vox.stats.tracking.lookups);
        SKIN_CHECK(g.compared >= 24);
        SKIN_CHECK(agrees(&g, UV_VOXEL_BIAS));
        SKIN_CHECK(!agrees(&gw, UV_VOXEL_BIAS)); /* the same test catches the flipped texture */
        SKIN_CHECK(gw.bad >= 3);
        SKIN_CHECK(s_uv.stats.leaks == 0 && s_uv.stats.tracking.truncated == 0);
    }
    skin_film_destroy(&vox);
    skin_film_destroy(&uv);
    skin_film_destroy(&wrong);
}

int main(void)
{
    SKIN_RUN(test_lerp_weights);
    SKIN_RUN(test_slab_interpolation);
    SKIN_RUN(test_bad_texture);
    SKIN_RUN(test_uv_matches_homogeneous);
    SKIN_RUN(test_uv_matches_voxel);
    return skin_test_finish();
}
