/*
 * make_parts.c — a test helper for tests/cli/test_merge.sh: writes partial renders
 * through skin_film (as `skinvdb render` would) and compares render files.
 *
 *   make_parts write DIR      writes the parts listed in write_parts() into DIR
 *   make_parts same A B TOL   exit 0 when A and B hold the same frame, crop and sample
 *                             counts and every mean and variance agrees within relative
 *                             TOL (0: float-exact means)
 *   make_parts attr FILE KEY  prints the attribute KEY of FILE (string, int or double)
 *
 * Samples are synthetic: sample s of pixel (x, y) under seed S comes from
 * skin_rng_make(S, y·W + x, s), so the film of seeds {1, 2} holds exactly the samples of
 * the seed-1 and seed-2 parts, and a crop of seed 5 exactly those of the full seed-5 film.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/film.h"
#include "skin/image.h"
#include "skin/rng.h"

#define FRAME_W 40
#define FRAME_H 24

/* Add samples [0, spp) of `seed` to every pixel of the film's crop. */
static void render_synthetic(skin_film_t *film, uint64_t seed, int spp)
{
    for (int y = film->crop.y0; y < film->crop.y1; ++y)
        for (int x = film->crop.x0; x < film->crop.x1; ++x)
            for (int s = 0; s < spp; ++s) {
                skin_rng_t rng = skin_rng_make(seed, (uint64_t)y * FRAME_W + (uint64_t)x, (uint64_t)s);
                skin_film_sample_t sample;
                memset(&sample, 0, sizeof sample);
                float u = skin_rng_uniform(&rng), v = skin_rng_uniform(&rng);
                sample.subsurface = skin_rgb(0.5f * u, 0.3f * u, 0.2f * u);
                sample.specular = skin_rgb_splat(0.05f * v);
                sample.beauty = skin_rgb_add(sample.subsurface, sample.specular);
                sample.normal = skin_vec3(0.0f, 0.0f, 1.0f);
                sample.depth = 2.0f + u;
                skin_film_add_sample(film, x, y, &sample);
            }
}

/* One part: `seeds` rendered with `spp` each over `crop` (NULL: whole frame). */
static int write_part(const char *dir, const char *name, const uint64_t *seeds, int seed_count, int spp,
                      const skin_film_crop_t *crop, int full_w, const char *mode)
{
    skin_context_t ctx = {0};
    skin_film_t *film = NULL;
    skin_result_t rc = skin_film_create(&ctx, full_w, FRAME_H, crop, &film);
    skin_film_meta_t meta;
    skin_film_meta_init(&meta);
    size_t used = 0;
    for (int i = 0; i < seed_count && rc == SKIN_OK; ++i) {
        render_synthetic(film, seeds[i], spp);
        used += (size_t)snprintf(meta.seed + used, sizeof meta.seed - used, "%s%llu", i ? "," : "",
                                 (unsigned long long)seeds[i]);
    }
    snprintf(meta.scene, sizeof meta.scene, "scenes/test.json");
    snprintf(meta.mode, sizeof meta.mode, "%s", mode);
    snprintf(meta.estimator, sizeof meta.estimator, "spectral");
    meta.render_seconds = 2.0;
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    if (rc == SKIN_OK)
        rc = skin_film_write(&ctx, film, path, NULL, 0.0f, &meta);
    skin_film_destroy(&film);
    if (rc != SKIN_OK)
        fprintf(stderr, "make_parts: %s\n", ctx.message);
    return rc == SKIN_OK ? 0 : 1;
}

/* Copy `name` to `out` with one pixel set to `poison` and attribute `skip` left out. */
static int write_doctored(const char *dir, const char *name, const char *out, const char *skip, float poison)
{
    skin_context_t ctx = {0};
    char src[4096], dst[4096];
    snprintf(src, sizeof src, "%s/%s", dir, name);
    snprintf(dst, sizeof dst, "%s/%s", dir, out);
    skin_image_t in, copy;
    memset(&copy, 0, sizeof copy);
    skin_result_t rc = skin_image_read(&ctx, src, 0, &in);
    const char *names[SKIN_IMAGE_MAX_CHANNELS];
    for (int c = 0; rc == SKIN_OK && c < in.channels; ++c)
        names[c] = in.channel_names[c];
    if (rc == SKIN_OK)
        rc = skin_image_create(&ctx, &copy, in.width, in.height, in.channels, names);
    if (rc == SKIN_OK) {
        memcpy(copy.pixels, in.pixels, (size_t)in.width * (size_t)in.height * (size_t)in.channels * sizeof(float));
        copy.pixels[3 * in.channels] = poison;
    }
    for (int i = 0; rc == SKIN_OK && i < in.attribute_count; ++i) {
        const skin_image_attribute_t *a = &in.attributes[i];
        if (skip && strcmp(a->name, skip) == 0)
            continue;
        if (a->type == SKIN_IMAGE_ATTRIBUTE_INT)
            rc = skin_image_set_int(&ctx, &copy, a->name, a->value_int);
        else if (a->type == SKIN_IMAGE_ATTRIBUTE_DOUBLE)
            rc = skin_image_set_double(&ctx, &copy, a->name, a->value_double);
        else
            rc = skin_image_set_string(&ctx, &copy, a->name, a->value_string);
    }
    if (rc == SKIN_OK)
        rc = skin_image_write_exr(&ctx, &copy, dst, NULL);
    skin_image_destroy(&in);
    skin_image_destroy(&copy);
    if (rc != SKIN_OK)
        fprintf(stderr, "make_parts: %s\n", ctx.message);
    return rc == SKIN_OK ? 0 : 1;
}

