/*
 * test_lut.c — the lookup table's build and files (lut.h, SPEC §7, §9).
 *
 *   - white Monte Carlo entries against direct skin_slab_run (slab.c, an independent
 *     walker: delta tracking through the transport core, absorption in the weights)
 *     at random entries of small tables, |diff| <= 4 sqrt(se_lut² + se_slab²);
 *   - limits that cannot lie: channel order at Cm = Ch = 0 and at full melanin,
 *     monotonic decrease with Cm, βm and Ch, values within (0, 1), stderr > 0;
 *   - bit-identical tables for 1 and 2 threads; interrupt leaves no table;
 *   - file round trip bit-exact; every corruption (truncations, each header byte
 *     flipped, payload flips, wrong magic or version, absurd bins, NaN or negative
 *     values with valid checksums) rejected with a message naming the file;
 *   - parameter validation names the option.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "harness.h"
#include "skin/bio.h"
#include "skin/lut.h"
#include "skin/rng.h"
#include "skin/slab.h"

static skin_lut_build_params_t small_params(int nm, int nb, int nh, uint64_t paths)
{
    skin_lut_build_params_t p = skin_lut_build_params_default();
    p.axis[SKIN_LUT_MELANIN].bins = nm;
    p.axis[SKIN_LUT_BLEND].bins = nb;
    p.axis[SKIN_LUT_HEMOGLOBIN].bins = nh;
    p.settings.paths = paths;
    p.settings.seed = 11;
    p.threads = 2;
    return p;
}

static const char *tmp_path(char *buf, size_t n, const char *name)
{
    const char *dir = getenv("SKIN_TEST_TMP");
    snprintf(buf, n, "%s/%s", dir && *dir ? dir : "/tmp", name);
    return buf;
}

/* ---------------------------------------------------------------- against the slab */

/* Compare `count` random entries of `lut` with skin_slab_run at `slab_paths`. */
static void compare_with_slab(const skin_lut_t *lut, int count, uint64_t slab_paths, uint64_t seed)
{
    skin_context_t ctx = {0};
    skin_rng_t rng = skin_rng_make(seed, 0, 0);
    double worst = 0.0;
    for (int n = 0; n < count; ++n) {
        int k[3];
        for (int a = 0; a < 3; ++a)
            k[a] = (int)(skin_rng_uniform_double(&rng) * lut->axis[a].bins);
        skin_bio_params_t bp = skin_bio_params_default();
        bp.melanin = skin_lut_axis_value(&lut->axis[SKIN_LUT_MELANIN], k[0]);
        bp.blend = skin_lut_axis_value(&lut->axis[SKIN_LUT_BLEND], k[1]);
        bp.hemoglobin = skin_lut_axis_value(&lut->axis[SKIN_LUT_HEMOGLOBIN], k[2]);
        bp.oxygenation = lut->settings.oxygenation;
        bp.g = lut->settings.g;
        skin_bio_optics_t o;
        SKIN_CHECK(skin_bio_compute(&ctx, &bp, &o) == SKIN_OK);
        skin_slab_params_t sp = skin_slab_params_default();
        sp.thickness_mm = lut->settings.thickness_mm;
        sp.ior = lut->settings.ior;
        sp.roughness = lut->settings.roughness;
        sp.distribution = lut->settings.distribution;
        sp.g = lut->settings.g;
        for (int c = 0; c < 3; ++c) {
            sp.mu_a_epidermis[c] = o.mu_a_epidermis[c];
            sp.mu_s_epidermis[c] = o.mu_s_epidermis[c];
            sp.mu_a_dermis[c] = o.mu_a_dermis[c];
            sp.mu_s_dermis[c] = o.mu_s_dermis[c];
        }
        sp.paths = slab_paths;
        sp.seed = seed + (uint64_t)n;
        sp.threads = 2;
        sp.estimator = SKIN_SLAB_PER_CHANNEL;
        skin_slab_result_t res;
        SKIN_CHECK(skin_slab_run(&ctx, &sp, &res) == SKIN_OK);
        size_t at = skin_lut_index(lut, k[0], k[1], k[2]);
        for (int c = 0; c < 3; ++c) {
            double v = lut->rd[at + (size_t)c], se = lut->rd_stderr[at + (size_t)c];
            double sigma = sqrt(se * se + res.rd_stderr[c] * res.rd_stderr[c]);
            SKIN_CHECK(se > 0.0);
            if (!SKIN_CHECK_NEAR(v, res.rd[c], 4.0 * sigma))
                SKIN_NOTE("entry (%d, %d, %d) channel %d: lut %.5f ± %.5f, slab %.5f ± %.5f", k[0], k[1], k[2], c, v,
                          se, res.rd[c], res.rd_stderr[c]);
            worst = fmax(worst, fabs(v - res.rd[c]) / sigma);
        }
    }
    SKIN_NOTE("%d entries x 3 channels against skin_slab_run: largest |diff| %.2f sigma", count, worst);
}

