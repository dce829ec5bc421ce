/*
 * cmd_slab.c — `skinvdb slab`: diffuse reflectance of the two-layer skin slab.
 *
 * Coefficients come from the biophysical model (bio.h) unless set directly with
 * --mua-* / --mus-* (mm⁻¹); each direct flag overrides just its own layer and quantity.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "skin/bio.h"
#include "skin/slab.h"

static skin_result_t parse_estimator(skin_cli_t *cli, const char *name, skin_slab_estimator_t *out)
{
    if (strcmp(name, "spectral") == 0)
        *out = SKIN_SLAB_SPECTRAL;
    else if (strcmp(name, "per-channel") == 0)
        *out = SKIN_SLAB_PER_CHANNEL;
    else
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--estimator: '%s' is not spectral or per-channel", name);
    return SKIN_OK;
}

static skin_result_t parse_channels(skin_cli_t *cli, const char *text, int *mask)
{
    *mask = 0;
    for (const char *c = text; *c; ++c) {
        if (*c == 'r' || *c == 'R')
            *mask |= 1;
        else if (*c == 'g' || *c == 'G')
            *mask |= 2;
        else if (*c == 'b' || *c == 'B')
            *mask |= 4;
        else if (*c != ',')
            return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--channels: '%s' is not a subset of r,g,b", text);
    }
    if (!*mask)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "--channels: empty");
    return SKIN_OK;
}

static void print_row(const char *name, const double *v, const double *err)
{
    printf("%-10s", name);
    for (int c = 0; c < 3; ++c) {
        if (err)
            printf("  %9.6f ± %-8.6f", v[c], err[c]);
        else
            printf("  %9.6f %-10s", v[c], "");
    }
    printf("\n");
}

static int run_slab(skin_cli_t *cli, int argc, char **argv)
{
    skin_slab_params_t sp = skin_slab_params_default();
    skin_bio_params_t bp = {0.02, 0.5, 0.025, SKIN_BIO_DEFAULT_OXYGENATION, 0.0};
    double mua_e[3], mus_e[3], mua_d[3], mus_d[3];
    int seen_mua_e = 0, seen_mus_e = 0, seen_mua_d = 0, seen_mus_d = 0;
    long long paths = (long long)sp.paths, seed = (long long)sp.seed, threads = 0;
    const char *estimator = "spectral", *distribution = "beckmann", *channels = "r,g,b";
    const skin_option_t options[] = {
        {"--melanin", SKIN_OPT_DOUBLE, &bp.melanin, NULL},
        {"--blend", SKIN_OPT_DOUBLE, &bp.blend, NULL},
        {"--hemoglobin", SKIN_OPT_DOUBLE, &bp.hemoglobin, NULL},
        {"--oxygenation", SKIN_OPT_DOUBLE, &bp.oxygenation, NULL},
        {"--g", SKIN_OPT_DOUBLE, &bp.g, NULL},
        {"--thickness-mm", SKIN_OPT_DOUBLE, &sp.thickness_mm, NULL},
        {"--dermis-thickness-mm", SKIN_OPT_DOUBLE, &sp.dermis_thickness_mm, NULL},
        {"--ior", SKIN_OPT_DOUBLE, &sp.ior, NULL},
        {"--roughness", SKIN_OPT_DOUBLE, &sp.roughness, NULL},
        {"--distribution", SKIN_OPT_STRING, &distribution, NULL},
        {"--paths", SKIN_OPT_INT, &paths, NULL},
        {"--seed", SKIN_OPT_INT, &seed, NULL},
        {"--threads", SKIN_OPT_INT, &threads, NULL},
        {"--estimator", SKIN_OPT_STRING, &estimator, NULL},
        {"--channels", SKIN_OPT_STRING, &channels, NULL},
        {"--mua-epidermis", SKIN_OPT_RGB, mua_e, &seen_mua_e},
        {"--mus-epidermis", SKIN_OPT_RGB, mus_e, &seen_mus_e},
        {"--mua-dermis", SKIN_OPT_RGB, mua_d, &seen_mua_d},
        {"--mus-dermis", SKIN_OPT_RGB, mus_d, &seen_mus_d},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (r == SKIN_OK)
        r = parse_estimator(cli, estimator, &sp.estimator);
    if (r == SKIN_OK)
        r = parse_channels(cli, channels, &sp.channel_mask);
    if (r == SKIN_OK && strcmp(distribution, "beckmann") != 0 && strcmp(distribution, "ggx") != 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--distribution: '%s' is not beckmann or ggx", distribution);
    if (r == SKIN_OK && paths <= 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--paths: %lld is not a positive count", paths);
    if (r == SKIN_OK && seed < 0)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--seed: %lld is negative", seed);
    if (r == SKIN_OK && (threads < 0 || threads > 1024))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--threads: %lld is not in 0..1024", threads);
    skin_bio_optics_t optics;
    if (r == SKIN_OK)
        r = skin_bio_compute(&cli->ctx, &bp, &optics);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);

    sp.distribution = strcmp(distribution, "ggx") == 0;
    sp.paths = (uint64_t)paths;
    sp.seed = (uint64_t)seed;
    sp.threads = (int)threads;
    sp.g = bp.g;
    for (int c = 0; c < 3; ++c) {
        sp.mu_a_epidermis[c] = seen_mua_e ? mua_e[c] : optics.mu_a_epidermis[c];
        sp.mu_s_epidermis[c] = seen_mus_e ? mus_e[c] : optics.mu_s_epidermis[c];
        sp.mu_a_dermis[c] = seen_mua_d ? mua_d[c] : optics.mu_a_dermis[c];
        sp.mu_s_dermis[c] = seen_mus_d ? mus_d[c] : optics.mu_s_dermis[c];
    }

    skin_slab_result_t res;
    r = skin_slab_run(&cli->ctx, &sp, &res);
    if (r != SKIN_OK && r != SKIN_ERR_INTERRUPTED)
        return skin_cli_fail(cli, r);
    if (r == SKIN_ERR_INTERRUPTED)
        skin_note(&cli->ctx, "interrupted: result of the %llu paths traced so far", (unsigned long long)res.paths);

    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "rd", skin_json_array(res.rd, 3));
        json_object_set_new(o, "rd_stderr", skin_json_array(res.rd_stderr, 3));
        json_object_set_new(o, "tt", skin_json_array(res.tt, 3));
        json_object_set_new(o, "tt_stderr", skin_json_array(res.tt_stderr, 3));
        json_object_set_new(o, "specular", skin_json_array(res.specular, 3));
        json_object_set_new(o, "absorbed", skin_json_array(res.absorbed, 3));
        json_object_set_new(o, "paths", json_integer((json_int_t)res.paths));
        json_object_set_new(o, "scattering_events", json_integer((json_int_t)res.scattering_events));
        json_object_set_new(o, "null_events", json_integer((json_int_t)res.null_events));
        json_object_set_new(o, "lost_paths", json_integer((json_int_t)res.lost_paths));
        json_object_set_new(o, "seconds", json_real(res.seconds));
        json_object_set_new(o, "events_per_second", json_real(res.events_per_second));
        json_object_set_new(o, "estimator", json_string(estimator));
        json_object_set_new(o, "seed", json_integer((json_int_t)sp.seed));
        json_object_set_new(o, "thickness_mm", json_real(sp.thickness_mm));
        json_object_set_new(o, "dermis_thickness_mm",
                            isinf(sp.dermis_thickness_mm) ? json_null() : json_real(sp.dermis_thickness_mm));
        json_object_set_new(o, "ior", json_real(sp.ior));
        json_object_set_new(o, "roughness", json_real(sp.roughness));
        json_object_set_new(o, "distribution", json_string(distribution));
        json_object_set_new(o, "g", json_real(sp.g));
        json_object_set_new(o, "mu_a_epidermis", skin_json_array(sp.mu_a_epidermis, 3));
        json_object_set_new(o, "mu_s_epidermis", skin_json_array(sp.mu_s_epidermis, 3));
        json_object_set_new(o, "mu_a_dermis", skin_json_array(sp.mu_a_dermis, 3));
        json_object_set_new(o, "mu_s_dermis", skin_json_array(sp.mu_s_dermis, 3));
        json_object_set_new(o, "interrupted", json_boolean(r == SKIN_ERR_INTERRUPTED));
        int rc = skin_json_emit(cli, o);
        return rc ? rc : (r == SKIN_ERR_INTERRUPTED ? 1 : 0);
    }
    printf("slab: epidermis %g mm over ", sp.thickness_mm);
    if (isinf(sp.dermis_thickness_mm))
        printf("a semi-infinite dermis");
    else
        printf("%g mm of dermis", sp.dermis_thickness_mm);
    printf(", ior %g, roughness %g (%s), g %g, %s, %llu paths, %.2f s\n", sp.ior, sp.roughness, distribution, sp.g,
           estimator, (unsigned long long)res.paths, res.seconds);
    printf("%-10s  %-20s  %-20s  %-20s\n", "", "R 700", "G 546.1", "B 435.8");
    print_row("Rd", res.rd, res.rd_stderr);
    if (!isinf(sp.dermis_thickness_mm))
        print_row("Tt", res.tt, res.tt_stderr);
    print_row("specular", res.specular, NULL);
    print_row("absorbed", res.absorbed, NULL);
    printf("%.3g collisions/s (%llu scattering, %llu null)\n", res.events_per_second,
           (unsigned long long)res.scattering_events, (unsigned long long)res.null_events);
    if (res.lost_paths)
        printf("%llu paths given up after 2^20 scatterings (counted as absorbed)\n",
               (unsigned long long)res.lost_paths);
    return r == SKIN_ERR_INTERRUPTED ? 1 : 0;
}

const skin_command_t skin_cmd_slab = {
    "slab",
    "Monte Carlo diffuse reflectance Rd of the two-layer skin slab (MCML-style)",
    "usage: skinvdb slab [biology | coefficients] [geometry] [sampling] [--json]\n"
    "\n"
    "Traces a collimated beam at normal incidence into a plane-parallel slab: an\n"
    "epidermis of thickness t over a dermis (semi-infinite unless given), index-matched\n"
    "to each other, under a rough dielectric surface. Prints per channel (R 700, G 546.1,\n"
    "B 435.8 nm) the diffuse reflectance Rd (light that entered and came back out, the\n"
    "first-surface reflection excluded), the total transmittance Tt (finite dermis), the\n"
    "specular reflection, and standard errors. Rd is what MCML reports as Rd.\n"
    "\n"
    "biology (the coefficients of SPEC §3; defaults: a fair skin)\n"
    "  --melanin Cm            [0, 1] (default 0.02)\n"
    "  --blend Bm              eumelanin share, [0, 1] (default 0.5)\n"
    "  --hemoglobin Ch         [0, 1] (default 0.025)\n"
    "  --oxygenation G         [0, 1] (default 0.75)\n"
    "  --g G                   Henyey-Greenstein anisotropy in (-1, 1) (default 0); mu_s = mu_s'/(1-g)\n"
    "coefficients (mm^-1, r,g,b; each overrides the biology for that layer and quantity)\n"
    "  --mua-epidermis r,g,b   --mus-epidermis r,g,b   (mu_s is the scattering coefficient)\n"
    "  --mua-dermis r,g,b      --mus-dermis r,g,b\n"
    "geometry and interface\n"
    "  --thickness-mm T        epidermis thickness, > 0 (default 0.1)\n"
    "  --dermis-thickness-mm D dermis thickness, > 0 (default: semi-infinite)\n"
    "  --ior N                 refractive index of both layers, >= 1 (default 1.4; 1 = no interface)\n"
    "  --roughness R           microfacet roughness alpha in [0, 1] (default 0.35; 0 = smooth)\n"
    "  --distribution D        beckmann (default) or ggx\n"
    "sampling\n"
    "  --paths N               paths (default 1000000; per channel with --estimator per-channel)\n"
    "  --seed S                (default 1); the result is bit-identical for any --threads\n"
    "  --threads N             (default: all cores)\n"
    "  --estimator E           spectral (default: one path for all channels, spectral tracking)\n"
    "                          or per-channel (one delta-tracked path per channel)\n"
    "  --channels r,g,b        subset of channels for --estimator per-channel (default all)\n"
    "  --json                  keys rd, rd_stderr, tt, tt_stderr, specular, absorbed, paths,\n"
    "                          seconds, events_per_second, and the inputs\n"
    "\n"
    "example (the MCML reference slab: n = 1, mua 1, mus 9, g 0.75, 0.2 mm → Rd 0.09734, Tt 0.66096):\n"
    "  skinvdb slab --ior 1 --g 0.75 --thickness-mm 0.1 --dermis-thickness-mm 0.1 \\\n"
    "    --mua-epidermis 1,1,1 --mus-epidermis 9,9,9 --mua-dermis 1,1,1 --mus-dermis 9,9,9\n",
    run_slab,
};
