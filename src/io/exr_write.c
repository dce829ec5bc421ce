/*
 * exr_write.c — writing a skin_image_t as a single-part scanline OpenEXR file through
 * OpenEXRCore, the C API of OpenEXR (see image.h, skin_image_write_exr).
 *
 * Layout: data window = display window = (0, 0) .. (width - 1, height - 1), increasing-Y
 * line order, ZIP (16 lines per chunk), PIZ (32) or no compression. Every channel is
 * stored as FLOAT (bit-exact) or HALF (OpenEXRCore rounds each float to the nearest half;
 * relative error <= 2^-11 for normal halves, overflow to infinity above 65504). The file
 * keeps channels sorted by name whatever order we add them in, so each chunk binds the
 * library's channel list to our interleaved pixels by name. Image attributes become
 * header attributes of type string, int or double.
 *
 * The file is written to skin_atomic_begin()'s temporary and renamed into place only when
 * exr_finish() succeeded, so no half-written EXR ever appears at the destination.
 * OpenEXRCore reports errors through a callback: ours keeps the first message for our
 * one-line error instead of letting the library print to stderr.
 */
#include <stdio.h>
#include <string.h>

#include <openexr.h>

#include "skin/atomic_file.h"
#include "skin/image.h"

/* Where the error callback leaves the library's first message (the root cause). */
typedef struct exr_error_sink {
    char message[512];
} exr_error_sink_t;

static void capture_exr_error(exr_const_context_t exr, exr_result_t code, const char *msg)
{
    void *user = NULL;
    if (exr_get_user_data(exr, &user) != EXR_ERR_SUCCESS || !user)
        return;
    exr_error_sink_t *sink = user;
    if (!sink->message[0])
        snprintf(sink->message, sizeof sink->message, "%s", msg ? msg : exr_get_default_error_message(code));
}

/* One line for a failed OpenEXRCore call: the callback's message, else the code's text. */
static skin_result_t exr_failure(skin_context_t *ctx, const char *path, const char *step, exr_result_t code,
                                 const exr_error_sink_t *sink)
{
    skin_result_t rc = code == EXR_ERR_OUT_OF_MEMORY ? SKIN_ERR_NOMEM : SKIN_ERR_IO;
    const char *what = sink->message[0] ? sink->message : exr_get_default_error_message(code);
    return skin_error(ctx, rc, "%s: cannot write EXR (%s): %s", path, step, what);
}

/* ---------------------------------------------------------------- validation */

/* Attribute names the format defines itself (single-part, multi-part and deep headers). */
static int reserved_attribute(const char *name)
{
    static const char *const reserved[] = {
        "channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
        "screenWindowCenter", "screenWindowWidth", "tiles", "type", "name", "version", "chunkCount",
        "maxSamplesPerPixel", "view"};
    for (size_t i = 0; i < sizeof reserved / sizeof reserved[0]; ++i) {
        if (strcmp(name, reserved[i]) == 0)
            return 1;
    }
    return 0;
}

