/*
 * test_image.c — the image module (include/skin/image.h): the container, the sRGB
 * curve, EXR and PNG round trips, the real 8-bit albedo JPEG, and every failure a user
 * can cause (missing, garbage, truncated or absurd files; writes to a missing directory;
 * names the format reserves) — each failing cleanly, naming the path, leaving no file.
 *
 * Files go to a private folder under $SKIN_TEST_TMP (else /tmp), removed at the end.
 * The albedo JPEG is the bundled scenes/head/albedo.jpg (harness.h skin_test_head_file);
 * without it that check is skipped (the test reports "Skipped"; under CI it fails).
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "harness.h"
#include "skin/image.h"

/*
 * Sanitizer hooks (read only in sanitizer builds). OpenImageIO 2.4.7's PNG reader leaks
 * its error string when libpng longjmps out of a truncated file (31 bytes per file,
 * inside OIIO::PNGInput::PngReadCallback): a library bug the cut.png check provokes on
 * purpose. The suppression names that frame only, so nothing of ours is hidden; the slow
 * unwinder is needed for the frame to show through libstdc++ (built without frame
 * pointers).
 */
const char *__asan_default_options(void);
const char *__asan_default_options(void)
{
    return "fast_unwind_on_malloc=0";
}

const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:OpenImageIO_v2_4::PNGInput::PngReadCallback\n";
}

/* ---------------------------------------------------------------- helpers */

typedef struct test_dir {
    char path[1024]; /* private folder for this run's files */
} test_dir_t;

/* The run's folder (the same for every caller in this process), created if needed. */
static const test_dir_t *test_dir_make(test_dir_t *dir)
{
    const char *base = getenv("SKIN_TEST_TMP");
    if (!base || !base[0])
        base = "/tmp";
    snprintf(dir->path, sizeof dir->path, "%s/test_image.%ld", base, (long)getpid());
    mkdir(base, 0755);
    mkdir(dir->path, 0755);
    return dir;
}

static void test_dir_file(const test_dir_t *dir, const char *name, char *out, size_t size)
{
    snprintf(out, size, "%s/%s", dir->path, name);
}

/* Number of entries in the folder whose name marks an atomic-write temporary. */
static int count_temporaries(const test_dir_t *dir)
{
    int count = 0;
    DIR *d = opendir(dir->path);
    if (!d)
        return -1;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strstr(e->d_name, ".skinvdb-tmp-"))
            count++;
    }
    closedir(d);
    return count;
}

static void test_dir_remove(const test_dir_t *dir)
{
    DIR *d = opendir(dir->path);
    if (!d)
        return;
    struct dirent *e;
    char full[2048];
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        snprintf(full, sizeof full, "%s/%s", dir->path, e->d_name);
        unlink(full);
    }
    closedir(d);
    rmdir(dir->path);
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static int starts_with(const char *text, const char *prefix)
{
    return strncmp(text, prefix, strlen(prefix)) == 0;
}

static int image_is_zeroed(const skin_image_t *img)
{
    return img->pixels == NULL && img->width == 0 && img->height == 0 && img->channels == 0 &&
           img->attributes == NULL && img->attribute_count == 0;
}

/* xorshift64*: a fixed, reproducible stream for test data. */
static uint64_t next_random(uint64_t *state)
{
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    return *state * 2685821657736338717ull;
}

