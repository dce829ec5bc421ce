/*
 * oiio_image.h — the C face of the OpenImageIO adapter (oiio_image.cpp).
 *
 * Two calls, nothing C++ crosses: decode any file OIIO reads into a skin_image_t as
 * float (values as stored, no transfer curve applied — image.c decides that), and write
 * an 8-bit RGB buffer to a file whose format OIIO picks from the extension. Every
 * exception is caught inside and becomes a result code plus "<path>: <what>".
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
