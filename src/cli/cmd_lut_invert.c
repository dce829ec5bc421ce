/*
 * cmd_lut_invert.c — `skinvdb lut invert`, `lut forward`, `lut train-mlp` (SPEC §7):
 * albedo ↔ coefficient textures through the lookup table, and the regressor's training.
 *
 * The `lut` dispatcher (cmd_lut.c) calls skin_cmd_lut_invert / _forward / _train_mlp with
 * the arguments after the subcommand's name, and prints skin_cmd_lut_*_usage for
 * `skinvdb help lut invert` etc.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "skin/image.h"
#include "skin/lut.h"
#include "skin/lut_invert.h"
#include "skin/mlp.h"

#ifndef SKIN_MLP_DEFAULT
#define SKIN_MLP_DEFAULT "lut/skin_mlp.bin"
#endif

const char skin_cmd_lut_invert_usage[] =
    "usage: skinvdb lut invert --lut skin.lut albedo.(png|jpg|exr) -o coef.exr\n"
    "                          [--method joint|fast|nearest|mlp] [--smooth guided|none]\n"
    "                          [--mlp weights.bin] [--residual r.exr] [--gamut-threshold dE]\n"
    "                          [--blend-prior B] [--blend-weight W] [--iterations N]\n"
    "                          [--blend-cells N] [--blend-smooth S] [--field-weight W]\n"
    "                          [--field-iterations N] [--gamut-mask m.exr] [--uncertainty u.exr]\n"
    "                          [--threads N] [--json]\n"
    "\n"
    "Per-texel melanin Cm, blend (eumelanin share) and hemoglobin Ch from an albedo: sRGB PNG/JPG\n"
    "are decoded to linear, EXR is read as linear (channels R, G, B by name). Output: an EXR with\n"
    "channels melanin, blend, hemoglobin and attributes naming the table and the method.\n"
    "Colour alone does not identify the three (blend and hemoglobin trade off along a valley of\n"
    "nearly equal colour), hence the default:\n"
    "  joint (default) blend is one smooth field over the texture (bilinear on --blend-cells 8\n"
    "                  cells along the longer side), melanin and hemoglobin are fitted per texel\n"
    "                  given it; the field is solved jointly over the texels the model can match\n"
    "                  (variable projection, --field-iterations 20 Gauss-Newton steps), pulled\n"
    "                  toward --blend-prior (0.5) with --field-weight (0.5 dE per unit blend per\n"
    "                  texel) where colours say nothing, and --blend-smooth (0.05) between nodes\n"
    "  fast            per texel: coarse inverse grid over CIELAB, then Levenberg-Marquardt on the\n"
    "                  trilinear table (continuous, no banding); blend is pulled toward\n"
    "                  --blend-prior with weight --blend-weight (0.05 dE per unit)\n"
    "  nearest         the paper's brute force: the exact nearest entry in CIELAB (dE76); slow\n"
    "  mlp             a trained per-texel network (lut train-mlp; default weights: the shipped\n"
    "                  lut/skin_mlp.bin), then the guided filter\n"
    "--smooth guided: He et al.'s guided filter of the maps with the albedo as guide (default\n"
    "for mlp; none otherwise). Texels whose residual (CIEDE2000 of the decoded answer)\n"
    "exceeds --gamut-threshold (1.0) are out of gamut (hair, stubble, baked shadows): they\n"
    "keep the nearest skin the model makes (with the method's prior), except where that\n"
    "answer has Cm or Ch at the upper end of its axis: those are filled from neighbouring skin\n"
    "(push-pull; not for nearest, the paper's baseline). --gamut-mask writes channel 'gamut'\n"
    "per texel: 0 in gamut, 1 nearest skin kept, 2 filled. --residual writes the dE00 per\n"
    "texel. --uncertainty writes, per texel and coefficient (channels melanin, blend,\n"
    "hemoglobin), how far it can move, the others following, while the decoded colour stays\n"
    "within dE00 0.5 (linearised; at most the axis' span): large where the maps are guesses.\n"
    "--json: texels, colours, out_of_gamut, filled, mean/max residual, seconds, albedo_scale.\n"
    "--albedo-scale auto|F: a scanned albedo's exposure is arbitrary (the bundled head's is\n"
    "brighter than any skin the slab reflects), so it is multiplied by F first; auto (the\n"
    "default) takes the F in [0.2, 2] nearest 1 whose mean dE00 is within 0.02 of the best\n"
    "fit (1 for an albedo already in gamut, such as one made by lut forward) and says so.\n";

const char skin_cmd_lut_forward_usage[] =
    "usage: skinvdb lut forward --lut skin.lut coef.exr -o albedo.(png|exr) [--json]\n"
    "\n"
    "The decoder (paper Fig. 9): linear albedo from a coefficient texture (channels melanin,\n"
    "blend, hemoglobin), trilinear in the table; values outside the axes clamp. PNG output is\n"
    "sRGB-encoded.\n";

const char skin_cmd_lut_train_mlp_usage[] =
    "usage: skinvdb lut train-mlp --lut skin.lut -o skin_mlp.bin [--seed S] [--hidden 32,32]\n"
    "                             [--epochs 40] [--samples 65536] [--batch 256]\n"
    "                             [--learning-rate 3e-3] [--threads N] [--json]\n"
    "\n"
    "Trains the per-texel regressor of `lut invert --method mlp`: CIELAB in, sigmoid-bounded\n"
    "melanin, blend, hemoglobin out, tanh hidden layers; samples drawn from the interpolated\n"
    "table; Adam. Deterministic from the seed, bit-identical for any thread count. Output: a\n"
    "small versioned weights file with a checksum. The shipped lut/skin_mlp.bin comes from\n"
    "  skinvdb lut train-mlp --lut skin.lut -o lut/skin_mlp.bin --seed 1\n"
    "on the default table.\n";

/* ---------------------------------------------------------------- shared */

