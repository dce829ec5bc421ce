/*
 * test_film.c — the film (skin/film.h): sums and estimates, tiles, the EXR round trip,
 * the PNG preview, and merging partial renders by seeds and by crops, including every
 * refusal.
 *
 * Synthetic renders: sample s of pixel (x, y) under seed S draws its values from
 * skin_rng_make(S, pixel, s), so a film of seeds {1, 2} holds exactly the samples of
 * a seed-1 film plus a seed-2 film, and a crop of a seed-5 film holds exactly the
 * samples of the whole seed-5 film's pixels. Merged results are compared with films
 * built from all samples at once.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "harness.h"
#include "skin/film.h"
#include "skin/image.h"
#include "skin/rng.h"

#define FRAME_W 37
#define FRAME_H 21

/* ---------------------------------------------------------------- helpers */

static void tmp_path(char *out, size_t size, const char *name)
{
    const char *dir = getenv("SKIN_TEST_TMP");
    snprintf(out, size, "%s/film_%ld_%s", dir && dir[0] ? dir : "/tmp", (long)getpid(), name);
}

/* The synthetic sample s of pixel (x, y) under `seed` (see the top). */
static void synthetic_sample(uint64_t seed, int x, int y, int s, skin_film_sample_t *out)
{
    skin_rng_t rng = skin_rng_make(seed, (uint64_t)y * FRAME_W + (uint64_t)x, (uint64_t)s);
    float scale = 0.2f + 0.05f * (float)((x + 2 * y) % 7);
    float sub = skin_rng_uniform(&rng), spec = skin_rng_uniform(&rng);
    float heavy = skin_rng_uniform(&rng) < 0.05f ? 20.0f : 1.0f; /* a firefly now and then */
    memset(out, 0, sizeof *out);
    for (int c = 0; c < 3; ++c) {
        out->subsurface.v[c] = scale * sub * heavy * (float)(c + 1);
        out->specular.v[c] = 0.1f * spec;
        out->beauty.v[c] = out->subsurface.v[c] + out->specular.v[c];
    }
    if (skin_rng_uniform(&rng) < 0.8f) { /* a hit */
        float z = 2.0f * skin_rng_uniform(&rng) - 1.0f, phi = 6.2831853f * skin_rng_uniform(&rng);
        float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
        out->normal = skin_vec3(r * cosf(phi), r * sinf(phi), z);
        out->depth = 3.0f + skin_rng_uniform(&rng);
    }
}

/* Add samples [s0, s0 + spp) of `seed` to every pixel of the film's crop. */
static void render_synthetic(skin_film_t *film, uint64_t seed, int s0, int spp)
{
    for (int y = film->crop.y0; y < film->crop.y1; ++y)
        for (int x = film->crop.x0; x < film->crop.x1; ++x)
            for (int s = s0; s < s0 + spp; ++s) {
                skin_film_sample_t sample;
                synthetic_sample(seed, x, y, s, &sample);
                skin_film_add_sample(film, x, y, &sample);
            }
}

static void meta_for(skin_film_meta_t *meta, uint64_t seed)
{
    skin_film_meta_init(meta);
    skin_film_meta_set_seed(meta, seed);
    snprintf(meta->scene, sizeof meta->scene, "/scenes/head.json");
    snprintf(meta->mode, sizeof meta->mode, "voxel");
    snprintf(meta->estimator, sizeof meta->estimator, "spectral");
    meta->render_seconds = 1.5;
}

/* A seed-`seed` film of `spp` samples over `crop` (NULL: whole frame) written to `name`. */
static skin_result_t write_part(skin_context_t *ctx, const char *name, char *path, size_t size, uint64_t seed,
                                int spp, const skin_film_crop_t *crop, int full_w)
{
    skin_film_t *film = NULL;
    tmp_path(path, size, name);
    skin_result_t rc = skin_film_create(ctx, full_w, FRAME_H, crop, &film);
    if (rc != SKIN_OK)
        return rc;
    render_synthetic(film, seed, 0, spp);
    skin_film_meta_t meta;
    meta_for(&meta, seed);
    rc = skin_film_write(ctx, film, path, NULL, 0.0f, &meta);
    skin_film_destroy(&film);
    return rc;
}

/* Largest relative difference of two films' estimates over the crop of `a` (which `b`
 * must contain); variance and mean are reported separately. Means are compared relative
 * to their value or 0.05, whichever is larger (normal components average to near zero,
 * where float rounding of the stored means is absolute, not relative). */
static void film_difference(const skin_film_t *a, const skin_film_t *b, double *mean_diff, double *variance_diff)
{
    *mean_diff = 0.0;
    *variance_diff = 0.0;
    for (int y = a->crop.y0; y < a->crop.y1; ++y)
        for (int x = a->crop.x0; x < a->crop.x1; ++x) {
            skin_film_estimate_t ea, eb;
            skin_film_estimate(a, x, y, &ea);
            skin_film_estimate(b, x, y, &eb);
            double means[2][13] = {
                {ea.beauty[0], ea.beauty[1], ea.beauty[2], ea.subsurface[0], ea.subsurface[1], ea.subsurface[2],
                 ea.specular[0], ea.specular[1], ea.specular[2], ea.normal[0], ea.normal[1], ea.normal[2], ea.depth},
                {eb.beauty[0], eb.beauty[1], eb.beauty[2], eb.subsurface[0], eb.subsurface[1], eb.subsurface[2],
                 eb.specular[0], eb.specular[1], eb.specular[2], eb.normal[0], eb.normal[1], eb.normal[2], eb.depth}};
            for (int k = 0; k < 13; ++k) {
                double d = fabs(means[0][k] - means[1][k]) / fmax(fabs(means[1][k]), 0.05);
                *mean_diff = d > *mean_diff ? d : *mean_diff;
            }
            for (int c = 0; c < 3; ++c) {
                double d = fabs(ea.variance[c] - eb.variance[c]) / fmax(eb.variance[c], 1e-12);
                *variance_diff = d > *variance_diff ? d : *variance_diff;
            }
            if (ea.samples != eb.samples)
                *mean_diff = INFINITY;
        }
}

