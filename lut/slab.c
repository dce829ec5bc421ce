/*
 * slab.c — the two-layer skin slab simulator (SPEC §7; see slab.h).
 *
 * Units: millimetres and mm⁻¹ throughout (the slab's scene unit is the millimetre).
 *
 * One path: a collimated photon packet of weight 1 per channel meets the top surface
 * along -z. The interface BSDF (importance mode: the walk carries flux from the light)
 * decides reflection — the first-surface specular term — or refraction into the
 * epidermis. Inside, free flights come from the tracking estimators over the layered
 * medium (exact per-layer majorants: no null collisions for one channel, channel
 * mismatch nulls for spectral tracking), with absorption folded into the weights
 * (implicit capture, as MCML's weight drop) and Russian roulette on the largest channel
 * weight. A flight that escapes reaches a boundary plane: there the interface is sampled
 * from inside (total internal reflection included), sending the packet out — into Rd at
 * the top, Tt at the bottom — or back in.
 *
 * Determinism: paths are processed in batches of SLAB_BATCH; path i is seeded from
 * (seed, i, channel); batch sums are kept per batch and reduced in batch order after the
 * parallel loop, so the result does not depend on the thread count or schedule.
 */
#include "skin/slab.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "skin/medium.h"
#include "skin/microfacet.h"
#include "skin/phase.h"
#include "skin/progress.h"
#include "skin/rng.h"
#include "skin/tracking.h"

#define SLAB_BATCH 2048
/* A packet whose largest channel weight falls below this plays Russian roulette. */
#define SLAB_ROULETTE_WEIGHT 0.5f
/* Scattering events after which a path is given up and counted as lost. Only media
 * without absorption get there: in a non-absorbing half-space the time to return to the
 * surface is heavy-tailed (P(n steps) ~ n^-1/2), so without a cap a run may not end. */
#define SLAB_MAX_SCATTERINGS (1u << 20)

/* The committed scene of one run, shared read-only by all threads. */
typedef struct slab_scene {
    skin_medium_t medium;   /* epidermis over dermis, mm */
    skin_interface_t top;   /* local frame n = +z (air above) */
    float z_bottom;         /* -INFINITY or -(t + d), mm */
    skin_tracking_options_t tracking;
} slab_scene_t;

/* Tallies of one batch (or of the whole run after reduction). */
typedef struct slab_tally {
    double rd[3], rd2[3]; /* sum and sum of squares of per-path contributions */
    double tt[3], tt2[3];
    double specular[3];
    uint64_t paths;
    uint64_t scatterings, nulls;
    uint64_t lost; /* paths stopped by SLAB_MAX_SCATTERINGS */
    int done; /* batch finished (not skipped by an interrupt) */
} slab_tally_t;

/* ---------------------------------------------------------------- parameters */

skin_slab_params_t skin_slab_params_default(void)
{
    skin_slab_params_t p;
    memset(&p, 0, sizeof p);
    p.thickness_mm = 0.1;
    p.dermis_thickness_mm = INFINITY;
    p.ior = 1.4;
    p.roughness = 0.35;
    p.distribution = SKIN_MICROFACET_BECKMANN;
    p.paths = 1000000;
    p.seed = 1;
    p.estimator = SKIN_SLAB_SPECTRAL;
    p.channel_mask = 7;
    return p;
}

static skin_result_t check_coefficients(skin_context_t *ctx, const char *name, const double *v)
{
    for (int c = 0; c < 3; ++c)
        if (!isfinite(v[c]) || v[c] < 0.0 || v[c] > 1e6)
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "%s: %g is not a coefficient in [0, 1e6] mm^-1", name, v[c]);
    return SKIN_OK;
}

