/*
 * tracking.c — the majorant-segment walker and the estimators built on it (see
 * tracking.h for the estimators' equations and conventions).
 *
 * The walker is the only code that steps along a ray. In a segment [t0, t1) of rate
 * mu > 0 it draws t += -ln(1 - u) / mu; a draw at or past t1 is thrown away and the walk
 * restarts at t1 in the next segment with a fresh draw (the exponential is memoryless, so
 * this samples the piecewise-constant-rate Poisson process exactly). Every tentative
 * collision costs one coefficient lookup. The estimators below only read the points the
 * walker gives and choose real / null / scatter / absorb, so every estimator crosses
 * segment boundaries the same way.
 *
 * Invariants: weights stay finite when the segments' majorants bound sigma_t (the
 * iterators guarantee it); a walk ends at t_max, at the safety cap, or when its estimator
 * stops it. Units: scene units and coefficients per scene unit.
 */
#include "skin/tracking.h"

/* ---------------------------------------------------------------- the walker */

static float skin_tracking_segment_rate(const skin_majorant_segment_t *seg, skin_tracking_rate_t rate, int channel)
{
    switch (rate) {
    case SKIN_TRACKING_RATE_MAX:
        return skin_rgb_max(seg->sigma_maj);
    case SKIN_TRACKING_RATE_CHANNEL:
        return seg->sigma_maj.v[channel];
    case SKIN_TRACKING_RATE_RESIDUAL_MAX: {
        float mu = 0.0f;
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            float residual = seg->sigma_maj.v[c] - seg->sigma_min.v[c];
            mu = residual > mu ? residual : mu;
        }
        return mu;
    }
    case SKIN_TRACKING_RATE_RESIDUAL_CHANNEL:
        return seg->sigma_maj.v[channel] - seg->sigma_min.v[channel];
    }
    SKIN_ASSERT(0 && "unknown tracking rate");
    return 0.0f;
}

void skin_tracking_walker_init(skin_tracking_walker_t *w, const skin_medium_t *m, const skin_tracking_ray_t *ray,
                               skin_tracking_rate_t rate, int channel)
{
    SKIN_ASSERT(channel >= 0 && channel < SKIN_CHANNELS);
    w->medium = m;
    skin_medium_majorants_init(&w->iter, m, ray->origin, ray->dir, ray->t_min, ray->t_max);
    w->origin = ray->origin;
    w->dir = ray->dir;
    w->t = ray->t_min;
    w->t_max = ray->t_max;
    w->mu = 0.0f;
    w->in_segment = 0;
    w->rate = rate;
    w->channel = channel;
    w->steps = 0;
    w->truncated = 0;
    w->tau_control = skin_rgb_splat(0.0f);
    w->tau_majorant = skin_rgb_splat(0.0f);
}

/* The current segment is crossed to its end: add its control optical depth. */
static void skin_tracking_walker_finish_segment(skin_tracking_walker_t *w)
{
    float length = w->segment.t1 - w->segment.t0;
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        if (w->segment.sigma_min.v[c] > 0.0f)
            w->tau_control.v[c] += w->segment.sigma_min.v[c] * length;
        if (w->segment.sigma_maj.v[c] > 0.0f)
            w->tau_majorant.v[c] += w->segment.sigma_maj.v[c] * length;
    }
    w->t = w->segment.t1;
    w->in_segment = 0;
}

int skin_tracking_walker_next(skin_tracking_walker_t *w, skin_rng_t *rng, skin_tracking_stats_t *stats,
                              skin_tracking_point_t *pt)
{
    for (;;) {
        if (!w->in_segment) {
            if (!skin_medium_majorants_next(&w->iter, &w->segment)) {
                w->t = w->t_max;
                return 0;
            }
            stats->segments++;
            w->in_segment = 1;
            w->t = w->segment.t0;
            w->mu = skin_tracking_segment_rate(&w->segment, w->rate, w->channel);
            if (!(w->mu > 0.0f)) {
                skin_tracking_walker_finish_segment(w);
                continue;
            }
        }
        if (w->steps >= SKIN_TRACKING_MAX_STEPS) {
            w->truncated = 1;
            stats->truncated++;
            return 0;
        }
        /* Exponential step: 1 - u is exact in float and lies in (0, 1], and logf is about
         * twice as fast as log1pf here (the walk's single most expensive operation). */
        float u = skin_rng_uniform(rng);
        float t = w->t - logf(1.0f - u) / w->mu;
        if (!(t < w->segment.t1)) {
            skin_tracking_walker_finish_segment(w);
            continue;
        }
        w->t = t;
        w->steps++;
        pt->t = t;
        pt->p = skin_vec3_madd(w->origin, w->dir, t);
        pt->mu = w->mu;
        pt->segment = w->segment;
        skin_medium_sample_point(w->medium, pt->p, w->segment.region, &pt->coef);
        stats->lookups++;
        stats->casts += (uint64_t)skin_medium_lookup_casts(w->medium);
        return 1;
    }
}