/* ---------------------------------------------------------------- sums and estimates */

static void test_create_and_errors(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 0, 10, NULL, &film) == SKIN_ERR_BAD_VALUE && film == NULL);
    SKIN_CHECK(strncmp(ctx.message, "film:", 5) == 0);
    skin_film_crop_t outside = {0, 0, 11, 5};
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &outside, &film) == SKIN_ERR_BAD_VALUE);
    skin_film_crop_t empty = {3, 3, 3, 8};
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &empty, &film) == SKIN_ERR_BAD_VALUE);
    skin_film_crop_t negative = {-1, 0, 4, 4};
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &negative, &film) == SKIN_ERR_BAD_VALUE);
    skin_film_crop_t crop = {2, 3, 9, 7};
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &crop, &film) == SKIN_OK);
    if (film) {
        SKIN_CHECK(film->width == 7 && film->height == 4 && film->full_width == 10);
        SKIN_CHECK(skin_film_contains(film, 2, 3) && skin_film_contains(film, 8, 6));
        SKIN_CHECK(!skin_film_contains(film, 9, 6) && !skin_film_contains(film, 2, 2));
        SKIN_CHECK(skin_film_pixel(film, 8, 6) == film->pixels + 3 * 7 + 6);
    }
    skin_film_destroy(&film);
    SKIN_CHECK(film == NULL);
    skin_film_destroy(&film);
    skin_film_destroy(NULL);
}

/* Variance of the mean on a pixel with known samples: 1, 2, 3, 4, 10 → mean 4,
 * s² = (9 + 4 + 1 + 0 + 36) / 4 = 12.5, variance of the mean 2.5. */
static void test_variance_of_mean(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 4, 4, NULL, &film) == SKIN_OK);
    if (!film)
        return;
    const float values[5] = {1, 2, 3, 4, 10};
    for (int i = 0; i < 5; ++i) {
        skin_film_sample_t s;
        memset(&s, 0, sizeof s);
        s.beauty = skin_rgb(values[i], 2.0f * values[i], 7.0f);
        s.depth = (float)i; /* 0, 1, 2, 3, 4: mean 2 */
        s.normal = skin_vec3(0.0f, 0.0f, i < 4 ? 1.0f : 0.0f); /* one miss: mean z = 0.8 */
        skin_film_add_sample(film, 1, 2, &s);
    }
    skin_film_estimate_t e;
    skin_film_estimate(film, 1, 2, &e);
    SKIN_CHECK(e.samples == 5);
    SKIN_CHECK_NEAR(e.beauty[0], 4.0, 1e-12);
    SKIN_CHECK_NEAR(e.variance[0], 2.5, 1e-12);
    SKIN_CHECK_NEAR(e.variance[1], 10.0, 1e-12); /* scaled by 2: variance by 4 */
    SKIN_CHECK_NEAR(e.variance[2], 0.0, 1e-12);  /* constant */
    SKIN_CHECK_NEAR(e.depth, 2.0, 1e-12);
    SKIN_CHECK_NEAR(e.normal[2], 0.8, 1e-7);

    skin_film_sample_t one;
    memset(&one, 0, sizeof one);
    one.beauty = skin_rgb_splat(3.0f);
    skin_film_add_sample(film, 0, 0, &one);
    skin_film_estimate(film, 0, 0, &e);
    SKIN_CHECK(e.samples == 1 && e.beauty[0] == 3.0 && e.variance[0] == 0.0); /* n < 2: 0 */
    skin_film_estimate(film, 3, 3, &e);
    SKIN_CHECK(e.samples == 0 && e.beauty[0] == 0.0 && e.variance[0] == 0.0);

    uint32_t lo = 99, hi = 0;
    skin_film_sample_range(film, &lo, &hi, NULL);
    SKIN_CHECK(lo == 0 && hi == 5);
    skin_film_clear(film);
    skin_film_sample_range(film, &lo, &hi, NULL);
    SKIN_CHECK(lo == 0 && hi == 0);
    skin_film_destroy(&film);
}

/* The variance AOV is an unbiased estimate of the variance of the mean: over many pixels
 * of uniform samples (Var U = 1/12) with n = 16, its average is 1/(12·16) within 4 sigma. */
static void test_variance_statistics(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    const int n = 16, side = 64;
    SKIN_CHECK(skin_film_create(&ctx, side, side, NULL, &film) == SKIN_OK);
    if (!film)
        return;
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x)
            for (int s = 0; s < n; ++s) {
                skin_rng_t rng = skin_rng_make(77, (uint64_t)(y * side + x), (uint64_t)s);
                skin_film_sample_t sample;
                memset(&sample, 0, sizeof sample);
                sample.beauty = skin_rgb_splat(skin_rng_uniform(&rng));
                skin_film_add_sample(film, x, y, &sample);
            }
    double sum = 0.0, sum_sq = 0.0, err_sq = 0.0;
    for (int y = 0; y < side; ++y)
        for (int x = 0; x < side; ++x) {
            skin_film_estimate_t e;
            skin_film_estimate(film, x, y, &e);
            sum += e.variance[0];
            sum_sq += e.variance[0] * e.variance[0];
            err_sq += (e.beauty[0] - 0.5) * (e.beauty[0] - 0.5);
        }
    double pixels = (double)(side * side), mean = sum / pixels;
    double stderr_mean = sqrt((sum_sq / pixels - mean * mean) / (pixels - 1.0));
    double expected = 1.0 / (12.0 * n);
    SKIN_NOTE("mean variance AOV %.6g, expected %.6g, 4 sigma %.3g; mean squared error %.6g", mean, expected,
              4.0 * stderr_mean, err_sq / pixels);
    SKIN_CHECK_NEAR(mean, expected, 4.0 * stderr_mean);
    SKIN_CHECK_REL(err_sq / pixels, expected, 0.1); /* the actual error of the means agrees */
    skin_film_destroy(&film);
}