static int write_bytes(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    size_t wrote = fwrite(data, 1, size, f);
    return fclose(f) == 0 && wrote == size;
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

static uint32_t float_bits(float v)
{
    uint32_t bits;
    memcpy(&bits, &v, sizeof bits);
    return bits;
}

/* ---------------------------------------------------------------- sRGB curve */

static void test_srgb_curve(void)
{
    /* IEC 61966-2-1 reference points (double-precision evaluations of the standard formula). */
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.0f), 0.0, 0.0);
    SKIN_CHECK_NEAR(skin_linear_to_srgb(1.0f), 1.0, 1e-6);
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.5f), 0.735356983, 1e-6);
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.18f), 0.461356130, 1e-6);
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.001f), 0.01292, 1e-7); /* the linear segment */
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.0031308f), 0.04045, 1e-6);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.0f), 0.0, 0.0);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(1.0f), 1.0, 1e-6);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.5f), 0.214041140, 1e-7);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(128.0f / 255.0f), 0.215860500, 1e-7);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.9f), 0.787412289, 1e-6);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.02f), 0.02 / 12.92, 1e-9);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.04045f), 0.0031308, 1e-7);
    SKIN_CHECK(isnan(skin_srgb_to_linear(NAN)) && isnan(skin_linear_to_srgb(NAN)));

    /* Each is the other's inverse over [0, 1], and both are increasing. */
    double worst_linear = 0.0, worst_encoded = 0.0;
    int increasing = 1;
    float previous = -1.0f;
    for (int i = 0; i <= 10000; ++i) {
        float x = (float)i / 10000.0f;
        float there_and_back = skin_srgb_to_linear(skin_linear_to_srgb(x));
        float back_and_there = skin_linear_to_srgb(skin_srgb_to_linear(x));
        worst_linear = fmax(worst_linear, fabs(there_and_back - x) / fmax(x, 1e-3));
        worst_encoded = fmax(worst_encoded, fabs(back_and_there - x) / fmax(x, 1e-3));
        float e = skin_linear_to_srgb(x);
        increasing &= e > previous;
        previous = e;
    }
    SKIN_CHECK(worst_linear < 1e-6);
    SKIN_CHECK(worst_encoded < 1e-6);
    SKIN_CHECK(increasing);
    /* Continuous where the two segments meet. */
    SKIN_CHECK_NEAR(skin_linear_to_srgb(0.0031307f), skin_linear_to_srgb(0.0031309f), 3e-6);
    SKIN_CHECK_NEAR(skin_srgb_to_linear(0.040449f), skin_srgb_to_linear(0.040451f), 3e-7);
    SKIN_NOTE("sRGB round trip over [0,1]: worst relative error %.2g (linear), %.2g (encoded)", worst_linear,
              worst_encoded);
}

/* ---------------------------------------------------------------- container */

