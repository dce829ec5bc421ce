/*
 * metrics.c — RMSE, relative MSE, PSNR, SSIM and heat maps (see metrics.h).
 */
#include "skin/metrics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SSIM_RADIUS 5 /* 11 × 11 window */
#define SSIM_SIGMA 1.5

/* Resolve the compared channels in both images. */
static skin_result_t resolve_channels(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                      const skin_image_t *b, const char *b_name, const char *const *names,
                                      int count, int *ia, int *ib)
{
    static const char *const rgb[3] = {"R", "G", "B"};
    if (!names) {
        names = rgb;
        count = 3;
        if (skin_image_find_channel(a, "R") < 0 || skin_image_find_channel(b, "R") < 0) {
            if (a->channels < 3 || b->channels < 3)
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: needs channels R, G, B (or three channels)",
                                  a->channels < 3 ? a_name : b_name);
            for (int c = 0; c < 3; ++c)
                ia[c] = ib[c] = c;
            return SKIN_OK;
        }
    }
    for (int c = 0; c < count; ++c) {
        ia[c] = skin_image_find_channel(a, names[c]);
        ib[c] = skin_image_find_channel(b, names[c]);
        if (ia[c] < 0 || ib[c] < 0)
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no channel '%s'", ia[c] < 0 ? a_name : b_name,
                              names[c]);
    }
    return SKIN_OK;
}

static skin_result_t size_mismatch(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                   const skin_image_t *b, const char *b_name)
{
    return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: %dx%d does not match %s (%dx%d)", a_name, a->width, a->height,
                      b_name, b->width, b->height);
}

static double srgb_encode(double v)
{
    v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

/* Display luminance of pixel p (channels ch[0..2], or a grey one when count == 1). */
static double display_luma(const skin_image_t *img, size_t p, const int *ch, int count)
{
    const float *px = img->pixels + p * (size_t)img->channels;
    if (count < 3)
        return srgb_encode(px[ch[0]]);
    return 0.2126 * srgb_encode(px[ch[0]]) + 0.7152 * srgb_encode(px[ch[1]]) + 0.0722 * srgb_encode(px[ch[2]]);
}

/* Mean SSIM of two luminance planes (w × h) with a separable Gaussian window. */
static double ssim_planes(const double *x, const double *y, int w, int h)
{
    int r = SSIM_RADIUS;
    if (w < 2 * r + 1 || h < 2 * r + 1)
        r = (w < h ? w : h) / 2;
    double kernel[2 * SSIM_RADIUS + 1], ksum = 0.0;
    for (int i = -r; i <= r; ++i)
        ksum += kernel[i + r] = exp(-0.5 * i * i / (SSIM_SIGMA * SSIM_SIGMA));
    for (int i = 0; i < 2 * r + 1; ++i)
        kernel[i] /= ksum;
    const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    double total = 0.0;
    long long count = 0;
    for (int cy = r; cy < h - r; ++cy)
        for (int cx = r; cx < w - r; ++cx) {
            double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
            for (int j = -r; j <= r; ++j)
                for (int i = -r; i <= r; ++i) {
                    double k = kernel[i + r] * kernel[j + r];
                    size_t p = (size_t)(cy + j) * (size_t)w + (size_t)(cx + i);
                    mx += k * x[p], my += k * y[p];
                    sxx += k * x[p] * x[p], syy += k * y[p] * y[p], sxy += k * x[p] * y[p];
                }
            double vx = sxx - mx * mx, vy = syy - my * my, cxy = sxy - mx * my;
            total += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
            ++count;
        }
    return count ? total / (double)count : 1.0;
}

skin_result_t skin_metrics_compare(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                   const skin_image_t *b, const char *b_name, const char *const *names, int count,
                                   skin_metrics_t *out)
{
    memset(out, 0, sizeof *out);
    if (a->width != b->width || a->height != b->height)
        return size_mismatch(ctx, a, a_name, b, b_name);
    if (count < 0 || count > SKIN_IMAGE_MAX_CHANNELS)
        return skin_error(ctx, SKIN_ERR_USAGE, "compare: bad channel count %d", count);
    int ia[SKIN_IMAGE_MAX_CHANNELS], ib[SKIN_IMAGE_MAX_CHANNELS];
    skin_result_t r = resolve_channels(ctx, a, a_name, b, b_name, names, count, ia, ib);
    if (r != SKIN_OK)
        return r;
    if (!names)
        count = 3;
    size_t pixels = (size_t)a->width * (size_t)a->height;
    double sq = 0.0, rel = 0.0, abs_sum = 0.0, max_abs = 0.0, peak = 1.0;
    for (size_t p = 0; p < pixels; ++p)
        for (int c = 0; c < count; ++c) {
            double va = a->pixels[p * (size_t)a->channels + (size_t)ia[c]];
            double vb = b->pixels[p * (size_t)b->channels + (size_t)ib[c]];
            if (!isfinite(va) || !isfinite(vb))
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: non-finite value at pixel (%zu, %zu)",
                                  isfinite(va) ? b_name : a_name, p % (size_t)a->width, p / (size_t)a->width);
            double d = va - vb;
            sq += d * d;
            rel += d * d / (vb * vb + 0.01);
            abs_sum += fabs(d);
            max_abs = fmax(max_abs, fabs(d));
            peak = fmax(peak, vb);
        }
    double n = (double)pixels * (double)count;
    out->values = (long long)n;
    out->rmse = sqrt(sq / n);
    out->relative_mse = rel / n;
    out->mean_abs = abs_sum / n;
    out->max_abs = max_abs;
    out->psnr = out->rmse > 0.0 ? 20.0 * log10(peak / out->rmse) : INFINITY;

    double *x = malloc(pixels * sizeof *x), *y = malloc(pixels * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return skin_error(ctx, SKIN_ERR_NOMEM, "%s: out of memory for SSIM", a_name);
    }
    int luma_channels = count >= 3 ? 3 : 1;
    for (size_t p = 0; p < pixels; ++p) {
        x[p] = display_luma(a, p, ia, luma_channels);
        y[p] = display_luma(b, p, ib, luma_channels);
    }
    out->ssim = sq == 0.0 ? 1.0 : ssim_planes(x, y, a->width, a->height);
    free(x);
    free(y);
    return SKIN_OK;
}