static void test_nonfinite_samples(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 2, 2, NULL, &film) == SKIN_OK);
    if (!film)
        return;
    skin_film_sample_t s;
    memset(&s, 0, sizeof s);
    s.beauty = skin_rgb(1.0f, NAN, INFINITY);
    s.depth = 2.0f;
    skin_film_add_sample(film, 1, 1, &s);
    s.beauty = skin_rgb_splat(1.0f);
    skin_film_add_sample(film, 1, 1, &s);
    const skin_film_pixel_t *p = skin_film_pixel(film, 1, 1);
    SKIN_CHECK(p->samples == 2 && p->nonfinite == 1);
    SKIN_CHECK(p->beauty[0] == 2.0 && p->beauty[1] == 1.0 && p->beauty[2] == 1.0 && p->depth == 4.0);
    uint64_t bad = 0;
    skin_film_sample_range(film, NULL, NULL, &bad);
    SKIN_CHECK(bad == 1);
    skin_film_destroy(&film);
}

/* ---------------------------------------------------------------- tiles */

static void test_tiles_cover_crop(void)
{
    skin_context_t ctx = {0};
    skin_film_crop_t crop = {5, 3, 42, 37}; /* 37 × 34: partial tiles on both edges */
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 50, 40, &crop, &film) == SKIN_OK);
    if (!film)
        return;
    int count = skin_film_tile_count(film);
    SKIN_CHECK(count == 3 * 3);
    int *hits = calloc(50 * 40, sizeof *hits);
    int ordered = 1, sized = 1;
    skin_film_tile_t previous = {-1, 0, 0, 0, 0};
    for (int t = 0; t < count && hits; ++t) {
        skin_film_tile_t tile;
        skin_film_tile(film, t, &tile);
        sized &= tile.index == t && tile.x1 - tile.x0 <= SKIN_FILM_TILE_SIZE && tile.y1 - tile.y0 <= SKIN_FILM_TILE_SIZE;
        sized &= tile.x1 > tile.x0 && tile.y1 > tile.y0;
        if (t > 0) /* row-major: next column, or first column of the next row */
            ordered &= (tile.y0 == previous.y0 && tile.x0 == previous.x1) ||
                       (tile.y0 == previous.y1 && tile.x0 == crop.x0);
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x)
                hits[y * 50 + x]++;
        previous = tile;
    }
    int exact = hits != NULL;
    for (int y = 0; y < 40 && hits; ++y)
        for (int x = 0; x < 50; ++x)
            exact &= hits[y * 50 + x] == (x >= crop.x0 && x < crop.x1 && y >= crop.y0 && y < crop.y1);
    SKIN_CHECK(exact);
    SKIN_CHECK(ordered);
    SKIN_CHECK(sized);
    free(hits);
    skin_film_destroy(&film);
}

/* Threads that own tiles write the same sums as one thread. */
typedef struct tile_worker {
    skin_film_t *film;
    int first, stride; /* tiles first, first + stride, ... */
} tile_worker_t;

static void *render_tiles(void *arg)
{
    tile_worker_t *w = arg;
    for (int t = w->first; t < skin_film_tile_count(w->film); t += w->stride) {
        skin_film_tile_t tile;
        skin_film_tile(w->film, t, &tile);
        for (int y = tile.y0; y < tile.y1; ++y)
            for (int x = tile.x0; x < tile.x1; ++x)
                for (int s = 0; s < 4; ++s) {
                    skin_film_sample_t sample;
                    synthetic_sample(3, x, y, s, &sample);
                    skin_film_add_sample(w->film, x, y, &sample);
                }
    }
    return NULL;
}

static void test_threads_own_tiles(void)
{
    skin_context_t ctx = {0};
    skin_film_t *threaded = NULL, *serial = NULL;
    SKIN_CHECK(skin_film_create(&ctx, FRAME_W, FRAME_H, NULL, &threaded) == SKIN_OK);
    SKIN_CHECK(skin_film_create(&ctx, FRAME_W, FRAME_H, NULL, &serial) == SKIN_OK);
    if (!threaded || !serial) {
        skin_film_destroy(&threaded);
        skin_film_destroy(&serial);
        return;
    }
    pthread_t threads[3];
    tile_worker_t workers[3];
    int started = 0;
    for (int i = 0; i < 3; ++i) {
        workers[i] = (tile_worker_t){threaded, i, 3};
        started += pthread_create(&threads[i], NULL, render_tiles, &workers[i]) == 0;
    }
    SKIN_CHECK(started == 3);
    for (int i = 0; i < started; ++i)
        pthread_join(threads[i], NULL);
    render_synthetic(serial, 3, 0, 4);
    size_t bytes = (size_t)FRAME_W * FRAME_H * sizeof *serial->pixels;
    SKIN_CHECK(memcmp(threaded->pixels, serial->pixels, bytes) == 0);
    skin_film_destroy(&threaded);
    skin_film_destroy(&serial);
}

/* ---------------------------------------------------------------- files */

