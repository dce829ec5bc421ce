/*
 * test_metrics.c — the comparison metrics against hand-computed values (metrics.h).
 */
#include <math.h>
#include <string.h>

#include "harness.h"
#include "skin/metrics.h"

static void fill(skin_image_t *img, int w, int h, float base, float step)
{
    skin_context_t ctx = {0};
    SKIN_CHECK(skin_image_create(&ctx, img, w, h, 3, NULL) == SKIN_OK);
    for (int p = 0; p < w * h; ++p)
        for (int c = 0; c < 3; ++c)
            img->pixels[3 * p + c] = base + step * (float)((p * 7 + c * 3) % 11);
}

static void test_identical(void)
{
    skin_context_t ctx = {0};
    skin_image_t a, b;
    fill(&a, 20, 16, 0.2f, 0.05f);
    fill(&b, 20, 16, 0.2f, 0.05f);
    skin_metrics_t m;
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a", &b, "b", NULL, 3, &m) == SKIN_OK);
    SKIN_CHECK(m.rmse == 0.0 && m.relative_mse == 0.0 && m.max_abs == 0.0);
    SKIN_CHECK(isinf(m.psnr) && m.psnr > 0.0);
    SKIN_CHECK(m.ssim == 1.0);
    SKIN_CHECK(m.values == 20 * 16 * 3);
    skin_image_destroy(&a);
    skin_image_destroy(&b);
}

static void test_known_offset(void)
{
    skin_context_t ctx = {0};
    skin_image_t a, b;
    fill(&a, 16, 16, 0.3f, 0.02f);
    fill(&b, 16, 16, 0.2f, 0.02f); /* a = b + 0.1 everywhere */
    skin_metrics_t m;
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a", &b, "b", NULL, 3, &m) == SKIN_OK);
    SKIN_CHECK_NEAR(m.rmse, 0.1, 1e-6);
    SKIN_CHECK_NEAR(m.mean_abs, 0.1, 1e-6);
    SKIN_CHECK_NEAR(m.max_abs, 0.1, 1e-6);
    SKIN_CHECK_NEAR(m.psnr, 20.0 * log10(1.0 / 0.1), 1e-4); /* peak 1: reference below 1 */
    /* relative MSE by hand over the reference values */
    double rel = 0.0;
    for (int i = 0; i < 16 * 16 * 3; ++i) {
        double vb = b.pixels[i];
        rel += 0.01 / (vb * vb + 0.01);
    }
    SKIN_CHECK_NEAR(m.relative_mse, rel / (16 * 16 * 3), 1e-6);
    SKIN_CHECK(m.ssim < 1.0 && m.ssim > 0.5); /* a brightness shift keeps the structure */
    skin_image_destroy(&a);
    skin_image_destroy(&b);
}

static void test_structure_loss(void)
{
    /* A checkerboard against its inverse: negative structure correlation. */
    skin_context_t ctx = {0};
    skin_image_t a, b;
    SKIN_CHECK(skin_image_create(&ctx, &a, 24, 24, 3, NULL) == SKIN_OK);
    SKIN_CHECK(skin_image_create(&ctx, &b, 24, 24, 3, NULL) == SKIN_OK);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x)
            for (int c = 0; c < 3; ++c) {
                int on = (x + y) % 2;
                a.pixels[3 * (y * 24 + x) + c] = on ? 0.8f : 0.1f;
                b.pixels[3 * (y * 24 + x) + c] = on ? 0.1f : 0.8f;
            }
    skin_metrics_t m;
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a", &b, "b", NULL, 3, &m) == SKIN_OK);
    SKIN_CHECK(m.ssim < 0.0);
    SKIN_CHECK_NEAR(m.rmse, 0.7, 1e-6);
    skin_image_t heat;
    SKIN_CHECK(skin_metrics_heatmap(&ctx, &a, &b, 0.0, &heat) == SKIN_OK);
    SKIN_CHECK(heat.pixels[0] == 1.0f && heat.pixels[1] == 1.0f && heat.pixels[2] == 1.0f); /* max → white */
    skin_image_destroy(&heat);
    skin_image_destroy(&a);
    skin_image_destroy(&b);
}

