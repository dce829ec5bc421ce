/*
 * metrics.h — image comparison for `skinvdb compare` and the mode comparisons (SPEC §8).
 *
 * Both images must have the same size; the compared channels are chosen by name (R, G,
 * B by default: the beauty of a render). Definitions, over every compared value v of
 * image a against reference b (n values):
 *   RMSE           sqrt(Σ (a - b)² / n)
 *   relative MSE   Σ (a - b)² / (b² + 0.01) / n   (Rousselle et al. 2011's form)
 *   PSNR           20 log10(peak / RMSE), peak = the reference's largest value (1 if it is
 *                  below 1); +inf for identical images
 *   SSIM           Wang et al. 2004 on luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of the
 *                  values clamped to [0, 1] and sRGB-encoded, 11 × 11 Gaussian window
 *                  (σ = 1.5), C1 = (0.01)², C2 = (0.03)², mean over every pixel whose
 *                  window fits inside the image (the whole image when smaller than 11 px)
 *   mean / max absolute difference
 * Non-finite values in either image are an error (they would make every metric NaN).
 *
 * Noise of a renderer without a reference (skin_metrics_noise; SPEC §6's figure of merit):
 * a and b are two renders that differ only in the seed. Per pixel and channel,
 * var = (a - b)² / 2 is an unbiased estimate of one render's variance; relative to
 * ((a + b) / 2)² + 1e-4 it is that pixel's relative variance, and relvar is its mean over
 * the object's pixels: those with depth.Z > 0 in a (skinvdb's depth AOV), else those with
 * alpha A > 0.5 in a (a renderer with a transparent film, e.g. Cycles), else every pixel.
 * Efficiency is then 1 / (relvar × seconds of one render).
 */
#ifndef SKIN_METRICS_H
#define SKIN_METRICS_H

#include "skin/context.h"
#include "skin/image.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_metrics {
    double rmse;
    double relative_mse;
    double psnr;          /* dB; INFINITY when identical */
    double ssim;          /* in [-1, 1]; 1 when identical */
    double mean_abs;
    double max_abs;
    long long values;     /* values compared */
} skin_metrics_t;

/* Compare channels `names[0..count)` of a against the reference b (same names in both;
 * count 3 and names NULL mean R, G, B, or the first three channels when those are absent).
 * `a_name`, `b_name` name the images in messages. */
skin_result_t skin_metrics_compare(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                   const skin_image_t *b, const char *b_name, const char *const *names, int count,
                                   skin_metrics_t *out);

typedef struct skin_metrics_noise {
    double relvar;         /* mean relative variance over the masked pixels and the channels */
    double relvar_rgb[3];  /* per channel (R, G, B) */
    double mean_rgb[3];    /* mean of (a + b) / 2 over the masked pixels, per channel */
    long long pixels;      /* pixels in the mask */
    const char *mask;      /* "depth.Z", "A" or "all": what chose the pixels (static string) */
} skin_metrics_noise_t;

/* The noise of one render from two that differ only in the seed: channels names[0..3)
 * (NULL: R, G, B, or the first three), the mask as described above. Errors: sizes differ,
 * a channel missing, non-finite values, an empty mask. */
skin_result_t skin_metrics_noise(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                 const skin_image_t *b, const char *b_name, const char *const *names,
                                 skin_metrics_noise_t *out);

/* A heat map of |a - b| (luminance of the per-channel absolute differences) as an RGB image:
 * black 0 → red → yellow → white at `scale` (scale <= 0: the largest difference). */
skin_result_t skin_metrics_heatmap(skin_context_t *ctx, const skin_image_t *a, const skin_image_t *b,
                                   double scale, skin_image_t *out);

SKIN_EXTERN_C_END

#endif