static void test_round_trip(void)
{
    skin_context_t ctx = {0};
    skin_film_crop_t crop = {4, 2, 30, 19};
    skin_film_t *film = NULL, *back = NULL;
    SKIN_CHECK(skin_film_create(&ctx, FRAME_W, FRAME_H, &crop, &film) == SKIN_OK);
    if (!film)
        return;
    render_synthetic(film, 11, 0, 6);
    skin_film_meta_t meta, read_meta;
    meta_for(&meta, 18446744073709551615ull); /* the largest 64-bit seed survives */
    SKIN_CHECK(skin_film_meta_add_extra(&ctx, &meta, "lights", "studio") == SKIN_OK);
    SKIN_CHECK(skin_film_meta_add_extra(&ctx, &meta, "lights", "sky") == SKIN_OK); /* replaced */
    SKIN_CHECK(skin_film_meta_add_extra(&ctx, &meta, "spp", "3") == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_film_meta_add_extra(&ctx, &meta, "version", "3") == SKIN_ERR_BAD_VALUE);
    char path[512];
    tmp_path(path, sizeof path, "roundtrip.exr");
    SKIN_CHECK(skin_film_write(&ctx, film, path, NULL, 0.0f, &meta) == SKIN_OK);

    /* The file as an image: crop-sized, the documented channels and attributes. */
    skin_image_t img;
    SKIN_CHECK(skin_image_read(&ctx, path, 0, &img) == SKIN_OK);
    SKIN_CHECK(img.width == 26 && img.height == 17 && img.channels == 16);
    const char *names[5] = {"R", "subsurface.B", "variance.G", "normal.Z", "depth.Z"};
    SKIN_CHECK(skin_image_require_channels(&ctx, &img, path, names, 5) == SKIN_OK);
    int spp = 0, x0 = -1, fw = 0;
    double seconds = 0.0;
    SKIN_CHECK(skin_image_get_int(&img, "spp", &spp) && spp == 6);
    SKIN_CHECK(skin_image_get_int(&img, "crop_x0", &x0) && x0 == 4);
    SKIN_CHECK(skin_image_get_int(&img, "full_width", &fw) && fw == FRAME_W);
    SKIN_CHECK(skin_image_get_double(&img, "render_seconds", &seconds) && seconds == 1.5);
    const char *seed = skin_image_get_string(&img, "seed");
    SKIN_CHECK(seed && strcmp(seed, "18446744073709551615") == 0);
    const char *version = skin_image_get_string(&img, "skinvdb_version");
    SKIN_CHECK(version && strcmp(version, SKIN_VERSION) == 0);
    /* Stored means are the floats of the film's estimates, bit for bit. */
    skin_film_estimate_t e;
    skin_film_estimate(film, 10, 5, &e);
    const float *v = skin_image_pixel(&img, 10 - 4, 5 - 2);
    int r = skin_image_find_channel(&img, "R"), var_b = skin_image_find_channel(&img, "variance.B");
    SKIN_CHECK(r >= 0 && v[r] == (float)e.beauty[0]);
    SKIN_CHECK(var_b >= 0 && v[var_b] == (float)e.variance[2]);
    skin_image_destroy(&img);

    SKIN_CHECK(skin_film_read(&ctx, path, &back, &read_meta) == SKIN_OK);
    if (back) {
        SKIN_CHECK(back->full_width == FRAME_W && back->full_height == FRAME_H);
        SKIN_CHECK(back->crop.x0 == 4 && back->crop.y0 == 2 && back->crop.x1 == 30 && back->crop.y1 == 19);
        int exact = 1;
        double variance_diff = 0.0;
        for (int y = crop.y0; y < crop.y1; ++y)
            for (int x = crop.x0; x < crop.x1; ++x) {
                skin_film_estimate_t a, b;
                skin_film_estimate(film, x, y, &a);
                skin_film_estimate(back, x, y, &b);
                exact &= a.samples == b.samples && (float)a.depth == (float)b.depth;
                for (int c = 0; c < 3; ++c) {
                    exact &= (float)a.beauty[c] == (float)b.beauty[c] && (float)a.normal[c] == (float)b.normal[c];
                    exact &= (float)a.subsurface[c] == (float)b.subsurface[c];
                    exact &= (float)a.specular[c] == (float)b.specular[c];
                    double d = fabs(a.variance[c] - b.variance[c]) / fmax(a.variance[c], 1e-30);
                    variance_diff = d > variance_diff ? d : variance_diff;
                }
            }
        SKIN_NOTE("round trip: means float-exact %s, variance max relative difference %.3g", exact ? "yes" : "no",
                  variance_diff);
        SKIN_CHECK(exact);
        SKIN_CHECK(variance_diff < 1e-6);
    }
    SKIN_CHECK(strcmp(read_meta.seed, "18446744073709551615") == 0 && read_meta.spp == 6);
    SKIN_CHECK(strcmp(read_meta.scene, "/scenes/head.json") == 0 && strcmp(read_meta.mode, "voxel") == 0);
    SKIN_CHECK(strcmp(read_meta.estimator, "spectral") == 0 && read_meta.render_seconds == 1.5);
    SKIN_CHECK(strcmp(read_meta.version, SKIN_VERSION) == 0);
    SKIN_CHECK(read_meta.extra_count == 1 && strcmp(read_meta.extra[0].key, "lights") == 0 &&
               strcmp(read_meta.extra[0].value, "sky") == 0);

    /* Written again from the read-back film: the same floats. */
    skin_film_t *again = NULL;
    char path2[512];
    tmp_path(path2, sizeof path2, "roundtrip2.exr");
    SKIN_CHECK(back && skin_film_write(&ctx, back, path2, NULL, 0.0f, &read_meta) == SKIN_OK);
    SKIN_CHECK(skin_film_read(&ctx, path2, &again, NULL) == SKIN_OK);
    double mean_diff = 1.0, variance_diff = 1.0;
    if (again && back)
        film_difference(again, back, &mean_diff, &variance_diff);
    SKIN_CHECK(mean_diff == 0.0);
    SKIN_CHECK(variance_diff < 1e-6);

    /* Half floats: the same within half rounding (2^-11 relative). */
    skin_film_t *half = NULL;
    meta.half = 1;
    SKIN_CHECK(skin_film_write(&ctx, film, path2, NULL, 0.0f, &meta) == SKIN_OK);
    SKIN_CHECK(skin_film_read(&ctx, path2, &half, NULL) == SKIN_OK);
    if (half) {
        film_difference(half, film, &mean_diff, &variance_diff);
        SKIN_NOTE("half EXR: mean max relative difference %.3g, variance %.3g", mean_diff, variance_diff);
        SKIN_CHECK(mean_diff < 1e-3);
        SKIN_CHECK(variance_diff < 2e-3);
    }
    skin_film_destroy(&half);
    skin_film_destroy(&again);
    skin_film_destroy(&back);
    skin_film_destroy(&film);
    unlink(path);
    unlink(path2);
}

