/*
 * exr_header.c — reading the metadata attributes of an EXR header back through
 * OpenEXRCore (see image.h, skin_image_read_exr_attributes).
 *
 * OpenImageIO decodes the pixels but renames some header attributes to its own
 * vocabulary; reading the header ourselves gives back exactly the names and types
 * exr_write.c stored. Part 0 only. Kept: string, int, double and float attributes (a float
 * becomes a double holding the same value), in file order, except those the format
 * defines (compression, windows, aspect ratio, part type ...) and names longer than an
 * image attribute can hold. Only the header is parsed; pixel chunks are never touched.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <openexr.h>

#include "skin/image.h"

/* The library's first complaint, kept for our one-line message. */
typedef struct exr_read_sink {
    char message[512];
} exr_read_sink_t;

static void capture_exr_read_error(exr_const_context_t exr, exr_result_t code, const char *msg)
{
    void *user = NULL;
    if (exr_get_user_data(exr, &user) != EXR_ERR_SUCCESS || !user)
        return;
    exr_read_sink_t *sink = user;
    if (!sink->message[0])
        snprintf(sink->message, sizeof sink->message, "%s", msg ? msg : exr_get_default_error_message(code));
}

/* Attributes that describe the file's layout rather than the picture (the names
 * exr_write.c refuses to write). OpenEXRCore reports a "type" even for a plain scanline
 * file and consumes a "version". */
static int structural_attribute(const char *name)
{
    static const char *const structural[] = {"pixelAspectRatio", "screenWindowWidth", "type", "name", "version",
                                             "chunkCount", "view", "tiles", "maxSamplesPerPixel"};
    for (size_t i = 0; i < sizeof structural / sizeof structural[0]; ++i) {
        if (strcmp(name, structural[i]) == 0)
            return 1;
    }
    return 0;
}

static skin_result_t copy_attribute(skin_context_t *ctx, skin_image_t *img, const exr_attribute_t *a)
{
    if (!a->name || strlen(a->name) >= SKIN_IMAGE_NAME_MAX || structural_attribute(a->name))
        return SKIN_OK;
    switch (a->type) {
    case EXR_ATTR_STRING: {
        /* EXR strings carry a length and need not end in a NUL: copy, then terminate. */
        int32_t n = a->string && a->string->str && a->string->length > 0 ? a->string->length : 0;
        char *text = malloc((size_t)n + 1);
        if (!text)
            return skin_error(ctx, SKIN_ERR_NOMEM, "image attribute %s: out of memory", a->name);
        if (n > 0)
            memcpy(text, a->string->str, (size_t)n);
        text[n] = '\0';
        skin_result_t rc = skin_image_set_string(ctx, img, a->name, text);
        free(text);
        return rc;
    }
    case EXR_ATTR_INT: return skin_image_set_int(ctx, img, a->name, a->i);
    case EXR_ATTR_DOUBLE: return skin_image_set_double(ctx, img, a->name, a->d);
    case EXR_ATTR_FLOAT: return skin_image_set_double(ctx, img, a->name, (double)a->f);
    default: return SKIN_OK;
    }
}

skin_result_t skin_image_read_exr_attributes(skin_context_t *ctx, const char *path, skin_image_t *img)
{
    if (!path || !path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "image path: empty");
    struct stat st;
    if (stat(path, &st) != 0)
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: no such file", path);
    exr_read_sink_t sink;
    memset(&sink, 0, sizeof sink);
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = capture_exr_read_error;
    init.user_data = &sink;

    exr_context_t exr = NULL;
    exr_result_t r = exr_start_read(&exr, path, &init);
    int32_t count = 0;
    if (r == EXR_ERR_SUCCESS)
        r = exr_get_attribute_count(exr, 0, &count);
    skin_result_t rc = SKIN_OK;
    for (int32_t i = 0; r == EXR_ERR_SUCCESS && rc == SKIN_OK && i < count; ++i) {
        const exr_attribute_t *a = NULL;
        r = exr_get_attribute_by_index(exr, 0, EXR_ATTR_LIST_FILE_ORDER, i, &a);
        if (r == EXR_ERR_SUCCESS && a)
            rc = copy_attribute(ctx, img, a);
    }
    if (exr)
        exr_finish(&exr);
    if (r != EXR_ERR_SUCCESS) {
        const char *what = sink.message[0] ? sink.message : exr_get_default_error_message(r);
        return skin_error(ctx, r == EXR_ERR_OUT_OF_MEMORY ? SKIN_ERR_NOMEM : SKIN_ERR_BAD_INPUT, "%s: %s", path,
                          what);
    }
    return rc;
}