static const char *base_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* An image of `names` channels filled from interleaved values, with the table recorded. */
static skin_result_t make_output(skin_cli_t *cli, int width, int height, const char *const names[3],
                                 const float *values, const char *lut_path, skin_image_t *out)
{
    skin_result_t r = skin_image_create(&cli->ctx, out, width, height, 3, names);
    if (r != SKIN_OK)
        return r;
    memcpy(out->pixels, values, (size_t)width * (size_t)height * 3 * sizeof *values);
    r = skin_image_set_string(&cli->ctx, out, "skinvdb_lut", base_name(lut_path));
    if (r == SKIN_OK)
        r = skin_image_set_string(&cli->ctx, out, "skinvdb_version", SKIN_VERSION);
    return r;
}

/* ---------------------------------------------------------------- lut invert */

int skin_cmd_lut_invert(skin_cli_t *cli, int argc, char **argv)
{
    const char *lut_path = NULL, *output = NULL, *method = NULL, *smooth = NULL, *mlp_path = NULL,
               *residual_path = NULL, *albedo_scale = "auto", *mask_path = NULL, *uncertainty_path = NULL;
    skin_lut_invert_params_t p = skin_lut_invert_params_default();
    long long iterations = p.iterations, threads = 0, blend_cells = p.blend_cells, field_iterations = p.field_iterations;
    const skin_option_t options[] = {
        {"--lut", SKIN_OPT_STRING, &lut_path, NULL},
        {"-o", SKIN_OPT_STRING, &output, NULL},
        {"--method", SKIN_OPT_STRING, &method, NULL},
        {"--smooth", SKIN_OPT_STRING, &smooth, NULL},
        {"--mlp", SKIN_OPT_STRING, &mlp_path, NULL},
        {"--residual", SKIN_OPT_STRING, &residual_path, NULL},
        {"--gamut-mask", SKIN_OPT_STRING, &mask_path, NULL},
        {"--uncertainty", SKIN_OPT_STRING, &uncertainty_path, NULL},
        {"--albedo-scale", SKIN_OPT_STRING, &albedo_scale, NULL},
        {"--gamut-threshold", SKIN_OPT_DOUBLE, &p.gamut_threshold, NULL},
        {"--blend-prior", SKIN_OPT_DOUBLE, &p.blend_prior, NULL},
        {"--blend-weight", SKIN_OPT_DOUBLE, &p.blend_weight, NULL},
        {"--iterations", SKIN_OPT_INT, &iterations, NULL},
        {"--blend-cells", SKIN_OPT_INT, &blend_cells, NULL},
        {"--blend-smooth", SKIN_OPT_DOUBLE, &p.blend_smooth, NULL},
        {"--field-weight", SKIN_OPT_DOUBLE, &p.field_weight, NULL},
        {"--field-iterations", SKIN_OPT_INT, &field_iterations, NULL},
        {"--threads", SKIN_OPT_INT, &threads, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char *inputs[1];
    int ninputs = 0;
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, inputs, 1, &ninputs);
    if (r == SKIN_OK && ninputs != 1)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "lut invert: expected one albedo image (see 'skinvdb help lut invert')");
    if (r == SKIN_OK && !lut_path)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--lut: required");
    if (r == SKIN_OK && !output)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (an .exr)");
    if (r == SKIN_OK && method && !skin_lut_invert_method_parse(method, &p.method))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--method: '%s' is not joint, fast, nearest or mlp", method);
    if (r == SKIN_OK && (blend_cells < 1 || blend_cells > 256))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--blend-cells: %lld is outside [1, 256]", blend_cells);
    if (r == SKIN_OK && (field_iterations < 0 || field_iterations > 1000))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--field-iterations: %lld is outside [0, 1000]", field_iterations);
    if (r == SKIN_OK && smooth) {
        if (strcmp(smooth, "guided") == 0)
            p.smooth = SKIN_LUT_SMOOTH_GUIDED;
        else if (strcmp(smooth, "none") == 0)
            p.smooth = SKIN_LUT_SMOOTH_NONE;
        else
            r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--smooth: '%s' is not guided or none", smooth);
    }
    if (r == SKIN_OK && (iterations < 1 || iterations > 1000 || threads < 0 || threads > 4096))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, iterations < 1 || iterations > 1000
                                                      ? "--iterations: outside [1, 1000]"
                                                      : "--threads: outside [0, 4096]");
    if (r == SKIN_OK && strcmp(albedo_scale, "auto") != 0) {
        char *end = NULL;
        p.albedo_scale = strtod(albedo_scale, &end);
        if (end == albedo_scale || *end || !(p.albedo_scale > 0.0 && p.albedo_scale <= 100.0))
            r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--albedo-scale: '%s' is not auto or a factor in (0, 100]",
                           albedo_scale);
    }
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    p.iterations = (int)iterations;
    p.threads = (int)threads;
    p.blend_cells = (int)blend_cells;
    p.field_iterations = (int)field_iterations;
    skin_mlp_t mlp = {0};
    if (p.method == SKIN_LUT_INVERT_MLP)
        p.mlp = &mlp; /* loaded below; validate wants it present */
    if ((r = skin_lut_invert_validate(&cli->ctx, &p)) != SKIN_OK)
        return skin_cli_fail(cli, r);

    skin_lut_t lut = {0};
    skin_lut_invert_stats_t st;
    skin_image_t out = {0}, res = {0}, mask = {0}, spread = {0};
    r = skin_lut_read(&cli->ctx, lut_path, &lut);
    if (r == SKIN_OK && p.method == SKIN_LUT_INVERT_MLP) {
        const char *weights = mlp_path ? mlp_path : SKIN_MLP_DEFAULT;
        r = skin_mlp_read(&cli->ctx, weights, &mlp);
        if (r == SKIN_OK && mlp.lut_fingerprint != skin_mlp_lut_fingerprint(&lut))
            skin_note(&cli->ctx, "%s: trained on a different table than %s", weights, lut_path);
    }
    if (r == SKIN_OK)
        r = skin_lut_invert_albedo(&cli->ctx, &lut, lut_path, &p, inputs[0], &out, residual_path ? &res : NULL,
                                   mask_path ? &mask : NULL, &st);
    if (r == SKIN_OK && st.albedo_scale != 1.0)
        skin_note(&cli->ctx, "%s: albedo scaled by %.3f to fit the table's gamut (--albedo-scale)", inputs[0],
                  st.albedo_scale);
    if (r == SKIN_OK && residual_path)
        r = skin_image_write_exr(&cli->ctx, &res, residual_path, NULL);
    if (r == SKIN_OK && mask_path)
        r = skin_image_write_exr(&cli->ctx, &mask, mask_path, NULL);
    if (r == SKIN_OK && uncertainty_path) {
        static const char *const names[3] = {SKIN_IMAGE_CHANNEL_MELANIN, SKIN_IMAGE_CHANNEL_BLEND,
                                             SKIN_IMAGE_CHANNEL_HEMOGLOBIN};
        r = skin_image_create(&cli->ctx, &spread, out.width, out.height, 3, names);
        if (r == SKIN_OK) {
            skin_lut_uncertainty_image(&lut, out.width, out.height, out.pixels, spread.pixels, p.threads);
            r = skin_image_set_double(&cli->ctx, &spread, "skinvdb_uncertainty_de00", SKIN_LUT_UNCERTAINTY_DE);
        }
        if (r == SKIN_OK)
            r = skin_image_write_exr(&cli->ctx, &spread, uncertainty_path, NULL);
    }
    if (r == SKIN_OK)
        r = skin_image_write_exr(&cli->ctx, &out, output, NULL);
    skin_image_destroy(&out);
    skin_image_destroy(&res);
    skin_image_destroy(&mask);
    skin_image_destroy(&spread);
    skin_mlp_destroy(&mlp);
    skin_lut_destroy(&lut);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "albedo", json_string(inputs[0]));
        json_object_set_new(o, "output", json_string(output));
        json_object_set_new(o, "method", json_string(skin_lut_invert_method_name(p.method)));
        json_object_set_new(o, "texels", json_integer((json_int_t)st.texels));
        json_object_set_new(o, "colours", json_integer((json_int_t)st.colours));
        json_object_set_new(o, "out_of_gamut", json_integer((json_int_t)st.out_of_gamut));
        json_object_set_new(o, "filled", json_integer((json_int_t)st.filled));
        json_object_set_new(o, "mean_residual_de00", json_real(st.mean_residual));
        json_object_set_new(o, "mean_residual_in_gamut_de00", json_real(st.mean_residual_in_gamut));
        json_object_set_new(o, "max_residual_de00", json_real(st.max_residual));
        json_object_set_new(o, "seconds", json_real(st.seconds));
        json_object_set_new(o, "albedo_scale", json_real(st.albedo_scale));
        return skin_json_emit(cli, o);
    }
    printf("lut invert %s -> %s (%s): %zu texels, %zu colours, %zu out of gamut (dE00 > %g)\n", inputs[0], output,
           skin_lut_invert_method_name(p.method), st.texels, st.colours, st.out_of_gamut, p.gamut_threshold);
    printf("  residual dE00: mean %.4f (in gamut %.4f), max %.4f; %.3f s\n", st.mean_residual,
           st.mean_residual_in_gamut, st.max_residual, st.seconds);
    return 0;
}