/* Pixels with different sample counts (an interrupted render) keep their counts. */
static void test_uneven_counts(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL, *back = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 8, 4, NULL, &film) == SKIN_OK);
    if (!film)
        return;
    render_synthetic(film, 4, 0, 3);
    for (int x = 0; x < 5; ++x) /* a pass stopped after five pixels of the first row */
        for (int s = 3; s < 4; ++s) {
            skin_film_sample_t sample;
            synthetic_sample(4, x, 0, s, &sample);
            skin_film_add_sample(film, x, 0, &sample);
        }
    skin_film_meta_t meta;
    meta_for(&meta, 4);
    char path[512];
    tmp_path(path, sizeof path, "uneven.exr");
    SKIN_CHECK(skin_film_write(&ctx, film, path, NULL, 0.0f, &meta) == SKIN_OK);
    skin_film_meta_t read_meta;
    SKIN_CHECK(skin_film_read(&ctx, path, &back, &read_meta) == SKIN_OK);
    SKIN_CHECK(read_meta.spp == 3); /* the smallest count */
    if (back) {
        SKIN_CHECK(skin_film_pixel(back, 4, 0)->samples == 4 && skin_film_pixel(back, 5, 0)->samples == 3);
        double mean_diff = 1.0, variance_diff = 1.0;
        film_difference(back, film, &mean_diff, &variance_diff);
        SKIN_CHECK(mean_diff < 1e-7);
        SKIN_CHECK(variance_diff < 1e-6);
    }
    skin_film_destroy(&back);
    skin_film_destroy(&film);
    unlink(path);
}

static void test_png_preview(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    skin_film_crop_t crop = {1, 1, 9, 6};
    SKIN_CHECK(skin_film_create(&ctx, 10, 8, &crop, &film) == SKIN_OK);
    if (!film)
        return;
    for (int y = crop.y0; y < crop.y1; ++y)
        for (int x = crop.x0; x < crop.x1; ++x) {
            skin_film_sample_t s;
            memset(&s, 0, sizeof s);
            s.beauty = skin_rgb(0.02f * (float)x, 0.1f, 0.05f * (float)y);
            skin_film_add_sample(film, x, y, &s);
        }
    skin_film_meta_t meta;
    meta_for(&meta, 1);
    char exr[512], png[512];
    tmp_path(exr, sizeof exr, "preview.exr");
    tmp_path(png, sizeof png, "preview.png");
    SKIN_CHECK(skin_film_write(&ctx, film, exr, png, 1.0f, &meta) == SKIN_OK);
    skin_image_t img;
    SKIN_CHECK(skin_image_read(&ctx, png, 0, &img) == SKIN_OK); /* sRGB decoded to linear */
    if (img.pixels) {
        SKIN_CHECK(img.width == 8 && img.height == 5 && img.channels >= 3);
        double worst = 0.0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const float *v = skin_image_pixel(&img, x, y);
                double want[3] = {2.0 * 0.02 * (x + 1), 2.0 * 0.1, 2.0 * 0.05 * (y + 1)}; /* × 2^1 */
                for (int c = 0; c < 3; ++c) {
                    double encoded = skin_linear_to_srgb((float)fmin(want[c], 1.0));
                    double got = skin_linear_to_srgb(v[c]);
                    worst = fmax(worst, fabs(encoded - got));
                }
            }
        SKIN_NOTE("PNG preview: worst sRGB-encoded difference %.4f (1/255 = %.4f)", worst, 1.0 / 255.0);
        SKIN_CHECK(worst <= 0.5 / 255.0 + 1e-6);
    }
    skin_image_destroy(&img);
    skin_film_destroy(&film);
    unlink(exr);
    unlink(png);
}