static void test_container(void)
{
    skin_context_t ctx = {0};
    skin_image_t img;
    SKIN_CHECK(skin_image_create(&ctx, &img, 4, 3, 3, NULL) == SKIN_OK);
    SKIN_CHECK(strcmp(img.channel_names[0], "R") == 0 && strcmp(img.channel_names[2], "B") == 0);
    SKIN_CHECK(img.pixels && img.pixels[4 * 3 * 3 - 1] == 0.0f);
    skin_image_pixel(&img, 3, 2)[1] = 7.0f;
    SKIN_CHECK(img.pixels[(2 * 4 + 3) * 3 + 1] == 7.0f);
    SKIN_CHECK(skin_image_find_channel(&img, "G") == 1 && skin_image_find_channel(&img, "g") == -1);

    /* Renaming keeps names unique. */
    SKIN_CHECK(skin_image_set_channel_name(&ctx, &img, 0, "G") == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_image_set_channel_name(&ctx, &img, 3, "A") == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_image_set_channel_name(&ctx, &img, 0, "red") == SKIN_OK && skin_image_find_channel(&img, "red") == 0);

    /* The missing-channel message lists what there is. */
    const char *want[2] = {"G", "melanin"};
    SKIN_CHECK(skin_image_require_channels(&ctx, &img, "albedo.exr", want, 2) == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strcmp(ctx.message, "albedo.exr: missing channel 'melanin' (has: red, G, B)") == 0);
    SKIN_CHECK(skin_image_require_coefficients(&ctx, &img, "albedo.exr") == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(strstr(ctx.message, "'melanin'") != NULL);

    /* Non-finite values are counted and the first is located. */
    size_t first = 12345;
    SKIN_CHECK(skin_image_count_nonfinite(&img, &first) == 0 && first == 12345);
    img.pixels[5] = INFINITY;
    img.pixels[9] = NAN;
    img.pixels[30] = -INFINITY;
    SKIN_CHECK(skin_image_count_nonfinite(&img, &first) == 3 && first == 5);

    /* Attributes: set, replace (even with another type), typed look-ups. */
    int i = 0;
    double d = 0.0;
    SKIN_CHECK(skin_image_set_int(&ctx, &img, "spp", 64) == SKIN_OK);
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "scene", "head.json") == SKIN_OK);
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "scene", "face.json") == SKIN_OK);
    SKIN_CHECK(img.attribute_count == 2 && strcmp(skin_image_get_string(&img, "scene"), "face.json") == 0);
    SKIN_CHECK(skin_image_get_int(&img, "spp", &i) && i == 64);
    SKIN_CHECK(skin_image_get_double(&img, "spp", &d) && d == 64.0);
    SKIN_CHECK(skin_image_get_string(&img, "spp") == NULL && skin_image_get_int(&img, "scene", &i) == 0);
    SKIN_CHECK(skin_image_set_double(&ctx, &img, "spp", 128.0) == SKIN_OK && img.attribute_count == 2);
    SKIN_CHECK(skin_image_get_int(&img, "spp", &i) && i == 128);
    SKIN_CHECK(skin_image_set_double(&ctx, &img, "spp", 128.5) == SKIN_OK && !skin_image_get_int(&img, "spp", &i));
    SKIN_CHECK(skin_image_set_double(&ctx, &img, "bad", NAN) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_image_set_int(&ctx, &img, "", 1) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(skin_image_find_attribute(&img, "bad") == NULL && img.attribute_count == 2);

    skin_image_destroy(&img);
    SKIN_CHECK(image_is_zeroed(&img));
    skin_image_destroy(&img); /* twice is fine */
    skin_image_destroy(NULL);

    /* Sizes and names out of range are refused, leaving the struct zeroed. */
    SKIN_CHECK(skin_image_create(&ctx, &img, 0, 5, 3, NULL) == SKIN_ERR_BAD_VALUE && image_is_zeroed(&img));
    SKIN_CHECK(skin_image_create(&ctx, &img, 40000, 40000, 3, NULL) == SKIN_ERR_BAD_VALUE && image_is_zeroed(&img));
    SKIN_CHECK(skin_image_create(&ctx, &img, 8, 8, SKIN_IMAGE_MAX_CHANNELS + 1, NULL) == SKIN_ERR_BAD_VALUE);
    const char *twice[2] = {"melanin", "melanin"};
    SKIN_CHECK(skin_image_create(&ctx, &img, 2, 2, 2, twice) == SKIN_ERR_BAD_VALUE && image_is_zeroed(&img));
    SKIN_CHECK(strstr(ctx.message, "'melanin' appears twice") != NULL);
}

/* ---------------------------------------------------------------- EXR */

static const char *const coefficient_names[5] = {"melanin", "blend", "hemoglobin", "thickness", "oxygenation"};

/* Awkward floats on purpose: negatives, denormals, huge values, infinity, random bits. */
static float awkward_value(uint64_t *rng, size_t i, int c)
{
    switch (i % 7) {
    case 0: return (float)c + 0.001f * (float)i;
    case 1: return -(float)(i % 97) * 0.37f;
    case 2: return 1e-40f * (float)(c + 1); /* denormal */
    case 3: return 3.0e38f;
    case 4: return c == 4 ? INFINITY : 0.0f;
    default: {
        uint32_t bits = (uint32_t)(next_random(rng) >> 32);
        bits &= 0xBF7FFFFFu; /* clear one exponent bit: never NaN or infinity */
        float v;
        memcpy(&v, &bits, sizeof v);
        return v;
    }
    }
}