/* ---------------------------------------------------------------- lut forward */

int skin_cmd_lut_forward(skin_cli_t *cli, int argc, char **argv)
{
    const char *lut_path = NULL, *output = NULL;
    const skin_option_t options[] = {
        {"--lut", SKIN_OPT_STRING, &lut_path, NULL},
        {"-o", SKIN_OPT_STRING, &output, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    const char *inputs[1];
    int ninputs = 0;
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, inputs, 1, &ninputs);
    if (r == SKIN_OK && ninputs != 1)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "lut forward: expected one coefficient EXR (see 'skinvdb help lut forward')");
    if (r == SKIN_OK && !lut_path)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--lut: required");
    if (r == SKIN_OK && !output)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (.png or .exr)");
    if (r == SKIN_OK) {
        const char *dot = strrchr(output, '.');
        if (!dot || (strcmp(dot, ".png") != 0 && strcmp(dot, ".exr") != 0))
            r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: %s: expected a .png or .exr", output);
    }
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    double t0 = skin_seconds();
    skin_lut_t lut = {0};
    skin_image_t in = {0}, out = {0};
    float *coef = NULL, *rgb = NULL;
    r = skin_lut_read(&cli->ctx, lut_path, &lut);
    if (r == SKIN_OK)
        r = skin_image_read(&cli->ctx, inputs[0], SKIN_IMAGE_READ_LINEAR, &in);
    if (r == SKIN_OK)
        r = skin_image_require_coefficients(&cli->ctx, &in, inputs[0]);
    size_t n = (size_t)in.width * (size_t)in.height;
    if (r == SKIN_OK) {
        coef = malloc(3 * n * sizeof *coef);
        rgb = malloc(3 * n * sizeof *rgb);
        if (!coef || !rgb)
            r = skin_error(&cli->ctx, SKIN_ERR_NOMEM, "%s: out of memory", inputs[0]);
    }
    if (r == SKIN_OK) {
        int ch[3] = {skin_image_find_channel(&in, SKIN_IMAGE_CHANNEL_MELANIN),
                     skin_image_find_channel(&in, SKIN_IMAGE_CHANNEL_BLEND),
                     skin_image_find_channel(&in, SKIN_IMAGE_CHANNEL_HEMOGLOBIN)};
        static const char *const names[3] = {SKIN_IMAGE_CHANNEL_MELANIN, SKIN_IMAGE_CHANNEL_BLEND,
                                             SKIN_IMAGE_CHANNEL_HEMOGLOBIN};
        size_t outside = 0, first = 0;
        int first_axis = 0;
        for (size_t i = 0; i < n; ++i)
            for (int a = 0; a < 3; ++a) {
                float v = in.pixels[i * (size_t)in.channels + (size_t)ch[a]];
                if (isfinite(v) && (v < 0.0f || v > 1.0f) && outside++ == 0) {
                    first = i;
                    first_axis = a;
                }
                coef[3 * i + (size_t)a] = v;
            }
        /* Fractions outside [0, 1] are not skin: refuse rather than clamp them silently. */
        if (outside)
            r = skin_error(&cli->ctx, SKIN_ERR_BAD_INPUT,
                           "%s: %zu values outside [0, 1], the first %s = %g at texel (%zu, %zu)", inputs[0], outside,
                           names[first_axis], in.pixels[first * (size_t)in.channels + (size_t)ch[first_axis]],
                           first % (size_t)in.width, first / (size_t)in.width);
        if (r == SKIN_OK && (r = skin_lut_forward_image(&cli->ctx, &lut, in.width, in.height, coef, rgb)) != SKIN_OK)
            r = skin_error(&cli->ctx, SKIN_ERR_BAD_INPUT, "%s: %s", inputs[0], /* the file, not "coefficients" */
                           strncmp(cli->ctx.message, "coefficients: ", 14) == 0 ? cli->ctx.message + 14
                                                                                : cli->ctx.message);
    }
    static const char *const rgb_names[3] = {"R", "G", "B"};
    if (r == SKIN_OK)
        r = make_output(cli, in.width, in.height, rgb_names, rgb, lut_path, &out);
    if (r == SKIN_OK)
        r = skin_image_write(&cli->ctx, &out, output);
    int width = in.width, height = in.height;
    skin_image_destroy(&in);
    skin_image_destroy(&out);
    free(coef);
    free(rgb);
    skin_lut_destroy(&lut);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "coefficients", json_string(inputs[0]));
        json_object_set_new(o, "output", json_string(output));
        json_object_set_new(o, "width", json_integer(width));
        json_object_set_new(o, "height", json_integer(height));
        json_object_set_new(o, "seconds", json_real(skin_seconds() - t0));
        return skin_json_emit(cli, o);
    }
    printf("lut forward %s -> %s (%d x %d)\n", inputs[0], output, width, height);
    return 0;
}

