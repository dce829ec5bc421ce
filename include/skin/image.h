/*
 * image.h — float images with named channels, and their files (SPEC §6 film, §7 textures).
 *
 * An image is width × height pixels of `channels` interleaved floats, row-major, top row
 * first: the value of channel c at pixel (x, y) is pixels[(y * width + x) * channels + c].
 * Every channel has a name ("R", "G", "B", "A", "melanin", ...), and the image carries a
 * short list of metadata attributes (string, int or double key-values) that EXR files
 * store in their header: the renderer records spp, seed, scene and version there, and
 * `merge` reads spp back. Coefficient textures (SPEC §7) are EXRs with the channels
 * melanin, blend and hemoglobin, optionally thickness and oxygenation.
 *
 * Values are linear. Reading decodes integer formats (8/16-bit PNG, JPEG, TIFF) from the
 * sRGB transfer curve to linear unless SKIN_IMAGE_READ_LINEAR says the file already is
 * linear; float formats (EXR, HDR) come back as stored. The alpha channel is never
 * decoded. Writing EXR keeps floats (or rounds to half); writing PNG multiplies by
 * 2^exposure, clamps to [0, 1] and encodes to 8-bit sRGB. Every write goes through
 * skin/atomic_file.h, so the destination either keeps its old content or gets the whole
 * new file.
 *
 * Channel order: EXR stores channels sorted by name and readers may reorder them (OIIO
 * puts R, G, B, A first), so code that reads a file finds channels by name
 * (skin_image_find_channel), never by position.
 *
 * Ownership: a skin_image_t owns `pixels` and `attributes` (and every attribute's string
 * value). skin_image_create and skin_image_read fill a caller-provided struct;
 * skin_image_destroy frees what it owns and zeroes it. A zeroed struct is a valid empty
 * image that destroy accepts, as does NULL. Functions that fill an image leave it zeroed
 * on failure. Strings passed in are copied; strings returned point into the image and
 * live until the attribute is replaced or the image destroyed.
 *
 * Errors follow context.h: one message "<path>: <what>" (for files, always the path
 * first). Reading: a missing file is SKIN_ERR_NOT_FOUND ("<path>: no such file"); a file
 * that cannot be decoded, or claims an absurd size, is SKIN_ERR_BAD_INPUT.
 */
#ifndef SKIN_IMAGE_H
#define SKIN_IMAGE_H

#include <stddef.h>

#include "skin/compat.h"
#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_IMAGE_MAX_CHANNELS 64        /* channels an image may have */
#define SKIN_IMAGE_NAME_MAX 64            /* bytes of a channel or attribute name, with the NUL */
#define SKIN_IMAGE_MAX_DIMENSION 65536    /* largest width or height accepted */
#define SKIN_IMAGE_MAX_VALUES (1u << 30)  /* largest width × height × channels (4 GiB of floats) */

/* Channel names of coefficient textures (SPEC §7). */
#define SKIN_IMAGE_CHANNEL_MELANIN "melanin"
#define SKIN_IMAGE_CHANNEL_BLEND "blend"
#define SKIN_IMAGE_CHANNEL_HEMOGLOBIN "hemoglobin"
#define SKIN_IMAGE_CHANNEL_THICKNESS "thickness"
#define SKIN_IMAGE_CHANNEL_OXYGENATION "oxygenation"

typedef enum skin_image_attribute_type {
    SKIN_IMAGE_ATTRIBUTE_STRING = 0,
    SKIN_IMAGE_ATTRIBUTE_INT,
    SKIN_IMAGE_ATTRIBUTE_DOUBLE
} skin_image_attribute_type_t;

typedef struct skin_image_attribute {
    char name[SKIN_IMAGE_NAME_MAX];   /* unique within the image */
    skin_image_attribute_type_t type; /* which value below is meaningful */
    int value_int;                    /* SKIN_IMAGE_ATTRIBUTE_INT (EXR ints are 32-bit) */
    double value_double;              /* SKIN_IMAGE_ATTRIBUTE_DOUBLE */
    char *value_string;               /* SKIN_IMAGE_ATTRIBUTE_STRING: owned, NUL-terminated */
} skin_image_attribute_t;

