/*
 * oiio_loader.c — skin_oiio_read and skin_oiio_write_rgb8 (oiio_image.h) through the
 * OpenImageIO module, opened with dlopen on the first call (pthread_once: one load per
 * process, safe from any thread) and kept for the life of the process.
 *
 * Where the module is looked for, in order: $SKIN_OIIO_MODULE (a path), the folder of the
 * running executable (/proc/self/exe), then SKIN_OIIO_MODULE_PATH as the build wrote it.
 * A module that cannot be opened, or whose ABI differs, is a run-time failure
 * (SKIN_ERR_IO, exit 1) naming the file and dlerror()'s reason: the install is broken, not
 * the user's image.
 */
#define _GNU_SOURCE
#include "adapters/oiio_image.h"

#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef SKIN_OIIO_MODULE_PATH
#define SKIN_OIIO_MODULE_PATH "libskinvdb_oiio.so"
#endif
#define SKIN_OIIO_MODULE_FILE "libskinvdb_oiio.so"

/* The process's one copy of what loading found (written once, under pthread_once). */
typedef struct oiio_module {
    const skin_oiio_module_api_t *api; /* NULL when loading failed */
    char path[PATH_MAX];              /* the module tried last */
    char why[512];                    /* dlerror() or the ABI mismatch, when api is NULL */
} oiio_module_t;

static oiio_module_t oiio_module_state;
static pthread_once_t oiio_module_once = PTHREAD_ONCE_INIT;

static const skin_oiio_host_t oiio_host = {skin_error, skin_image_create, skin_image_destroy, skin_image_find_channel,
                                           skin_image_size_valid};

static int oiio_try(oiio_module_t *m, const char *path)
{
    snprintf(m->path, sizeof m->path, "%s", path);
    void *handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char *e = dlerror();
        snprintf(m->why, sizeof m->why, "%s", e ? e : "cannot be opened");
        return 0;
    }
    skin_oiio_module_fn entry = (skin_oiio_module_fn)dlsym(handle, SKIN_OIIO_MODULE_SYMBOL);
    m->api = entry ? entry(SKIN_OIIO_ABI) : NULL;
    if (!m->api) {
        snprintf(m->why, sizeof m->why, "%s", entry ? "built for another version of skinvdb" : "not a skinvdb module");
        dlclose(handle);
        return 0;
    }
    return 1;
}

static void oiio_load(void)
{
    oiio_module_t *m = &oiio_module_state;
    const char *env = getenv("SKIN_OIIO_MODULE");
    if (env && env[0]) {
        oiio_try(m, env);
        return;
    }
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) {
            char beside[PATH_MAX];
            slash[1] = '\0';
            if (snprintf(beside, sizeof beside, "%s%s", exe, SKIN_OIIO_MODULE_FILE) < (int)sizeof beside &&
                access(beside, R_OK) == 0 && oiio_try(m, beside))
                return;
        }
    }
    oiio_try(m, SKIN_OIIO_MODULE_PATH);
}

static const skin_oiio_module_api_t *oiio_api(skin_context_t *ctx)
{
    pthread_once(&oiio_module_once, oiio_load);
    if (!oiio_module_state.api)
        skin_error(ctx, SKIN_ERR_IO, "OpenImageIO module %s: %s", oiio_module_state.path, oiio_module_state.why);
    return oiio_module_state.api;
}

skin_result_t skin_oiio_read(skin_context_t *ctx, const char *path, skin_image_t *img, skin_oiio_file_info_t *info)
{
    memset(img, 0, sizeof *img);
    memset(info, 0, sizeof *info);
    info->alpha_channel = -1;
    const skin_oiio_module_api_t *api = oiio_api(ctx);
    return api ? api->read(&oiio_host, ctx, path, img, info) : SKIN_ERR_IO;
}

skin_result_t skin_oiio_write_rgb8(skin_context_t *ctx, const char *file_path, const char *report_path, int width,
                                   int height, const uint8_t *rgb)
{
    const skin_oiio_module_api_t *api = oiio_api(ctx);
    return api ? api->write_rgb8(&oiio_host, ctx, file_path, report_path, width, height, rgb) : SKIN_ERR_IO;
}