/* ---------------------------------------------------------------- lut train-mlp */

static skin_result_t parse_hidden(skin_cli_t *cli, const char *text, skin_mlp_train_params_t *p)
{
    p->hidden_count = 0;
    const char *c = text;
    while (*c) {
        char *end = NULL;
        long v = strtol(c, &end, 10);
        if (end == c || p->hidden_count >= SKIN_MLP_MAX_LAYERS - 1 || v < 1 || v > SKIN_MLP_MAX_WIDTH)
            return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--hidden: '%s' is not 1 to %d widths in [1, %d] (e.g. 32,32)",
                              text, SKIN_MLP_MAX_LAYERS - 1, SKIN_MLP_MAX_WIDTH);
        p->hidden[p->hidden_count++] = (int)v;
        c = *end == ',' ? end + 1 : end;
        if (*end && *end != ',')
            return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--hidden: '%s' is not a comma-separated list", text);
    }
    if (p->hidden_count == 0)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--hidden: empty");
    return SKIN_OK;
}

int skin_cmd_lut_train_mlp(skin_cli_t *cli, int argc, char **argv)
{
    const char *lut_path = NULL, *output = NULL, *hidden = NULL;
    long long seed = 1, epochs = 40, samples = 65536, batch = 256, threads = 0;
    skin_mlp_train_params_t p = skin_mlp_train_params_default();
    const skin_option_t options[] = {
        {"--lut", SKIN_OPT_STRING, &lut_path, NULL},
        {"-o", SKIN_OPT_STRING, &output, NULL},
        {"--seed", SKIN_OPT_INT, &seed, NULL},
        {"--hidden", SKIN_OPT_STRING, &hidden, NULL},
        {"--epochs", SKIN_OPT_INT, &epochs, NULL},
        {"--samples", SKIN_OPT_INT, &samples, NULL},
        {"--batch", SKIN_OPT_INT, &batch, NULL},
        {"--learning-rate", SKIN_OPT_DOUBLE, &p.learning_rate, NULL},
        {"--threads", SKIN_OPT_INT, &threads, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (r == SKIN_OK && !lut_path)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--lut: required");
    if (r == SKIN_OK && !output)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the weights file)");
    if (r == SKIN_OK && hidden)
        r = parse_hidden(cli, hidden, &p);
    if (r == SKIN_OK && seed < 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--seed: %lld is negative", seed);
    if (r == SKIN_OK && (epochs < 1 || epochs > 100000 || samples < 16 || samples > (1 << 24) || batch < 1 ||
                         batch > samples || threads < 0 || threads > 4096))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: out of range",
                       epochs < 1 || epochs > 100000 ? "--epochs"
                       : samples < 16 || samples > (1 << 24) ? "--samples"
                       : batch < 1 || batch > samples ? "--batch"
                                                       : "--threads");
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    p.seed = (uint64_t)seed;
    p.epochs = (int)epochs;
    p.samples = (int)samples;
    p.batch = (int)batch;
    p.threads = (int)threads;
    if ((r = skin_mlp_train_validate(&cli->ctx, &p)) != SKIN_OK)
        return skin_cli_fail(cli, r);
    skin_lut_t lut = {0};
    skin_mlp_t mlp = {0};
    skin_mlp_train_report_t rep = {0};
    r = skin_lut_read(&cli->ctx, lut_path, &lut);
    if (r == SKIN_OK)
        r = skin_mlp_train(&cli->ctx, &lut, &p, &mlp, &rep);
    if (r == SKIN_OK)
        r = skin_mlp_write(&cli->ctx, output, &mlp);
    size_t params = mlp.param_count;
    skin_mlp_destroy(&mlp);
    skin_lut_destroy(&lut);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "output", json_string(output));
        json_object_set_new(o, "parameters", json_integer((json_int_t)params));
        json_object_set_new(o, "seed", json_integer((json_int_t)p.seed));
        json_object_set_new(o, "epochs", json_integer(p.epochs));
        json_object_set_new(o, "rmse_unit", json_real(rep.rmse_unit));
        json_object_set_new(o, "seconds", json_real(rep.seconds));
        return skin_json_emit(cli, o);
    }
    printf("lut train-mlp -> %s: %zu parameters, %d epochs, training RMSE %.4f (axis units), %.2f s\n", output, params,
           p.epochs, rep.rmse_unit, rep.seconds);
    return 0;
}