typedef struct skin_image {
    int width;                    /* pixels per row, >= 1 */
    int height;                   /* rows, >= 1; row 0 is the top */
    int channels;                 /* values per pixel, 1 .. SKIN_IMAGE_MAX_CHANNELS */
    float *pixels;                /* owned: width * height * channels linear floats */
    char channel_names[SKIN_IMAGE_MAX_CHANNELS][SKIN_IMAGE_NAME_MAX]; /* [0, channels) used */
    int attribute_count;          /* entries in `attributes` */
    skin_image_attribute_t *attributes; /* owned: metadata, in the order set or read */
} skin_image_t;

/* ---------------------------------------------------------------- lifetime */

/* Non-zero when a width × height × channels image is within the limits above. */
int skin_image_size_valid(int width, int height, int channels);

/*
 * Allocate a zero-filled image. `names` holds `channels` names, or is NULL for defaults:
 * "Y" for one channel, R,G,B for three, R,G,B,A for four, "c0", "c1", ... otherwise.
 * Errors: SKIN_ERR_BAD_VALUE (size out of range, empty, long or duplicate name),
 * SKIN_ERR_NOMEM. `img` is overwritten (destroy an image before reusing its struct).
 */
skin_result_t skin_image_create(skin_context_t *ctx, skin_image_t *img, int width, int height, int channels,
                                const char *const *names);

/* Free what the image owns and zero it. Accepts NULL and zeroed images; safe twice. */
void skin_image_destroy(skin_image_t *img);

/* Pointer to the first channel of pixel (x, y). No bounds check beyond SKIN_ASSERT. */
static inline float *skin_image_pixel(const skin_image_t *img, int x, int y)
{
    SKIN_ASSERT(x >= 0 && x < img->width && y >= 0 && y < img->height);
    return img->pixels + ((size_t)y * (size_t)img->width + (size_t)x) * (size_t)img->channels;
}

/* ---------------------------------------------------------------- channels */

/* Rename channel `channel`. Errors: SKIN_ERR_BAD_VALUE (index, empty/long/duplicate name). */
skin_result_t skin_image_set_channel_name(skin_context_t *ctx, skin_image_t *img, int channel, const char *name);

/* Index of the channel called `name` (exact, case-sensitive), or -1. */
int skin_image_find_channel(const skin_image_t *img, const char *name);

/*
 * Check that every one of `names[0 .. count)` is a channel of `img`. On the first one
 * missing: SKIN_ERR_BAD_INPUT "<path>: missing channel 'melanin' (has: R, G, B)".
 * `path` names the image in the message (a file, or any label).
 */
skin_result_t skin_image_require_channels(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                          const char *const *names, int count);

/* skin_image_require_channels for a coefficient texture: melanin, blend, hemoglobin. */
skin_result_t skin_image_require_coefficients(skin_context_t *ctx, const skin_image_t *img, const char *path);

/* Number of NaN or infinite values; the index into `pixels` of the first in *first_index
 * (may be NULL; left alone when there is none). */
size_t skin_image_count_nonfinite(const skin_image_t *img, size_t *first_index);

/* ---------------------------------------------------------------- attributes */

/* Add an attribute, or replace the one of the same name (whatever its type).
 * Errors: SKIN_ERR_BAD_VALUE (empty or long name, NULL string, non-finite double),
 * SKIN_ERR_NOMEM. */
skin_result_t skin_image_set_string(skin_context_t *ctx, skin_image_t *img, const char *name, const char *value);
skin_result_t skin_image_set_int(skin_context_t *ctx, skin_image_t *img, const char *name, int value);
skin_result_t skin_image_set_double(skin_context_t *ctx, skin_image_t *img, const char *name, double value);

/* The attribute called `name`, or NULL. */
const skin_image_attribute_t *skin_image_find_attribute(const skin_image_t *img, const char *name);

/* Typed look-ups; each returns 1 and sets *out when the attribute exists with a usable
 * type, else 0 and leaves *out alone. get_int also takes a double holding an exact
 * 32-bit integer; get_double also takes an int. */
int skin_image_get_int(const skin_image_t *img, const char *name, int *out);
int skin_image_get_double(const skin_image_t *img, const char *name, double *out);
const char *skin_image_get_string(const skin_image_t *img, const char *name); /* NULL if absent */

/* ---------------------------------------------------------------- transfer curve */

