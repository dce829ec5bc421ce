/*
 * film_merge.c — merging partial renders of one frame into one film (SPEC §8 `merge`;
 * see skin/film.h, skin_film_merge_files).
 *
 * Two ways to split a frame, and so two ways to merge:
 *   seeds  every part renders the same crop with its own seeds; sums add, so the merged
 *          mean is the spp-weighted mean of the parts and the variance of the mean comes
 *          from the summed Σ L and Σ L² (never an average of the parts' variances);
 *   crops  every part renders its own crop with the same seeds and spp; the crops are
 *          disjoint and tile their bounding box, which becomes the result's crop.
 * Which one applies is read off the headers: all crops equal → seeds; else crops. All
 * headers are read and checked before any pixels, so a bad part is refused in
 * milliseconds; then each part is read, checked (NaN pixels) and added in turn, holding
 * one part and the result in memory.
 *
 * Invariants: the result film's crop holds every part's crop; nothing is written here
 * (the caller writes the result, atomically).
 */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "film_internal.h"
#include "skin/film.h"
#include "skin/image.h"
#include "skin/progress.h"

/* What the headers say about one input. */
typedef struct merge_part {
    const char *path;          /* as given */
    skin_film_header_t header; /* frame, crop, spp */
    uint64_t *seeds;           /* owned: the part's seed list */
    int seed_count;
} merge_part_t;

/* A seed and the part it came from, for finding repeats across parts. */
typedef struct seed_owner {
    uint64_t seed;
    int part;
} seed_owner_t;

const char *skin_film_merge_kind_name(skin_film_merge_kind_t kind)
{
    switch (kind) {
    case SKIN_FILM_MERGE_COPY: return "copy";
    case SKIN_FILM_MERGE_SEEDS: return "seeds";
    case SKIN_FILM_MERGE_CROPS: return "crops";
    }
    return "unknown";
}

static void free_parts(merge_part_t *parts, int count)
{
    for (int i = 0; parts && i < count; ++i)
        free(parts[i].seeds);
    free(parts);
}

/* ---------------------------------------------------------------- headers */

static const char *file_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

static int crops_equal(const skin_film_crop_t *a, const skin_film_crop_t *b)
{
    return a->x0 == b->x0 && a->y0 == b->y0 && a->x1 == b->x1 && a->y1 == b->y1;
}

/* The part's seed list as numbers (the header parse checked its syntax). */
static skin_result_t parse_part_seeds(skin_context_t *ctx, merge_part_t *part, const char *text)
{
    int n = 0;
    skin_film_seed_list_parse(text, NULL, SKIN_FILM_SEED_MAX, &n);
    part->seeds = malloc((size_t)(n > 0 ? n : 1) * sizeof *part->seeds);
    if (!part->seeds)
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory", part->path);
    if (!skin_film_seed_list_parse(text, part->seeds, n, &part->seed_count))
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: seed list '%.64s' repeats a seed", part->path, text);
    return SKIN_OK;
}

/* A part must describe the same picture as the first: frame, mode, estimator, scene. */
static skin_result_t check_same_render(skin_context_t *ctx, const merge_part_t *part, const skin_film_meta_t *m,
                                       const merge_part_t *first, const skin_film_meta_t *m0)
{
    const skin_film_header_t *h = &part->header, *h0 = &first->header;
    if (h->full_width != h0->full_width || h->full_height != h0->full_height)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: frame %d x %d differs from %s's %d x %d", part->path,
                          h->full_width, h->full_height, first->path, h0->full_width, h0->full_height);
    if (strcmp(m->mode, m0->mode) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: mode '%s' differs from %s's '%s'", part->path, m->mode,
                          first->path, m0->mode);
    if (strcmp(m->estimator, m0->estimator) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: estimator '%s' differs from %s's '%s'", part->path,
                          m->estimator, first->path, m0->estimator);
    if (strcmp(file_name(m->scene), file_name(m0->scene)) != 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: scene '%s' differs from %s's '%s'", part->path, m->scene,
                          first->path, m0->scene);
    return SKIN_OK;
}

