/*
 * tracking.h — free-flight sampling and transmittance estimators in media (SPEC §6).
 *
 * One routine walks majorant segments: the walker (skin_tracking_walker_*). Given a
 * sampling rate mu per segment (chosen from the segment's sigma_maj / sigma_min by a
 * skin_tracking_rate_t), it draws exponential steps of rate mu; a step that lands past
 * the segment's end is discarded and a fresh one is drawn from the next segment's start
 * (memoryless restart, as pbrt-v4's SampleT_maj); segments with mu = 0 are crossed
 * without a draw. At each tentative collision it looks the coefficients up and hands the
 * point to its caller, an estimator:
 *
 *   skin_tracking_delta          delta tracking (Woodcock) on one channel, majorant
 *                                sigma_maj[c]: the first real collision (COLLISION, with
 *                                the coefficients there) or ESCAPE at t_max. Analog: the
 *                                caller decides scatter or absorb.
 *   skin_tracking_spectral       spectral tracking (Kutz et al. 2017, "Spectral and
 *                                decomposition tracking for rendering heterogeneous
 *                                volumes"): one path for all channels, scalar majorant
 *                                mu = max_c sigma_maj[c], null coefficient
 *                                sigma_n,c = mu - sigma_t,c. At a tentative collision event
 *                                x in {a, s, n} is chosen with P_x ∝ avg_c |sigma_x,c w_c|
 *                                (history-aware, w the path throughput before the event) or
 *                                ∝ avg_c |sigma_x,c| (history-free), and the throughput is
 *                                updated w_c *= sigma_x,c / (mu P_x). Absorption is either
 *                                an event (ABSORB ends the path: the estimator with P_a) or
 *                                folded into the weights (only s and n are chosen; the
 *                                missing sigma_a lowers the weights): both are unbiased
 *                                because absorbed paths carry no emission here.
 *   skin_tracking_per_channel    the wavelength-dependent alternative: the path picks one
 *                                channel uniformly (skin_tracking_per_channel_begin, weight
 *                                3 on it and 0 on the others: the one-sample estimator of
 *                                each channel with probability 1/3) and delta-tracks it with
 *                                that channel's majorant; absorption as event or weight
 *                                (w_c *= sigma_s,c / sigma_t,c at every real collision).
 *   skin_tracking_transmittance  T_c = exp(-∫ sigma_t,c dt) over [t_min, t_max]:
 *                                RATIO          ratio tracking, T *= 1 - sigma_t / mu;
 *                                RESIDUAL_RATIO residual ratio tracking (Novák et al. 2014)
 *                                               with the segment's sigma_min as control:
 *                                               T = exp(-∫ sigma_min) × ratio tracking of
 *                                               the residual with rate sigma_maj - sigma_min
 *                                               (exact, zero variance, where sigma_t is
 *                                               constant over a segment);
 *                                DELTA          the track-length (binary) estimator: 1 if
 *                                               delta tracking escapes, 0 otherwise.
 *                                Majorant: MAX runs one pass for all channels with the
 *                                max-channel rate (DELTA couples the channels through one
 *                                uniform per tentative collision, each channel's marginal
 *                                being exact delta tracking); PER_CHANNEL runs one pass per
 *                                channel with that channel's own rate (fewer steps on the
 *                                thin channels, three walks).
 *
 * Estimators return events and never decide what they mean (the integrator and the slab
 * simulator do); Russian roulette is the caller's business. t_max must be finite for the
 * transmittance estimators (the caller clips the ray to the medium), and may be +INFINITY
 * for free flights in a medium that absorbs or scatters in every channel far away.
 * A safety cap (SKIN_TRACKING_MAX_STEPS tentative collisions per call) keeps a
 * malformed medium from hanging a render: a flight that hits it ends as ABSORB with zero
 * throughput and a transmittance as zero, counted in stats.truncated.
 *
 * Units: lengths in scene units along unit directions, coefficients per scene unit (see
 * medium.h). Statistics are a plain struct the caller owns (one per thread) and the
 * estimators add to; in ratio-type estimators every tentative collision counts as null.
 */