static void test_exr_float_roundtrip(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    skin_context_t ctx = {0};
    char path[1200];
    test_dir_file(dir, "coefficients.exr", path, sizeof path);
    skin_image_t img, back;
    const int w = 37, h = 23; /* not a multiple of ZIP's 16 lines: exercises a short last chunk */
    SKIN_CHECK(skin_image_create(&ctx, &img, w, h, 5, coefficient_names) == SKIN_OK);
    uint64_t rng = 0x9E3779B97F4A7C15ull;
    size_t infinities = 0;
    for (size_t p = 0; p < (size_t)w * h; ++p) {
        for (int c = 0; c < 5; ++c) {
            img.pixels[p * 5 + (size_t)c] = awkward_value(&rng, p, c);
            infinities += isinf(img.pixels[p * 5 + (size_t)c]) != 0;
        }
    }
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "scene", "/work/scenes/head.json") == SKIN_OK);
    SKIN_CHECK(skin_image_set_int(&ctx, &img, "spp", 1024) == SKIN_OK);
    SKIN_CHECK(skin_image_set_int(&ctx, &img, "seed", -7) == SKIN_OK);
    SKIN_CHECK(skin_image_set_double(&ctx, &img, "thickness_mm", 0.1) == SKIN_OK);
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "skinvdb_version", "0.1.0") == SKIN_OK);
    char long_text[5001];
    for (int k = 0; k < 5000; ++k)
        long_text[k] = (char)('a' + k % 26);
    long_text[5000] = '\0';
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "scene_text", long_text) == SKIN_OK);

    int wrote = SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK);
    if (!wrote)
        SKIN_NOTE("write: %s", ctx.message);
    int read = SKIN_CHECK(skin_image_read(&ctx, path, 0, &back) == SKIN_OK);
    if (!read)
        SKIN_NOTE("read: %s", ctx.message);
    SKIN_CHECK(back.width == w && back.height == h && back.channels == 5);
    SKIN_CHECK(skin_image_require_coefficients(&ctx, &back, path) == SKIN_OK);

    /* Bit-exact, every channel matched by name (the file stores them sorted). */
    size_t mismatches = 0;
    int map[5];
    for (int c = 0; c < 5; ++c)
        map[c] = skin_image_find_channel(&back, coefficient_names[c]);
    int all_found = map[0] >= 0 && map[1] >= 0 && map[2] >= 0 && map[3] >= 0 && map[4] >= 0;
    SKIN_CHECK(all_found);
    for (size_t p = 0; all_found && read && p < (size_t)w * h; ++p) {
        for (int c = 0; c < 5; ++c)
            mismatches += float_bits(img.pixels[p * 5 + (size_t)c]) != float_bits(back.pixels[p * 5 + (size_t)map[c]]);
    }
    SKIN_CHECK(mismatches == 0);
    SKIN_CHECK(infinities > 0 && skin_image_count_nonfinite(&back, NULL) == infinities);

    /* Exactly our attributes come back, with their types and values. */
    int spp = 0, seed = 0;
    double thickness = 0.0;
    SKIN_CHECK(back.attribute_count == 6);
    SKIN_CHECK(skin_image_get_string(&back, "scene") && strcmp(skin_image_get_string(&back, "scene"),
                                                               "/work/scenes/head.json") == 0);
    SKIN_CHECK(skin_image_get_int(&back, "spp", &spp) && spp == 1024);
    SKIN_CHECK(skin_image_find_attribute(&back, "spp") &&
               skin_image_find_attribute(&back, "spp")->type == SKIN_IMAGE_ATTRIBUTE_INT);
    SKIN_CHECK(skin_image_get_int(&back, "seed", &seed) && seed == -7);
    SKIN_CHECK(skin_image_get_double(&back, "thickness_mm", &thickness) && thickness == 0.1);
    SKIN_CHECK(skin_image_find_attribute(&back, "thickness_mm") &&
               skin_image_find_attribute(&back, "thickness_mm")->type == SKIN_IMAGE_ATTRIBUTE_DOUBLE);
    SKIN_CHECK(skin_image_get_string(&back, "skinvdb_version") &&
               strcmp(skin_image_get_string(&back, "skinvdb_version"), "0.1.0") == 0);
    SKIN_CHECK(skin_image_get_string(&back, "scene_text") &&
               strcmp(skin_image_get_string(&back, "scene_text"), long_text) == 0);

    /* The header alone, as merge reads it. */
    skin_image_t header = {0};
    SKIN_CHECK(skin_image_read_exr_attributes(&ctx, path, &header) == SKIN_OK);
    SKIN_CHECK(header.attribute_count == 6 && header.pixels == NULL);
    SKIN_CHECK(skin_image_get_int(&header, "spp", &spp) && spp == 1024);
    skin_image_destroy(&header);

    /* Overwriting replaces the whole file (rename over the old one). */
    img.pixels[0] = 42.0f;
    SKIN_CHECK(skin_image_set_int(&ctx, &img, "spp", 2048) == SKIN_OK);
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_OK);
    skin_image_destroy(&back);
    SKIN_CHECK(skin_image_read(&ctx, path, 0, &back) == SKIN_OK);
    int m = skin_image_find_channel(&back, "melanin");
    SKIN_CHECK(m >= 0 && back.pixels && back.pixels[m] == 42.0f);
    SKIN_CHECK(skin_image_get_int(&back, "spp", &spp) && spp == 2048);
    skin_image_destroy(&back);
    skin_image_destroy(&img);
}

