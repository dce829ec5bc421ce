/*
 * render.h — building a renderable scene from a description and rendering it to a film.
 *
 * skin_render_create() turns a validated skin_scene_desc_t (scene.h) into everything
 * the kernel reads (integrator.h): meshes loaded (or generated) and checked closed, the
 * inner surface offset by the epidermis thickness, one Embree scene with both
 * surfaces of every skin object, the interface BSDFs, the layer media from the
 * biophysical model (mm⁻¹ converted to per scene unit with unit_mm), the light set and
 * the camera. skin_render_run() renders passes of one sample per pixel over 16 × 16
 * tiles on all threads until the sample count, the time limit or an interrupt stops it;
 * each pixel's samples are seeded from (seed, full-frame pixel index, sample index) and
 * accumulated in sample order, so an image is bit-identical for any thread count and a
 * crop equals the same window of the full frame.
 *
 * Ownership: the render object owns meshes, the Embree device and scene, the lights;
 * skin_render_destroy(&r) accepts NULL and nulls the handle. The description is only
 * read during create.
 */
#ifndef SKIN_RENDER_H
#define SKIN_RENDER_H

#include "skin/film.h"
#include "skin/integrator.h"
#include "skin/scene.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_render skin_render_t;

/* Command-line overrides of the scene's integrator block (a negative/zero value keeps the scene's). */
typedef struct skin_render_options {
    int spp;                 /* > 0: samples per pixel */
    long long seed;          /* >= 0: seed */
    int estimator;           /* >= 0: skin_estimator_t */
    int nee;                 /* >= 0: skin_nee_t */
    int guide;               /* >= 0: skin_guide_mode_t */
    int threads;             /* > 0: worker threads; 0: all cores */
    double time_limit;       /* > 0: stop at the first pass boundary past this many seconds */
    int allow_open;          /* accept open skin meshes */
    int max_depth;           /* > 0: cap */
} skin_render_options_t;

/* What a run did. */
typedef struct skin_render_summary {
    int spp;                       /* complete passes (every pixel has at least this many samples) */
    double seconds;                /* wall time of the passes */
    double build_seconds;          /* wall time of skin_render_create */
    skin_render_stats_t stats;     /* summed over threads */
    int interrupted;               /* stopped by SIGINT */
    int time_limited;              /* stopped by the time limit */
    uint32_t folded_triangles;     /* inner-surface triangles folded by the offset (all skin objects) */
} skin_render_summary_t;

skin_render_options_t skin_render_options_default(void);

/* Build. Errors name the scene file and key path or the asset file. */
skin_result_t skin_render_create(skin_context_t *ctx, const skin_scene_desc_t *scene,
                                 const skin_render_options_t *options, skin_render_t **out);

/* Full resolution and effective settings after overrides. */
int skin_render_width(const skin_render_t *r);
int skin_render_height(const skin_render_t *r);
int skin_render_spp(const skin_render_t *r);
uint64_t skin_render_seed(const skin_render_t *r);
const char *skin_render_estimator_name(const skin_render_t *r);

/* Render into `film` (created by the caller with the full resolution and a crop). */
skin_result_t skin_render_run(skin_context_t *ctx, skin_render_t *r, skin_film_t *film,
                              skin_render_summary_t *summary);

/* Progressive rendering: make the next skin_render_run() take the sample passes
 * [first_pass, first_pass + count) (count >= 1) and stop at `time_limit` seconds (<= 0:
 * none); skin_render_spp() then returns count. Passes are seeded by their index, so runs
 * of [0, 1), [1, 2), [2, 4), ... into one film equal one run of all of them, bit for bit,
 * and the film can be read between runs (compare-modes' convergence series). */
void skin_render_set_passes(skin_render_t *r, int first_pass, int count, double time_limit);

void skin_render_destroy(skin_render_t **r);

SKIN_EXTERN_C_END

#endif