/* The sRGB transfer curve (IEC 61966-2-1): encoded = 12.92 · linear for linear <= 0.0031308,
 * else 1.055 · linear^(1/2.4) - 0.055; skin_srgb_to_linear is its inverse (threshold
 * 0.04045). Not clamped: negative values follow the linear segment, values above 1 the
 * power segment; NaN stays NaN. */
float skin_srgb_to_linear(float encoded);
float skin_linear_to_srgb(float linear);

/* ---------------------------------------------------------------- files */

enum {
    SKIN_IMAGE_READ_LINEAR = 1u << 0 /* integer formats hold linear values: skip sRGB decoding */
};

/*
 * Read PNG, JPEG, EXR, HDR, TIFF (anything OpenImageIO reads) into `img` (overwritten;
 * zeroed on failure). The first subimage at full resolution; the data window of an EXR.
 * Channel names come from the file. EXR header attributes of type string, int, float and
 * double come back as attributes (floats as doubles), except those the format defines
 * (the reserved names of skin_image_write_exr); other formats give no attributes.
 * Errors: SKIN_ERR_NOT_FOUND (missing or unreadable file), SKIN_ERR_BAD_INPUT (corrupt,
 * unsupported, deep, or too large), SKIN_ERR_BAD_VALUE (unknown flags), SKIN_ERR_NOMEM.
 */
skin_result_t skin_image_read(skin_context_t *ctx, const char *path, unsigned flags, skin_image_t *img);

/* Read only the attributes of the EXR at `path` into `img` (adding to or replacing what
 * it holds; pixels untouched) — cheap for `merge` and `info`. Errors as skin_image_read. */
skin_result_t skin_image_read_exr_attributes(skin_context_t *ctx, const char *path, skin_image_t *img);

typedef enum skin_image_exr_pixel {
    SKIN_IMAGE_EXR_FLOAT = 0, /* 32-bit float: bit-exact */
    SKIN_IMAGE_EXR_HALF       /* 16-bit half: ~3 significant digits; |v| > 65504 becomes inf */
} skin_image_exr_pixel_t;

typedef enum skin_image_exr_compression {
    SKIN_IMAGE_EXR_ZIP = 0, /* lossless, 16 scanlines per chunk: the default */
    SKIN_IMAGE_EXR_PIZ,     /* lossless wavelet, better on noisy renders */
    SKIN_IMAGE_EXR_NONE
} skin_image_exr_compression_t;

typedef struct skin_image_exr_options {
    skin_image_exr_pixel_t pixel;             /* every channel is stored this way */
    skin_image_exr_compression_t compression;
} skin_image_exr_options_t; /* zero-initialised = float, ZIP */

/*
 * Write a scanline EXR (OpenEXRCore) with every channel under its name and every
 * attribute in the header. `options` may be NULL (float, ZIP). Atomic: nothing appears at
 * `path` unless the whole file was written. Attribute names the format defines are
 * refused: channels, compression, dataWindow, displayWindow, lineOrder, pixelAspectRatio,
 * screenWindowCenter, screenWindowWidth, tiles, type, name, version, chunkCount,
 * maxSamplesPerPixel, view ("version" is the multi-part format version: store a program
 * version as e.g. "skinvdb_version"). Errors: SKIN_ERR_BAD_VALUE (empty image,
 * unnamed/duplicate channels, a reserved attribute name), SKIN_ERR_NOT_FOUND (directory
 * missing), SKIN_ERR_IO, SKIN_ERR_NOMEM.
 */
skin_result_t skin_image_write_exr(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                   const skin_image_exr_options_t *options);

/*
 * Write an 8-bit sRGB PNG preview: each value times 2^exposure_stops, clamped to [0, 1]
 * (NaN to 0), sRGB-encoded, rounded. Colour comes from the channels R, G, B if present,
 * else the first three, else the first channel as grey; alpha is not written. Atomic as
 * above. Errors: SKIN_ERR_BAD_VALUE (empty image, non-finite exposure), SKIN_ERR_NOT_FOUND,
 * SKIN_ERR_IO, SKIN_ERR_NOMEM.
 */
skin_result_t skin_image_write_png(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                   float exposure_stops);

/* Write by extension: ".exr" as float ZIP EXR, ".png" as a PNG at exposure 0.
 * Other extensions: SKIN_ERR_USAGE. */
skin_result_t skin_image_write(skin_context_t *ctx, const skin_image_t *img, const char *path);

SKIN_EXTERN_C_END

#endif
