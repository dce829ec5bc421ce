/*
 * fuzz_oiio.h — for the targets whose files go through the OpenImageIO module (image, exr,
 * envmap): load the module before fuzzing starts.
 *
 * skin_image_read opens libskinvdb_oiio.so with dlopen on first use. libFuzzer counts the
 * coverage of the modules loaded before it starts (it reported cov 33 with the module and
 * 32 without: the adapter's code was invisible to it), and a module that fails to load
 * turns every input into the same clean refusal, which a fuzzer would happily run for
 * hours. So LLVMFuzzerInitialize reads a 1×1 PNG through it, and stops the run if that
 * fails. replay.c calls it too.
 */
#ifndef SKIN_FUZZ_OIIO_H
#define SKIN_FUZZ_OIIO_H

#include "fuzz.h"
#include "skin/image.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    static const uint8_t png[] = {
        0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00,
        0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00, 0x00, 0x90, 0x77, 0x53, 0xde, 0x00, 0x00, 0x00,
        0x0c, 0x49, 0x44, 0x41, 0x54, 0x08, 0x99, 0x63, 0x68, 0x68, 0x68, 0x00, 0x00, 0x03, 0x04, 0x01, 0x81, 0x1e,
        0xce, 0xff, 0xa6, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
    char path[512];
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_image_t img;
    if (skin_fuzz_temp_file(png, sizeof png, ".png", path, sizeof path) != 0 ||
        skin_image_read(&ctx, path, 0, &img) != SKIN_OK) {
        fprintf(stderr, "fuzz: cannot read a 1x1 PNG through the OpenImageIO module: %s\n", ctx.message);
        abort();
    }
    skin_image_destroy(&img);
    unlink(path);
    return 0;
}

#endif