static void test_exr_half_roundtrip(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    skin_context_t ctx = {0};
    char path[1200];
    test_dir_file(dir, "beauty_half.exr", path, sizeof path);
    skin_image_t img, back;
    const int w = 64, h = 45;
    const char *names[4] = {"R", "G", "B", "variance"};
    SKIN_CHECK(skin_image_create(&ctx, &img, w, h, 4, names) == SKIN_OK);
    uint64_t rng = 12345;
    size_t n = (size_t)w * h * 4;
    for (size_t i = 0; i < n; ++i) {
        double u = (double)(next_random(&rng) >> 11) * 0x1.0p-53;
        double magnitude = pow(10.0, -3.0 + 7.0 * u); /* 1e-3 .. 1e4: normal halves */
        img.pixels[i] = (float)((i % 3 == 0 ? -1.0 : 1.0) * magnitude);
    }
    img.pixels[1] = 1.0e5f; /* beyond 65504: becomes infinity, as documented */
    skin_image_exr_options_t options = {SKIN_IMAGE_EXR_HALF, SKIN_IMAGE_EXR_PIZ};
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, &options) == SKIN_OK);
    int read = SKIN_CHECK(skin_image_read(&ctx, path, 0, &back) == SKIN_OK);
    SKIN_CHECK(back.channels == 4 && back.width == w && back.height == h);

    int map[4];
    for (int c = 0; c < 4; ++c)
        map[c] = skin_image_find_channel(&back, names[c]);
    int all_found = map[0] >= 0 && map[1] >= 0 && map[2] >= 0 && map[3] >= 0;
    SKIN_CHECK(all_found);
    double worst = 0.0;
    size_t not_half = 0;
    for (size_t p = 0; read && all_found && p < (size_t)w * h; ++p) {
        for (int c = 0; c < 4; ++c) {
            if (p == 0 && c == 1)
                continue;
            float v = img.pixels[p * 4 + (size_t)c], got = back.pixels[p * 4 + (size_t)map[c]];
            worst = fmax(worst, fabs((double)got - (double)v) / fabs((double)v));
            not_half += (float_bits(got) & 0x1FFFu) != 0; /* a half has 10 mantissa bits of 23 */
        }
    }
    SKIN_CHECK(worst <= 0x1.0p-11); /* round to nearest: at most half an ulp of 2^-10 */
    SKIN_CHECK(worst > 0.0);        /* it really was rounded */
    SKIN_CHECK(not_half == 0);
    SKIN_CHECK(read && all_found && isinf(back.pixels[map[1]]));
    SKIN_NOTE("half EXR (PIZ): worst relative error %.3g (bound 2^-11 = %.3g)", worst, 0x1.0p-11);

    /* Half files are smaller than float ones of the same image. */
    char float_path[1200];
    test_dir_file(dir, "beauty_float.exr", float_path, sizeof float_path);
    options.pixel = SKIN_IMAGE_EXR_FLOAT;
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, float_path, &options) == SKIN_OK);
    SKIN_CHECK(file_size(path) > 0 && file_size(path) < file_size(float_path));
    skin_image_destroy(&back);
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- PNG */