skin_result_t skin_metrics_noise(skin_context_t *ctx, const skin_image_t *a, const char *a_name,
                                 const skin_image_t *b, const char *b_name, const char *const *names,
                                 skin_metrics_noise_t *out)
{
    memset(out, 0, sizeof *out);
    if (a->width != b->width || a->height != b->height)
        return size_mismatch(ctx, a, a_name, b, b_name);
    int ia[3], ib[3];
    skin_result_t r = resolve_channels(ctx, a, a_name, b, b_name, names, 3, ia, ib);
    if (r != SKIN_OK)
        return r;
    int mask = skin_image_find_channel(a, "depth.Z");
    double threshold = 0.0;
    out->mask = "depth.Z";
    if (mask < 0) {
        mask = skin_image_find_channel(a, "A");
        threshold = 0.5;
        out->mask = mask < 0 ? "all" : "A";
    }
    size_t pixels = (size_t)a->width * (size_t)a->height;
    double sum[3] = {0.0, 0.0, 0.0}, mean[3] = {0.0, 0.0, 0.0};
    long long n = 0;
    for (size_t p = 0; p < pixels; ++p) {
        const float *pa = a->pixels + p * (size_t)a->channels, *pb = b->pixels + p * (size_t)b->channels;
        if (mask >= 0 && !(pa[mask] > threshold))
            continue;
        for (int c = 0; c < 3; ++c) {
            double va = pa[ia[c]], vb = pb[ib[c]];
            if (!isfinite(va) || !isfinite(vb))
                return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: non-finite value at pixel (%zu, %zu)",
                                  isfinite(va) ? b_name : a_name, p % (size_t)a->width, p / (size_t)a->width);
            double m = 0.5 * (va + vb);
            sum[c] += 0.5 * (va - vb) * (va - vb) / (m * m + 1e-4);
            mean[c] += m;
        }
        ++n;
    }
    if (n == 0)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "%s: no object pixels (%s mask is empty)", a_name, out->mask);
    for (int c = 0; c < 3; ++c) {
        out->relvar_rgb[c] = sum[c] / (double)n;
        out->mean_rgb[c] = mean[c] / (double)n;
        out->relvar += out->relvar_rgb[c] / 3.0;
    }
    out->pixels = n;
    return SKIN_OK;
}

skin_result_t skin_metrics_heatmap(skin_context_t *ctx, const skin_image_t *a, const skin_image_t *b,
                                   double scale, skin_image_t *out)
{
    memset(out, 0, sizeof *out);
    int ia[3], ib[3];
    skin_result_t r = resolve_channels(ctx, a, "a", b, "b", NULL, 3, ia, ib);
    if (r != SKIN_OK)
        return r;
    if ((r = skin_image_create(ctx, out, a->width, a->height, 3, NULL)) != SKIN_OK)
        return r;
    size_t pixels = (size_t)a->width * (size_t)a->height;
    double largest = 0.0;
    for (int pass = 0; pass < 2; ++pass)
        for (size_t p = 0; p < pixels; ++p) {
            double d = 0.0;
            const double w[3] = {0.2126, 0.7152, 0.0722};
            for (int c = 0; c < 3; ++c)
                d += w[c] * fabs((double)a->pixels[p * (size_t)a->channels + (size_t)ia[c]] -
                                 (double)b->pixels[p * (size_t)b->channels + (size_t)ib[c]]);
            if (pass == 0) {
                largest = fmax(largest, d);
                continue;
            }
            double s = scale > 0.0 ? scale : largest;
            double t = s > 0.0 ? fmin(1.0, d / s) : 0.0;
            float *px = out->pixels + 3 * p;
            px[0] = (float)fmin(1.0, 3.0 * t);        /* black → red */
            px[1] = (float)fmin(1.0, fmax(0.0, 3.0 * t - 1.0)); /* → yellow */
            px[2] = (float)fmax(0.0, 3.0 * t - 2.0);  /* → white */
        }
    return SKIN_OK;
}