static void test_against_slab(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = small_params(6, 3, 6, 1u << 16);
    skin_lut_t lut;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &lut) == SKIN_OK);
    SKIN_CHECK(lut.entry_count == 108);
    if (lut.rd)
        compare_with_slab(&lut, 24, 1u << 14, 101);
    skin_lut_destroy(&lut);
}

/* Other settings: forward scattering (HG sampling and the azimuth rotation), GGX, a
 * thinner epidermis, sqrt spacing, partial ranges. */
static void test_against_slab_settings(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = small_params(4, 2, 4, 1u << 15);
    p.settings.g = 0.7;
    p.settings.distribution = 1; /* GGX */
    p.settings.roughness = 0.2;
    p.settings.thickness_mm = 0.06;
    p.settings.oxygenation = 0.5;
    for (int a = 0; a < 3; ++a)
        p.axis[a].spacing = SKIN_LUT_SPACING_SQRT;
    p.axis[SKIN_LUT_MELANIN].lo = 0.01;
    p.axis[SKIN_LUT_MELANIN].hi = 0.5;
    p.axis[SKIN_LUT_HEMOGLOBIN].hi = 0.3;
    skin_lut_t lut;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &lut) == SKIN_OK);
    if (lut.rd)
        compare_with_slab(&lut, 6, 1u << 13, 202);
    skin_lut_destroy(&lut);
}

/* ---------------------------------------------------------------- limits */

static void test_limits(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = small_params(6, 3, 6, 1u << 15);
    skin_lut_t lut;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &lut) == SKIN_OK);
    if (!lut.rd)
        return;
    int nm = lut.axis[0].bins, nb = lut.axis[1].bins, nh = lut.axis[2].bins;
    /* Absorption rises from red to blue, so does reflectance fall: without pigments
     * (μa_other) and, far more, under full melanin. */
    const float *clear = lut.rd + skin_lut_index(&lut, 0, 0, 0);
    const float *dark = lut.rd + skin_lut_index(&lut, nm - 1, nb - 1, 0);
    SKIN_CHECK(clear[0] > clear[1] && clear[1] > clear[2]);
    SKIN_CHECK(dark[0] > dark[1] && dark[1] > dark[2]);
    SKIN_CHECK(dark[0] < 0.5 * clear[0] && dark[2] < 0.05 * clear[2]);
    /* Every pigment absorbs more than the baseline tissue at every channel: Rd falls
     * along each axis. The entries share their walks, so it falls walk by walk — exactly,
     * up to float rounding. */
    int order_ok = 1, range_ok = 1;
    for (int im = 0; im < nm; ++im)
        for (int ib = 0; ib < nb; ++ib)
            for (int ih = 0; ih < nh; ++ih) {
                const float *v = lut.rd + skin_lut_index(&lut, im, ib, ih);
                const float *e = lut.rd_stderr + skin_lut_index(&lut, im, ib, ih);
                for (int c = 0; c < 3; ++c) {
                    range_ok &= v[c] > 0.0f && v[c] < 0.97f && e[c] > 0.0f && e[c] < 0.01f;
                    if (im + 1 < nm)
                        order_ok &= lut.rd[skin_lut_index(&lut, im + 1, ib, ih) + (size_t)c] <= v[c] * (1.0f + 1e-6f);
                    if (ih + 1 < nh)
                        order_ok &= lut.rd[skin_lut_index(&lut, im, ib, ih + 1) + (size_t)c] <= v[c] * (1.0f + 1e-6f);
                    if (ib + 1 < nb && im > 0) /* eumelanin absorbs more than pheomelanin */
                        order_ok &= lut.rd[skin_lut_index(&lut, im, ib + 1, ih) + (size_t)c] <= v[c] * (1.0f + 1e-6f);
                }
            }
    SKIN_CHECK(order_ok);
    SKIN_CHECK(range_ok);
    /* Blend has no effect without melanin: the rows of Cm = 0 are identical. */
    SKIN_CHECK(memcmp(lut.rd + skin_lut_index(&lut, 0, 0, 0), lut.rd + skin_lut_index(&lut, 0, nb - 1, 0),
                      sizeof(float) * 3 * (size_t)nh) == 0);
    SKIN_NOTE("Cm = Ch = 0: Rd %.4f %.4f %.4f; Cm = 1, eumelanin: %.4f %.4f %.4f", clear[0], clear[1], clear[2],
              dark[0], dark[1], dark[2]);
    skin_lut_destroy(&lut);
}