static void test_png_roundtrip(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    skin_context_t ctx = {0};
    char path[1200];
    test_dir_file(dir, "ramp.png", path, sizeof path);
    skin_image_t img, back, raw;
    const int w = 300, h = 2;
    SKIN_CHECK(skin_image_create(&ctx, &img, w, h, 3, NULL) == SKIN_OK);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float t = (float)x / (float)(w - 1); /* linear ramp, 0 .. 1 */
            float *v = skin_image_pixel(&img, x, y);
            v[0] = t;
            v[1] = t * t;
            v[2] = y == 0 ? 1.0f - t : 1.4f * t - 0.2f; /* row 1 leaves [0, 1] at both ends */
        }
    }
    SKIN_CHECK(skin_image_write_png(&ctx, &img, path, 0.0f) == SKIN_OK);
    int read = SKIN_CHECK(skin_image_read(&ctx, path, 0, &back) == SKIN_OK);
    int read_raw = SKIN_CHECK(skin_image_read(&ctx, path, SKIN_IMAGE_READ_LINEAR, &raw) == SKIN_OK);
    SKIN_CHECK(back.width == w && back.height == h && back.channels == 3);
    SKIN_CHECK(skin_image_find_channel(&back, "R") == 0 && skin_image_find_channel(&back, "B") == 2);
    SKIN_CHECK(back.attribute_count == 0);

    double worst = 0.0, worst_code = 0.0;
    size_t n = (size_t)w * h * 3;
    for (size_t i = 0; read && read_raw && i < n; ++i) {
        float expected = fminf(fmaxf(img.pixels[i], 0.0f), 1.0f);
        float expected_srgb = skin_linear_to_srgb(expected);
        /* Decoded to linear, then re-encoded: within one 8-bit step of the source. */
        worst = fmax(worst, fabs((double)skin_linear_to_srgb(back.pixels[i]) - (double)expected_srgb));
        /* Read as linear: exactly the rounded 8-bit code. */
        worst_code = fmax(worst_code, fabs((double)raw.pixels[i] - floor(expected_srgb * 255.0 + 0.5) / 255.0));
    }
    SKIN_CHECK(worst <= 1.0 / 255.0);
    SKIN_CHECK(worst_code <= 1e-6);
    SKIN_CHECK(read && back.pixels[0] == 0.0f && back.pixels[(size_t)(w - 1) * 3] == 1.0f);
    SKIN_NOTE("PNG round trip: worst sRGB error %.3g of 1/255 = %.3g; stored codes exact to %.2g", worst,
              1.0 / 255.0, worst_code);
    skin_image_destroy(&back);
    skin_image_destroy(&raw);

    /* Exposure: +1 stop doubles; NaN becomes black; one channel is written as grey. */
    skin_image_t grey;
    SKIN_CHECK(skin_image_create(&ctx, &grey, 3, 1, 1, NULL) == SKIN_OK);
    grey.pixels[0] = 0.2f;
    grey.pixels[1] = NAN;
    grey.pixels[2] = 0.05f;
    SKIN_CHECK(skin_image_write_png(&ctx, &grey, path, 1.0f) == SKIN_OK);
    SKIN_CHECK(skin_image_read(&ctx, path, 0, &back) == SKIN_OK);
    SKIN_CHECK(back.channels == 3 && back.width == 3);
    if (back.pixels && back.channels == 3) {
        SKIN_CHECK_NEAR(skin_linear_to_srgb(back.pixels[0]), skin_linear_to_srgb(0.4f), 0.5 / 255.0 + 1e-6);
        SKIN_CHECK(back.pixels[1] == back.pixels[0] && back.pixels[2] == back.pixels[0]);
        SKIN_CHECK(back.pixels[3] == 0.0f && back.pixels[4] == 0.0f && back.pixels[5] == 0.0f);
        SKIN_CHECK_NEAR(skin_linear_to_srgb(back.pixels[6]), skin_linear_to_srgb(0.1f), 0.5 / 255.0 + 1e-6);
    }
    SKIN_CHECK(skin_image_write_png(&ctx, &grey, path, NAN) == SKIN_ERR_BAD_VALUE);
    skin_image_destroy(&back);
    skin_image_destroy(&grey);
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- the real albedo */