#ifndef SKIN_TRACKING_H
#define SKIN_TRACKING_H

#include "skin/compat.h"
#include "skin/medium.h"
#include "skin/rng.h"
#include "skin/vecmath.h"

SKIN_EXTERN_C_BEGIN

#define SKIN_TRACKING_MAX_STEPS (1u << 24)

/* A ray segment: origin + t dir for t in [t_min, t_max]; dir is a unit vector. */
typedef struct skin_tracking_ray {
    skin_vec3_t origin; /* scene units */
    skin_vec3_t dir;    /* unit length */
    float t_min, t_max; /* scene units along dir, t_min <= t_max */
} skin_tracking_ray_t;

/* Work counters, owned by the caller (per thread) and only ever added to. */
typedef struct skin_tracking_stats {
    uint64_t real_collisions; /* tentative collisions taken as real (scatter, absorb, binary stop) */
    uint64_t null_collisions; /* tentative collisions passed through (all of them in ratio tracking) */
    uint64_t lookups;         /* coefficient queries (skin_medium_sample_point calls) */
    uint64_t segments;        /* majorant segments visited, vacuum ones included */
    uint64_t truncated;       /* calls stopped by SKIN_TRACKING_MAX_STEPS */
    uint64_t casts;           /* ray casts made by those lookups (uv medium: 2 each) */
} skin_tracking_stats_t;

/* How the walker picks its exponential rate mu from a segment. */
typedef enum skin_tracking_rate {
    SKIN_TRACKING_RATE_MAX = 0,         /* mu = max_c sigma_maj[c] */
    SKIN_TRACKING_RATE_CHANNEL,         /* mu = sigma_maj[channel] */
    SKIN_TRACKING_RATE_RESIDUAL_MAX,    /* mu = max_c (sigma_maj[c] - sigma_min[c]) */
    SKIN_TRACKING_RATE_RESIDUAL_CHANNEL /* mu = sigma_maj[channel] - sigma_min[channel] */
} skin_tracking_rate_t;

/* A tentative collision handed out by the walker. */
typedef struct skin_tracking_point {
    float t;                         /* ray parameter, scene units */
    skin_vec3_t p;                   /* origin + t dir */
    float mu;                        /* the rate it was sampled with, per scene unit */
    skin_majorant_segment_t segment; /* the segment it lies in */
    skin_medium_coefficients_t coef; /* coefficients at p */
} skin_tracking_point_t;

/* The walker's state: one per flight, on the stack. */
typedef struct skin_tracking_walker {
    const skin_medium_t *medium;     /* not owned */
    skin_majorant_iter_t iter;       /* the medium's majorant iterator over the ray */
    skin_majorant_segment_t segment; /* current segment (valid when in_segment) */
    skin_vec3_t origin, dir;         /* the ray */
    float t;                         /* current ray parameter */
    float t_max;                     /* end of the ray segment */
    float mu;                        /* rate on the current segment, per scene unit */
    int in_segment;                  /* non-zero while a segment is being walked */
    skin_tracking_rate_t rate;       /* how mu is chosen */
    int channel;                     /* channel of the _CHANNEL rates */
    uint32_t steps;                  /* tentative collisions so far (safety cap) */
    int truncated;                   /* non-zero once the cap stopped the walk */
    skin_rgb_t tau_control;          /* ∫ sigma_min dt over the segments fully crossed */
    skin_rgb_t tau_majorant;         /* ∫ sigma_maj dt over the segments fully crossed, per channel */
} skin_tracking_walker_t;

typedef enum skin_tracking_event_type {
    SKIN_TRACKING_ESCAPE = 0, /* reached t_max */
    SKIN_TRACKING_COLLISION,  /* delta tracking: a real collision, meaning left to the caller */
    SKIN_TRACKING_SCATTER,    /* scatter at p: sample the phase function there */
    SKIN_TRACKING_ABSORB      /* the path ends at p */
} skin_tracking_event_type_t;

