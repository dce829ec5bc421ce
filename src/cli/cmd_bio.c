/*
 * cmd_bio.c — `skinvdb bio`: optical coefficients of both layers for given biology.
 */
#include <stdio.h>

#include "cli/cli.h"
#include "skin/bio.h"

static int run_bio(skin_cli_t *cli, int argc, char **argv)
{
    skin_bio_params_t p = skin_bio_params_default();
    int seen_melanin = 0, seen_blend = 0, seen_hemoglobin = 0;
    const skin_option_t options[] = {
        {"--melanin", SKIN_OPT_DOUBLE, &p.melanin, &seen_melanin},
        {"--blend", SKIN_OPT_DOUBLE, &p.blend, &seen_blend},
        {"--hemoglobin", SKIN_OPT_DOUBLE, &p.hemoglobin, &seen_hemoglobin},
        {"--oxygenation", SKIN_OPT_DOUBLE, &p.oxygenation, NULL},
        {"--g", SKIN_OPT_DOUBLE, &p.g, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (!seen_melanin || !seen_blend || !seen_hemoglobin)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_USAGE,
                                             "%s: required (bio needs --melanin, --blend and --hemoglobin)",
                                             !seen_melanin ? "--melanin" : !seen_blend ? "--blend" : "--hemoglobin"));
    skin_bio_optics_t o;
    if ((r = skin_bio_compute(&cli->ctx, &p, &o)) != SKIN_OK)
        return skin_cli_fail(cli, r);

    if (cli->json) {
        json_t *obj = json_object();
        json_object_set_new(obj, "melanin", json_real(p.melanin));
        json_object_set_new(obj, "blend", json_real(p.blend));
        json_object_set_new(obj, "hemoglobin", json_real(p.hemoglobin));
        json_object_set_new(obj, "oxygenation", json_real(p.oxygenation));
        json_object_set_new(obj, "g", json_real(p.g));
        json_object_set_new(obj, "wavelength_nm", skin_json_array(skin_bio_wavelength_nm, SKIN_CHANNELS));
        json_object_set_new(obj, "units", json_string("mm^-1"));
        json_object_set_new(obj, "mu_a_epidermis", skin_json_array(o.mu_a_epidermis, SKIN_CHANNELS));
        json_object_set_new(obj, "mu_a_dermis", skin_json_array(o.mu_a_dermis, SKIN_CHANNELS));
        json_object_set_new(obj, "mu_s_epidermis", skin_json_array(o.mu_s_epidermis, SKIN_CHANNELS));
        json_object_set_new(obj, "mu_s_dermis", skin_json_array(o.mu_s_dermis, SKIN_CHANNELS));
        return skin_json_emit(cli, obj);
    }
    printf("melanin %g, blend %g, hemoglobin %g, oxygenation %g, g %g\n", p.melanin, p.blend, p.hemoglobin,
           p.oxygenation, p.g);
    printf("%-16s %12s %12s %12s   (mm^-1)\n", "", "R 700", "G 546.1", "B 435.8");
    const struct { const char *name; const double *v; } rows[] = {
        {"mu_a epidermis", o.mu_a_epidermis},
        {"mu_a dermis", o.mu_a_dermis},
        {"mu_s epidermis", o.mu_s_epidermis},
        {"mu_s dermis", o.mu_s_dermis},
    };
    for (int i = 0; i < 4; ++i)
        printf("%-16s %12.6g %12.6g %12.6g\n", rows[i].name, rows[i].v[0], rows[i].v[1], rows[i].v[2]);
    return 0;
}

const skin_command_t skin_cmd_bio = {
    "bio",
    "absorption and scattering of epidermis and dermis for given melanin, blend, hemoglobin",
    "usage: skinvdb bio --melanin Cm --blend Bm --hemoglobin Ch [--oxygenation G] [--g G] [--json]\n"
    "\n"
    "Prints the absorption coefficient mu_a and the scattering coefficient mu_s of the\n"
    "epidermis and the dermis at R 700, G 546.1 and B 435.8 nm, in mm^-1 (paper Eqs. 1-7).\n"
    "\n"
    "  --melanin Cm       melanin volume fraction of the epidermis, [0, 1] (typical 0.013-0.43)\n"
    "  --blend Bm         eumelanin share of the melanin, [0, 1]\n"
    "  --hemoglobin Ch    hemoglobin volume fraction of the dermis, [0, 1] (typical 0.001-0.1)\n"
    "  --oxygenation G    oxygenated share of the hemoglobin, [0, 1] (default 0.75)\n"
    "  --g G              Henyey-Greenstein anisotropy, (-1, 1) (default 0: isotropic, mu_s = mu_s')\n"
    "                     mu_s = mu_s' / (1 - g)\n"
    "  --json             one JSON object: the inputs, mu_a_epidermis, mu_a_dermis,\n"
    "                     mu_s_epidermis, mu_s_dermis (arrays R, G, B)\n"
    "\n"
    "example: skinvdb bio --melanin 0.02 --blend 0.5 --hemoglobin 0.025 --json\n",
    run_bio,
};
