/*
 * stats.h — statistics the Monte Carlo tests share: Pearson's chi-square as a normal score
 * Gauss-Legendre nodes for integrating a pdf over a histogram cell, and a per-channel
 * accumulator of samples (mean and standard error).
 */
#ifndef SKIN_TEST_STATS_H
#define SKIN_TEST_STATS_H

#include <math.h>

#include "skin/vecmath.h"

/* 5-point Gauss-Legendre nodes and weights on [-1, 1]. */
static const double gl_x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                               0.9061798459386640};
static const double gl_w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                               0.2369268850561891};

/* Pearson's statistic over cells with expectation >= 5 (the rest pooled into one), as a
 * Wilson-Hilferty normal score; *impossible counts samples in cells of zero probability. */
static inline double chi2_score(const double *observed, const double *expected, int cells, int *dof, int *impossible)
{
    double chi2 = 0.0, pool_obs = 0.0, pool_exp = 0.0;
    int k = 0;
    *impossible = 0;
    for (int c = 0; c < cells; c++) {
        if (expected[c] <= 0.0) {
            *impossible += observed[c] > 0.0;
            continue;
        }
        if (expected[c] < 5.0) {
            pool_obs += observed[c];
            pool_exp += expected[c];
            continue;
        }
        chi2 += (observed[c] - expected[c]) * (observed[c] - expected[c]) / expected[c];
        k++;
    }
    if (pool_exp >= 5.0) {
        chi2 += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        k++;
    }
    *dof = k - 1;
    double v = 2.0 / (9.0 * *dof);
    return (cbrt(chi2 / *dof) - (1.0 - v)) / sqrt(v);
}

/* Per-channel sum and sum of squares of Monte Carlo samples. */
typedef struct accumulator {
    double sum[SKIN_CHANNELS], sum2[SKIN_CHANNELS];
    long n;
} accumulator_t;

static inline void acc_add(accumulator_t *a, skin_rgb_t x)
{
    for (int c = 0; c < SKIN_CHANNELS; c++) {
        a->sum[c] += x.v[c];
        a->sum2[c] += (double)x.v[c] * x.v[c];
    }
    a->n++;
}

static inline double acc_mean(const accumulator_t *a, int c) { return a->sum[c] / (double)a->n; }

/* Standard error of the mean. */
static inline double acc_se(const accumulator_t *a, int c)
{
    double mean = acc_mean(a, c), var = a->sum2[c] / (double)a->n - mean * mean;
    return sqrt((var > 0.0 ? var : 0.0) / (double)(a->n - 1));
}

#endif