static skin_result_t check_exr_image(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                     const skin_image_exr_options_t *options)
{
    if (!path || !path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "output path: empty");
    if (!img || !img->pixels || !skin_image_size_valid(img->width, img->height, img->channels))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: no image to write", path);
    if (options->pixel != SKIN_IMAGE_EXR_FLOAT && options->pixel != SKIN_IMAGE_EXR_HALF)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: unknown EXR pixel type %d", path, (int)options->pixel);
    if (options->compression != SKIN_IMAGE_EXR_ZIP && options->compression != SKIN_IMAGE_EXR_PIZ &&
        options->compression != SKIN_IMAGE_EXR_NONE)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: unknown EXR compression %d", path, (int)options->compression);
    for (int c = 0; c < img->channels; ++c) {
        if (!img->channel_names[c][0])
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: channel %d has no name", path, c);
        if (skin_image_find_channel(img, img->channel_names[c]) != c)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: channel '%s' appears twice", path, img->channel_names[c]);
    }
    for (int i = 0; i < img->attribute_count; ++i) {
        if (reserved_attribute(img->attributes[i].name))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: attribute name '%s' is reserved by the EXR format", path,
                              img->attributes[i].name);
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- header */

static exr_compression_t exr_compression_of(skin_image_exr_compression_t compression)
{
    switch (compression) {
    case SKIN_IMAGE_EXR_PIZ: return EXR_COMPRESSION_PIZ;
    case SKIN_IMAGE_EXR_NONE: return EXR_COMPRESSION_NONE;
    case SKIN_IMAGE_EXR_ZIP: break;
    }
    return EXR_COMPRESSION_ZIP;
}

static exr_result_t define_header(exr_context_t exr, const skin_image_t *img, const skin_image_exr_options_t *options,
                                  const char **step)
{
    int part = 0;
    *step = "part";
    exr_result_t r = exr_add_part(exr, NULL, EXR_STORAGE_SCANLINE, &part);
    if (r == EXR_ERR_SUCCESS)
        r = exr_initialize_required_attr_simple(exr, part, img->width, img->height,
                                                exr_compression_of(options->compression));
    exr_pixel_type_t type = options->pixel == SKIN_IMAGE_EXR_HALF ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT;
    *step = "channels";
    /* The perceptual flag only steers the lossy B44/DWA codecs; logarithmic is OpenEXR's default. */
    for (int c = 0; r == EXR_ERR_SUCCESS && c < img->channels; ++c)
        r = exr_add_channel(exr, part, img->channel_names[c], type, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    *step = "attributes";
    for (int i = 0; r == EXR_ERR_SUCCESS && i < img->attribute_count; ++i) {
        const skin_image_attribute_t *a = &img->attributes[i];
        switch (a->type) {
        case SKIN_IMAGE_ATTRIBUTE_STRING: r = exr_attr_set_string(exr, part, a->name, a->value_string); break;
        case SKIN_IMAGE_ATTRIBUTE_INT: r = exr_attr_set_int(exr, part, a->name, a->value_int); break;
        case SKIN_IMAGE_ATTRIBUTE_DOUBLE: r = exr_attr_set_double(exr, part, a->name, a->value_double); break;
        }
    }
    *step = "header";
    if (r == EXR_ERR_SUCCESS)
        r = exr_write_header(exr);
    return r;
}

/* ---------------------------------------------------------------- pixels */

/* Point each of the chunk's channels (file order) at our interleaved floats for that name. */
static void bind_channels(exr_encode_pipeline_t *encoder, const skin_image_t *img, int start_y)
{
    size_t row = (size_t)img->width * (size_t)img->channels;
    for (int k = 0; k < encoder->channel_count; ++k) {
        exr_coding_channel_info_t *ch = &encoder->channels[k];
        int c = skin_image_find_channel(img, ch->channel_name);
        const float *first = img->pixels + (size_t)start_y * row + (size_t)c;
        ch->encode_from_ptr = (const uint8_t *)first;
        ch->user_data_type = EXR_PIXEL_FLOAT;
        ch->user_bytes_per_element = (int16_t)sizeof(float);
        ch->user_pixel_stride = (int32_t)(sizeof(float) * (size_t)img->channels);
        ch->user_line_stride = (int32_t)(sizeof(float) * row);
    }
}

static exr_result_t write_pixels(exr_context_t exr, const skin_image_t *img, const char **step)
{
    int32_t lines = 0;
    *step = "chunk layout";
    exr_result_t r = exr_get_scanlines_per_chunk(exr, 0, &lines);
    if (r == EXR_ERR_SUCCESS && lines < 1)
        r = EXR_ERR_INVALID_ARGUMENT;
    exr_encode_pipeline_t encoder = EXR_ENCODE_PIPELINE_INITIALIZER;
    int started = 0;
    *step = "pixels";
    for (int y = 0; r == EXR_ERR_SUCCESS && y < img->height; y += lines) {
        exr_chunk_info_t chunk;
        r = exr_write_scanline_chunk_info(exr, 0, y, &chunk);
        if (r != EXR_ERR_SUCCESS)
            break;
        r = started ? exr_encoding_update(exr, 0, &chunk, &encoder) : exr_encoding_initialize(exr, 0, &chunk, &encoder);
        if (r != EXR_ERR_SUCCESS)
            break;
        bind_channels(&encoder, img, chunk.start_y);
        if (!started) {
            r = exr_encoding_choose_default_routines(exr, 0, &encoder);
            started = 1;
        }
        if (r == EXR_ERR_SUCCESS)
            r = exr_encoding_run(exr, 0, &encoder);
    }
    if (started) {
        exr_result_t d = exr_encoding_destroy(exr, &encoder);
        if (r == EXR_ERR_SUCCESS)
            r = d;
    }
    return r;
}

/* ---------------------------------------------------------------- the file */

/* Write the whole EXR to `file_path` (a temporary); messages name `path`. */
static skin_result_t write_exr_file(skin_context_t *ctx, const skin_image_t *img, const char *file_path,
                                    const char *path, const skin_image_exr_options_t *options)
{
    exr_error_sink_t sink;
    memset(&sink, 0, sizeof sink);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_exr_error;
    init.user_data = &sink;

    exr_context_t exr = NULL;
    const char *step = "open";
    exr_result_t r = exr_start_write(&exr, file_path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (r == EXR_ERR_SUCCESS)
        r = define_header(exr, img, options, &step);
    if (r == EXR_ERR_SUCCESS)
        r = write_pixels(exr, img, &step);
    if (exr) {
        exr_result_t f = exr_finish(&exr);
        if (r == EXR_ERR_SUCCESS) {
            r = f;
            step = "finish";
        }
    }
    return r == EXR_ERR_SUCCESS ? SKIN_OK : exr_failure(ctx, path, step, r, &sink);
}

skin_result_t skin_image_write_exr(skin_context_t *ctx, const skin_image_t *img, const char *path,
                                   const skin_image_exr_options_t *options)
{
    skin_image_exr_options_t defaults;
    memset(&defaults, 0, sizeof defaults);
    if (!options)
        options = &defaults;
    skin_result_t rc = check_exr_image(ctx, img, path, options);
    if (rc != SKIN_OK)
        return rc;
    skin_atomic_file_t file;
    rc = skin_atomic_begin(ctx, &file, path);
    if (rc != SKIN_OK)
        return rc;
    rc = write_exr_file(ctx, img, file.tmp_path, path, options);
    if (rc == SKIN_OK)
        rc = skin_atomic_commit(ctx, &file);
    skin_atomic_abort(&file);
    return rc;
}