/* Read and check every header; *meta gets the first part's meta. */
static skin_result_t read_headers(skin_context_t *ctx, merge_part_t *parts, int count, skin_film_meta_t *meta,
                                  skin_film_meta_t *scratch)
{
    skin_result_t rc = SKIN_OK;
    for (int i = 0; i < count && rc == SKIN_OK; ++i) {
        skin_film_meta_t *m = i == 0 ? meta : scratch;
        skin_image_t attributes;
        memset(&attributes, 0, sizeof attributes);
        rc = skin_image_read_exr_attributes(ctx, parts[i].path, &attributes);
        if (rc == SKIN_OK)
            rc = skin_film_header_parse(ctx, parts[i].path, &attributes, &parts[i].header, m);
        skin_image_destroy(&attributes);
        if (rc == SKIN_OK)
            rc = parse_part_seeds(ctx, &parts[i], m->seed);
        if (rc == SKIN_OK && i > 0)
            rc = check_same_render(ctx, &parts[i], m, &parts[0], meta);
    }
    return rc;
}

/* ---------------------------------------------------------------- seeds */

static int compare_seed_owners(const void *a, const void *b)
{
    const seed_owner_t *x = a, *y = b;
    if (x->seed != y->seed)
        return x->seed < y->seed ? -1 : 1;
    return x->part - y->part;
}

/* Parts of one crop must not share a seed: the same samples would count twice. */
static skin_result_t check_distinct_seeds(skin_context_t *ctx, const merge_part_t *parts, int count)
{
    size_t total = 0;
    for (int i = 0; i < count; ++i)
        total += (size_t)parts[i].seed_count;
    seed_owner_t *all = malloc(total * sizeof *all);
    if (!all)
        return skin_error(ctx, SKIN_ERR_NOMEM, "merge: out of memory for %zu seeds", total);
    size_t k = 0;
    for (int i = 0; i < count; ++i) {
        for (int s = 0; s < parts[i].seed_count; ++s) {
            all[k].seed = parts[i].seeds[s];
            all[k++].part = i;
        }
    }
    qsort(all, total, sizeof *all, compare_seed_owners);
    skin_result_t rc = SKIN_OK;
    for (size_t j = 1; j < total && rc == SKIN_OK; ++j) {
        if (all[j].seed == all[j - 1].seed)
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT,
                            "%s: seed %" PRIu64 " is also in %s (parts of one crop need distinct seeds)",
                            parts[all[j].part].path, all[j].seed, parts[all[j - 1].part].path);
    }
    free(all);
    return rc;
}

/* "1,2" + "3" into meta->seed, in input order. */
static skin_result_t join_seeds(skin_context_t *ctx, const merge_part_t *parts, int count, skin_film_meta_t *meta)
{
    size_t used = 0;
    meta->seed[0] = '\0';
    for (int i = 0; i < count; ++i) {
        for (int s = 0; s < parts[i].seed_count; ++s) {
            int n = snprintf(meta->seed + used, sizeof meta->seed - used, "%s%" PRIu64, used ? "," : "",
                             parts[i].seeds[s]);
            if (n < 0 || (size_t)n >= sizeof meta->seed - used)
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: too many seeds to record (the list exceeds %d bytes)",
                                  parts[i].path, SKIN_FILM_SEED_MAX - 1);
            used += (size_t)n;
        }
    }
    return SKIN_OK;
}

/* ---------------------------------------------------------------- crops */

static int same_seeds(const merge_part_t *a, const merge_part_t *b)
{
    if (a->seed_count != b->seed_count)
        return 0;
    for (int i = 0; i < a->seed_count; ++i) {
        int found = 0;
        for (int j = 0; j < b->seed_count && !found; ++j)
            found = a->seeds[i] == b->seeds[j];
        if (!found)
            return 0;
    }
    return 1;
}

