/*
 * cmd_lut.c — `skinvdb lut SUBCOMMAND`: the albedo lookup table (SPEC §7, lut.h).
 *
 * build and info live here; forward, invert and train-mlp are the inversion's
 * (cmd_lut_invert.c). Weak stand-ins keep a tree without that file linking: they fail
 * with one error line and exit 2.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "skin/atomic_file.h"
#include "skin/lut.h"
#include "skin/microfacet.h"

static const char *const axis_label[SKIN_LUT_AXES] = {"melanin", "blend", "hemoglobin"};
static const char *const channel_label[3] = {"R 700", "G 546.1", "B 435.8"};
static const char *const bins_option[SKIN_LUT_AXES] = {"--melanin-bins", "--blend-bins", "--hemoglobin-bins"};
static const char *const range_option[SKIN_LUT_AXES] = {"--melanin-range", "--blend-range", "--hemoglobin-range"};

/* ---------------------------------------------------------------- describing a table */

static const char *spacing_name(skin_lut_spacing_t s) { return s == SKIN_LUT_SPACING_SQRT ? "sqrt" : "linear"; }
static const char *distribution_name(int d) { return d == SKIN_MICROFACET_GGX ? "ggx" : "beckmann"; }

static json_t *lut_json(const char *path, const skin_lut_t *lut)
{
    skin_lut_summary_t sum;
    skin_lut_summarize(lut, &sum);
    const skin_lut_settings_t *s = &lut->settings;
    json_t *o = json_object(), *axes = json_object();
    json_object_set_new(o, "file", json_string(path));
    json_object_set_new(o, "format", json_string("lut"));
    json_object_set_new(o, "format_version", json_integer(SKIN_LUT_FORMAT_VERSION));
    json_object_set_new(o, "version", json_string(lut->version));
    json_object_set_new(o, "entries", json_integer((json_int_t)lut->entry_count));
    for (int a = 0; a < SKIN_LUT_AXES; ++a) {
        json_t *j = json_object();
        json_object_set_new(j, "bins", json_integer(lut->axis[a].bins));
        json_object_set_new(j, "lo", json_real(lut->axis[a].lo));
        json_object_set_new(j, "hi", json_real(lut->axis[a].hi));
        json_object_set_new(j, "spacing", json_string(spacing_name(lut->axis[a].spacing)));
        json_object_set_new(axes, axis_label[a], j);
    }
    json_object_set_new(o, "axes", axes);
    json_t *st = json_object();
    json_object_set_new(st, "thickness_mm", json_real(s->thickness_mm));
    json_object_set_new(st, "ior", json_real(s->ior));
    json_object_set_new(st, "roughness", json_real(s->roughness));
    json_object_set_new(st, "distribution", json_string(distribution_name(s->distribution)));
    json_object_set_new(st, "g", json_real(s->g));
    json_object_set_new(st, "oxygenation", json_real(s->oxygenation));
    json_object_set_new(st, "paths", json_integer((json_int_t)s->paths));
    json_object_set_new(st, "seed", json_integer((json_int_t)s->seed));
    json_object_set_new(st, "seconds", json_real(s->seconds));
    json_object_set_new(o, "settings", st);
    json_object_set_new(o, "rd_min", skin_json_array(sum.rd_min, 3));
    json_object_set_new(o, "rd_max", skin_json_array(sum.rd_max, 3));
    json_object_set_new(o, "stderr_max", skin_json_array(sum.stderr_max, 3));
    json_object_set_new(o, "stderr_mean", skin_json_array(sum.stderr_mean, 3));
    return o;
}

