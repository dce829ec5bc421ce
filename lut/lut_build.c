/*
 * lut_build.c — building the albedo lookup table by white Monte Carlo (lut.h, SPEC §7).
 *
 * Per channel: N walks (settings.paths) through the baseline slab (lut_walk.c), in
 * chunks of LUT_BUILD_CHUNK; each chunk's exits are reweighted into every entry at once
 * (lut_reweight.c) and added to double sums, so memory stays bounded for any N. Then
 *   Rd = sum / N,  stderr = sqrt((sum2 - sum² / N) / ((N - 1) N)).
 * Optics come from bio.h at the table's oxygenation and g: μa_epidermis(Cm, βm) per
 * row, μa_dermis(Ch) per column, μs per layer (independent of the coefficients). The
 * baseline μa0 of a layer is the smallest μa over the table's nodes.
 *
 * Determinism: walk k of channel c is seeded from (seed, k, c); walks run in fixed
 * batches whose exits are concatenated in walk order; each entry's sums run over the
 * records in that order (lut_reweight.c). The table is bit-identical for any --threads.
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lut/lut_internal.h"
#include "skin/bio.h"
#include "skin/lut.h"
#include "skin/progress.h"

#define LUT_BUILD_CHUNK 65536u /* walks per reweighting pass */
#define LUT_BUILD_BATCH 1024u  /* walks per parallel work item */
#define LUT_BUILD_MAX_PATHS (1ull << 34)

/* ---------------------------------------------------------------- parameters */

skin_lut_build_params_t skin_lut_build_params_default(void)
{
    skin_lut_build_params_t p;
    memset(&p, 0, sizeof p);
    /* Melanin and hemoglobin on sqrt spacing: Rd changes fastest near 0 (about as the
     * square root of the absorption), where linear nodes leave one interval across
     * Ch 0-0.01. Blend enters the absorption linearly and stays linear. This layout keeps
     * trilinear Rd within twice the table's standard error of the slab over typical skin
     * (tests/lut/test_lut_spacing.c); the paper's linear 101 x 11 x 101 misses by 30x. */
    const int bins[SKIN_LUT_AXES] = {81, 13, 81};
    for (int a = 0; a < SKIN_LUT_AXES; ++a) {
        p.axis[a].bins = bins[a];
        p.axis[a].lo = 0.0;
        p.axis[a].hi = 1.0;
        p.axis[a].spacing = a == SKIN_LUT_BLEND ? SKIN_LUT_SPACING_LINEAR : SKIN_LUT_SPACING_SQRT;
    }
    p.settings.thickness_mm = SKIN_BIO_DEFAULT_THICKNESS_MM;
    p.settings.ior = 1.4;
    p.settings.roughness = 0.35;
    p.settings.distribution = SKIN_MICROFACET_BECKMANN;
    p.settings.g = 0.0;
    p.settings.oxygenation = SKIN_BIO_DEFAULT_OXYGENATION;
    p.settings.paths = 1u << 18;
    p.settings.seed = 1;
    return p;
}

static const char *const axis_option[SKIN_LUT_AXES] = {"melanin", "blend", "hemoglobin"};