static int crops_overlap(const skin_film_crop_t *a, const skin_film_crop_t *b)
{
    return a->x0 < b->x1 && b->x0 < a->x1 && a->y0 < b->y1 && b->y0 < a->y1;
}

/* Crops of one render: same seeds and spp, disjoint, tiling their bounding box. */
static skin_result_t check_crops(skin_context_t *ctx, const merge_part_t *parts, int count, skin_film_crop_t *box)
{
    const merge_part_t *first = &parts[0];
    *box = first->header.crop;
    uint64_t area = 0;
    for (int i = 0; i < count; ++i) {
        const merge_part_t *p = &parts[i];
        const skin_film_crop_t *c = &p->header.crop;
        if (!same_seeds(p, first) || p->header.spp != first->header.spp)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                              "%s: mixed parts: its crop differs from %s's but so do its seeds or spp (seed %" PRIu64
                              "%s, %d spp vs seed %" PRIu64 "%s, %d spp); merge parts of one crop with distinct "
                              "seeds, or crops of one seed and spp",
                              p->path, first->path, p->seeds[0], p->seed_count > 1 ? ",..." : "", p->header.spp,
                              first->seeds[0], first->seed_count > 1 ? ",..." : "", first->header.spp);
        for (int j = 0; j < i; ++j) {
            const skin_film_crop_t *o = &parts[j].header.crop;
            if (crops_overlap(c, o))
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: crop %d,%d,%d,%d overlaps %s's crop %d,%d,%d,%d",
                                  p->path, c->x0, c->y0, c->x1, c->y1, parts[j].path, o->x0, o->y0, o->x1, o->y1);
        }
        box->x0 = c->x0 < box->x0 ? c->x0 : box->x0;
        box->y0 = c->y0 < box->y0 ? c->y0 : box->y0;
        box->x1 = c->x1 > box->x1 ? c->x1 : box->x1;
        box->y1 = c->y1 > box->y1 ? c->y1 : box->y1;
        area += (uint64_t)(c->x1 - c->x0) * (uint64_t)(c->y1 - c->y0);
    }
    uint64_t box_area = (uint64_t)(box->x1 - box->x0) * (uint64_t)(box->y1 - box->y0);
    if (area != box_area)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT,
                          "%s: the crops of the %d parts leave %" PRIu64 " pixels of their bounding box "
                          "%d,%d,%d,%d uncovered",
                          parts[count - 1].path, count, box_area - area, box->x0, box->y0, box->x1, box->y1);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- pixels */

/* Read each part and add it into `out`, checking it still says what its header said. */
static skin_result_t add_parts(skin_context_t *ctx, const merge_part_t *parts, int count, skin_film_t *out,
                               skin_film_meta_t *scratch, double *seconds)
{
    skin_progress_t *progress = ctx ? ctx->progress : NULL;
    skin_progress_begin(progress, "merge", (uint64_t)count);
    skin_result_t rc = SKIN_OK;
    *seconds = 0.0;
    for (int i = 0; i < count && rc == SKIN_OK; ++i) {
        if (skin_context_interrupted(ctx)) {
            rc = skin_error(ctx, SKIN_ERR_INTERRUPTED, "merge: interrupted before %s", parts[i].path);
            break;
        }
        skin_film_t *part = NULL;
        rc = skin_film_read(ctx, parts[i].path, &part, scratch);
        if (rc == SKIN_OK && (!crops_equal(&part->crop, &parts[i].header.crop) || scratch->spp != parts[i].header.spp))
            rc = skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: the file changed while being merged", parts[i].path);
        if (rc == SKIN_OK)
            rc = skin_film_add_film(ctx, out, part);
        *seconds += scratch->render_seconds;
        skin_film_destroy(&part);
        skin_progress_add(progress, 1);
    }
    skin_progress_end(progress);
    return rc;
}