static void test_albedo_jpeg(void)
{
    char path[1200];
    if (!skin_test_head_file(path, sizeof path, "albedo.jpg")[0]) {
        SKIN_SKIP("the bundled albedo (scenes/head/albedo.jpg) not found under $SKIN_SOURCE_DIR or $SKIN_SHARED_DIR");
        return;
    }
    skin_context_t ctx = {0};
    skin_image_t img, raw;
    int read = SKIN_CHECK(skin_image_read(&ctx, path, 0, &img) == SKIN_OK);
    int read_raw = SKIN_CHECK(skin_image_read(&ctx, path, SKIN_IMAGE_READ_LINEAR, &raw) == SKIN_OK);
    SKIN_CHECK(img.width == 1024 && img.height == 1024 && img.channels == 3);
    SKIN_CHECK(skin_image_count_nonfinite(&img, NULL) == 0);
    if (read && read_raw && img.channels == 3 && raw.channels == 3) {
        size_t n = (size_t)img.width * img.height * 3, outside = 0;
        double worst = 0.0, mean = 0.0, mean_raw = 0.0;
        for (size_t i = 0; i < n; ++i) {
            outside += !(img.pixels[i] >= 0.0f && img.pixels[i] <= 1.0f);
            worst = fmax(worst, fabs((double)img.pixels[i] - (double)skin_srgb_to_linear(raw.pixels[i])));
            mean += img.pixels[i];
            mean_raw += raw.pixels[i];
        }
        mean /= (double)n;
        mean_raw /= (double)n;
        SKIN_CHECK(outside == 0);
        SKIN_CHECK(worst == 0.0); /* the default read is exactly the decoded codes */
        SKIN_CHECK(mean < mean_raw && mean > 0.01);
        SKIN_NOTE("albedo.jpg: %dx%dx%d, mean linear %.4f, mean sRGB %.4f", img.width, img.height, img.channels, mean,
                  mean_raw);
    }
    skin_image_destroy(&img);
    skin_image_destroy(&raw);
}

/* ---------------------------------------------------------------- bad input */