skin_result_t skin_lut_build_validate(skin_context_t *ctx, const skin_lut_build_params_t *p)
{
    uint64_t entries = 1;
    for (int a = 0; a < SKIN_LUT_AXES; ++a) {
        const skin_lut_axis_t *ax = &p->axis[a];
        if (ax->bins < 2 || ax->bins > SKIN_LUT_MAX_BINS)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--%s-bins: %d is outside 2..%d", axis_option[a], ax->bins,
                              SKIN_LUT_MAX_BINS);
        if (!(ax->lo >= 0.0 && ax->lo < ax->hi && ax->hi <= 1.0))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--%s-range: %g,%g is not lo,hi with 0 <= lo < hi <= 1",
                              axis_option[a], ax->lo, ax->hi);
        if (ax->spacing != SKIN_LUT_SPACING_LINEAR && ax->spacing != SKIN_LUT_SPACING_SQRT)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--spacing: %d is not linear or sqrt", (int)ax->spacing);
        entries *= (uint64_t)ax->bins;
    }
    if (entries > SKIN_LUT_MAX_ENTRIES)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                          "--melanin-bins/--blend-bins/--hemoglobin-bins: %llu entries exceed the limit of %u",
                          (unsigned long long)entries, (unsigned)SKIN_LUT_MAX_ENTRIES);
    const skin_lut_settings_t *s = &p->settings;
    if (!(s->thickness_mm > 0.0 && s->thickness_mm <= 100.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--thickness-mm: %g is outside (0, 100]", s->thickness_mm);
    if (!(s->ior >= 1.0 && s->ior <= 4.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--ior: %g is outside [1, 4]", s->ior);
    if (!(s->roughness >= 0.0 && s->roughness <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--roughness: %g is outside [0, 1]", s->roughness);
    if (s->distribution != SKIN_MICROFACET_BECKMANN && s->distribution != SKIN_MICROFACET_GGX)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--distribution: %d is not beckmann or ggx", s->distribution);
    if (!(s->g > -1.0 && s->g < 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--g: %g is outside (-1, 1)", s->g);
    if (!(s->oxygenation >= 0.0 && s->oxygenation <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--oxygenation: %g is outside [0, 1]", s->oxygenation);
    if (s->paths < 2 || s->paths > LUT_BUILD_MAX_PATHS)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--paths: %llu is outside 2..2^34", (unsigned long long)s->paths);
    if (p->threads > 1024)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--threads: %d is outside 0..1024", p->threads);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- optics */

/* Absorption of every row (Cm, βm) and column (Ch) per channel, and μs per layer. */
typedef struct build_optics {
    double *mu_a_epidermis[3]; /* rows, row = im × nb + ib */
    double *mu_a_dermis[3];    /* columns */
    double mu_s[3][2];         /* [channel][layer] */
} build_optics_t;

static skin_result_t optics_compute(skin_context_t *ctx, const skin_lut_build_params_t *p, build_optics_t *o)
{
    const skin_lut_axis_t *am = &p->axis[SKIN_LUT_MELANIN], *ab = &p->axis[SKIN_LUT_BLEND];
    const skin_lut_axis_t *ah = &p->axis[SKIN_LUT_HEMOGLOBIN];
    skin_bio_params_t bp = skin_bio_params_default();
    bp.oxygenation = p->settings.oxygenation;
    bp.g = p->settings.g;
    skin_bio_optics_t opt;
    skin_result_t r;
    for (int im = 0; im < am->bins; ++im)
        for (int ib = 0; ib < ab->bins; ++ib) {
            bp.melanin = skin_lut_axis_value(am, im);
            bp.blend = skin_lut_axis_value(ab, ib);
            bp.hemoglobin = 0.0;
            if ((r = skin_bio_compute(ctx, &bp, &opt)) != SKIN_OK)
                return r;
            for (int c = 0; c < 3; ++c)
                o->mu_a_epidermis[c][im * ab->bins + ib] = opt.mu_a_epidermis[c];
        }
    for (int ih = 0; ih < ah->bins; ++ih) {
        bp.melanin = bp.blend = 0.0;
        bp.hemoglobin = skin_lut_axis_value(ah, ih);
        if ((r = skin_bio_compute(ctx, &bp, &opt)) != SKIN_OK)
            return r;
        for (int c = 0; c < 3; ++c) {
            o->mu_a_dermis[c][ih] = opt.mu_a_dermis[c];
            o->mu_s[c][0] = opt.mu_s_epidermis[c];
            o->mu_s[c][1] = opt.mu_s_dermis[c];
        }
    }
    return SKIN_OK;
}

/* Baseline (smallest) absorption and the excess of every node over it, as floats. */
static double excess_over_min(const double *mu_a, int n, float *delta)
{
    double lo = mu_a[0];
    for (int i = 1; i < n; ++i)
        lo = mu_a[i] < lo ? mu_a[i] : lo;
    for (int i = 0; i < n; ++i)
        delta[i] = (float)(mu_a[i] - lo);
    return lo;
}

/* ---------------------------------------------------------------- the build */

/* Working memory of one build. */
typedef struct build_work {
    build_optics_t optics;
    float *delta_rows, *delta_columns; /* excess absorption of the current channel */
    double *sum, *sum2;                /* entry_count each */
    lut_records_t rec;                 /* LUT_BUILD_CHUNK slots */
    size_t *batch_count;               /* exits per batch of the chunk */
    lut_walk_stats_t *batch_stats;
    float *b;                          /* LUT_BUILD_CHUNK × stride */
} build_work_t;

static void work_free(build_work_t *w)
{
    for (int c = 0; c < 3; ++c) {
        free(w->optics.mu_a_epidermis[c]);
        free(w->optics.mu_a_dermis[c]);
    }
    free(w->delta_rows);
    free(w->delta_columns);
    free(w->sum);
    free(w->sum2);
    free(w->rec.weight);
    free(w->rec.len_epidermis);
    free(w->rec.len_dermis);
    free(w->batch_count);
    free(w->batch_stats);
    free(w->b);
    memset(w, 0, sizeof *w);
}

static int work_alloc(build_work_t *w, int rows, int columns, size_t entries)
{
    memset(w, 0, sizeof *w);
    int ok = 1;
    for (int c = 0; c < 3; ++c) {
        ok &= (w->optics.mu_a_epidermis[c] = malloc(sizeof(double) * (size_t)rows)) != NULL;
        ok &= (w->optics.mu_a_dermis[c] = malloc(sizeof(double) * (size_t)columns)) != NULL;
    }
    size_t batches = LUT_BUILD_CHUNK / LUT_BUILD_BATCH;
    ok &= (w->delta_rows = malloc(sizeof(float) * (size_t)rows)) != NULL;
    ok &= (w->delta_columns = malloc(sizeof(float) * (size_t)columns)) != NULL;
    ok &= (w->sum = malloc(sizeof(double) * entries)) != NULL;
    ok &= (w->sum2 = malloc(sizeof(double) * entries)) != NULL;
    ok &= (w->rec.weight = malloc(sizeof(float) * LUT_BUILD_CHUNK)) != NULL;
    ok &= (w->rec.len_epidermis = malloc(sizeof(float) * LUT_BUILD_CHUNK)) != NULL;
    ok &= (w->rec.len_dermis = malloc(sizeof(float) * LUT_BUILD_CHUNK)) != NULL;
    ok &= (w->batch_count = calloc(batches, sizeof(size_t))) != NULL;
    ok &= (w->batch_stats = calloc(batches, sizeof(lut_walk_stats_t))) != NULL;
    ok &= (w->b = malloc(sizeof(float) * LUT_BUILD_CHUNK * lut_reweight_stride(columns))) != NULL;
    return ok;
}

/* Trace walks first .. first + count - 1 and gather their exits, in walk order, at the
 * front of w->rec. */
static void chunk_walk(const lut_walk_setup_t *setup, build_work_t *w, uint64_t first, uint64_t count, int threads,
                       lut_walk_stats_t *stats)
{
    long long batches = (long long)((count + LUT_BUILD_BATCH - 1) / LUT_BUILD_BATCH);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long long bi = 0; bi < batches; ++bi) {
        size_t off = (size_t)bi * LUT_BUILD_BATCH;
        uint64_t n = count - off < LUT_BUILD_BATCH ? count - off : LUT_BUILD_BATCH;
        lut_records_t part = {w->rec.weight + off, w->rec.len_epidermis + off, w->rec.len_dermis + off, 0};
        lut_walk_stats_t st = {0, 0};
        lut_walk_paths(setup, first + off, n, &part, &st);
        w->batch_count[bi] = part.count;
        w->batch_stats[bi] = st;
    }
    size_t at = 0;
    for (long long bi = 0; bi < batches; ++bi) {
        size_t off = (size_t)bi * LUT_BUILD_BATCH, n = w->batch_count[bi];
        memmove(w->rec.weight + at, w->rec.weight + off, n * sizeof(float));
        memmove(w->rec.len_epidermis + at, w->rec.len_epidermis + off, n * sizeof(float));
        memmove(w->rec.len_dermis + at, w->rec.len_dermis + off, n * sizeof(float));
        at += n;
        stats->scatterings += w->batch_stats[bi].scatterings;
        stats->lost += w->batch_stats[bi].lost;
    }
    w->rec.count = at;
}

/* Add the chunk's records to every entry's sums. */
static void chunk_reweight(build_work_t *w, int rows, int columns, int threads)
{
    size_t records = w->rec.count, stride = lut_reweight_stride(columns);
    long long slabs = (long long)((records + 255) / 256);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long long s = 0; s < slabs; ++s) {
        size_t k0 = (size_t)s * 256, k1 = k0 + 256 < records ? k0 + 256 : records;
        lut_reweight_columns(&w->rec, k0, k1, w->delta_columns, columns, w->b + k0 * stride);
    }
#pragma omp parallel num_threads(threads)
    {
        int t = omp_get_thread_num(), n = omp_get_num_threads();
        int r0 = (int)((long long)rows * t / n), r1 = (int)((long long)rows * (t + 1) / n);
        lut_reweight_rows(&w->rec, 0, records, w->b, w->delta_rows, r0, r1, columns, w->sum, w->sum2);
    }
}

static void channel_finish(const build_work_t *w, size_t entries, uint64_t paths, int c, skin_lut_t *out)
{
    double n = (double)paths;
    for (size_t e = 0; e < entries; ++e) {
        double mean = w->sum[e] / n;
        double var = (w->sum2[e] - w->sum[e] * mean) / (n - 1.0);
        double err = sqrt(fmax(var, 0.0) / n);
        out->rd[e * 3 + (size_t)c] = (float)fmin(fmax(mean, 0.0), 1.0);
        out->rd_stderr[e * 3 + (size_t)c] = (float)err;
    }
}

skin_result_t skin_lut_build(skin_context_t *ctx, const skin_lut_build_params_t *p, skin_lut_t *out)
{
    memset(out, 0, sizeof *out);
    skin_result_t r = skin_lut_build_validate(ctx, p);
    if (r != SKIN_OK)
        return r;
    int nm = p->axis[SKIN_LUT_MELANIN].bins, nb = p->axis[SKIN_LUT_BLEND].bins;
    int columns = p->axis[SKIN_LUT_HEMOGLOBIN].bins, rows = nm * nb;
    size_t entries = (size_t)rows * (size_t)columns;
    build_work_t w;
    if (!work_alloc(&w, rows, columns, entries) || !(out->rd = malloc(sizeof(float) * entries * 3)) ||
        !(out->rd_stderr = malloc(sizeof(float) * entries * 3))) {
        work_free(&w);
        skin_lut_destroy(out);
        return skin_error(ctx, SKIN_ERR_NOMEM, "lut build: cannot allocate a table of %zu entries", entries);
    }
    if ((r = optics_compute(ctx, p, &w.optics)) != SKIN_OK) {
        work_free(&w);
        skin_lut_destroy(out);
        return r;
    }
    memcpy(out->axis, p->axis, sizeof out->axis);
    out->settings = p->settings;
    out->entry_count = entries;
    snprintf(out->version, sizeof out->version, "%s", SKIN_VERSION);

    int threads = p->threads > 0 ? p->threads : omp_get_num_procs();
    uint64_t paths = p->settings.paths;
    lut_walk_setup_t setup;
    memset(&setup, 0, sizeof setup);
    setup.thickness_mm = p->settings.thickness_mm;
    setup.g = (float)p->settings.g;
    setup.seed = p->settings.seed;
    setup.top = skin_interface_make((skin_microfacet_distribution_t)p->settings.distribution,
                                    (float)p->settings.roughness, (float)p->settings.ior, 1.0f,
                                    SKIN_INTERFACE_IMPORTANCE);
    lut_walk_stats_t stats = {0, 0};
    skin_progress_begin(ctx->progress, "lut build", paths * 3u);
    double t0 = skin_seconds();
    for (int c = 0; c < 3 && !skin_context_interrupted(ctx); ++c) {
        setup.channel = c;
        setup.mu_s[0] = w.optics.mu_s[c][0];
        setup.mu_s[1] = w.optics.mu_s[c][1];
        setup.mu_a0[0] = excess_over_min(w.optics.mu_a_epidermis[c], rows, w.delta_rows);
        setup.mu_a0[1] = excess_over_min(w.optics.mu_a_dermis[c], columns, w.delta_columns);
        memset(w.sum, 0, sizeof(double) * entries);
        memset(w.sum2, 0, sizeof(double) * entries);
        for (uint64_t first = 0; first < paths && !skin_context_interrupted(ctx); first += LUT_BUILD_CHUNK) {
            uint64_t count = paths - first < LUT_BUILD_CHUNK ? paths - first : LUT_BUILD_CHUNK;
            chunk_walk(&setup, &w, first, count, threads, &stats);
            chunk_reweight(&w, rows, columns, threads);
            skin_progress_add(ctx->progress, count);
        }
        channel_finish(&w, entries, paths, c, out);
    }
    out->settings.seconds = skin_seconds() - t0;
    skin_progress_end(ctx->progress);
    work_free(&w);
    if (skin_context_interrupted(ctx)) {
        skin_lut_destroy(out);
        return skin_error(ctx, SKIN_ERR_INTERRUPTED, "lut build: interrupted");
    }
    if (stats.lost)
        skin_note(ctx, "lut build: %llu walks given up after 2^22 scatterings (counted as absorbed)",
                  (unsigned long long)stats.lost);
    return SKIN_OK;
}