typedef struct skin_tracking_event {
    skin_tracking_event_type_t type;
    float t;                         /* where: ray parameter (t_max for ESCAPE) */
    skin_vec3_t p;                   /* origin + t dir (the origin for an infinite escape) */
    skin_medium_coefficients_t coef; /* coefficients at p (zero for ESCAPE) */
    skin_rgb_t throughput;           /* path throughput after the event, unitless */
} skin_tracking_event_t;

typedef enum skin_tracking_absorption {
    SKIN_TRACKING_ABSORB_EVENT = 0, /* absorption is an event that ends the path */
    SKIN_TRACKING_ABSORB_WEIGHT     /* absorption only lowers weights; paths end by escape (or RR) */
} skin_tracking_absorption_t;

typedef struct skin_tracking_options {
    skin_tracking_absorption_t absorption;
    int history_aware; /* non-zero: P_x ∝ avg |sigma_x w| (Kutz §5.1); zero: ∝ avg sigma_x */
} skin_tracking_options_t;

typedef enum skin_tracking_transmittance_estimator {
    SKIN_TRACKING_RATIO = 0,
    SKIN_TRACKING_RESIDUAL_RATIO,
    SKIN_TRACKING_DELTA_BINARY
} skin_tracking_transmittance_estimator_t;

typedef enum skin_tracking_majorant {
    SKIN_TRACKING_MAJORANT_MAX = 0,  /* one pass, max-channel rate */
    SKIN_TRACKING_MAJORANT_PER_CHANNEL /* one pass per channel, own rate */
} skin_tracking_majorant_t;

/* ---------------------------------------------------------------- the walker */

void skin_tracking_walker_init(skin_tracking_walker_t *w, const skin_medium_t *m, const skin_tracking_ray_t *ray,
                               skin_tracking_rate_t rate, int channel);

/* The next tentative collision: 1 and *pt filled, or 0 at t_max (or at the safety cap). */
int skin_tracking_walker_next(skin_tracking_walker_t *w, skin_rng_t *rng, skin_tracking_stats_t *stats,
                              skin_tracking_point_t *pt);

/* ---------------------------------------------------------------- free flights */

/* Delta tracking on `channel`: COLLISION or ESCAPE; throughput (1, 1, 1). */
void skin_tracking_delta(const skin_medium_t *m, const skin_tracking_ray_t *ray, int channel, skin_rng_t *rng,
                         skin_tracking_stats_t *stats, skin_tracking_event_t *ev);

/* Spectral tracking from path throughput `throughput`: SCATTER, ABSORB or ESCAPE. */
void skin_tracking_spectral(const skin_medium_t *m, const skin_tracking_ray_t *ray, skin_rgb_t throughput,
                            const skin_tracking_options_t *opt, skin_rng_t *rng, skin_tracking_stats_t *stats,
                            skin_tracking_event_t *ev);

/* Start a per-channel path: picks *channel uniformly, returns its initial throughput (3 e_c). */
skin_rgb_t skin_tracking_per_channel_begin(skin_rng_t *rng, int *channel);

/* One per-channel flight on the path's channel: SCATTER, ABSORB or ESCAPE. */
void skin_tracking_per_channel(const skin_medium_t *m, const skin_tracking_ray_t *ray, int channel,
                               skin_rgb_t throughput, skin_tracking_absorption_t absorption, skin_rng_t *rng,
                               skin_tracking_stats_t *stats, skin_tracking_event_t *ev);

/* ---------------------------------------------------------------- transmittance */

/* An unbiased estimate of exp(-∫ sigma_t,c dt) per channel over [t_min, t_max] (finite). */
skin_rgb_t skin_tracking_transmittance(const skin_medium_t *m, const skin_tracking_ray_t *ray,
                                       skin_tracking_transmittance_estimator_t estimator,
                                       skin_tracking_majorant_t majorant, skin_rng_t *rng,
                                       skin_tracking_stats_t *stats);

SKIN_EXTERN_C_END

#endif