static void lut_print(const char *path, const skin_lut_t *lut)
{
    skin_lut_summary_t sum;
    skin_lut_summarize(lut, &sum);
    const skin_lut_settings_t *s = &lut->settings;
    printf("%s: skinvdb LUT (format %d), built by skinvdb %s, %zu entries\n", path, SKIN_LUT_FORMAT_VERSION,
           lut->version, lut->entry_count);
    for (int a = 0; a < SKIN_LUT_AXES; ++a)
        printf("  %-10s %4d nodes over [%g, %g], %s spacing\n", axis_label[a], lut->axis[a].bins, lut->axis[a].lo,
               lut->axis[a].hi, spacing_name(lut->axis[a].spacing));
    printf("  slab: epidermis %g mm over a semi-infinite dermis, ior %g, roughness %g (%s), g %g, oxygenation %g\n",
           s->thickness_mm, s->ior, s->roughness, distribution_name(s->distribution), s->g, s->oxygenation);
    printf("  Monte Carlo: %llu paths per channel, seed %llu, built in %.1f s\n", (unsigned long long)s->paths,
           (unsigned long long)s->seed, s->seconds);
    printf("  %-10s %-10s %-10s %-12s %-12s\n", "channel", "Rd min", "Rd max", "stderr max", "stderr mean");
    for (int c = 0; c < 3; ++c)
        printf("  %-10s %-10.6f %-10.6f %-12.6f %-12.6f\n", channel_label[c], sum.rd_min[c], sum.rd_max[c],
               sum.stderr_max[c], sum.stderr_mean[c]);
}

int skin_cli_lut_describe(skin_cli_t *cli, const char *path)
{
    skin_lut_t lut;
    skin_result_t r = skin_lut_read(&cli->ctx, path, &lut);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    int code = 0;
    if (cli->json)
        code = skin_json_emit(cli, lut_json(path, &lut));
    else
        lut_print(path, &lut);
    skin_lut_destroy(&lut);
    return code;
}

/* ---------------------------------------------------------------- lut build */

/* "lo,hi" into two doubles. */
static skin_result_t parse_range(skin_cli_t *cli, const char *option, const char *text, skin_lut_axis_t *axis)
{
    char *end = NULL;
    double lo = strtod(text, &end);
    if (end == text || *end != ',')
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected lo,hi, got '%s'", option, text);
    const char *second = end + 1;
    double hi = strtod(second, &end);
    if (end == second || *end != '\0')
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected lo,hi, got '%s'", option, text);
    axis->lo = lo;
    axis->hi = hi;
    return SKIN_OK;
}

static skin_result_t parse_bins(skin_cli_t *cli, const char *option, long long v, skin_lut_axis_t *axis)
{
    if (v < 2 || v > SKIN_LUT_MAX_BINS)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: %lld is outside 2..%d", option, v, SKIN_LUT_MAX_BINS);
    axis->bins = (int)v;
    return SKIN_OK;
}