static void test_threads_and_interrupt(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = small_params(3, 2, 3, 5000);
    skin_lut_t one, two;
    p.threads = 1;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &one) == SKIN_OK);
    p.threads = 2;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &two) == SKIN_OK);
    size_t bytes = sizeof(float) * 3 * one.entry_count;
    SKIN_CHECK(one.rd && two.rd && one.entry_count == two.entry_count && memcmp(one.rd, two.rd, bytes) == 0 &&
               memcmp(one.rd_stderr, two.rd_stderr, bytes) == 0);
    skin_lut_destroy(&one);
    skin_lut_destroy(&two);

    volatile sig_atomic_t stop = 1;
    ctx.interrupted = &stop;
    skin_lut_t none;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &none) == SKIN_ERR_INTERRUPTED);
    SKIN_CHECK(none.rd == NULL && none.rd_stderr == NULL && none.entry_count == 0);
    skin_lut_destroy(&none);
    skin_lut_destroy(NULL);
}

static void test_validation(void)
{
    skin_context_t ctx = {0};
    struct {
        const char *option;
        skin_lut_build_params_t p;
    } cases[10];
    int n = 0;
    for (int i = 0; i < 10; ++i)
        cases[i].p = skin_lut_build_params_default();
    cases[n].option = "--melanin-bins";
    cases[n++].p.axis[0].bins = 1;
    cases[n].option = "--hemoglobin-bins";
    cases[n++].p.axis[2].bins = SKIN_LUT_MAX_BINS + 1;
    cases[n].option = "--blend-range";
    cases[n].p.axis[1].lo = 0.6;
    cases[n++].p.axis[1].hi = 0.2;
    cases[n].option = "--melanin-bins/--blend-bins/--hemoglobin-bins";
    cases[n].p.axis[0].bins = cases[n].p.axis[1].bins = cases[n].p.axis[2].bins = 4096;
    ++n;
    cases[n].option = "--ior";
    cases[n++].p.settings.ior = 0.5;
    cases[n].option = "--g";
    cases[n++].p.settings.g = 1.0;
    cases[n].option = "--thickness-mm";
    cases[n++].p.settings.thickness_mm = NAN;
    cases[n].option = "--oxygenation";
    cases[n++].p.settings.oxygenation = 1.5;
    cases[n].option = "--paths";
    cases[n++].p.settings.paths = 1;
    cases[n].option = "--roughness";
    cases[n++].p.settings.roughness = -0.1;
    for (int i = 0; i < n; ++i) {
        ctx.message[0] = '\0';
        SKIN_CHECK(skin_lut_build_validate(&ctx, &cases[i].p) == SKIN_ERR_BAD_VALUE);
        SKIN_CHECK(strncmp(ctx.message, cases[i].option, strlen(cases[i].option)) == 0);
    }
    skin_lut_build_params_t ok = skin_lut_build_params_default();
    SKIN_CHECK(skin_lut_build_validate(&ctx, &ok) == SKIN_OK);
    SKIN_CHECK(ok.axis[0].bins * ok.axis[1].bins * ok.axis[2].bins == 85293 && ok.settings.paths == (1u << 18));
    SKIN_CHECK(ok.axis[0].spacing == SKIN_LUT_SPACING_SQRT && ok.axis[1].spacing == SKIN_LUT_SPACING_LINEAR &&
               ok.axis[2].spacing == SKIN_LUT_SPACING_SQRT);
}

/* ---------------------------------------------------------------- files */