static void test_write_errors(void)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    SKIN_CHECK(skin_film_create(&ctx, 4, 4, NULL, &film) == SKIN_OK);
    if (!film)
        return;
    render_synthetic(film, 1, 0, 2);
    skin_film_meta_t meta;
    meta_for(&meta, 1);
    char exr[512];
    tmp_path(exr, sizeof exr, "werr.exr");
    SKIN_CHECK(skin_film_write(&ctx, film, exr, "/nonexistent-dir/x.png", 0.0f, &meta) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(access(exr, F_OK) != 0); /* the EXR waits for the preview's directory check */
    SKIN_CHECK(skin_film_write(&ctx, film, "/nonexistent-dir/x.exr", NULL, 0.0f, &meta) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(strstr(ctx.message, "/nonexistent-dir/") != NULL);
    skin_film_meta_t bad = meta;
    bad.seed[0] = '\0';
    SKIN_CHECK(skin_film_write(&ctx, film, exr, NULL, 0.0f, &bad) == SKIN_ERR_BAD_VALUE);
    snprintf(bad.seed, sizeof bad.seed, "1,,2");
    SKIN_CHECK(skin_film_write(&ctx, film, exr, NULL, 0.0f, &bad) == SKIN_ERR_BAD_VALUE);
    snprintf(bad.seed, sizeof bad.seed, "18446744073709551616"); /* 2^64 */
    SKIN_CHECK(skin_film_write(&ctx, film, exr, NULL, 0.0f, &bad) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_film_write(&ctx, film, exr, exr, NAN, &meta) == SKIN_ERR_BAD_VALUE);
    bad = meta;
    bad.render_seconds = INFINITY;
    SKIN_CHECK(skin_film_write(&ctx, film, exr, NULL, 0.0f, &bad) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(access(exr, F_OK) != 0);

    /* Empty scene, mode and estimator are allowed and come back empty. */
    skin_film_meta_t sparse, back_meta;
    skin_film_meta_init(&sparse);
    skin_film_meta_set_seed(&sparse, 0);
    skin_film_t *back = NULL;
    SKIN_CHECK(skin_film_write(&ctx, film, exr, NULL, 0.0f, &sparse) == SKIN_OK);
    SKIN_CHECK(skin_film_read(&ctx, exr, &back, &back_meta) == SKIN_OK);
    SKIN_CHECK(strcmp(back_meta.seed, "0") == 0 && back_meta.scene[0] == '\0' && back_meta.mode[0] == '\0');
    skin_film_destroy(&back);
    unlink(exr);
    skin_film_destroy(&film);
}

/* ---------------------------------------------------------------- merging */

static void test_merge_seeds(void)
{
    skin_context_t ctx = {0};
    char a[512], b[512], c[512];
    SKIN_CHECK(write_part(&ctx, "seed1.exr", a, sizeof a, 1, 8, NULL, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "seed2.exr", b, sizeof b, 2, 8, NULL, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "seed3.exr", c, sizeof c, 3, 4, NULL, FRAME_W) == SKIN_OK);
    skin_film_t *all = NULL, *merged = NULL;
    SKIN_CHECK(skin_film_create(&ctx, FRAME_W, FRAME_H, NULL, &all) == SKIN_OK);
    if (!all)
        return;
    render_synthetic(all, 1, 0, 8);
    render_synthetic(all, 2, 0, 8);
    render_synthetic(all, 3, 0, 4);
    const char *paths[3] = {a, b, c};
    skin_film_meta_t meta;
    skin_film_merge_report_t report;
    SKIN_CHECK(skin_film_merge_files(&ctx, paths, 3, &merged, &meta, &report) == SKIN_OK);
    if (merged) {
        double mean_diff = 1.0, variance_diff = 1.0;
        film_difference(merged, all, &mean_diff, &variance_diff);
        SKIN_NOTE("seed merge of 8 + 8 + 4 spp vs one 20-spp film: mean %.3g, variance %.3g (max relative)",
                  mean_diff, variance_diff);
        SKIN_CHECK(mean_diff < 1e-6);
        SKIN_CHECK(variance_diff < 1e-5);
        SKIN_CHECK(report.kind == SKIN_FILM_MERGE_SEEDS && report.parts == 3 && report.spp == 20);
        SKIN_CHECK(strcmp(meta.seed, "1,2,3") == 0);
        SKIN_CHECK_NEAR(meta.render_seconds, 4.5, 1e-12);
        SKIN_CHECK(strcmp(meta.mode, "voxel") == 0 && strcmp(meta.scene, "/scenes/head.json") == 0);

        /* Averaging the parts' variances instead would be far off: the test can fail. */
        skin_film_t *p1 = NULL;
        SKIN_CHECK(skin_film_read(&ctx, a, &p1, NULL) == SKIN_OK);
        if (p1) {
            skin_film_estimate_t e1, em;
            skin_film_estimate(p1, 3, 3, &e1);
            skin_film_estimate(merged, 3, 3, &em);
            SKIN_CHECK(fabs(em.variance[0] - e1.variance[0]) > 0.1 * e1.variance[0]);
        }
        skin_film_destroy(&p1);

        /* The merged file merges again with a new seed; a repeated one is refused. */
        char m[512], d[512];
        tmp_path(m, sizeof m, "merged12.exr");
        SKIN_CHECK(skin_film_write(&ctx, merged, m, NULL, 0.0f, &meta) == SKIN_OK);
        SKIN_CHECK(write_part(&ctx, "seed4.exr", d, sizeof d, 4, 2, NULL, FRAME_W) == SKIN_OK);
        const char *again[2] = {m, d};
        skin_film_t *twice = NULL;
        SKIN_CHECK(skin_film_merge_files(&ctx, again, 2, &twice, &meta, &report) == SKIN_OK);
        SKIN_CHECK(strcmp(meta.seed, "1,2,3,4") == 0 && report.spp == 22);
        skin_film_destroy(&twice);
        const char *repeat[2] = {m, b};
        SKIN_CHECK(skin_film_merge_files(&ctx, repeat, 2, &twice, &meta, &report) == SKIN_ERR_BAD_INPUT);
        SKIN_CHECK(twice == NULL && strncmp(ctx.message, b, strlen(b)) == 0 && strstr(ctx.message, "seed 2"));
        unlink(m);
        unlink(d);
    }
    /* One part is a copy. */
    skin_film_t *copy = NULL;
    SKIN_CHECK(skin_film_merge_files(&ctx, paths, 1, &copy, &meta, &report) == SKIN_OK);
    SKIN_CHECK(report.kind == SKIN_FILM_MERGE_COPY && strcmp(meta.seed, "1") == 0 && report.spp == 8);
    skin_film_destroy(&copy);
    skin_film_destroy(&merged);
    skin_film_destroy(&all);
    unlink(a);
    unlink(b);
    unlink(c);
}

static void test_merge_crops(void)
{
    skin_context_t ctx = {0};
    /* Three crops of uneven shape tiling rows 0..21 of columns 0..37, seed 5. */
    const skin_film_crop_t crops[3] = {{0, 0, 37, 7}, {0, 7, 12, 21}, {12, 7, 37, 21}};
    char paths[3][512];
    const char *names[3] = {"crop_a.exr", "crop_b.exr", "crop_c.exr"};
    for (int i = 0; i < 3; ++i)
        SKIN_CHECK(write_part(&ctx, names[i], paths[i], sizeof paths[i], 5, 6, &crops[i], FRAME_W) == SKIN_OK);
    skin_film_t *full = NULL, *stitched = NULL;
    SKIN_CHECK(skin_film_create(&ctx, FRAME_W, FRAME_H, NULL, &full) == SKIN_OK);
    if (!full)
        return;
    render_synthetic(full, 5, 0, 6);
    const char *list[3] = {paths[2], paths[0], paths[1]}; /* any order */
    skin_film_meta_t meta;
    skin_film_merge_report_t report;
    SKIN_CHECK(skin_film_merge_files(&ctx, list, 3, &stitched, &meta, &report) == SKIN_OK);
    if (stitched) {
        double mean_diff = 1.0, variance_diff = 1.0;
        film_difference(stitched, full, &mean_diff, &variance_diff);
        SKIN_NOTE("stitched 3 crops vs the full film: mean %.3g, variance %.3g (max relative)", mean_diff,
                  variance_diff);
        SKIN_CHECK(mean_diff < 1e-6);
        SKIN_CHECK(variance_diff < 1e-5);
        SKIN_CHECK(report.kind == SKIN_FILM_MERGE_CROPS && report.spp == 6 && strcmp(meta.seed, "5") == 0);
        SKIN_CHECK(stitched->crop.x0 == 0 && stitched->crop.y1 == FRAME_H && stitched->crop.x1 == FRAME_W);
    }
    /* Two crops stitch into their own bounding box, not the frame. */
    skin_film_t *lower = NULL;
    const char *two[2] = {paths[1], paths[2]};
    SKIN_CHECK(skin_film_merge_files(&ctx, two, 2, &lower, &meta, &report) == SKIN_OK);
    SKIN_CHECK(lower && lower->crop.x0 == 0 && lower->crop.y0 == 7 && lower->crop.x1 == 37 && lower->crop.y1 == 21);
    skin_film_destroy(&lower);
    skin_film_destroy(&stitched);
    skin_film_destroy(&full);
    for (int i = 0; i < 3; ++i)
        unlink(paths[i]);
}

/* Write `img` with every film attribute but `skip` (NULL: all) and one pixel value. */
static skin_result_t write_doctored(skin_context_t *ctx, const char *source, const char *path, const char *skip,
                                    float poison)
{
    skin_image_t in, out;
    skin_result_t rc = skin_image_read(ctx, source, 0, &in);
    if (rc != SKIN_OK)
        return rc;
    const char *names[SKIN_IMAGE_MAX_CHANNELS];
    for (int c = 0; c < in.channels; ++c)
        names[c] = in.channel_names[c];
    rc = skin_image_create(ctx, &out, in.width, in.height, in.channels, names);
    if (rc == SKIN_OK) {
        memcpy(out.pixels, in.pixels, (size_t)in.width * in.height * in.channels * sizeof(float));
        out.pixels[5 * in.channels] = poison;
    }
    for (int i = 0; rc == SKIN_OK && i < in.attribute_count; ++i) {
        const skin_image_attribute_t *a = &in.attributes[i];
        if (skip && strcmp(a->name, skip) == 0)
            continue;
        if (a->type == SKIN_IMAGE_ATTRIBUTE_INT)
            rc = skin_image_set_int(ctx, &out, a->name, a->value_int);
        else if (a->type == SKIN_IMAGE_ATTRIBUTE_DOUBLE)
            rc = skin_image_set_double(ctx, &out, a->name, a->value_double);
        else
            rc = skin_image_set_string(ctx, &out, a->name, a->value_string);
    }
    if (rc == SKIN_OK)
        rc = skin_image_write_exr(ctx, &out, path, NULL);
    skin_image_destroy(&in);
    skin_image_destroy(&out);
    return rc;
}

/* merge_files(a, b) fails with `code` and a message that starts with `offender`. */
static void expect_refusal(const char *a, const char *b, skin_result_t code, const char *offender, const char *what)
{
    skin_context_t ctx = {0};
    const char *paths[2] = {a, b};
    skin_film_t *film = NULL;
    skin_film_meta_t meta;
    skin_result_t rc = skin_film_merge_files(&ctx, paths, 2, &film, &meta, NULL);
    int ok = rc == code && film == NULL && strncmp(ctx.message, offender, strlen(offender)) == 0 &&
             strstr(ctx.message, what) != NULL && !strchr(ctx.message, '\n');
    if (!SKIN_CHECK(ok))
        fprintf(stderr, "  got %d: %s (wanted %d, '%s' ... '%s')\n", (int)rc, ctx.message, (int)code, offender, what);
    skin_film_destroy(&film);
}

static void test_merge_refusals(void)
{
    skin_context_t ctx = {0};
    char s1[512], s2[512], dup[512], wide[512], left[512], mid[512], right[512], mixed[512], nan_file[512],
        no_spp[512], gap[512], uv[512], missing[512];
    const skin_film_crop_t left_crop = {0, 0, 20, FRAME_H}, mid_crop = {15, 0, 30, FRAME_H},
                           right_crop = {20, 0, FRAME_W, FRAME_H}, gap_crop = {25, 0, FRAME_W, FRAME_H};
    SKIN_CHECK(write_part(&ctx, "r_s1.exr", s1, sizeof s1, 1, 4, NULL, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_s2.exr", s2, sizeof s2, 2, 4, NULL, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_dup.exr", dup, sizeof dup, 1, 2, NULL, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_wide.exr", wide, sizeof wide, 3, 4, NULL, FRAME_W + 8) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_left.exr", left, sizeof left, 5, 4, &left_crop, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_mid.exr", mid, sizeof mid, 5, 4, &mid_crop, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_right.exr", right, sizeof right, 5, 4, &right_crop, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_mixed.exr", mixed, sizeof mixed, 6, 4, &right_crop, FRAME_W) == SKIN_OK);
    SKIN_CHECK(write_part(&ctx, "r_gap.exr", gap, sizeof gap, 5, 4, &gap_crop, FRAME_W) == SKIN_OK);
    tmp_path(nan_file, sizeof nan_file, "r_nan.exr");
    tmp_path(no_spp, sizeof no_spp, "r_nospp.exr");
    tmp_path(uv, sizeof uv, "r_uv.exr");
    tmp_path(missing, sizeof missing, "r_missing.exr");
    SKIN_CHECK(write_doctored(&ctx, s2, nan_file, NULL, NAN) == SKIN_OK);
    SKIN_CHECK(write_doctored(&ctx, s2, no_spp, "spp", 0.5f) == SKIN_OK);
    {
        skin_film_t *film = NULL;
        SKIN_CHECK(skin_film_read(&ctx, s2, &film, NULL) == SKIN_OK);
        skin_film_meta_t meta;
        meta_for(&meta, 9);
        snprintf(meta.mode, sizeof meta.mode, "uv");
        SKIN_CHECK(film && skin_film_write(&ctx, film, uv, NULL, 0.0f, &meta) == SKIN_OK);
        skin_film_destroy(&film);
    }
    expect_refusal(s1, wide, SKIN_ERR_BAD_INPUT, wide, "frame");
    expect_refusal(s1, no_spp, SKIN_ERR_BAD_INPUT, no_spp, "'spp'");
    expect_refusal(s1, dup, SKIN_ERR_BAD_INPUT, dup, "seed 1");
    expect_refusal(left, mid, SKIN_ERR_BAD_INPUT, mid, "overlaps");
    expect_refusal(left, mixed, SKIN_ERR_BAD_INPUT, mixed, "mixed");
    expect_refusal(s1, left, SKIN_ERR_BAD_INPUT, left, "mixed"); /* seed 1 whole frame + seed 5 crop */
    expect_refusal(s1, nan_file, SKIN_ERR_BAD_INPUT, nan_file, "NaN");
    expect_refusal(left, gap, SKIN_ERR_BAD_INPUT, gap, "uncovered");
    expect_refusal(s1, uv, SKIN_ERR_BAD_INPUT, uv, "mode");
    expect_refusal(s1, missing, SKIN_ERR_NOT_FOUND, missing, "no such file");
    expect_refusal(s1, s1, SKIN_ERR_BAD_INPUT, s1, "seed 1"); /* the same file twice */
    {
        const char *pair[2] = {left, right}; /* control: these two do merge */
        skin_film_t *film = NULL;
        skin_film_meta_t meta;
        SKIN_CHECK(skin_film_merge_files(&ctx, pair, 2, &film, &meta, NULL) == SKIN_OK);
        skin_film_destroy(&film);
    }

    skin_film_t *film = NULL;
    skin_film_meta_t meta;
    SKIN_CHECK(skin_film_merge_files(&ctx, NULL, 0, &film, &meta, NULL) == SKIN_ERR_USAGE);
    SKIN_CHECK(skin_film_read(&ctx, no_spp, &film, NULL) == SKIN_ERR_BAD_INPUT && film == NULL);
    SKIN_CHECK(strstr(ctx.message, "not a file made by skinvdb render") != NULL);
    SKIN_CHECK(skin_film_read(&ctx, nan_file, &film, NULL) == SKIN_ERR_BAD_INPUT);
    SKIN_NOTE("NaN refusal: %s", ctx.message);
    const char *all[] = {s1, s2, dup, wide, left, mid, right, mixed, nan_file, no_spp, gap, uv};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; ++i)
        unlink(all[i]);
}

static void test_add_film_checks(void)
{
    skin_context_t ctx = {0};
    skin_film_t *big = NULL, *small = NULL, *other = NULL;
    skin_film_crop_t inner = {2, 2, 6, 6}, outer = {4, 4, 10, 10};
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &inner, &big) == SKIN_OK);
    SKIN_CHECK(skin_film_create(&ctx, 10, 10, &outer, &small) == SKIN_OK);
    SKIN_CHECK(skin_film_create(&ctx, 12, 10, &inner, &other) == SKIN_OK);
    if (big && small && other) {
        SKIN_CHECK(skin_film_add_film(&ctx, big, small) == SKIN_ERR_BAD_VALUE);
        SKIN_CHECK(skin_film_add_film(&ctx, big, other) == SKIN_ERR_BAD_VALUE);
    }
    skin_film_destroy(&big);
    skin_film_destroy(&small);
    skin_film_destroy(&other);
}

int main(void)
{
    SKIN_RUN(test_create_and_errors);
    SKIN_RUN(test_variance_of_mean);
    SKIN_RUN(test_variance_statistics);
    SKIN_RUN(test_nonfinite_samples);
    SKIN_RUN(test_tiles_cover_crop);
    SKIN_RUN(test_threads_own_tiles);
    SKIN_RUN(test_round_trip);
    SKIN_RUN(test_uneven_counts);
    SKIN_RUN(test_png_preview);
    SKIN_RUN(test_write_errors);
    SKIN_RUN(test_merge_seeds);
    SKIN_RUN(test_merge_crops);
    SKIN_RUN(test_merge_refusals);
    SKIN_RUN(test_add_film_checks);
    return skin_test_finish();
}
