/*
 * oiio_image.cpp — OpenImageIO behind a C interface (see oiio_image.h).
 *
 * Reading asks OIIO for subimage 0, MIP level 0 as 32-bit float over all channels:
 * integer formats come back as v / (2^bits - 1), float formats as stored; the caller
 * applies any transfer curve. The header's size is checked against image.h's limits
 * before anything is allocated, so a file that claims 40000 × 40000 pixels fails at
 * once instead of asking for gigabytes. Writing hands OIIO a finished 8-bit RGB buffer.
 *
 * Built as its own module (see oiio_image.h): everything of skinvdb's it calls goes
 * through the host table, so the module links OpenImageIO alone.
 *
 * Invariants: no C++ exception leaves this file (each entry point catches everything and
 * maps std::bad_alloc to SKIN_ERR_NOMEM, anything else to the call's error code plus
 * e.what()); every OIIO error is retrieved (OIIO complains at exit about pending ones);
 * messages start with the path.
 */
#include "adapters/oiio_image.h"

#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>

namespace {

/* OIIO messages may span lines; keep one line, without a trailing newline. */
std::string one_line(std::string msg)
{
    for (char &ch : msg) {
        if (ch == '\n' || ch == '\r')
            ch = ' ';
    }
    while (!msg.empty() && msg.back() == ' ')
        msg.pop_back();
    if (msg.empty())
        msg = "unknown OpenImageIO error";
    return msg;
}

bool is_float_format(const OIIO::TypeDesc &type)
{
    return type.basetype == OIIO::TypeDesc::FLOAT || type.basetype == OIIO::TypeDesc::HALF ||
           type.basetype == OIIO::TypeDesc::DOUBLE;
}

/* Take the file's channel names (an unnamed channel keeps create's default), then check
 * that they are unique: readers find channels by name. */
skin_result_t copy_channel_names(const skin_oiio_host_t *host, skin_context_t *ctx, const char *path, const OIIO::ImageSpec &spec,
                                 skin_image_t *img)
{
    for (int c = 0; c < img->channels && c < (int)spec.channelnames.size(); ++c) {
        const std::string &name = spec.channelnames[(size_t)c];
        if (name.empty())
            continue;
        if (name.size() >= SKIN_IMAGE_NAME_MAX)
            return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: channel name '%.40s...' is longer than %d bytes", path,
                              name.c_str(), SKIN_IMAGE_NAME_MAX - 1);
        std::memset(img->channel_names[c], 0, SKIN_IMAGE_NAME_MAX);
        std::memcpy(img->channel_names[c], name.c_str(), name.size());
    }
    for (int c = 1; c < img->channels; ++c) {
        if (host->image_find_channel(img, img->channel_names[c]) != c)
            return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: channel '%s' appears twice", path, img->channel_names[c]);
    }
    return SKIN_OK;
}

skin_result_t read_checked(const skin_oiio_host_t *host, skin_context_t *ctx, const char *path, skin_image_t *img, skin_oiio_file_info_t *info)
{
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
    if (!in)
        return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, one_line(OIIO::geterror()).c_str());
    const OIIO::ImageSpec &spec = in->spec();
    if (spec.deep)
        return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: deep images are not supported", path);
    if (spec.depth > 1)
        return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: volume images (depth %d) are not supported", path, spec.depth);
    if (!host->image_size_valid(spec.width, spec.height, spec.nchannels))
        return host->error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: image size %d x %d with %d channels is out of range (at most %d per side, %d channels, "
                          "%u values)",
                          path, spec.width, spec.height, spec.nchannels, SKIN_IMAGE_MAX_DIMENSION,
                          SKIN_IMAGE_MAX_CHANNELS, SKIN_IMAGE_MAX_VALUES);

    skin_result_t rc = host->image_create(ctx, img, spec.width, spec.height, spec.nchannels, nullptr);
    if (rc != SKIN_OK)
        return host->error(ctx, rc, "%s: cannot hold %d x %d x %d floats", path, spec.width, spec.height,
                          spec.nchannels);
    rc = copy_channel_names(host, ctx, path, spec, img);
    if (rc != SKIN_OK)
        return rc;
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img->pixels))
        return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, one_line(in->geterror()).c_str());
    if (!in->close())
        return host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, one_line(in->geterror()).c_str());

    info->integer_format = !is_float_format(spec.format);
    info->alpha_channel = spec.alpha_channel >= 0 && spec.alpha_channel < spec.nchannels ? spec.alpha_channel : -1;
    std::snprintf(info->format_name, sizeof info->format_name, "%s", in->format_name());
    return SKIN_OK;
}

skin_result_t write_checked(const skin_oiio_host_t *host, skin_context_t *ctx, const char *file_path, const char *report_path, int width,
                            int height, const uint8_t *rgb)
{
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file_path);
    if (!out)
        return host->error(ctx, SKIN_ERR_IO, "%s: %s", report_path, one_line(OIIO::geterror()).c_str());
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    if (!out->open(file_path, spec))
        return host->error(ctx, SKIN_ERR_IO, "%s: %s", report_path, one_line(out->geterror()).c_str());
    bool wrote = out->write_image(OIIO::TypeDesc::UINT8, rgb);
    bool closed = out->close();
    if (!wrote || !closed)
        return host->error(ctx, SKIN_ERR_IO, "%s: %s", report_path, one_line(out->geterror()).c_str());
    return SKIN_OK;
}

skin_result_t module_read(const skin_oiio_host_t *host, skin_context_t *ctx, const char *path, skin_image_t *img,
                          skin_oiio_file_info_t *info)
{
    std::memset(img, 0, sizeof *img);
    std::memset(info, 0, sizeof *info);
    info->alpha_channel = -1;
    skin_result_t rc;
    try {
        rc = read_checked(host, ctx, path, img, info);
    } catch (const std::bad_alloc &) {
        rc = host->error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while decoding", path);
    } catch (const std::exception &e) {
        rc = host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: %s", path, e.what());
    } catch (...) {
        rc = host->error(ctx, SKIN_ERR_BAD_INPUT, "%s: unknown exception while decoding", path);
    }
    if (rc != SKIN_OK) {
        OIIO::geterror(); /* drop anything still pending */
        host->image_destroy(img);
    }
    return rc;
}

skin_result_t module_write_rgb8(const skin_oiio_host_t *host, skin_context_t *ctx, const char *file_path,
                               const char *report_path, int width, int height, const uint8_t *rgb)
{
    skin_result_t rc;
    try {
        rc = write_checked(host, ctx, file_path, report_path, width, height, rgb);
    } catch (const std::bad_alloc &) {
        rc = host->error(ctx, SKIN_ERR_NOMEM, "%s: out of memory while encoding", report_path);
    } catch (const std::exception &e) {
        rc = host->error(ctx, SKIN_ERR_IO, "%s: %s", report_path, e.what());
    } catch (...) {
        rc = host->error(ctx, SKIN_ERR_IO, "%s: unknown exception while encoding", report_path);
    }
    if (rc != SKIN_OK)
        OIIO::geterror();
    return rc;
}

const skin_oiio_module_api_t module_api = {SKIN_OIIO_ABI, module_read, module_write_rgb8};

} // namespace

extern "C" __attribute__((visibility("default"))) const skin_oiio_module_api_t *skin_oiio_module(int abi)
{
    return abi == SKIN_OIIO_ABI ? &module_api : nullptr;
}