static void test_missing_file(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    skin_context_t ctx = {0};
    char path[1200];
    test_dir_file(dir, "does-not-exist.exr", path, sizeof path);
    skin_image_t img;
    SKIN_CHECK(skin_image_read(&ctx, path, 0, &img) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(starts_with(ctx.message, path) && strstr(ctx.message, ": no such file") != NULL);
    SKIN_CHECK(image_is_zeroed(&img));
    test_dir_file(dir, "no-such-dir/albedo.png", path, sizeof path);
    SKIN_CHECK(skin_image_read(&ctx, path, 0, &img) == SKIN_ERR_NOT_FOUND && starts_with(ctx.message, path));
    SKIN_CHECK(skin_image_read_exr_attributes(&ctx, path, &img) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(skin_image_read(&ctx, dir->path, 0, &img) == SKIN_ERR_BAD_INPUT && starts_with(ctx.message, dir->path));
    SKIN_CHECK(skin_image_read(&ctx, path, 0x80u, &img) == SKIN_ERR_BAD_VALUE);
}

static void check_bad_input(const char *path, const char *must_contain)
{
    skin_context_t ctx = {0};
    skin_image_t img;
    skin_result_t rc = skin_image_read(&ctx, path, 0, &img);
    SKIN_CHECK(rc == SKIN_ERR_BAD_INPUT);
    SKIN_CHECK(starts_with(ctx.message, path));
    SKIN_CHECK(!must_contain || strstr(ctx.message, must_contain) != NULL);
    SKIN_CHECK(image_is_zeroed(&img));
    if (rc != SKIN_ERR_BAD_INPUT || (must_contain && !strstr(ctx.message, must_contain)))
        SKIN_NOTE("%s: got %s, \"%s\"", path, skin_result_string(rc), ctx.message);
    skin_image_destroy(&img);
}

static void test_garbage_files(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    unsigned char noise[4096];
    uint64_t rng = 777;
    for (size_t i = 0; i < sizeof noise; ++i)
        noise[i] = (unsigned char)(next_random(&rng) >> 56);
    const char *names[4] = {"garbage.exr", "garbage.png", "garbage.jpg", "garbage.hdr"};
    for (int k = 0; k < 4; ++k) {
        char path[1200];
        test_dir_file(dir, names[k], path, sizeof path);
        SKIN_CHECK(write_bytes(path, noise, sizeof noise));
        check_bad_input(path, NULL);
    }

    /* An empty file. */
    char path[1200];
    test_dir_file(dir, "empty.exr", path, sizeof path);
    SKIN_CHECK(write_bytes(path, "", 0));
    check_bad_input(path, NULL);

    /* A header claiming 40000 x 40000 RGB: refused before any allocation. */
    test_dir_file(dir, "huge.hdr", path, sizeof path);
    const char huge[] = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 40000 +X 40000\n";
    SKIN_CHECK(write_bytes(path, huge, sizeof huge - 1));
    check_bad_input(path, "out of range");

    /* Real files cut short. */
    skin_context_t ctx = {0};
    skin_image_t img;
    SKIN_CHECK(skin_image_create(&ctx, &img, 200, 120, 3, NULL) == SKIN_OK);
    for (size_t i = 0; i < (size_t)200 * 120 * 3; ++i)
        img.pixels[i] = (float)(next_random(&rng) >> 40) * 0x1.0p-24f;
    const char *cut[2] = {"cut.exr", "cut.png"};
    for (int k = 0; k < 2; ++k) {
        test_dir_file(dir, cut[k], path, sizeof path);
        SKIN_CHECK(skin_image_write(&ctx, &img, path) == SKIN_OK);
        long size = file_size(path);
        SKIN_CHECK(size > 1000 && truncate(path, size / 2) == 0);
        check_bad_input(path, NULL);
    }
    skin_image_destroy(&img);
}

/* ---------------------------------------------------------------- atomic writes */

static void test_failed_writes_leave_nothing(void)
{
    test_dir_t here;
    const test_dir_t *dir = test_dir_make(&here);
    skin_context_t ctx = {0};
    skin_image_t img;
    SKIN_CHECK(skin_image_create(&ctx, &img, 8, 8, 3, NULL) == SKIN_OK);
    char missing_dir[1200], path[1300];
    test_dir_file(dir, "no-such-dir", missing_dir, sizeof missing_dir);
    snprintf(path, sizeof path, "%s/out.exr", missing_dir);
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(starts_with(ctx.message, path));
    snprintf(path, sizeof path, "%s/out.png", missing_dir);
    SKIN_CHECK(skin_image_write_png(&ctx, &img, path, 0.0f) == SKIN_ERR_NOT_FOUND);
    SKIN_CHECK(starts_with(ctx.message, path));
    SKIN_CHECK(!file_exists(path) && !file_exists(missing_dir));

    /* Refused before any byte is written: reserved attribute names, duplicate channels. */
    test_dir_file(dir, "refused.exr", path, sizeof path);
    SKIN_CHECK(skin_image_set_string(&ctx, &img, "version", "0.1.0") == SKIN_OK);
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(starts_with(ctx.message, path) && strstr(ctx.message, "'version' is reserved") != NULL);
    skin_image_destroy(&img);
    SKIN_CHECK(skin_image_create(&ctx, &img, 8, 8, 3, NULL) == SKIN_OK);
    memcpy(img.channel_names[2], "G", 2); /* bypassing the setters */
    SKIN_CHECK(skin_image_write_exr(&ctx, &img, path, NULL) == SKIN_ERR_BAD_VALUE);
    SKIN_CHECK(strstr(ctx.message, "'G' appears twice") != NULL);
    SKIN_CHECK(!file_exists(path));
    test_dir_file(dir, "refused.tiff", path, sizeof path);
    SKIN_CHECK(skin_image_write(&ctx, &img, path) == SKIN_ERR_USAGE && !file_exists(path));
    skin_image_t empty = {0};
    test_dir_file(dir, "empty_out.png", path, sizeof path);
    SKIN_CHECK(skin_image_write_png(&ctx, &empty, path, 0.0f) == SKIN_ERR_BAD_VALUE && !file_exists(path));
    skin_image_destroy(&img);

    /* After all the writes of this run, successful or not, no temporary is left. */
    SKIN_CHECK(count_temporaries(dir) == 0);
}

int main(void)
{
    SKIN_RUN(test_srgb_curve);
    SKIN_RUN(test_container);
    SKIN_RUN(test_exr_float_roundtrip);
    SKIN_RUN(test_exr_half_roundtrip);
    SKIN_RUN(test_png_roundtrip);
    SKIN_RUN(test_albedo_jpeg);
    SKIN_RUN(test_missing_file);
    SKIN_RUN(test_garbage_files);
    SKIN_RUN(test_failed_writes_leave_nothing);
    test_dir_t dir;
    test_dir_remove(test_dir_make(&dir));
    return skin_test_finish();
}