/* ---------------------------------------------------------------- events */

static void skin_tracking_event_at(skin_tracking_event_t *ev, skin_tracking_event_type_t type,
                                   const skin_tracking_point_t *pt, skin_rgb_t throughput)
{
    ev->type = type;
    ev->t = pt->t;
    ev->p = pt->p;
    ev->coef = pt->coef;
    ev->throughput = throughput;
}

static void skin_tracking_event_escape(skin_tracking_event_t *ev, const skin_tracking_ray_t *ray,
                                       skin_rgb_t throughput)
{
    ev->type = SKIN_TRACKING_ESCAPE;
    ev->t = ray->t_max;
    ev->p = isfinite(ray->t_max) ? skin_vec3_madd(ray->origin, ray->dir, ray->t_max) : ray->origin;
    ev->coef.sigma_a = skin_rgb_splat(0.0f);
    ev->coef.sigma_s = skin_rgb_splat(0.0f);
    ev->coef.g = 0.0f;
    ev->coef.region = SKIN_MEDIUM_REGION_UNKNOWN;
    ev->throughput = throughput;
}

/* The walk hit the safety cap: end the path with nothing. */
static void skin_tracking_event_truncated(skin_tracking_event_t *ev, const skin_tracking_walker_t *w)
{
    ev->type = SKIN_TRACKING_ABSORB;
    ev->t = w->t;
    ev->p = skin_vec3_madd(w->origin, w->dir, w->t);
    skin_medium_sample_point(w->medium, ev->p, SKIN_MEDIUM_REGION_UNKNOWN, &ev->coef);
    ev->throughput = skin_rgb_splat(0.0f);
}

/* ---------------------------------------------------------------- delta tracking */

/* Walk `channel` with its own majorant until a real collision: 1 and *pt, or 0 at t_max. */
static int skin_tracking_delta_walk(skin_tracking_walker_t *w, int channel, skin_rng_t *rng,
                                    skin_tracking_stats_t *stats, skin_tracking_point_t *pt)
{
    while (skin_tracking_walker_next(w, rng, stats, pt)) {
        float sigma_t = pt->coef.sigma_a.v[channel] + pt->coef.sigma_s.v[channel];
        SKIN_ASSERT(sigma_t <= pt->mu * 1.001f + 1e-6f);
        if (skin_rng_uniform(rng) * pt->mu < sigma_t) {
            stats->real_collisions++;
            return 1;
        }
        stats->null_collisions++;
    }
    return 0;
}

void skin_tracking_delta(const skin_medium_t *m, const skin_tracking_ray_t *ray, int channel, skin_rng_t *rng,
                         skin_tracking_stats_t *stats, skin_tracking_event_t *ev)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    skin_tracking_walker_init(&w, m, ray, SKIN_TRACKING_RATE_CHANNEL, channel);
    if (skin_tracking_delta_walk(&w, channel, rng, stats, &pt))
        skin_tracking_event_at(ev, SKIN_TRACKING_COLLISION, &pt, skin_rgb_splat(1.0f));
    else if (w.truncated)
        skin_tracking_event_truncated(ev, &w);
    else
        skin_tracking_event_escape(ev, ray, skin_rgb_splat(1.0f));
}

/* ---------------------------------------------------------------- per-channel estimator */

skin_rgb_t skin_tracking_per_channel_begin(skin_rng_t *rng, int *channel)
{
    int c = (int)(skin_rng_uniform(rng) * (float)SKIN_CHANNELS);
    c = c < SKIN_CHANNELS ? c : SKIN_CHANNELS - 1;
    skin_rgb_t throughput = skin_rgb_splat(0.0f);
    throughput.v[c] = (float)SKIN_CHANNELS;
    *channel = c;
    return throughput;
}

void skin_tracking_per_channel(const skin_medium_t *m, const skin_tracking_ray_t *ray, int channel,
                               skin_rgb_t throughput, skin_tracking_absorption_t absorption, skin_rng_t *rng,
                               skin_tracking_stats_t *stats, skin_tracking_event_t *ev)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    skin_tracking_walker_init(&w, m, ray, SKIN_TRACKING_RATE_CHANNEL, channel);
    if (!skin_tracking_delta_walk(&w, channel, rng, stats, &pt)) {
        if (w.truncated)
            skin_tracking_event_truncated(ev, &w);
        else
            skin_tracking_event_escape(ev, ray, throughput);
        return;
    }
    float sigma_s = pt.coef.sigma_s.v[channel];
    float sigma_t = pt.coef.sigma_a.v[channel] + sigma_s;
    if (absorption == SKIN_TRACKING_ABSORB_WEIGHT) {
        throughput.v[channel] *= sigma_s / sigma_t;
        skin_tracking_event_at(ev, SKIN_TRACKING_SCATTER, &pt, throughput);
    } else if (skin_rng_uniform(rng) * sigma_t < sigma_s) {
        skin_tracking_event_at(ev, SKIN_TRACKING_SCATTER, &pt, throughput);
    } else {
        skin_tracking_event_at(ev, SKIN_TRACKING_ABSORB, &pt, throughput);
    }
}