static int run_build(skin_cli_t *cli, int argc, char **argv)
{
    skin_lut_build_params_t p = skin_lut_build_params_default();
    const char *output = NULL, *spacing = NULL, *distribution = "beckmann";
    const char *range[SKIN_LUT_AXES] = {NULL, NULL, NULL};
    long long bins[SKIN_LUT_AXES], paths = (long long)p.settings.paths, seed = (long long)p.settings.seed;
    long long threads = 0;
    for (int a = 0; a < SKIN_LUT_AXES; ++a)
        bins[a] = p.axis[a].bins;
    const skin_option_t options[] = {
        {"-o", SKIN_OPT_STRING, &output, NULL},
        {"--melanin-bins", SKIN_OPT_INT, &bins[0], NULL},
        {"--blend-bins", SKIN_OPT_INT, &bins[1], NULL},
        {"--hemoglobin-bins", SKIN_OPT_INT, &bins[2], NULL},
        {"--melanin-range", SKIN_OPT_STRING, &range[0], NULL},
        {"--blend-range", SKIN_OPT_STRING, &range[1], NULL},
        {"--hemoglobin-range", SKIN_OPT_STRING, &range[2], NULL},
        {"--spacing", SKIN_OPT_STRING, &spacing, NULL},
        {"--thickness-mm", SKIN_OPT_DOUBLE, &p.settings.thickness_mm, NULL},
        {"--ior", SKIN_OPT_DOUBLE, &p.settings.ior, NULL},
        {"--roughness", SKIN_OPT_DOUBLE, &p.settings.roughness, NULL},
        {"--distribution", SKIN_OPT_STRING, &distribution, NULL},
        {"--g", SKIN_OPT_DOUBLE, &p.settings.g, NULL},
        {"--oxygenation", SKIN_OPT_DOUBLE, &p.settings.oxygenation, NULL},
        {"--paths", SKIN_OPT_INT, &paths, NULL},
        {"--seed", SKIN_OPT_INT, &seed, NULL},
        {"--threads", SKIN_OPT_INT, &threads, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (r == SKIN_OK && !output)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the .lut file to write)");
    for (int a = 0; a < SKIN_LUT_AXES && r == SKIN_OK; ++a) {
        r = parse_bins(cli, bins_option[a], bins[a], &p.axis[a]);
        if (r == SKIN_OK && range[a])
            r = parse_range(cli, range_option[a], range[a], &p.axis[a]);
    }
    if (r == SKIN_OK && spacing) {
        if (strcmp(spacing, "linear") == 0 || strcmp(spacing, "sqrt") == 0)
            for (int a = 0; a < SKIN_LUT_AXES; ++a)
                p.axis[a].spacing = strcmp(spacing, "sqrt") == 0 ? SKIN_LUT_SPACING_SQRT : SKIN_LUT_SPACING_LINEAR;
        else
            r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--spacing: '%s' is not linear or sqrt", spacing);
    }
    if (r == SKIN_OK) {
        if (strcmp(distribution, "beckmann") == 0 || strcmp(distribution, "ggx") == 0)
            p.settings.distribution = strcmp(distribution, "ggx") == 0 ? SKIN_MICROFACET_GGX : SKIN_MICROFACET_BECKMANN;
        else
            r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--distribution: '%s' is not beckmann or ggx", distribution);
    }
    if (r == SKIN_OK && (paths < 2 || paths > (1ll << 34)))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--paths: %lld is outside 2..2^34", paths);
    if (r == SKIN_OK && seed < 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--seed: %lld is negative", seed);
    if (r == SKIN_OK && (threads < 0 || threads > 1024))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--threads: %lld is not in 0..1024", threads);
    if (r == SKIN_OK) {
        p.settings.paths = (uint64_t)paths;
        p.settings.seed = (uint64_t)seed;
        p.threads = (int)threads;
        r = skin_lut_build_validate(&cli->ctx, &p);
    }
    if (r == SKIN_OK) {
        /* Fail on an unwritable destination now, not after minutes of Monte Carlo. */
        skin_atomic_file_t probe;
        r = skin_atomic_begin(&cli->ctx, &probe, output);
        if (r == SKIN_OK)
            skin_atomic_abort(&probe);
    }
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);

    skin_lut_t lut;
    r = skin_lut_build(&cli->ctx, &p, &lut);
    if (r == SKIN_OK)
        r = skin_lut_write(&cli->ctx, output, &lut);
    if (r != SKIN_OK) {
        skin_lut_destroy(&lut);
        return skin_cli_fail(cli, r);
    }
    double seconds = lut.settings.seconds;
    double rate = seconds > 0.0 ? 3.0 * (double)lut.settings.paths / seconds : 0.0;
    int code = 0;
    if (cli->json) {
        json_t *o = lut_json(output, &lut);
        json_object_set_new(o, "paths_per_second", json_real(rate));
        code = skin_json_emit(cli, o);
    } else {
        lut_print(output, &lut);
        printf("  %.3g paths/s (3 channels)\n", rate);
    }
    skin_lut_destroy(&lut);
    return code;
}

/* ---------------------------------------------------------------- lut info */

static int run_info(skin_cli_t *cli, int argc, char **argv)
{
    const skin_option_t options[] = {{NULL, SKIN_OPT_FLAG, NULL, NULL}};
    const char *positional[1];
    int npos = 0;
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, positional, 1, &npos);
    if (r == SKIN_OK && npos != 1)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "lut info: expected one .lut file (see 'skinvdb help lut')");
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    return skin_cli_lut_describe(cli, positional[0]);
}

/* ---------------------------------------------------------------- dispatch */

static int run_lut(skin_cli_t *cli, int argc, char **argv)
{
    if (argc < 1)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_USAGE,
                                             "lut: expected a subcommand: build, info, forward, invert, train-mlp"));
    const char *sub = argv[0];
    if (strcmp(sub, "build") == 0)
        return run_build(cli, argc - 1, argv + 1);
    if (strcmp(sub, "info") == 0)
        return run_info(cli, argc - 1, argv + 1);
    if (strcmp(sub, "forward") == 0)
        return skin_cmd_lut_forward(cli, argc - 1, argv + 1);
    if (strcmp(sub, "invert") == 0)
        return skin_cmd_lut_invert(cli, argc - 1, argv + 1);
    if (strcmp(sub, "train-mlp") == 0)
        return skin_cmd_lut_train_mlp(cli, argc - 1, argv + 1);
    return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_USAGE,
                                         "lut %s: unknown subcommand (build, info, forward, invert, train-mlp)", sub));
}