skin_result_t skin_slab_validate(skin_context_t *ctx, const skin_slab_params_t *p)
{
    skin_result_t r;
    if (!(p->thickness_mm > 0.0) || !isfinite(p->thickness_mm))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--thickness-mm: %g is not a positive thickness", p->thickness_mm);
    if (!(p->dermis_thickness_mm > 0.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--dermis-thickness-mm: %g is not a positive thickness",
                          p->dermis_thickness_mm);
    if (!(p->ior >= 1.0 && p->ior <= 4.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--ior: %g is outside [1, 4]", p->ior);
    if (!(p->roughness >= 0.0 && p->roughness <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--roughness: %g is outside [0, 1]", p->roughness);
    if (!(p->g > -1.0 && p->g < 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--g: %g is outside (-1, 1)", p->g);
    if ((r = check_coefficients(ctx, "--mua-epidermis", p->mu_a_epidermis)) != SKIN_OK ||
        (r = check_coefficients(ctx, "--mus-epidermis", p->mu_s_epidermis)) != SKIN_OK ||
        (r = check_coefficients(ctx, "--mua-dermis", p->mu_a_dermis)) != SKIN_OK ||
        (r = check_coefficients(ctx, "--mus-dermis", p->mu_s_dermis)) != SKIN_OK)
        return r;
    if (isinf(p->dermis_thickness_mm))
        for (int c = 0; c < 3; ++c)
            if (p->mu_a_dermis[c] + p->mu_s_dermis[c] <= 0.0)
                return skin_error(ctx, SKIN_ERR_BAD_VALUE,
                                  "--mua-dermis/--mus-dermis: a semi-infinite dermis needs mu_a + mu_s > 0");
    if (p->paths == 0 || p->paths > (1ull << 40))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--paths: %llu is outside 1..2^40",
                          (unsigned long long)p->paths);
    if (p->channel_mask <= 0 || p->channel_mask > 7)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--channels: empty channel set");
    return SKIN_OK;
}

static skin_rgb_t rgb_from(const double *v) { return skin_rgb((float)v[0], (float)v[1], (float)v[2]); }

static skin_result_t scene_build(skin_context_t *ctx, const skin_slab_params_t *p, slab_scene_t *s)
{
    float t = (float)p->thickness_mm;
    s->z_bottom = isinf(p->dermis_thickness_mm) ? -INFINITY : (float)(-(p->thickness_mm + p->dermis_thickness_mm));
    skin_medium_layer_t layers[2];
    memset(layers, 0, sizeof layers);
    layers[0].z_top = 0.0f;
    layers[0].z_bottom = -t;
    layers[0].sigma_a = rgb_from(p->mu_a_epidermis);
    layers[0].sigma_s = rgb_from(p->mu_s_epidermis);
    layers[0].g = (float)p->g;
    layers[1].z_top = -t;
    layers[1].z_bottom = s->z_bottom;
    layers[1].sigma_a = rgb_from(p->mu_a_dermis);
    layers[1].sigma_s = rgb_from(p->mu_s_dermis);
    layers[1].g = (float)p->g;
    skin_medium_init_layered(&s->medium, SKIN_MEDIUM_LAYERED, layers, 2);
    const char *why = skin_medium_commit(&s->medium);
    if (why)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "slab: %s", why);
    s->top = skin_interface_make((skin_microfacet_distribution_t)p->distribution, (float)p->roughness, (float)p->ior,
                                 1.0f, SKIN_INTERFACE_IMPORTANCE);
    s->tracking.absorption = SKIN_TRACKING_ABSORB_WEIGHT;
    s->tracking.history_aware = 1;
    return SKIN_OK;
}

/* ---------------------------------------------------------------- one path */

/* Russian roulette on the largest weight: survive with probability max(w) / threshold. */
static int roulette(skin_rgb_t *w, skin_rng_t *rng)
{
    float q = skin_rgb_max(*w);
    if (q >= SLAB_ROULETTE_WEIGHT)
        return 1;
    float survive = q / SLAB_ROULETTE_WEIGHT;
    if (survive <= 0.0f || skin_rng_uniform(rng) >= survive)
        return 0;
    *w = skin_rgb_scale(*w, 1.0f / survive);
    return 1;
}

/*
 * Trace one packet. channel < 0: spectral tracking carries all channels; otherwise
 * delta tracking of that channel only (weight on the other channels stays 0).
 * Adds the path's contributions to rd/tt/specular (per channel). Returns 1 when the
 * path was given up after SLAB_MAX_SCATTERINGS, 0 otherwise.
 */
static int trace_path(const slab_scene_t *s, int channel, skin_rng_t *rng, skin_tracking_stats_t *stats,
                      float rd[3], float tt[3], float spec[3])
{
    uint32_t scatterings = 0;
    skin_rgb_t w = channel < 0 ? skin_rgb_splat(1.0f) : skin_rgb(channel == 0, channel == 1, channel == 2);
    /* Entry: the beam comes down along -z; wo points back up towards the source. */
    float u1 = skin_rng_uniform(rng), u2 = skin_rng_uniform(rng), u3 = skin_rng_uniform(rng);
    skin_interface_sample_t in = skin_interface_sample(&s->top, skin_vec3(0.0f, 0.0f, 1.0f), u1, u2, u3);
    if (in.flags & SKIN_INTERFACE_REFLECTION) {
        for (int c = 0; c < 3; ++c)
            spec[c] += w.v[c] * in.weight;
        return 0;
    }
    if (!(in.flags & SKIN_INTERFACE_TRANSMISSION))
        return 0; /* lost on the microsurface */
    w = skin_rgb_scale(w, in.weight);
    skin_vec3_t pos = skin_vec3(0.0f, 0.0f, 0.0f);
    skin_vec3_t dir = in.wi;

    for (;;) {
        /* Distance to the boundary plane ahead (none when going down into a semi-infinite dermis). */
        float t_max;
        if (dir.z > 0.0f)
            t_max = -pos.z / dir.z;
        else if (dir.z < 0.0f && !isinf(s->z_bottom))
            t_max = (s->z_bottom - pos.z) / dir.z;
        else
            t_max = INFINITY;
        skin_tracking_ray_t ray = {pos, dir, 0.0f, fmaxf(t_max, 0.0f)};
        skin_tracking_event_t ev;
        if (channel < 0)
            skin_tracking_spectral(&s->medium, &ray, w, &s->tracking, rng, stats, &ev);
        else
            skin_tracking_per_channel(&s->medium, &ray, channel, w, SKIN_TRACKING_ABSORB_WEIGHT, rng, stats, &ev);
        w = ev.throughput;

        if (ev.type == SKIN_TRACKING_SCATTER) {
            if (!roulette(&w, rng))
                return 0;
            if (++scatterings >= SLAB_MAX_SCATTERINGS)
                return 1;
            skin_phase_t phase = skin_phase_make(ev.coef.g);
            float v1 = skin_rng_uniform(rng), v2 = skin_rng_uniform(rng);
            pos = ev.p;
            dir = skin_phase_sample(&phase, dir, v1, v2).d_out;
            continue;
        }
        if (ev.type != SKIN_TRACKING_ESCAPE || isinf(ray.t_max))
            return 0; /* absorbed, or lost sideways in a non-scattering layer */

        /* At a boundary plane: sample the interface from inside. At the bottom the frame
         * is mirrored in z so that its normal (pointing out, -z) is the local +z. */
        int bottom = dir.z < 0.0f;
        skin_vec3_t d_local = bottom ? skin_vec3(dir.x, dir.y, -dir.z) : dir;
        float b1 = skin_rng_uniform(rng), b2 = skin_rng_uniform(rng), b3 = skin_rng_uniform(rng);
        skin_interface_sample_t out = skin_interface_sample(&s->top, skin_vec3_neg(d_local), b1, b2, b3);
        if (!out.flags)
            return 0;
        w = skin_rgb_scale(w, out.weight);
        if (out.flags & SKIN_INTERFACE_TRANSMISSION) {
            float *tally = bottom ? tt : rd;
            for (int c = 0; c < 3; ++c)
                tally[c] += w.v[c];
            return 0;
        }
        pos = skin_vec3(pos.x + dir.x * t_max, pos.y + dir.y * t_max, bottom ? s->z_bottom : 0.0f);
        dir = bottom ? skin_vec3(out.wi.x, out.wi.y, -out.wi.z) : out.wi;
        if (!roulette(&w, rng))
            return 0;
    }
}

/* ---------------------------------------------------------------- batches */

static void run_batch(const slab_scene_t *s, const skin_slab_params_t *p, int channel, uint64_t first,
                      uint64_t count, slab_tally_t *tally)
{
    skin_tracking_stats_t stats;
    memset(&stats, 0, sizeof stats);
    for (uint64_t i = first; i < first + count; ++i) {
        skin_rng_t rng = skin_rng_make(p->seed, i, (uint64_t)(channel + 1));
        float rd[3] = {0, 0, 0}, tt[3] = {0, 0, 0}, spec[3] = {0, 0, 0};
        tally->lost += (uint64_t)trace_path(s, channel, &rng, &stats, rd, tt, spec);
        for (int c = 0; c < 3; ++c) {
            tally->rd[c] += rd[c];
            tally->rd2[c] += (double)rd[c] * rd[c];
            tally->tt[c] += tt[c];
            tally->tt2[c] += (double)tt[c] * tt[c];
            tally->specular[c] += spec[c];
        }
    }
    tally->paths = count;
    tally->scatterings = stats.real_collisions;
    tally->nulls = stats.null_collisions;
    tally->done = 1;
}

/* Mean and standard error of the mean from a sum and a sum of squares over n samples. */
static void mean_stderr(double sum, double sum2, double n, double *mean, double *err)
{
    *mean = sum / n;
    double var = n > 1.0 ? (sum2 - sum * sum / n) / (n - 1.0) : 0.0;
    *err = sqrt(fmax(var, 0.0) / n);
}

skin_result_t skin_slab_run(skin_context_t *ctx, const skin_slab_params_t *p, skin_slab_result_t *out)
{
    memset(out, 0, sizeof *out);
    skin_result_t r = skin_slab_validate(ctx, p);
    if (r != SKIN_OK)
        return r;
    slab_scene_t scene;
    if ((r = scene_build(ctx, p, &scene)) != SKIN_OK)
        return r;

    /* Work list: one pass over the paths (spectral) or one per selected channel. */
    int channels[3], pass_count = 0;
    if (p->estimator == SKIN_SLAB_SPECTRAL)
        channels[pass_count++] = -1;
    else
        for (int c = 0; c < 3; ++c)
            if (p->channel_mask & (1 << c))
                channels[pass_count++] = c;
    uint64_t batches_per_pass = (p->paths + SLAB_BATCH - 1) / SLAB_BATCH;
    uint64_t batch_count = batches_per_pass * (uint64_t)pass_count;
    slab_tally_t *tallies = calloc(batch_count, sizeof *tallies);
    if (!tallies)
        return skin_error(ctx, SKIN_ERR_NOMEM, "--paths: cannot allocate %llu batch tallies",
                          (unsigned long long)batch_count);

    int threads = p->threads > 0 ? p->threads : omp_get_num_procs();
    skin_progress_begin(ctx->progress, "slab", p->paths * (uint64_t)pass_count);
    double t0 = skin_seconds();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long long b = 0; b < (long long)batch_count; ++b) {
        if (skin_context_interrupted(ctx))
            continue;
        int pass = (int)((uint64_t)b / batches_per_pass);
        uint64_t first = ((uint64_t)b % batches_per_pass) * SLAB_BATCH;
        uint64_t count = p->paths - first < SLAB_BATCH ? p->paths - first : SLAB_BATCH;
        run_batch(&scene, p, channels[pass], first, count, &tallies[b]);
        skin_progress_add(ctx->progress, count);
    }
    out->seconds = skin_seconds() - t0;
    skin_progress_end(ctx->progress);

    /* Reduce in batch order, per pass; a per-channel pass fills its own channel only. */
    for (int pass = 0; pass < pass_count; ++pass) {
        slab_tally_t sum;
        memset(&sum, 0, sizeof sum);
        for (uint64_t k = 0; k < batches_per_pass; ++k) {
            const slab_tally_t *t = &tallies[(uint64_t)pass * batches_per_pass + k];
            if (!t->done)
                continue;
            for (int c = 0; c < 3; ++c) {
                sum.rd[c] += t->rd[c];
                sum.rd2[c] += t->rd2[c];
                sum.tt[c] += t->tt[c];
                sum.tt2[c] += t->tt2[c];
                sum.specular[c] += t->specular[c];
            }
            sum.paths += t->paths;
            sum.scatterings += t->scatterings;
            sum.nulls += t->nulls;
            sum.lost += t->lost;
        }
        out->paths += sum.paths;
        out->scattering_events += sum.scatterings;
        out->null_events += sum.nulls;
        out->lost_paths += sum.lost;
        if (sum.paths == 0)
            continue;
        double n = (double)sum.paths;
        for (int c = 0; c < 3; ++c) {
            if (channels[pass] >= 0 && channels[pass] != c)
                continue;
            mean_stderr(sum.rd[c], sum.rd2[c], n, &out->rd[c], &out->rd_stderr[c]);
            mean_stderr(sum.tt[c], sum.tt2[c], n, &out->tt[c], &out->tt_stderr[c]);
            out->specular[c] = sum.specular[c] / n;
            out->absorbed[c] = 1.0 - out->rd[c] - out->tt[c] - out->specular[c];
        }
    }
    free(tallies);
    out->events_per_second =
        out->seconds > 0.0 ? (double)(out->scattering_events + out->null_events) / out->seconds : 0.0;
    if (skin_context_interrupted(ctx))
        return skin_error(ctx, SKIN_ERR_INTERRUPTED, "slab: interrupted after %llu paths",
                          (unsigned long long)out->paths);
    return SKIN_OK;
}
