/*
 * rng.h — the per-path random number generator (PCG32, O'Neill 2014).
 *
 * State lives in the path, never in a global. A path is seeded from
 * (user seed, pixel or photon index, sample index) through a 64-bit mix, so any
 * scheduling of paths over threads gives bit-identical results.
 */
#ifndef SKIN_RNG_H
#define SKIN_RNG_H

#include "skin/compat.h"

typedef struct skin_rng {
    uint64_t state; /* LCG state */
    uint64_t inc;   /* stream selector, always odd */
} skin_rng_t;

/* SplitMix64 finaliser: a bijective avalanche mix of 64 bits. */
SKIN_DEVICE uint64_t skin_hash64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

SKIN_DEVICE uint32_t skin_rng_next_u32(skin_rng_t *rng)
{
    uint64_t old = rng->state;
    rng->state = old * 6364136223846793005ull + rng->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

/* Seed a path: `seed` is the user's, `index` a pixel or photon id, `sample` the pass. */
SKIN_DEVICE skin_rng_t skin_rng_make(uint64_t seed, uint64_t index, uint64_t sample)
{
    skin_rng_t rng;
    uint64_t h = skin_hash64(seed ^ skin_hash64(index ^ skin_hash64(sample + 0x632be59bd9b4e019ull)));
    rng.state = 0u;
    rng.inc = (skin_hash64(h + 1u) << 1u) | 1u;
    skin_rng_next_u32(&rng);
    rng.state += h;
    skin_rng_next_u32(&rng);
    return rng;
}

/* Uniform float in [0, 1): 24 random mantissa bits, never 1. */
SKIN_DEVICE float skin_rng_uniform(skin_rng_t *rng)
{
    return (float)(skin_rng_next_u32(rng) >> 8) * (1.0f / 16777216.0f);
}

/* Uniform double in [0, 1) with 53 random bits (host-side statistics, LUT sampling). */
SKIN_DEVICE double skin_rng_uniform_double(skin_rng_t *rng)
{
    uint64_t hi = skin_rng_next_u32(rng) >> 5, lo = skin_rng_next_u32(rng) >> 6;
    return ((double)hi * 67108864.0 + (double)lo) * (1.0 / 9007199254740992.0);
}

#endif
