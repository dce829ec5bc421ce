/*
 * oiio_image.h — the C face of the OpenImageIO adapter (oiio_image.cpp).
 *
 * Two calls, nothing C++ crosses: decode any file OIIO reads into a skin_image_t as
 * float (values as stored, no transfer curve applied — image.c decides that), and write
 * an 8-bit RGB buffer to a file whose format OIIO picks from the extension. Every
 * exception is caught inside and becomes a result code plus "<path>: <what>".
 *
 * Loaded on first use. Debian's OpenImageIO brings 264 shared libraries (opencv, ffmpeg,
 * gdal, ...), 0.3 s of start-up (0.6 s under the sanitizers) relocated in every process
 * that links it; so the adapter is a module of its own (libskinvdb_oiio.so, linked to
 * OIIO and nothing of ours), which oiio_loader.c opens with dlopen the first time an image
 * is read or a PNG written: `bio`, `slab`, `info`, `help` and every refusal of a bad scene
 * or mesh start without it. The module reaches back into skinvdb only through the
 * skin_oiio_host_t table it is handed (errors, image buffers), so it links no skinvdb
 * library. Where it is looked for: $SKIN_OIIO_MODULE, else next to the running executable,
 * else where the build put it (SKIN_OIIO_MODULE_PATH, compiled in).
 */
#ifndef SKIN_ADAPTERS_OIIO_IMAGE_H
#define SKIN_ADAPTERS_OIIO_IMAGE_H

#include <stdint.h>

#include "skin/context.h"
#include "skin/image.h"

SKIN_EXTERN_C_BEGIN

/* What the file said about its pixels, beyond the image itself. */
typedef struct skin_oiio_file_info {
    int integer_format;   /* 1: stored as integers (PNG, JPEG, 8/16-bit TIFF), read as v / max */
    int alpha_channel;    /* index of the alpha channel in the image, -1 if none */
    char format_name[32]; /* OIIO's reader: "png", "jpeg", "openexr", "hdr", "tiff", ... */
} skin_oiio_file_info_t;

/* What the module calls back into (oiio_loader.c fills it with skinvdb's own functions). */
typedef struct skin_oiio_host {
    skin_result_t (*error)(skin_context_t *ctx, skin_result_t code, const char *fmt, ...);
    skin_result_t (*image_create)(skin_context_t *ctx, skin_image_t *img, int width, int height, int channels,
                                  const char *const *names);
    void (*image_destroy)(skin_image_t *img);
    int (*image_find_channel)(const skin_image_t *img, const char *name);
    int (*image_size_valid)(int width, int height, int channels);
} skin_oiio_host_t;

/* The module's entry points (the calls below, with the host table first). */
typedef struct skin_oiio_module_api {
    int abi;
    skin_result_t (*read)(const skin_oiio_host_t *host, skin_context_t *ctx, const char *path, skin_image_t *img,
                          skin_oiio_file_info_t *info);
    skin_result_t (*write_rgb8)(const skin_oiio_host_t *host, skin_context_t *ctx, const char *file_path,
                                const char *report_path, int width, int height, const uint8_t *rgb);
} skin_oiio_module_api_t;

/* The one symbol the module exports; `abi` must equal SKIN_OIIO_ABI (layouts above). */
#define SKIN_OIIO_ABI 1
#define SKIN_OIIO_MODULE_SYMBOL "skin_oiio_module"
typedef const skin_oiio_module_api_t *(*skin_oiio_module_fn)(int abi);

/*
 * Decode subimage 0, level 0 of `path` (which must exist) into `img` (created here, with
 * the file's channel names; zeroed on failure). Errors: SKIN_ERR_BAD_INPUT (cannot be
 * decoded, deep or volume data, size beyond image.h's limits, bad channel names),
 * SKIN_ERR_NOMEM.
 */
skin_result_t skin_oiio_read(skin_context_t *ctx, const char *path, skin_image_t *img, skin_oiio_file_info_t *info);

/*
 * Write width × height interleaved 8-bit RGB (top row first) to `file_path`, tagged sRGB.
 * `report_path` names the file in messages (the final path of an atomic write).
 * Errors: SKIN_ERR_IO, SKIN_ERR_NOMEM.
 */
skin_result_t skin_oiio_write_rgb8(skin_context_t *ctx, const char *file_path, const char *report_path, int width,
                                   int height, const uint8_t *rgb);

SKIN_EXTERN_C_END

#endif
