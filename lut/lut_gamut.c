/*
 * lut_gamut.c — texels the table cannot reproduce (hair, stubble, baked shadows): the
 * gamut mask and its fallback (lut_invert.h, SPEC §7, issue 14).
 *
 * A texel is out of gamut when the ΔE00 between its albedo and the decoded answer exceeds
 * the gamut threshold. Its answer is then the nearest skin the model makes (with the
 * method's prior: the blend field for joint) — unless that answer sits at the upper end of
 * the melanin or hemoglobin axis (the fit ran into the table's edge, e.g. Ch = 1 over a dark
 * beard, decoded purple; the lower end, no pigment, is a skin value and stays): such a
 * coefficient is not skin but an artefact of the bound, so
 * the texel's three coefficients are filled from neighbouring skin instead. Donors are the
 * texels not at an upper end (an in-gamut texel there keeps its answer but gives none). The fill is push-pull (Gortler et al. 1996): a pyramid of 2 × 2 weighted
 * means of the donors, then every texel to fill takes the mean of the finest level whose
 * block holds a donor. With no donor at all the answers stay.
 *
 * Codes: SKIN_LUT_GAMUT_IN (0), SKIN_LUT_GAMUT_NEAREST (1: out of gamut, nearest skin
 * kept), SKIN_LUT_GAMUT_FILLED (2: out of gamut at an axis end, filled).
 */
#include "skin/lut_invert.h"

#include <stdlib.h>
#include <string.h>

#include "skin/colour.h"

/* Cm or Ch at the upper end of its axis, within SKIN_LUT_GAMUT_END of its span (the
 * lower end, no pigment, is skin). */
static int at_axis_end(const skin_lut_t *lut, const float *coef)
{
    const int axes[2] = {SKIN_LUT_MELANIN, SKIN_LUT_HEMOGLOBIN};
    for (int k = 0; k < 2; ++k) {
        const skin_lut_axis_t *ax = &lut->axis[axes[k]];
        if (coef[axes[k]] >= ax->hi - SKIN_LUT_GAMUT_END * (ax->hi - ax->lo))
            return 1;
    }
    return 0;
}

/* One level of the pyramid: width × height texels of 3 values and a weight. */
typedef struct fill_level {
    int width, height;
    float *value; /* × 3 */
    float *weight;
} fill_level_t;

static float texel_residual(const skin_lut_t *lut, const float *rgb, const float *coef)
{
    double target[3] = {rgb[0], rgb[1], rgb[2]}, c[3] = {coef[0], coef[1], coef[2]}, back[3], la[3], lb[3];
    skin_lut_forward(lut, c, back);
    skin_colour_lab_from_linear(target, la);
    skin_colour_lab_from_linear(back, lb);
    return (float)skin_colour_ciede2000(la, lb);
}

skin_result_t skin_lut_gamut_fallback(skin_context_t *ctx, const skin_lut_t *lut, double threshold, int width,
                                      int height, const float *rgb, float *coef, float *residual,
                                      unsigned char *gamut, size_t *filled)
{
    size_t count = (size_t)width * (size_t)height, to_fill = 0;
    for (size_t i = 0; i < count; ++i) {
        gamut[i] = residual[i] <= threshold ? SKIN_LUT_GAMUT_IN
                   : at_axis_end(lut, coef + 3 * i) ? SKIN_LUT_GAMUT_FILLED
                                                    : SKIN_LUT_GAMUT_NEAREST;
        to_fill += gamut[i] == SKIN_LUT_GAMUT_FILLED;
    }
    *filled = 0;
    if (to_fill == 0 || to_fill == count) {
        for (size_t i = 0; i < count; ++i)
            gamut[i] = gamut[i] == SKIN_LUT_GAMUT_FILLED ? SKIN_LUT_GAMUT_NEAREST : gamut[i];
        return SKIN_OK;
    }
    int levels = 1;
    for (int w = width, h = height; w > 1 || h > 1; w = (w + 1) / 2, h = (h + 1) / 2)
        ++levels;
    fill_level_t *pyr = calloc((size_t)levels, sizeof *pyr);
    int ok = pyr != NULL;
    for (int l = 0, w = width, h = height; ok && l < levels; ++l, w = (w + 1) / 2, h = (h + 1) / 2) {
        pyr[l].width = w;
        pyr[l].height = h;
        ok = (pyr[l].value = calloc((size_t)w * (size_t)h * 3, sizeof(float))) != NULL &&
             (pyr[l].weight = calloc((size_t)w * (size_t)h, sizeof(float))) != NULL;
    }
    if (!ok) {
        for (int l = 0; pyr && l < levels; ++l) {
            free(pyr[l].value);
            free(pyr[l].weight);
        }
        free(pyr);
        return skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for the gamut fill");
    }
    for (size_t i = 0; i < count; ++i)
        if (gamut[i] != SKIN_LUT_GAMUT_FILLED && !at_axis_end(lut, coef + 3 * i)) {
            memcpy(pyr[0].value + 3 * i, coef + 3 * i, 3 * sizeof(float));
            pyr[0].weight[i] = 1.0f;
        }
    /* pull: weighted means of 2 × 2 blocks */
    for (int l = 1; l < levels; ++l) {
        const fill_level_t *fine = &pyr[l - 1];
        fill_level_t *c = &pyr[l];
        for (int y = 0; y < c->height; ++y)
            for (int x = 0; x < c->width; ++x) {
                double sum[3] = {0, 0, 0}, wsum = 0.0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        int fx = 2 * x + dx, fy = 2 * y + dy;
                        if (fx >= fine->width || fy >= fine->height)
                            continue;
                        size_t f = (size_t)fy * (size_t)fine->width + (size_t)fx;
                        double w = fine->weight[f];
                        wsum += w;
                        for (int a = 0; a < 3; ++a)
                            sum[a] += w * fine->value[3 * f + (size_t)a];
                    }
                size_t at = (size_t)y * (size_t)c->width + (size_t)x;
                c->weight[at] = (float)wsum;
                for (int a = 0; a < 3 && wsum > 0.0; ++a)
                    c->value[3 * at + (size_t)a] = (float)(sum[a] / wsum);
            }
    }
    /* push: a texel to fill takes its finest ancestor block that holds a donor */
    for (size_t i = 0; i < count; ++i) {
        if (gamut[i] != SKIN_LUT_GAMUT_FILLED)
            continue;
        int x = (int)(i % (size_t)width), y = (int)(i / (size_t)width);
        for (int l = 1; l < levels; ++l) {
            x /= 2;
            y /= 2;
            size_t at = (size_t)y * (size_t)pyr[l].width + (size_t)x;
            if (pyr[l].weight[at] > 0.0f) {
                memcpy(coef + 3 * i, pyr[l].value + 3 * at, 3 * sizeof(float));
                break;
            }
        }
        residual[i] = texel_residual(lut, rgb + 3 * i, coef + 3 * i);
        ++*filled;
    }
    for (int l = 0; l < levels; ++l) {
        free(pyr[l].value);
        free(pyr[l].weight);
    }
    free(pyr);
    return SKIN_OK;
}