/* Record how the result was made, where the meta has room. */
static void note_merge(skin_film_meta_t *meta, skin_film_merge_kind_t kind, int count)
{
    char parts[32];
    snprintf(parts, sizeof parts, "%d", count);
    const char *keys[2] = {"merge", "merge_parts"};
    const char *values[2] = {skin_film_merge_kind_name(kind), parts};
    for (int k = 0; k < 2; ++k) {
        int slot = meta->extra_count;
        for (int i = 0; i < meta->extra_count; ++i) {
            if (strcmp(meta->extra[i].key, keys[k]) == 0)
                slot = i;
        }
        if (slot == SKIN_FILM_EXTRA_MAX)
            continue;
        snprintf(meta->extra[slot].key, sizeof meta->extra[slot].key, "%s", keys[k]);
        snprintf(meta->extra[slot].value, sizeof meta->extra[slot].value, "%s", values[k]);
        if (slot == meta->extra_count)
            meta->extra_count++;
    }
}

/* ---------------------------------------------------------------- merge */

static skin_result_t decide_kind(skin_context_t *ctx, const merge_part_t *parts, int count,
                                 skin_film_merge_kind_t *kind, skin_film_crop_t *crop)
{
    *crop = parts[0].header.crop;
    if (count == 1) {
        *kind = SKIN_FILM_MERGE_COPY;
        return SKIN_OK;
    }
    int same_crop = 1;
    for (int i = 1; i < count; ++i)
        same_crop = same_crop && crops_equal(&parts[i].header.crop, &parts[0].header.crop);
    *kind = same_crop ? SKIN_FILM_MERGE_SEEDS : SKIN_FILM_MERGE_CROPS;
    return same_crop ? check_distinct_seeds(ctx, parts, count) : check_crops(ctx, parts, count, crop);
}

skin_result_t skin_film_merge_files(skin_context_t *ctx, const char *const *paths, int count, skin_film_t **out,
                                    skin_film_meta_t *meta, skin_film_merge_report_t *report)
{
    *out = NULL;
    skin_film_meta_init(meta);
    if (count < 1)
        return skin_error(ctx, SKIN_ERR_USAGE, "merge: no input files");
    merge_part_t *parts = calloc((size_t)count, sizeof *parts);
    skin_film_meta_t *scratch = malloc(sizeof *scratch);
    skin_result_t rc = SKIN_OK;
    if (!parts || !scratch)
        rc = skin_error(ctx, SKIN_ERR_NOMEM, "merge: out of memory for %d parts", count);
    for (int i = 0; i < count && rc == SKIN_OK; ++i)
        parts[i].path = paths[i];
    if (rc == SKIN_OK)
        rc = read_headers(ctx, parts, count, meta, scratch);
    skin_film_merge_kind_t kind = SKIN_FILM_MERGE_COPY;
    skin_film_crop_t crop = {0, 0, 0, 0};
    if (rc == SKIN_OK)
        rc = decide_kind(ctx, parts, count, &kind, &crop);
    if (rc == SKIN_OK && kind == SKIN_FILM_MERGE_SEEDS)
        rc = join_seeds(ctx, parts, count, meta);
    skin_film_t *film = NULL;
    if (rc == SKIN_OK)
        rc = skin_film_create(ctx, parts[0].header.full_width, parts[0].header.full_height, &crop, &film);
    double seconds = 0.0;
    if (rc == SKIN_OK)
        rc = add_parts(ctx, parts, count, film, scratch, &seconds);
    free_parts(parts, count);
    free(scratch);
    if (rc != SKIN_OK) {
        skin_film_destroy(&film);
        skin_film_meta_init(meta);
        return rc;
    }
    meta->render_seconds = seconds;
    note_merge(meta, kind, count);
    if (report) {
        memset(report, 0, sizeof *report);
        report->kind = kind;
        report->parts = count;
        report->crop = crop;
        skin_film_sample_range(film, &report->spp, NULL, NULL);
    }
    *out = film;
    return SKIN_OK;
}