static void test_errors(void)
{
    skin_context_t ctx = {0};
    skin_image_t a, b;
    fill(&a, 16, 16, 0.3f, 0.02f);
    fill(&b, 16, 8, 0.3f, 0.02f);
    skin_metrics_t m;
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a.exr", &b, "b.exr", NULL, 3, &m) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "a.exr") == ctx.message && strstr(ctx.message, "16x16") != NULL);
    skin_image_destroy(&b);
    fill(&b, 16, 16, 0.3f, 0.02f);
    b.pixels[5] = NAN;
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a.exr", &b, "b.exr", NULL, 3, &m) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "b.exr") == ctx.message);
    const char *names[1] = {"melanin"};
    SKIN_CHECK(skin_metrics_compare(&ctx, &a, "a.exr", &a, "a.exr", names, 1, &m) == SKIN_ERR_BAD_INPUT);
    skin_image_destroy(&a);
    skin_image_destroy(&b);
}

/* compare --noise: relvar from two seeds, over the depth mask, the alpha mask, or all pixels. */
static void test_noise(void)
{
    skin_context_t ctx = {0};
    skin_image_t a, b;
    const char *names[5] = {"R", "G", "B", "depth.Z", "A"};
    SKIN_CHECK(skin_image_create(&ctx, &a, 4, 1, 5, names) == SKIN_OK);
    SKIN_CHECK(skin_image_create(&ctx, &b, 4, 1, 5, names) == SKIN_OK);
    /* Pixels 0, 1 are the object (depth > 0), 2, 3 the sky; alpha marks pixels 0 and 2. */
    const float va[4] = {1.2f, 0.5f, 7.0f, 3.0f}, vb[4] = {0.8f, 0.5f, 1.0f, 1.0f};
    for (int p = 0; p < 4; ++p) {
        for (int c = 0; c < 3; ++c) {
            a.pixels[5 * p + c] = va[p] * (float)(c + 1);
            b.pixels[5 * p + c] = vb[p] * (float)(c + 1);
        }
        a.pixels[5 * p + 3] = p < 2 ? 1.0f : 0.0f;
        a.pixels[5 * p + 4] = (p % 2 == 0) ? 1.0f : 0.0f;
    }
    skin_metrics_noise_t m;
    SKIN_CHECK(skin_metrics_noise(&ctx, &a, "a", &b, "b", NULL, &m) == SKIN_OK);
    /* Pixel 0, channel c: values 1.2k, 0.8k (k = c + 1): (0.4k)^2 / 2 / (k^2 + 1e-4); pixel 1: 0. */
    double expect[3];
    for (int c = 0; c < 3; ++c) {
        double k = c + 1.0;
        expect[c] = 0.5 * (0.5 * 0.16 * k * k / (k * k + 1e-4));
        SKIN_CHECK_REL(m.relvar_rgb[c], expect[c], 1e-5);
    }
    SKIN_CHECK_REL(m.relvar, (expect[0] + expect[1] + expect[2]) / 3.0, 1e-5);
    SKIN_CHECK(m.pixels == 2 && strcmp(m.mask, "depth.Z") == 0);
    SKIN_CHECK_REL(m.mean_rgb[0], 0.5 * (1.0 + 0.5), 1e-6);
    /* Without a depth channel the alpha decides (pixels 0 and 2). */
    strcpy(a.channel_names[3], "Z.other");
    SKIN_CHECK(skin_metrics_noise(&ctx, &a, "a", &b, "b", NULL, &m) == SKIN_OK);
    SKIN_CHECK(m.pixels == 2 && strcmp(m.mask, "A") == 0);
    double sky = 0.5 * 36.0 / (16.0 + 1e-4); /* pixel 2, R: 7 and 1 */
    SKIN_CHECK_REL(m.relvar_rgb[0], 0.5 * (2.0 * expect[0] + sky), 1e-5);
    /* An empty mask is an error naming the image. */
    for (int p = 0; p < 4; ++p)
        a.pixels[5 * p + 4] = 0.0f;
    SKIN_CHECK(skin_metrics_noise(&ctx, &a, "a.exr", &b, "b.exr", NULL, &m) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "a.exr") == ctx.message);
    skin_image_destroy(&a);
    skin_image_destroy(&b);
}

int main(void)
{
    SKIN_RUN(test_identical);
    SKIN_RUN(test_known_offset);
    SKIN_RUN(test_structure_loss);
    SKIN_RUN(test_errors);
    SKIN_RUN(test_noise);
    return skin_test_finish();
}