static int write_parts(const char *dir)
{
    const uint64_t s1[1] = {1}, s2[1] = {2}, s12[2] = {1, 2}, s3[1] = {3}, s4[1] = {4}, s5[1] = {5}, s7[1] = {7};
    const skin_film_crop_t left = {0, 0, 20, FRAME_H}, right = {20, 0, FRAME_W, FRAME_H};
    const skin_film_crop_t middle = {10, 0, 30, FRAME_H}, far_right = {30, 0, FRAME_W, FRAME_H};
    int bad = 0;
    bad |= write_part(dir, "seed1.exr", s1, 1, 4, NULL, FRAME_W, "voxel");
    bad |= write_part(dir, "seed2.exr", s2, 1, 4, NULL, FRAME_W, "voxel");
    bad |= write_part(dir, "seed12.exr", s12, 2, 4, NULL, FRAME_W, "voxel");   /* = seed1 + seed2 */
    bad |= write_part(dir, "seed4.exr", s4, 1, 2, NULL, FRAME_W, "voxel");
    bad |= write_part(dir, "dup1.exr", s1, 1, 2, NULL, FRAME_W, "voxel");      /* seed 1 again */
    bad |= write_part(dir, "wide.exr", s3, 1, 4, NULL, FRAME_W + 8, "voxel");  /* another frame */
    bad |= write_part(dir, "uv.exr", s3, 1, 4, NULL, FRAME_W, "uv");           /* another mode */
    bad |= write_part(dir, "full5.exr", s5, 1, 4, NULL, FRAME_W, "voxel");
    bad |= write_part(dir, "left5.exr", s5, 1, 4, &left, FRAME_W, "voxel");    /* = full5 | right5 */
    bad |= write_part(dir, "right5.exr", s5, 1, 4, &right, FRAME_W, "voxel");
    bad |= write_part(dir, "middle5.exr", s5, 1, 4, &middle, FRAME_W, "voxel"); /* overlaps left5 */
    bad |= write_part(dir, "farright5.exr", s5, 1, 4, &far_right, FRAME_W, "voxel"); /* gap after left5 */
    bad |= write_part(dir, "right7.exr", s7, 1, 4, &right, FRAME_W, "voxel");  /* mixed with left5 */
    bad |= write_doctored(dir, "seed2.exr", "nan.exr", NULL, NAN);
    bad |= write_doctored(dir, "seed2.exr", "nospp.exr", "spp", 0.25f);
    return bad;
}

static int compare(const char *a, const char *b, double tol)
{
    skin_context_t ctx = {0};
    skin_film_t *fa = NULL, *fb = NULL;
    skin_result_t rc = skin_film_read(&ctx, a, &fa, NULL);
    if (rc == SKIN_OK)
        rc = skin_film_read(&ctx, b, &fb, NULL);
    if (rc != SKIN_OK) {
        fprintf(stderr, "make_parts: %s\n", ctx.message);
        skin_film_destroy(&fa);
        return 2;
    }
    int same = fa->full_width == fb->full_width && fa->full_height == fb->full_height &&
               memcmp(&fa->crop, &fb->crop, sizeof fa->crop) == 0;
    double worst = 0.0;
    for (int y = fa->crop.y0; same && y < fa->crop.y1; ++y)
        for (int x = fa->crop.x0; x < fa->crop.x1; ++x) {
            skin_film_estimate_t ea, eb;
            skin_film_estimate(fa, x, y, &ea);
            skin_film_estimate(fb, x, y, &eb);
            same &= ea.samples == eb.samples;
            const double va[8] = {ea.beauty[0], ea.beauty[1], ea.beauty[2], ea.variance[0], ea.variance[1],
                                  ea.variance[2], ea.normal[2], ea.depth};
            const double vb[8] = {eb.beauty[0], eb.beauty[1], eb.beauty[2], eb.variance[0], eb.variance[1],
                                  eb.variance[2], eb.normal[2], eb.depth};
            for (int k = 0; k < 8; ++k) {
                double d = tol == 0.0 && k != 3 && k != 4 && k != 5
                               ? ((float)va[k] != (float)vb[k])
                               : fabs(va[k] - vb[k]) / fmax(fabs(vb[k]), 1e-12);
                worst = d > worst ? d : worst;
            }
        }
    double limit = tol == 0.0 ? 1e-6 : tol; /* float-exact means; variances to 1e-6 */
    printf("same frame and counts: %s; worst difference %.3g\n", same ? "yes" : "no", worst);
    skin_film_destroy(&fa);
    skin_film_destroy(&fb);
    return same && worst <= limit ? 0 : 1;
}

static int print_attribute(const char *path, const char *key)
{
    skin_context_t ctx = {0};
    skin_image_t img;
    memset(&img, 0, sizeof img);
    if (skin_image_read_exr_attributes(&ctx, path, &img) != SKIN_OK) {
        fprintf(stderr, "make_parts: %s\n", ctx.message);
        return 2;
    }
    const skin_image_attribute_t *a = skin_image_find_attribute(&img, key);
    int rc = a ? 0 : 1;
    if (a && a->type == SKIN_IMAGE_ATTRIBUTE_STRING)
        printf("%s\n", a->value_string);
    else if (a && a->type == SKIN_IMAGE_ATTRIBUTE_INT)
        printf("%d\n", a->value_int);
    else if (a)
        printf("%.17g\n", a->value_double);
    skin_image_destroy(&img);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "write") == 0)
        return write_parts(argv[2]);
    if (argc == 5 && strcmp(argv[1], "same") == 0)
        return compare(argv[2], argv[3], atof(argv[4]));
    if (argc == 4 && strcmp(argv[1], "attr") == 0)
        return print_attribute(argv[2], argv[3]);
    fprintf(stderr, "usage: make_parts write DIR | same A B TOL | attr FILE KEY\n");
    return 2;
}