/* ---------------------------------------------------------------- spectral tracking */

/* avg_c |sigma_c w_c| (history-aware) or avg_c |sigma_c|: the unnormalised event weight. */
static float skin_tracking_event_weight(skin_rgb_t sigma, skin_rgb_t w, int history_aware)
{
    float sum = 0.0f;
    for (int c = 0; c < SKIN_CHANNELS; c++)
        sum += fabsf(history_aware ? sigma.v[c] * w.v[c] : sigma.v[c]);
    return sum * (1.0f / (float)SKIN_CHANNELS);
}

/* w_c *= sigma_c / (mu P): the spectral-tracking weight update for the chosen event. */
static skin_rgb_t skin_tracking_reweight(skin_rgb_t w, skin_rgb_t sigma, float mu, float probability)
{
    float scale = 1.0f / (mu * probability);
    for (int c = 0; c < SKIN_CHANNELS; c++)
        w.v[c] *= sigma.v[c] * scale;
    return w;
}

void skin_tracking_spectral(const skin_medium_t *m, const skin_tracking_ray_t *ray, skin_rgb_t throughput,
                            const skin_tracking_options_t *opt, skin_rng_t *rng, skin_tracking_stats_t *stats,
                            skin_tracking_event_t *ev)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    int absorb_event = opt->absorption == SKIN_TRACKING_ABSORB_EVENT;
    skin_tracking_walker_init(&w, m, ray, SKIN_TRACKING_RATE_MAX, 0);
    while (skin_tracking_walker_next(&w, rng, stats, &pt)) {
        skin_rgb_t sigma_a = pt.coef.sigma_a, sigma_s = pt.coef.sigma_s;
        skin_rgb_t sigma_n = skin_rgb_add(skin_rgb_splat(pt.mu), skin_rgb_scale(skin_rgb_add(sigma_a, sigma_s), -1.0f));
        float weight_a = absorb_event ? skin_tracking_event_weight(sigma_a, throughput, opt->history_aware) : 0.0f;
        float weight_s = skin_tracking_event_weight(sigma_s, throughput, opt->history_aware);
        float weight_n = skin_tracking_event_weight(sigma_n, throughput, opt->history_aware);
        float total = weight_a + weight_s + weight_n;
        /* Zero throughput, or (folded) a pure absorber at its majorant: the path carries nothing. */
        if (!(total > 0.0f)) {
            stats->real_collisions++;
            skin_tracking_event_at(ev, SKIN_TRACKING_ABSORB, &pt, skin_rgb_splat(0.0f));
            return;
        }
        float xi = skin_rng_uniform(rng) * total;
        if (xi < weight_a) {
            stats->real_collisions++;
            throughput = skin_tracking_reweight(throughput, sigma_a, pt.mu, weight_a / total);
            skin_tracking_event_at(ev, SKIN_TRACKING_ABSORB, &pt, throughput);
            return;
        }
        if (xi < weight_a + weight_s) {
            stats->real_collisions++;
            throughput = skin_tracking_reweight(throughput, sigma_s, pt.mu, weight_s / total);
            skin_tracking_event_at(ev, SKIN_TRACKING_SCATTER, &pt, throughput);
            return;
        }
        stats->null_collisions++;
        throughput = skin_tracking_reweight(throughput, sigma_n, pt.mu, weight_n / total);
    }
    if (w.truncated)
        skin_tracking_event_truncated(ev, &w);
    else
        skin_tracking_event_escape(ev, ray, throughput);
}

/* ---------------------------------------------------------------- transmittance */

static int skin_tracking_all_zero(skin_rgb_t t) { return t.v[0] == 0.0f && t.v[1] == 0.0f && t.v[2] == 0.0f; }

/*
 * Ratio tracking (residual = 0) or residual ratio tracking (residual = 1) of the channels
 * in `mask` with one walk of the given rate: T_c *= 1 - (sigma_t,c - control_c) / mu at
 * every tentative collision, then T_c *= exp(-∫ control_c), control = sigma_min or 0.
 */
