/*
 * cmd_envmap.c — `skinvdb envmap`: write the procedural studio environment as an EXR.
 */
#include <stdio.h>

#include "cli/cli.h"
#include "skin/envmap.h"
#include "skin/image.h"

static int run_envmap(skin_cli_t *cli, int argc, char **argv)
{
    const char *out = NULL;
    long long width = 512;
    const skin_option_t options[] = {
        {"-o", SKIN_OPT_STRING, &out, NULL},
        {"--width", SKIN_OPT_INT, &width, NULL},
        {NULL, SKIN_OPT_FLAG, NULL, NULL},
    };
    skin_result_t r = skin_cli_parse(cli, options, argc, argv, NULL, 0, NULL);
    if (r == SKIN_OK && !out)
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "-o: required (the EXR to write)");
    if (r == SKIN_OK && (width < 8 || width > 16384 || width % 2))
        r = skin_error(&cli->ctx, SKIN_ERR_USAGE, "--width: %lld is not an even number in 8..16384", width);
    skin_image_t img = {0};
    if (r == SKIN_OK)
        r = skin_envmap_make_studio(&cli->ctx, (int)width, (int)width / 2, &img);
    if (r == SKIN_OK)
        r = skin_image_write_exr(&cli->ctx, &img, out, NULL);
    skin_image_destroy(&img);
    if (r != SKIN_OK)
        return skin_cli_fail(cli, r);
    if (cli->json) {
        json_t *o = json_object();
        json_object_set_new(o, "exr", json_string(out));
        json_object_set_new(o, "width", json_integer(width));
        json_object_set_new(o, "height", json_integer(width / 2));
        return skin_json_emit(cli, o);
    }
    printf("envmap: %s (%lldx%lld, studio lighting for a camera on +z)\n", out, width, width / 2);
    return 0;
}

const skin_command_t skin_cmd_envmap = {
    "envmap",
    "write the procedural studio environment map (equirectangular EXR)",
    "usage: skinvdb envmap -o sky.exr [--width W] [--json]\n"
    "\n"
    "Writes a linear-radiance equirectangular environment (width W, height W/2, default\n"
    "512) for a subject at the origin seen from +z: a warm key light above camera left,\n"
    "a cool fill camera right, a rim light behind, a dim grey sky and floor. Use it as an\n"
    "\"environment\" light in a scene file (scenes/README.md gives the mapping).\n",
    run_envmap,
};
