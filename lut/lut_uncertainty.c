/*
 * lut_uncertainty.c — how far each coefficient can move while the colour stays within
 * ΔE00 0.5 (lut_invert.h, SPEC §7, issue 14 item 3): where the maps are guesses.
 *
 * At a texel's coefficients c the decoded colour's CIELAB moves by J δ for a small change
 * δ (J: the trilinear forward's Jacobian in coefficient units chained with ∂Lab/∂rgb), and
 * CIEDE2000 is locally a quadratic form: ΔE00² ≈ dLabᵀ M dLab, M measured by finite
 * differences of skin_colour_ciede2000 at the decoded colour (steps of 0.01 in L*, a*, b*).
 * The coefficients within ΔE00 ≤ e = SKIN_LUT_UNCERTAINTY_DE of the answer form the
 * ellipsoid δᵀ (Jᵀ M J) δ ≤ e², whose extent along coefficient a — how far a can move when
 * the other two follow to keep the colour — is e sqrt((Jᵀ M J)⁻¹_aa). Along the blend-
 * hemoglobin valley that is large. A ridge (e / span)² on each axis' diagonal makes a
 * coefficient with no effect on colour (blend at Cm = 0) reach its span without leaving the
 * others undefined; the result is clamped to the span.
 * Linearised: it describes the neighbourhood of the answer, not distant basins.
 */
#include "skin/lut_invert.h"

#include <math.h>
#include <omp.h>

#include "skin/colour.h"

/* M (symmetric 3 × 3) with ΔE00(lab, lab + d)² ≈ dᵀ M d. */
static void ciede2000_metric(const double lab[3], double m[3][3])
{
    const double h = 0.01;
    double d2[3];
    for (int i = 0; i < 3; ++i) {
        double q[3] = {lab[0], lab[1], lab[2]};
        q[i] += h;
        double e = skin_colour_ciede2000(lab, q);
        d2[i] = e * e;
        m[i][i] = d2[i] / (h * h);
    }
    for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j) {
            double q[3] = {lab[0], lab[1], lab[2]};
            q[i] += h;
            q[j] += h;
            double e = skin_colour_ciede2000(lab, q);
            m[i][j] = m[j][i] = (e * e - d2[i] - d2[j]) / (2.0 * h * h);
        }
}

void skin_lut_uncertainty_texel(const skin_lut_t *lut, const double coef[3], double half_width[3])
{
    double rgb[3], j_rgb[3][3], lab[3], j_lab[3][3], j[3][3], m[3][3], a[3][3];
    skin_lut_forward_jacobian(lut, coef, rgb, j_rgb);
    skin_colour_lab_from_linear_jacobian(rgb, lab, j_lab);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k)
            j[i][k] = j_lab[i][0] * j_rgb[0][k] + j_lab[i][1] * j_rgb[1][k] + j_lab[i][2] * j_rgb[2][k];
    ciede2000_metric(lab, m);
    /* A = Jᵀ M J */
    for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) {
            double s = 0.0;
            for (int i = 0; i < 3; ++i)
                for (int k = 0; k < 3; ++k)
                    s += j[i][p] * m[i][k] * j[k][q];
            a[p][q] = s;
        }
    /* a ridge of (e / span)² per axis: a coefficient with no effect on colour then
     * reaches its span, without making the others' extents ill-defined */
    for (int k = 0; k < 3; ++k) {
        double span = lut->axis[k].hi - lut->axis[k].lo;
        a[k][k] += SKIN_LUT_UNCERTAINTY_DE * SKIN_LUT_UNCERTAINTY_DE / (span * span);
    }
    double c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    double c11 = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    double c22 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    double det = a[0][0] * c00 + a[0][1] * (a[1][2] * a[2][0] - a[1][0] * a[2][2]) +
                 a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    const double cof[3] = {c00, c11, c22};
    for (int k = 0; k < 3; ++k) {
        double span = lut->axis[k].hi - lut->axis[k].lo;
        double inv_kk = det > 0.0 ? cof[k] / det : INFINITY;
        double w = inv_kk >= 0.0 ? SKIN_LUT_UNCERTAINTY_DE * sqrt(inv_kk) : INFINITY;
        half_width[k] = isfinite(w) && w < span ? w : span;
    }
}

void skin_lut_uncertainty_image(const skin_lut_t *lut, int width, int height, const float *coef, float *out,
                                int threads)
{
    long long count = (long long)width * (long long)height;
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : omp_get_num_procs())
    for (long long i = 0; i < count; ++i) {
        double c[3] = {coef[3 * i], coef[3 * i + 1], coef[3 * i + 2]}, w[3];
        skin_lut_uncertainty_texel(lut, c, w);
        for (int k = 0; k < 3; ++k)
            out[3 * i + k] = (float)w[k];
    }
}