/* CRC-32 (IEEE, reflected), bit by bit: independent of lut_file.c's table version. */
static uint32_t crc32_bitwise(const unsigned char *p, size_t n)
{
    uint32_t crc = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int k = 0; k < 8; ++k)
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static void put_u32le(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; ++i)
        p[i] = (unsigned char)(v >> (8 * i));
}

/* Recompute both checksums of a file image (so a test reaches the field checks). */
static void fix_checksums(unsigned char *b, size_t size)
{
    put_u32le(b + 200, crc32_bitwise(b + 208, size - 208));
    put_u32le(b + 204, crc32_bitwise(b, 204));
}

static unsigned char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc(n > 0 ? (size_t)n : 1u);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *size = (size_t)n;
    return b;
}

/* Parse must fail with a message that starts with the name. */
static int rejects(const void *bytes, size_t size, const char *expect)
{
    skin_context_t ctx = {0};
    skin_lut_t lut;
    skin_result_t r = skin_lut_parse(&ctx, "damaged.lut", bytes, size, &lut);
    int ok = r == SKIN_ERR_BAD_INPUT && strncmp(ctx.message, "damaged.lut: ", 13) == 0 && lut.rd == NULL &&
             (!expect || strstr(ctx.message, expect));
    if (!ok)
        SKIN_NOTE("parse of %zu bytes: result %d, message '%s' (expected '%s')", size, (int)r, ctx.message,
                  expect ? expect : "any");
    skin_lut_destroy(&lut);
    return ok;
}