static skin_rgb_t skin_tracking_ratio_walk(const skin_medium_t *m, const skin_tracking_ray_t *ray, int residual,
                                           skin_tracking_rate_t rate, int channel, skin_rgb_t mask, skin_rng_t *rng,
                                           skin_tracking_stats_t *stats)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    skin_rgb_t transmittance = mask;
    skin_tracking_walker_init(&w, m, ray, rate, channel);
    while (skin_tracking_walker_next(&w, rng, stats, &pt)) {
        stats->null_collisions++;
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            float control = residual ? pt.segment.sigma_min.v[c] : 0.0f;
            float sigma = pt.coef.sigma_a.v[c] + pt.coef.sigma_s.v[c] - control;
            transmittance.v[c] *= 1.0f - sigma / pt.mu;
        }
        if (skin_tracking_all_zero(transmittance))
            return transmittance;
    }
    if (w.truncated)
        return skin_rgb_splat(0.0f);
    if (residual) {
        for (int c = 0; c < SKIN_CHANNELS; c++)
            transmittance.v[c] *= expf(-w.tau_control.v[c]);
    }
    return transmittance;
}

/*
 * Track-length (binary) estimate of the channels in `mask` with one walk: each channel
 * stops at the first tentative collision where u mu < sigma_t,c, one u shared by all.
 */
static skin_rgb_t skin_tracking_delta_binary_walk(const skin_medium_t *m, const skin_tracking_ray_t *ray,
                                                  skin_tracking_rate_t rate, int channel, skin_rgb_t mask,
                                                  skin_rng_t *rng, skin_tracking_stats_t *stats)
{
    skin_tracking_walker_t w;
    skin_tracking_point_t pt;
    skin_rgb_t alive = mask;
    skin_tracking_walker_init(&w, m, ray, rate, channel);
    while (skin_tracking_walker_next(&w, rng, stats, &pt)) {
        float threshold = skin_rng_uniform(rng) * pt.mu;
        int stopped = 0;
        for (int c = 0; c < SKIN_CHANNELS; c++) {
            if (alive.v[c] != 0.0f && threshold < pt.coef.sigma_a.v[c] + pt.coef.sigma_s.v[c]) {
                alive.v[c] = 0.0f;
                stopped = 1;
            }
        }
        if (stopped)
            stats->real_collisions++;
        else
            stats->null_collisions++;
        if (skin_tracking_all_zero(alive))
            return alive;
    }
    return w.truncated ? skin_rgb_splat(0.0f) : alive;
}

/* One estimator walk over the channels in `mask`. */
static skin_rgb_t skin_tracking_transmittance_walk(const skin_medium_t *m, const skin_tracking_ray_t *ray,
                                                   skin_tracking_transmittance_estimator_t estimator,
                                                   int per_channel, int channel, skin_rgb_t mask, skin_rng_t *rng,
                                                   skin_tracking_stats_t *stats)
{
    switch (estimator) {
    case SKIN_TRACKING_RATIO:
        return skin_tracking_ratio_walk(m, ray, 0, per_channel ? SKIN_TRACKING_RATE_CHANNEL : SKIN_TRACKING_RATE_MAX,
                                        channel, mask, rng, stats);
    case SKIN_TRACKING_RESIDUAL_RATIO:
        return skin_tracking_ratio_walk(
            m, ray, 1, per_channel ? SKIN_TRACKING_RATE_RESIDUAL_CHANNEL : SKIN_TRACKING_RATE_RESIDUAL_MAX, channel,
            mask, rng, stats);
    case SKIN_TRACKING_DELTA_BINARY:
        return skin_tracking_delta_binary_walk(
            m, ray, per_channel ? SKIN_TRACKING_RATE_CHANNEL : SKIN_TRACKING_RATE_MAX, channel, mask, rng, stats);
    }
    SKIN_ASSERT(0 && "unknown transmittance estimator");
    return skin_rgb_splat(0.0f);
}

skin_rgb_t skin_tracking_transmittance(const skin_medium_t *m, const skin_tracking_ray_t *ray,
                                       skin_tracking_transmittance_estimator_t estimator,
                                       skin_tracking_majorant_t majorant, skin_rng_t *rng,
                                       skin_tracking_stats_t *stats)
{
    SKIN_ASSERT(isfinite(ray->t_max) || !(ray->t_max > ray->t_min));
    if (majorant == SKIN_TRACKING_MAJORANT_MAX)
        return skin_tracking_transmittance_walk(m, ray, estimator, 0, 0, skin_rgb_splat(1.0f), rng, stats);
    skin_rgb_t transmittance;
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        skin_rgb_t mask = skin_rgb_splat(0.0f);
        mask.v[c] = 1.0f;
        transmittance.v[c] = skin_tracking_transmittance_walk(m, ray, estimator, 1, c, mask, rng, stats).v[c];
    }
    return transmittance;
}