const skin_command_t skin_cmd_lut = {
    "lut",
    "the albedo lookup table: build (white Monte Carlo), info; forward, invert, train-mlp",
    "usage: skinvdb lut build -o FILE.lut [axes] [slab] [sampling] [--json]\n"
    "       skinvdb lut info FILE.lut [--json]\n"
    "       skinvdb lut forward | invert | train-mlp ...   (see below)\n"
    "\n"
    "The table holds, for every node (Cm, Bm, Ch) of a 3-D grid, the diffuse reflectance\n"
    "Rd (R 700, G 546.1, B 435.8 nm, linear) of the two-layer skin slab that `skinvdb slab`\n"
    "simulates: epidermis t over a semi-infinite dermis, the rough dielectric surface,\n"
    "light along the normal, first-surface specular excluded (SPEC §7), with each value's\n"
    "Monte Carlo standard error. The default table is 81 x 13 x 81 = 85,293 entries, sqrt\n"
    "spacing on Cm and Ch: its trilinear Rd is within twice its standard error of a direct\n"
    "slab run over Cm 0-0.5, Bm 0-1, Ch 0-0.3. The paper's 101 x 11 x 101 linear table\n"
    "(--melanin-bins 101 --blend-bins 11 --hemoglobin-bins 101 --spacing linear) is 30x\n"
    "off near Ch = 0, where Rd changes fastest.\n"
    "\n"
    "lut build: white Monte Carlo. Scattering depends on the channel only, so one set of\n"
    "walks per channel, traced with the smallest absorption of the table, serves every\n"
    "entry: each walk's path lengths in the two layers reweight it to any absorption.\n"
    "axes\n"
    "  --melanin-bins N        nodes along Cm (default 81)\n"
    "  --blend-bins N          nodes along Bm, the eumelanin share (default 13)\n"
    "  --hemoglobin-bins N     nodes along Ch (default 81); 2..4096 per axis\n"
    "  --melanin-range lo,hi   (default 0,1); likewise --blend-range, --hemoglobin-range\n"
    "  --spacing S             linear or sqrt (nodes dense near lo) on every axis; default:\n"
    "                          sqrt on Cm and Ch, linear on Bm\n"
    "slab\n"
    "  --thickness-mm T        epidermis thickness (default 0.1)\n"
    "  --ior N                 refractive index of the skin, [1, 4] (default 1.4)\n"
    "  --roughness R           interface roughness alpha, [0, 1] (default 0.35)\n"
    "  --distribution D        beckmann (default) or ggx\n"
    "  --g G                   Henyey-Greenstein anisotropy, mu_s = mu_s'/(1-g) (default 0)\n"
    "  --oxygenation G         hemoglobin oxygenation the table is built at (default 0.75)\n"
    "sampling\n"
    "  --paths N               walks per channel (default 262144 = 2^18: stderr <= ~0.001)\n"
    "  --seed S                (default 1); the table is bit-identical for any --threads\n"
    "  --threads N             (default: all cores)\n"
    "  --json                  file, entries, axes, settings, rd_min, rd_max, stderr_max,\n"
    "                          stderr_mean (per channel), paths_per_second\n"
    "\n"
    "lut info: the axes, build settings, skinvdb version, entry count, and per channel the\n"
    "range of Rd and the largest and mean standard error (`skinvdb info FILE.lut` too).\n"
    "\n"
    "File format (.lut, version 1): little-endian; a 208-byte header (magic \"SKINLUT\",\n"
    "format version, axes, settings, version string, entry count, CRC-32s of header and\n"
    "payload), then Rd and its stderr as float32, entry (im, ib, ih) at\n"
    "((im nb + ib) nh + ih) x 3 + channel. Every field is validated when read.\n"
    "\n"
    "lut forward --lut FILE.lut coef.exr -o albedo.png   coefficients -> albedo (trilinear)\n"
    "lut invert --lut FILE.lut albedo.(png|jpg|exr) -o coef.exr [--method joint|fast|nearest|mlp]\n"
    "lut train-mlp                                      the regressor behind --method mlp\n"
    "(these three come with the inversion; a build without it reports so.)\n"
    "\n"
    "example: skinvdb lut build -o skin.lut && skinvdb lut info skin.lut\n",
    run_lut,
};