static void test_file_round_trip_and_corruption(void)
{
    skin_context_t ctx = {0};
    skin_lut_build_params_t p = small_params(4, 3, 5, 4000);
    p.axis[SKIN_LUT_HEMOGLOBIN].spacing = SKIN_LUT_SPACING_SQRT;
    p.axis[SKIN_LUT_HEMOGLOBIN].hi = 0.4;
    skin_lut_t lut, back;
    SKIN_CHECK(skin_lut_build(&ctx, &p, &lut) == SKIN_OK);
    char path[512], path2[512];
    tmp_path(path, sizeof path, "test_lut_a.lut");
    tmp_path(path2, sizeof path2, "test_lut_b.lut");
    SKIN_CHECK(skin_lut_write(&ctx, path, &lut) == SKIN_OK);
    SKIN_CHECK(skin_lut_file_sniff(path));
    SKIN_CHECK(skin_lut_read(&ctx, path, &back) == SKIN_OK);
    size_t bytes = sizeof(float) * 3 * lut.entry_count;
    SKIN_CHECK(back.rd && back.entry_count == lut.entry_count && memcmp(back.rd, lut.rd, bytes) == 0 &&
               memcmp(back.rd_stderr, lut.rd_stderr, bytes) == 0);
    SKIN_CHECK(memcmp(back.axis, lut.axis, sizeof lut.axis) == 0);
    SKIN_CHECK(back.settings.thickness_mm == lut.settings.thickness_mm && back.settings.ior == lut.settings.ior &&
               back.settings.roughness == lut.settings.roughness && back.settings.g == lut.settings.g &&
               back.settings.oxygenation == lut.settings.oxygenation && back.settings.paths == lut.settings.paths &&
               back.settings.seed == lut.settings.seed && back.settings.seconds == lut.settings.seconds &&
               back.settings.distribution == lut.settings.distribution);
    SKIN_CHECK(strcmp(back.version, lut.version) == 0 && strcmp(back.version, SKIN_VERSION) == 0);
    /* Writing what was read gives the same bytes. */
    SKIN_CHECK(skin_lut_write(&ctx, path2, &back) == SKIN_OK);
    size_t size = 0, size2 = 0;
    unsigned char *file = slurp(path, &size), *file2 = slurp(path2, &size2);
    SKIN_CHECK(file && file2 && size == size2 && size == 208 + 24 * lut.entry_count && memcmp(file, file2, size) == 0);
    skin_lut_destroy(&back);
    remove(path2);
    if (!file || !file2) {
        free(file);
        free(file2);
        skin_lut_destroy(&lut);
        return;
    }

    /* Truncations, trailing bytes. */
    const size_t cuts[] = {0, 7, 8, 15, 16, 100, 203, 207, 208, 209, 208 + 12 * lut.entry_count, size - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; ++i)
        SKIN_CHECK(rejects(file, cuts[i], NULL));
    unsigned char *longer = malloc(size + 4);
    memcpy(longer, file, size);
    memset(longer + size, 0, 4);
    SKIN_CHECK(rejects(longer, size + 4, "trailing"));
    free(longer);
    /* Every header byte flipped, and payload bytes spread over both arrays. */
    int header_ok = 1;
    for (size_t at = 0; at < 208; ++at) {
        memcpy(file2, file, size);
        file2[at] ^= (unsigned char)(1u << (at % 8));
        header_ok &= rejects(file2, size, NULL);
    }
    SKIN_CHECK(header_ok);
    for (size_t at = 208; at < size; at += 37) {
        memcpy(file2, file, size);
        file2[at] ^= 0x10;
        SKIN_CHECK(rejects(file2, size, "checksum"));
    }
    /* Damage behind valid checksums: each field check on its own. */
    memcpy(file2, file, size);
    memcpy(file2, "SKINLUX", 8);
    SKIN_CHECK(rejects(file2, size, "magic"));
    memcpy(file2, file, size);
    put_u32le(file2 + 8, 2);
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "version 2"));
    memcpy(file2, file, size);
    put_u32le(file2 + 16, 100000); /* melanin bins */
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "nodes"));
    memcpy(file2, file, size);
    put_u32le(file2 + 16, 3); /* bins that do not match the entry count */
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "entry count"));
    memcpy(file2, file, size);
    put_u32le(file2 + 16 + 24 + 4, 7); /* blend spacing */
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "spacing"));
    double bad_hi = 1.5;
    memcpy(file2, file, size);
    memcpy(file2 + 16 + 16, &bad_hi, 8); /* melanin hi (little-endian host) */
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "range"));
    memcpy(file2, file, size);
    memset(file2 + 160, 'x', 32); /* version string without its NUL */
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "version string"));
    float nan_value = NAN, negative = -0.01f, big = 1.5f;
    memcpy(file2, file, size);
    memcpy(file2 + 208 + 4 * 7, &nan_value, 4);
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "rd value"));
    memcpy(file2, file, size);
    memcpy(file2 + 208 + 4 * (3 * lut.entry_count + 5), &negative, 4);
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "stderr value"));
    memcpy(file2, file, size);
    memcpy(file2 + 208, &big, 4);
    fix_checksums(file2, size);
    SKIN_CHECK(rejects(file2, size, "rd value"));
    /* Random garbage never crashes; a valid image still parses after all this. */
    skin_rng_t rng = skin_rng_make(5, 5, 5);
    for (int t = 0; t < 200; ++t) {
        size_t n = (size_t)(skin_rng_uniform_double(&rng) * (double)size);
        for (size_t i = 0; i < n; ++i)
            file2[i] = (unsigned char)skin_rng_next_u32(&rng);
        if (n >= 8)
            memcpy(file2, "SKINLUT", 8);
        SKIN_CHECK(rejects(file2, n, NULL));
    }
    skin_lut_t again;
    SKIN_CHECK(skin_lut_parse(&ctx, "ok.lut", file, size, &again) == SKIN_OK && again.entry_count == lut.entry_count);
    skin_lut_destroy(&again);

    /* Files that are not there or not files. */
    ctx.message[0] = '\0';
    SKIN_CHECK(skin_lut_read(&ctx, "/nonexistent/none.lut", &again) == SKIN_ERR_NOT_FOUND &&
               strstr(ctx.message, "/nonexistent/none.lut"));
    const char *dir = getenv("SKIN_TEST_TMP");
    dir = dir && *dir ? dir : "/tmp";
    SKIN_CHECK(skin_lut_read(&ctx, dir, &again) == SKIN_ERR_BAD_INPUT && strstr(ctx.message, dir));
    SKIN_CHECK(skin_lut_write(&ctx, "/nonexistent/dir/x.lut", &lut) != SKIN_OK);
    free(file);
    free(file2);
    remove(path);
    skin_lut_destroy(&lut);
}

int main(void)
{
    SKIN_RUN(test_validation);
    SKIN_RUN(test_file_round_trip_and_corruption);
    SKIN_RUN(test_threads_and_interrupt);
    SKIN_RUN(test_limits);
    SKIN_RUN(test_against_slab);
    SKIN_RUN(test_against_slab_settings);
    return skin_test_finish();
}
