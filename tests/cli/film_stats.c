/*
 * film_stats.c — a test helper for the command-line tests (the scripts of tests/cli): pooled means of
 * render files, read back through skin_film_read (the variance AOV is the variance of each
 * pixel's mean, film.h), so that a script can compare two renders within their noise.
 *
 *   film_stats info FILE.exr [--mask depth]
 *       prints one line "spp N samples MIN..MAX pixels P mean R G B err R G B variance V": the file's
 *       spp attribute, the per-pixel sample counts, per channel the mean of the beauty over
 *       the pixels with its standard error sqrt(Σ variance) / P, and the mean over pixels
 *       and channels of the variance AOV (what an RMSE against an independent render of the
 *       same noise should square to, halved)
 *   film_stats agree A.exr B.exr [--sigmas K] [--bias REL] [--power REL] [--mask depth]
 *       per channel, the pooled means a ± ea and b ± eb (B is the expected value) and
 *       σ = sqrt(ea² + eb²); exit 0 when every channel has |a - b| <= K σ + REL |b| (K
 *       default 4, REL default 0) and, with --power, σ <= REL |b| (the check can see a bias
 *       of 4 REL); 1 when not. The two files must hold the same crop of the same frame and
 *       come from independent renders (different seeds or modes).
 *
 * --mask depth: only pixels whose depth AOV is positive in A (the camera ray hit something),
 * so that sky pixels (no variance, the same in both) do not dilute the relative figures.
 * Exit 2 for bad usage or a file skin_film_read refuses (its message on stderr).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin/film.h"

typedef struct pooled {
    double mean[3], err[3];
    double mean_variance; /* mean over the pixels and channels of the variance of a pixel's mean */
    long pixels;
    uint32_t min_samples, max_samples;
} pooled_t;

/* Pooled beauty of `film` over the pixels where `mask` (NULL: every pixel) has positive depth. */
static pooled_t pool(const skin_film_t *film, const skin_film_t *mask)
{
    pooled_t p;
    memset(&p, 0, sizeof p);
    double sum[3] = {0, 0, 0}, var[3] = {0, 0, 0};
    p.min_samples = UINT32_MAX;
    for (int y = film->crop.y0; y < film->crop.y1; ++y)
        for (int x = film->crop.x0; x < film->crop.x1; ++x) {
            skin_film_estimate_t e;
            if (mask) {
                skin_film_estimate(mask, x, y, &e);
                if (!(e.depth > 0.0))
                    continue;
            }
            skin_film_estimate(film, x, y, &e);
            for (int c = 0; c < 3; ++c)
                sum[c] += e.beauty[c], var[c] += e.variance[c];
            p.min_samples = e.samples < p.min_samples ? e.samples : p.min_samples;
            p.max_samples = e.samples > p.max_samples ? e.samples : p.max_samples;
            p.pixels++;
        }
    for (int c = 0; c < 3 && p.pixels > 0; ++c) {
        p.mean[c] = sum[c] / (double)p.pixels;
        p.err[c] = sqrt(var[c]) / (double)p.pixels;
        p.mean_variance += var[c] / (3.0 * (double)p.pixels);
    }
    if (p.pixels == 0)
        p.min_samples = 0;
    return p;
}

static skin_film_t *load(const char *path, skin_film_meta_t *meta)
{
    skin_context_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.quiet = 1;
    skin_film_t *film = NULL;
    if (skin_film_read(&ctx, path, &film, meta) != SKIN_OK)
        fprintf(stderr, "film_stats: %s\n", ctx.message);
    return film;
}

static int usage(void)
{
    fprintf(stderr, "usage: film_stats info FILE.exr [--mask depth]\n"
                    "       film_stats agree A.exr B.exr [--sigmas K] [--bias REL] [--power REL] [--mask depth]\n");
    return 2;
}

static int info(const char *path, int masked)
{
    skin_film_meta_t meta;
    skin_film_t *film = load(path, &meta);
    if (!film)
        return 2;
    pooled_t p = pool(film, masked ? film : NULL);
    printf("spp %d samples %u..%u pixels %ld mean %.9g %.9g %.9g err %.9g %.9g %.9g variance %.9g\n", meta.spp,
           p.min_samples, p.max_samples, p.pixels, p.mean[0], p.mean[1], p.mean[2], p.err[0], p.err[1], p.err[2],
           p.mean_variance);
    skin_film_destroy(&film);
    return 0;
}

static int agree(const char *path_a, const char *path_b, double sigmas, double bias, double power, int masked)
{
    skin_film_t *a = load(path_a, NULL), *b = load(path_b, NULL);
    int rc = 2;
    if (a && b && (a->full_width != b->full_width || a->full_height != b->full_height ||
                   memcmp(&a->crop, &b->crop, sizeof a->crop) != 0))
        fprintf(stderr, "film_stats: %s and %s hold different frames or crops\n", path_a, path_b);
    else if (a && b) {
        pooled_t pa = pool(a, masked ? a : NULL), pb = pool(b, masked ? a : NULL);
        rc = pa.pixels > 0 ? 0 : 1;
        for (int c = 0; c < 3; ++c) {
            double sigma = sqrt(pa.err[c] * pa.err[c] + pb.err[c] * pb.err[c]);
            double diff = pa.mean[c] - pb.mean[c], rel = pb.mean[c] != 0.0 ? sigma / fabs(pb.mean[c]) : INFINITY;
            int ok = fabs(diff) <= sigmas * sigma + bias * fabs(pb.mean[c]); /* NaN fails */
            int powered = power <= 0.0 || sigma <= power * fabs(pb.mean[c]);
            printf("channel %d: %.6g ± %.3g vs %.6g ± %.3g over %ld pixels, difference %+.2f sigma (sigma %.3f %% of "
                   "the mean)%s%s\n",
                   c, pa.mean[c], pa.err[c], pb.mean[c], pb.err[c], pa.pixels, sigma > 0.0 ? diff / sigma : 0.0,
                   100.0 * rel, ok ? "" : " DISAGREE", powered ? "" : " UNDERPOWERED");
            if (!ok || !powered)
                rc = 1;
        }
    }
    skin_film_destroy(&a);
    skin_film_destroy(&b);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 3)
        return usage();
    int is_info = strcmp(argv[1], "info") == 0, is_agree = strcmp(argv[1], "agree") == 0;
    int first = is_info ? 3 : 4;
    if ((!is_info && !is_agree) || argc < first)
        return usage();
    double sigmas = 4.0, bias = 0.0, power = 0.0;
    int masked = 0;
    for (int i = first; i < argc; i += 2) {
        if (i + 1 >= argc)
            return usage();
        char *end = NULL;
        double v = strtod(argv[i + 1], &end);
        if (strcmp(argv[i], "--mask") == 0 && strcmp(argv[i + 1], "depth") == 0)
            masked = 1;
        else if (!end || *end || !(v >= 0.0))
            return usage();
        else if (is_agree && strcmp(argv[i], "--sigmas") == 0)
            sigmas = v;
        else if (is_agree && strcmp(argv[i], "--bias") == 0)
            bias = v;
        else if (is_agree && strcmp(argv[i], "--power") == 0)
            power = v;
        else
            return usage();
    }
    return is_info ? info(argv[2], masked) : agree(argv[2], argv[3], sigmas, bias, power, masked);
}
