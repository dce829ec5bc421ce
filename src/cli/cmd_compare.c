/*
 * cmd_compare.c — `skinvdb compare`: error metrics between two images (metrics.h).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "skin/image.h"
#include "skin/metrics.h"

/* Split "a,b,c" into names (pointers into buf). */
static int split_names(char *buf, const char **names, int max)
{
    int n = 0;
    for (char *tok = strtok(buf, ","); tok && n < max; tok = strtok(NULL, ","))
        names[n++] = tok;
    return n;
}

static json_t *json_number_or_null(double v) { return isfinite(v) ? json_real(v) : json_null(); }

/* compare --noise: relvar of one render from the images a and b of two seeds (metrics.h). */
static int report_noise(skin_cli_t *cli, const char *const *files, const skin_image_t *a, const skin_image_t *b,
                        const char *const *names)
{
    skin_metrics_noise_t m;
    skin_result_t r = skin_metrics_noise(&cli->ctx, a, files[0], b, files[1], names, &m);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object(), *rgb = json_array(), *mean = json_array();
        for (int c = 0; c < 3; ++c) {
            json_array_append_new(rgb, json_real(m.relvar_rgb[c]));
            json_array_append_new(mean, json_real(m.mean_rgb[c]));
        }
        json_object_set_new(o, "a", json_string(files[0]));
        json_object_set_new(o, "b", json_string(files[1]));
        json_object_set_new(o, "relvar", json_real(m.relvar));
        json_object_set_new(o, "relvar_rgb", rgb);
        json_object_set_new(o, "mean_rgb", mean);
        json_object_set_new(o, "pixels", json_integer(m.pixels));
        json_object_set_new(o, "mask", json_string(m.mask));
        return skin_json_emit(cli, o);
    }
    printf("noise of one render from %s and %s (%lld pixels, mask %s)\n", files[0], files[1], m.pixels, m.mask);
    printf("  relvar %.6g (R %.6g, G %.6g, B %.6g), mean %.6g %.6g %.6g\n", m.relvar, m.relvar_rgb[0],
           m.relvar_rgb[1], m.relvar_rgb[2], m.mean_rgb[0], m.mean_rgb[1], m.mean_rgb[2]);
    return 0;
}

static int run_compare(skin_cli_t *cli, int argc, char **argv)
{
    const char *heatmap = NULL, *channels = NULL, *aov = NULL;
    double scale = 0.0;
    int noise = 0;
    const skin_option_t options[] = {
        {"--noise", SKIN_OPT_FLAG, &noise, NULL},
        {"--heatmap", SKIN_OPT_STRING, &heatmap, NULL},
        {"--heatmap-scale", SKIN_OPT_DOUBLE, &scale, NULL},
        {"--channels", SKIN_OPT_STRING, &channels, NULL},
        {"--aov", SKIN_OPT_STRING, &aov, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char *files[2];
    int nfiles = 0;
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, files, 2, &nfiles);
    if (r == SKIN_OK && nfiles != 2)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "compare: expected two images (see 'skinvdb help compare')");
    if (r == SKIN_OK && (channels && aov))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--aov: give --aov or --channels, not both");
    if (r == SKIN_OK && !(scale >= 0.0 && isfinite(scale)))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--heatmap-scale: %g is not a non-negative number", scale);
    if (r == SKIN_OK && noise && (channels || heatmap))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--noise: takes no --channels or --heatmap");
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);

    char buf[1024], aov_names[3][80];
    const char *names[SKIN_IMAGE_MAX_CHANNELS];
    const char *const *use = NULL;
    int count = 3;
    if (channels) {
        snprintf(buf, sizeof buf, "%s", channels);
        count = split_names(buf, names, SKIN_IMAGE_MAX_CHANNELS);
        if (count == 0)
            return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_USAGE, "--channels: empty list"));
        use = names;
    } else if (aov) {
        for (int c = 0; c < 3; ++c) {
            snprintf(aov_names[c], sizeof aov_names[c], "%s.%c", aov, "RGB"[c]);
            names[c] = aov_names[c];
        }
        use = names;
    }
    skin_image_t a = {0}, b = {0}, heat = {0};
    skin_metrics_t m;
    r = skin_image_read(&cli->ctx, files[0], 0, &a);
    if (r == SKIN_OK)
        r = skin_image_read(&cli->ctx, files[1], 0, &b);
    if (r == SKIN_OK && noise) {
        int code = report_noise(cli, files, &a, &b, use);
        skin_image_destroy(&a);
        skin_image_destroy(&b);
        return code;
    }
    if (r == SKIN_OK)
        r = skin_metrics_compare(&cli->ctx, &a, files[0], &b, files[1], use, count, &m);
    if (r == SKIN_OK && heatmap) {
        r = skin_metrics_heatmap(&cli->ctx, &a, &b, scale, &heat);
        if (r == SKIN_OK)
            r = skin_image_write_png(&cli->ctx, &heat, heatmap, 0.0f);
    }
    skin_image_destroy(&a);
    skin_image_destroy(&b);
    skin_image_destroy(&heat);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "a", json_string(files[0]));
        json_object_set_new(o, "b", json_string(files[1]));
        json_object_set_new(o, "rmse", json_real(m.rmse));
        json_object_set_new(o, "relative_mse", json_real(m.relative_mse));
        json_object_set_new(o, "psnr", json_number_or_null(m.psnr));
        json_object_set_new(o, "ssim", json_real(m.ssim));
        json_object_set_new(o, "mean_abs", json_real(m.mean_abs));
        json_object_set_new(o, "max_abs", json_real(m.max_abs));
        json_object_set_new(o, "values", json_integer(m.values));
        json_object_set_new(o, "heatmap", heatmap ? json_string(heatmap) : json_null());
        return skin_json_emit(cli, o);
    }
    printf("compare %s against %s (%lld values)\n", files[0], files[1], m.values);
    printf("  RMSE %.6g, relative MSE %.6g, PSNR %s%.2f dB, SSIM %.5f, mean |d| %.6g, max |d| %.6g\n", m.rmse,
           m.relative_mse, isfinite(m.psnr) ? "" : "+", isfinite(m.psnr) ? m.psnr : INFINITY, m.ssim, m.mean_abs,
           m.max_abs);
    if (heatmap)
        printf("  heat map: %s\n", heatmap);
    return 0;
}

const skin_command_t skin_cmd_compare = {
    "compare",
    "error metrics between two images: RMSE, relative MSE, PSNR, SSIM (+ heat map); --noise: relvar of two seeds",
    "usage: skinvdb compare A.exr B.exr [--aov NAME | --channels C1,C2,...] [--heatmap d.png]\n"
    "                       [--heatmap-scale S] [--json]\n"
    "       skinvdb compare A.exr B.exr --noise [--aov NAME] [--json]\n"
    "\n"
    "Compares image A against the reference B (same size; any format skinvdb reads). By\n"
    "default the beauty channels R, G, B; --aov subsurface compares subsurface.R/G/B, and\n"
    "--channels any named channels. Reports RMSE, relative MSE (sum (a-b)^2/(b^2+0.01)/n),\n"
    "PSNR (peak = the reference's largest value, at least 1; +inf when identical), SSIM\n"
    "(luminance of the sRGB-encoded values, 11x11 Gaussian window, sigma 1.5), mean and max\n"
    "absolute difference. --heatmap writes |A - B| as a black-red-yellow-white PNG scaled to\n"
    "the largest difference (or to --heatmap-scale).\n"
    "\n"
    "--noise: A and B are two renders that differ only in the seed. Reports relvar, the\n"
    "mean over the object's pixels (depth.Z > 0 in A, else alpha A > 0.5, else all) of\n"
    "(a - b)^2 / 2 / (((a + b) / 2)^2 + 1e-4): one render's relative variance, so that\n"
    "1 / (relvar x CPU seconds) is the renderer's efficiency (tools/bench_noise.sh);\n"
    "--aov subsurface (or specular) measures that part of the image alone.\n",
    run_compare,
};
