/*
 * lut_invert.c — albedo → (Cm, βm, Ch): the coarse inverse, the per-texel solvers and
 * the image loop (lut_invert.h).
 *
 * Coarse inverse. CIELAB of every entry (its node's reflectance) is binned into a grid
 * over the entries' Lab bounding box (cells of about 1.5 ΔE, at most 48 per axis); each
 * cell keeps the node nearest its centre. Empty cells (gaps between entries, and the
 * out-of-gamut margin) take the node of the nearest filled cell by a breadth-first fill
 * from all filled cells at once (6-neighbour, so "nearest" in the city-block sense: a
 * start, not an answer). A texel's start is the node of the cell its Lab falls in
 * (clamped to the grid).
 *
 * Several starts. Along a valley of the blend axis distinct (Cm, βm, Ch) give nearly
 * the same colour, and Levenberg-Marquardt from one node can end in the wrong basin (or at
 * blend = 0 with residual left). So the grid keeps one start per blend group (the blend
 * nodes cut into SKIN_LUT_INVERSE_STARTS groups): the middle group is solved first, the
 * others get FAST_PROBE_STEPS evaluations each, and the lowest total cost (colour plus
 * blend prior) goes on to convergence.
 *
 * Distinct colours. Texels with bit-identical colours share the answer, so each distinct
 * colour is solved once (a hash of the three floats); 8-bit sources have few.
 *
 * Fast solve. Levenberg-Marquardt in the spacing coordinates u ∈ [0, 1]³, residual
 * r = (Lab(F(u)) - Lab_target, w (u_blend - prior)), Jacobian by the chain rule
 * ∂Lab/∂rgb (colour.c) · ∂rgb/∂u (lut_eval.c). A coordinate on a bound whose gradient
 * points outward is held (active set), the others take the damped normal-equation
 * step (Jᵀ J + μ diag(Jᵀ J)) δ = -Jᵀ r, the result is clamped to the box, and the step
 * is kept only if the cost fell (μ / 4) — else μ × 8 and try again. Each evaluation
 * counts against the budget. Stops when the free gradient is below 1e-12, the step below
 * 1e-9, or the cost stalls (relative decrease below 1e-10).
 *
 * Nearest. Squared ΔE76 to every entry, in float, in blocks of 256 (vectorised minimum,
 * then a scan of the block that holds it), lowest index on ties.
 */
#include "skin/lut_invert.h"

#include <float.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "skin/colour.h"
#include "skin/mlp.h"
#include "skin/progress.h"

#define GRID_MAX_CELLS 48
#define GRID_CELL_LAB 1.5
#define NEAREST_BLOCK 256
#define FAST_PROBE_STEPS 4  /* evaluations per other start before the best goes on */

skin_lut_invert_params_t skin_lut_invert_params_default(void)
{
    skin_lut_invert_params_t p;
    memset(&p, 0, sizeof p);
    p.method = SKIN_LUT_INVERT_JOINT;
    p.smooth = SKIN_LUT_SMOOTH_DEFAULT;
    p.iterations = 12;
    p.blend_prior = 0.5;
    p.blend_weight = 0.05;
    p.blend_cells = 8;
    p.blend_smooth = 0.05;
    p.field_weight = 0.5;
    p.field_iterations = 20;
    p.gamut_threshold = 1.0;
    p.guided_radius = 2;
    p.guided_eps = 1e-3;
    return p;
}

const char *skin_lut_invert_method_name(skin_lut_invert_method_t method)
{
    switch (method) {
    case SKIN_LUT_INVERT_FAST: return "fast";
    case SKIN_LUT_INVERT_NEAREST: return "nearest";
    case SKIN_LUT_INVERT_MLP: return "mlp";
    case SKIN_LUT_INVERT_JOINT: return "joint";
    }
    return "?";
}

int skin_lut_invert_method_parse(const char *name, skin_lut_invert_method_t *out)
{
    static const skin_lut_invert_method_t all[] = {SKIN_LUT_INVERT_JOINT, SKIN_LUT_INVERT_FAST,
                                                   SKIN_LUT_INVERT_NEAREST, SKIN_LUT_INVERT_MLP};
    for (int i = 0; i < 4; ++i)
        if (strcmp(name, skin_lut_invert_method_name(all[i])) == 0) {
            *out = all[i];
            return 1;
        }
    return 0;
}

skin_result_t skin_lut_invert_validate(skin_context_t *ctx, const skin_lut_invert_params_t *p)
{
    if (p->method != SKIN_LUT_INVERT_FAST && p->method != SKIN_LUT_INVERT_NEAREST && p->method != SKIN_LUT_INVERT_MLP &&
        p->method != SKIN_LUT_INVERT_JOINT)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--method: unknown method %d", (int)p->method);
    if (p->smooth != SKIN_LUT_SMOOTH_DEFAULT && p->smooth != SKIN_LUT_SMOOTH_NONE && p->smooth != SKIN_LUT_SMOOTH_GUIDED)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--smooth: unknown mode %d", (int)p->smooth);
    if (p->method == SKIN_LUT_INVERT_MLP && !p->mlp)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--mlp: the mlp method needs trained weights");
    if (p->iterations < 1 || p->iterations > 1000)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--iterations: %d is outside [1, 1000]", p->iterations);
    if (!(p->blend_prior >= 0.0 && p->blend_prior <= 1.0))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--blend-prior: %g is outside [0, 1]", p->blend_prior);
    if (!(p->blend_weight >= 0.0 && p->blend_weight <= 1e3))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--blend-weight: %g is outside [0, 1000]", p->blend_weight);
    if (p->blend_cells < 1 || p->blend_cells > 256)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--blend-cells: %d is outside [1, 256]", p->blend_cells);
    if (!(p->field_weight >= 0.0 && p->field_weight <= 1e3))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--field-weight: %g is outside [0, 1000]", p->field_weight);
    if (!(p->blend_smooth >= 0.0 && p->blend_smooth <= 1e3))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--blend-smooth: %g is outside [0, 1000]", p->blend_smooth);
    if (p->field_iterations < 0 || p->field_iterations > 1000)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--field-iterations: %d is outside [0, 1000]", p->field_iterations);
    if (!(p->albedo_scale == 0.0 || (p->albedo_scale > 0.0 && p->albedo_scale <= 100.0)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--albedo-scale: %g is not auto or in (0, 100]", p->albedo_scale);
    if (!(p->gamut_threshold > 0.0 && isfinite(p->gamut_threshold)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--gamut-threshold: %g is not a positive number",
                          p->gamut_threshold);
    if (p->guided_radius < 0 || p->guided_radius > 64)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--guided-radius: %d is outside [0, 64]", p->guided_radius);
    if (!(p->guided_eps > 0.0 && isfinite(p->guided_eps)))
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "--guided-eps: %g is not a positive number", p->guided_eps);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- coarse inverse */

void skin_lut_inverse_destroy(skin_lut_inverse_t *inv)
{
    if (!inv)
        return;
    free(inv->entry_lab);
    free(inv->start);
    memset(inv, 0, sizeof *inv);
}

static void entry_unit(const skin_lut_t *lut, size_t entry, double u[3])
{
    int nb = lut->axis[SKIN_LUT_BLEND].bins, nh = lut->axis[SKIN_LUT_HEMOGLOBIN].bins;
    int ih = (int)(entry % (size_t)nh);
    int ib = (int)((entry / (size_t)nh) % (size_t)nb);
    int im = (int)(entry / ((size_t)nh * (size_t)nb));
    u[0] = (double)im / (double)(lut->axis[0].bins - 1);
    u[1] = (double)ib / (double)(nb - 1);
    u[2] = (double)ih / (double)(nh - 1);
}

static size_t grid_cell_of(const skin_lut_inverse_t *inv, const double lab[3])
{
    size_t index = 0;
    for (int i = 0; i < 3; ++i) {
        double x = (lab[i] - inv->lab_lo[i]) / inv->lab_cell[i];
        int k = x > 0.0 ? (int)(x < (double)inv->dims[i] ? x : (double)inv->dims[i]) : 0;
        if (k > inv->dims[i] - 1)
            k = inv->dims[i] - 1;
        index = index * (size_t)inv->dims[i] + (size_t)k;
    }
    return index;
}

/* Breadth-first fill of the cells whose owner is SIZE_MAX from their filled neighbours. */
static void grid_fill(const skin_lut_inverse_t *inv, size_t *owner, size_t *queue)
{
    size_t cells = (size_t)inv->dims[0] * (size_t)inv->dims[1] * (size_t)inv->dims[2];
    size_t head = 0, tail = 0;
    for (size_t c = 0; c < cells; ++c)
        if (owner[c] != SIZE_MAX)
            queue[tail++] = c;
    const size_t stride[3] = {(size_t)inv->dims[1] * (size_t)inv->dims[2], (size_t)inv->dims[2], 1};
    while (head < tail) {
        size_t c = queue[head++];
        size_t rest = c;
        int coord[3];
        for (int i = 0; i < 3; ++i) {
            coord[i] = (int)(rest / stride[i]);
            rest %= stride[i];
        }
        for (int i = 0; i < 3; ++i)
            for (int s = -1; s <= 1; s += 2) {
                int k = coord[i] + s;
                if (k < 0 || k >= inv->dims[i])
                    continue;
                size_t n = s < 0 ? c - stride[i] : c + stride[i];
                if (owner[n] == SIZE_MAX) {
                    owner[n] = owner[c];
                    queue[tail++] = n;
                }
            }
    }
}

skin_result_t skin_lut_inverse_build(skin_context_t *ctx, const skin_lut_t *lut, skin_lut_inverse_t *out)
{
    memset(out, 0, sizeof *out);
    size_t n = lut->entry_count;
    if (n == 0 || !lut->rd)
        return skin_error(ctx, SKIN_ERR_BAD_INPUT, "lut: empty table");
    out->lut = lut;
    out->entry_lab = malloc(3 * n * sizeof *out->entry_lab);
    if (!out->entry_lab)
        return skin_error(ctx, SKIN_ERR_NOMEM, "lut: out of memory for the inverse (%zu entries)", n);
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    for (size_t e = 0; e < n; ++e) {
        double rgb[3] = {lut->rd[3 * e], lut->rd[3 * e + 1], lut->rd[3 * e + 2]}, lab[3];
        if (!(isfinite(rgb[0]) && isfinite(rgb[1]) && isfinite(rgb[2]))) {
            skin_lut_inverse_destroy(out);
            return skin_error(ctx, SKIN_ERR_BAD_INPUT, "lut: entry %zu is not finite", e);
        }
        skin_colour_lab_from_linear(rgb, lab);
        for (int i = 0; i < 3; ++i) {
            out->entry_lab[(size_t)i * n + e] = (float)lab[i];
            lo[i] = lab[i] < lo[i] ? lab[i] : lo[i];
            hi[i] = lab[i] > hi[i] ? lab[i] : hi[i];
        }
    }
    for (int i = 0; i < 3; ++i) {
        double span = hi[i] - lo[i] + 2.0 * GRID_CELL_LAB;
        int cells = (int)ceil(span / GRID_CELL_LAB);
        out->dims[i] = cells < 2 ? 2 : (cells > GRID_MAX_CELLS ? GRID_MAX_CELLS : cells);
        out->lab_lo[i] = lo[i] - GRID_CELL_LAB;
        out->lab_cell[i] = span / (double)out->dims[i];
    }
    size_t cells = (size_t)out->dims[0] * (size_t)out->dims[1] * (size_t)out->dims[2];
    size_t *owner = malloc(cells * sizeof *owner);
    size_t *queue = malloc(cells * sizeof *queue);
    float *best = malloc(cells * sizeof *best);
    out->start = malloc(cells * SKIN_LUT_INVERSE_STARTS * 3 * sizeof *out->start);
    if (!owner || !queue || !best || !out->start) {
        free(owner);
        free(queue);
        free(best);
        skin_lut_inverse_destroy(out);
        return skin_error(ctx, SKIN_ERR_NOMEM, "lut: out of memory for the inverse grid");
    }
    const size_t stride[3] = {(size_t)out->dims[1] * (size_t)out->dims[2], (size_t)out->dims[2], 1};
    int nb = lut->axis[SKIN_LUT_BLEND].bins, nh = lut->axis[SKIN_LUT_HEMOGLOBIN].bins;
    for (int group = 0; group < SKIN_LUT_INVERSE_STARTS; ++group) {
        for (size_t c = 0; c < cells; ++c) {
            owner[c] = SIZE_MAX;
            best[c] = FLT_MAX;
        }
        int any = 0;
        for (size_t e = 0; e < n; ++e) {
            int ib = (int)((e / (size_t)nh) % (size_t)nb);
            if (ib * SKIN_LUT_INVERSE_STARTS / nb != group)
                continue;
            double lab[3] = {out->entry_lab[e], out->entry_lab[n + e], out->entry_lab[2 * n + e]};
            size_t c = grid_cell_of(out, lab), rest = c;
            double d2 = 0.0;
            for (int i = 0; i < 3; ++i) {
                double centre = out->lab_lo[i] + ((double)(rest / stride[i]) + 0.5) * out->lab_cell[i];
                rest %= stride[i];
                d2 += (lab[i] - centre) * (lab[i] - centre);
            }
            if ((float)d2 < best[c]) {
                best[c] = (float)d2;
                owner[c] = e;
                any = 1;
            }
        }
        if (any)
            grid_fill(out, owner, queue);
        for (size_t c = 0; c < cells; ++c) {
            double u[3] = {NAN, NAN, NAN};
            if (owner[c] != SIZE_MAX)
                entry_unit(lut, owner[c], u);
            for (int a = 0; a < 3; ++a)
                out->start[(c * SKIN_LUT_INVERSE_STARTS + (size_t)group) * 3 + (size_t)a] = (float)u[a];
        }
    }
    free(owner);
    free(queue);
    free(best);
    return SKIN_OK;
}

/* ---------------------------------------------------------------- fast */

/* Residual r (4: Lab difference, blend term) and Jacobian J (4 × 3) at u; returns |r|². */
static double fit_evaluate(const skin_lut_t *lut, const skin_lut_invert_params_t *p, const double u[3],
                           const double lab_target[3], double r[4], double jac[4][3])
{
    double rgb[3], j_rgb[3][3], lab[3], j_lab[3][3];
    skin_lut_forward_unit(lut, u, rgb, j_rgb);
    skin_colour_lab_from_linear_jacobian(rgb, lab, j_lab);
    for (int i = 0; i < 3; ++i) {
        r[i] = lab[i] - lab_target[i];
        for (int a = 0; a < 3; ++a)
            jac[i][a] = j_lab[i][0] * j_rgb[0][a] + j_lab[i][1] * j_rgb[1][a] + j_lab[i][2] * j_rgb[2][a];
    }
    r[3] = p->blend_weight * (u[1] - p->blend_prior);
    jac[3][0] = 0.0;
    jac[3][1] = p->blend_weight;
    jac[3][2] = 0.0;
    return r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
}

/* Solve the symmetric 3 × 3 system A x = b (Cramer); 0 if singular. */
static int solve3(const double a[3][3], const double b[3], double x[3])
{
    double c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    double c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    double c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    double det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
    if (!(fabs(det) > 1e-300))
        return 0;
    double inv = 1.0 / det;
    double i01 = a[0][2] * a[2][1] - a[0][1] * a[2][2], i02 = a[0][1] * a[1][2] - a[0][2] * a[1][1];
    double i11 = a[0][0] * a[2][2] - a[0][2] * a[2][0], i12 = a[0][2] * a[1][0] - a[0][0] * a[1][2];
    double i21 = a[0][1] * a[2][0] - a[0][0] * a[2][1], i22 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    x[0] = (c00 * b[0] + i01 * b[1] + i02 * b[2]) * inv;
    x[1] = (c01 * b[0] + i11 * b[1] + i12 * b[2]) * inv;
    x[2] = (c02 * b[0] + i21 * b[1] + i22 * b[2]) * inv;
    return 1;
}

/* Levenberg-Marquardt from u (updated in place); returns the final cost, r the residual. */
static double fit_solve(const skin_lut_t *lut, const skin_lut_invert_params_t *p, const double lab_t[3], double u[3],
                        double r[4], int evaluations)
{
    double jac[4][3];
    double cost = fit_evaluate(lut, p, u, lab_t, r, jac);
    double mu = 1e-3;
    for (int it = 1; it < evaluations; ++it) {
        if (cost < 1e-16)
            break;
        double h[3][3], g[3];
        for (int a = 0; a < 3; ++a) {
            g[a] = 0.0;
            for (int i = 0; i < 4; ++i)
                g[a] += jac[i][a] * r[i];
            for (int b = 0; b < 3; ++b) {
                h[a][b] = 0.0;
                for (int i = 0; i < 4; ++i)
                    h[a][b] += jac[i][a] * jac[i][b];
            }
        }
        int held[3];
        double g_free = 0.0;
        for (int a = 0; a < 3; ++a) {
            held[a] = (u[a] <= 0.0 && g[a] > 0.0) || (u[a] >= 1.0 && g[a] < 0.0);
            g_free = held[a] ? g_free : fmax(g_free, fabs(g[a]));
        }
        if (g_free < 1e-12)
            break;
        double m[3][3], rhs[3], step[3];
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b)
                m[a][b] = held[a] || held[b] ? 0.0 : h[a][b];
            m[a][a] = held[a] ? 1.0 : h[a][a] * (1.0 + mu) + 1e-12;
            rhs[a] = held[a] ? 0.0 : -g[a];
        }
        if (!solve3(m, rhs, step))
            break;
        double trial[3], moved = 0.0;
        for (int a = 0; a < 3; ++a) {
            double t = u[a] + step[a];
            trial[a] = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
            moved = fmax(moved, fabs(trial[a] - u[a]));
        }
        if (moved < 1e-9)
            break;
        double r_new[4], jac_new[4][3];
        double cost_new = fit_evaluate(lut, p, trial, lab_t, r_new, jac_new);
        if (cost_new < cost) {
            int stalled = cost - cost_new < 1e-10 * cost;
            memcpy(u, trial, 3 * sizeof *u);
            memcpy(r, r_new, sizeof r_new);
            memcpy(jac, jac_new, sizeof jac);
            cost = cost_new;
            mu = mu * 0.25 > 1e-9 ? mu * 0.25 : 1e-9;
            if (stalled)
                break;
        } else {
            mu *= 8.0;
            if (mu > 1e8)
                break;
        }
    }
    return cost;
}

void skin_lut_invert_texel_fast(const skin_lut_inverse_t *inv, const skin_lut_invert_params_t *p, const double rgb[3],
                                double coef[3], double *residual_e76)
{
    const skin_lut_t *lut = inv->lut;
    double lab_t[3];
    skin_colour_lab_from_linear(rgb, lab_t);
    const float *s = inv->start + 3 * SKIN_LUT_INVERSE_STARTS * grid_cell_of(inv, lab_t);
    double best_u[3] = {p->blend_prior, p->blend_prior, p->blend_prior}, best_r[4] = {0, 0, 0, 0};
    double best_cost = INFINITY;
    /* The middle blend group first, to convergence. */
    const int middle = SKIN_LUT_INVERSE_STARTS / 2;
    if (s[3 * middle] == s[3 * middle]) {
        double u[3] = {s[3 * middle], s[3 * middle + 1], s[3 * middle + 2]};
        best_cost = fit_solve(lut, p, lab_t, u, best_r, p->iterations);
        memcpy(best_u, u, sizeof u);
    }
    {
        /* Then a few steps from every other group; the best of all (colour and blend prior
         * together) goes on to convergence. */
        int improved = 0;
        for (int k = 0; k < SKIN_LUT_INVERSE_STARTS; ++k) {
            if (k == middle || s[3 * k] != s[3 * k])
                continue;
            double u[3] = {s[3 * k], s[3 * k + 1], s[3 * k + 2]}, r[4];
            double cost = fit_solve(lut, p, lab_t, u, r, FAST_PROBE_STEPS);
            if (cost < best_cost) {
                best_cost = cost;
                memcpy(best_u, u, sizeof u);
                memcpy(best_r, r, sizeof r);
                improved = 1;
            }
        }
        if (improved)
            fit_solve(lut, p, lab_t, best_u, best_r, p->iterations);
    }
    for (int a = 0; a < 3; ++a)
        coef[a] = skin_lut_value_from_unit(&lut->axis[a], best_u[a]);
    if (residual_e76)
        *residual_e76 = sqrt(best_r[0] * best_r[0] + best_r[1] * best_r[1] + best_r[2] * best_r[2]);
}

/* ---------------------------------------------------------------- nearest */

size_t skin_lut_invert_texel_nearest(const skin_lut_inverse_t *inv, const double rgb[3], double coef[3])
{
    const skin_lut_t *lut = inv->lut;
    const size_t n = lut->entry_count;
    const float *el = inv->entry_lab, *ea = inv->entry_lab + n, *eb = inv->entry_lab + 2 * n;
    double lab[3];
    skin_colour_lab_from_linear(rgb, lab);
    const float tl = (float)lab[0], ta = (float)lab[1], tb = (float)lab[2];
    float best = FLT_MAX;
    size_t best_index = 0;
    float d[NEAREST_BLOCK];
    for (size_t start = 0; start < n; start += NEAREST_BLOCK) {
        size_t count = n - start < NEAREST_BLOCK ? n - start : NEAREST_BLOCK;
        float block_min = FLT_MAX;
        for (size_t i = 0; i < count; ++i) {
            float dl = el[start + i] - tl, da = ea[start + i] - ta, db = eb[start + i] - tb;
            d[i] = dl * dl + da * da + db * db;
            block_min = d[i] < block_min ? d[i] : block_min;
        }
        if (block_min < best) {
            for (size_t i = 0; i < count; ++i)
                if (d[i] == block_min) {
                    best = block_min;
                    best_index = start + i;
                    break;
                }
        }
    }
    double u[3];
    entry_unit(lut, best_index, u);
    int nh = lut->axis[SKIN_LUT_HEMOGLOBIN].bins, nb = lut->axis[SKIN_LUT_BLEND].bins;
    int k[3] = {(int)(best_index / ((size_t)nh * (size_t)nb)), (int)((best_index / (size_t)nh) % (size_t)nb),
                (int)(best_index % (size_t)nh)};
    for (int a = 0; a < 3; ++a)
        coef[a] = skin_lut_axis_value(&lut->axis[a], k[a]);
    return best_index;
}

/* ---------------------------------------------------------------- images */

static int thread_count(int requested) { return requested > 0 ? requested : omp_get_num_procs(); }

skin_result_t skin_lut_forward_image(skin_context_t *ctx, const skin_lut_t *lut, int width, int height,
                                     const float *coef, float *rgb)
{
    size_t count = (size_t)width * (size_t)height;
    for (size_t i = 0; i < count; ++i)
        if (!(isfinite(coef[3 * i]) && isfinite(coef[3 * i + 1]) && isfinite(coef[3 * i + 2])))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "coefficients: texel (%zu, %zu) is not finite",
                              i % (size_t)width, i / (size_t)width);
#pragma omp parallel for schedule(static) num_threads(thread_count(0))
    for (long long i = 0; i < (long long)count; ++i) {
        double c[3] = {coef[3 * i], coef[3 * i + 1], coef[3 * i + 2]}, out[3];
        skin_lut_forward(lut, c, out);
        for (int k = 0; k < 3; ++k)
            rgb[3 * i + k] = (float)out[k];
    }
    return SKIN_OK;
}

static skin_lut_smooth_t effective_smooth(const skin_lut_invert_params_t *p)
{
    if (p->smooth != SKIN_LUT_SMOOTH_DEFAULT)
        return p->smooth;
    return p->method == SKIN_LUT_INVERT_MLP ? SKIN_LUT_SMOOTH_GUIDED : SKIN_LUT_SMOOTH_NONE;
}

/* ---------------------------------------------------------------- distinct colours */

/* Texels that share a colour (exactly: the same three float bit patterns) share an answer,
 * so each distinct colour is solved once. 8-bit sources have few (the head albedo's 2048²
 * upscale about 1 in 20); float sources lose only the hashing. */
typedef struct colour_set {
    size_t count;       /* distinct colours */
    size_t *first;      /* count: a texel holding each */
    uint32_t *of_texel; /* texels: which distinct colour */
} colour_set_t;

static uint64_t colour_hash(const float *rgb)
{
    uint32_t bits[3];
    memcpy(bits, rgb, sizeof bits);
    uint64_t h = bits[0] * 0x9E3779B97F4A7C15ull;
    h = (h ^ (h >> 29) ^ bits[1]) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 31) ^ bits[2]) * 0x94D049BB133111EBull;
    return h ^ (h >> 32);
}

static void colour_set_destroy(colour_set_t *set)
{
    free(set->first);
    free(set->of_texel);
    memset(set, 0, sizeof *set);
}

static int colour_set_build(colour_set_t *set, const float *rgb, size_t texels)
{
    memset(set, 0, sizeof *set);
    size_t slots = 1024;
    while (slots < 2 * texels)
        slots *= 2;
    uint32_t *table = calloc(slots, sizeof *table); /* distinct colour + 1, 0 = empty */
    set->first = malloc(texels * sizeof *set->first);
    set->of_texel = malloc(texels * sizeof *set->of_texel);
    if (!table || !set->first || !set->of_texel || texels >= UINT32_MAX) {
        free(table);
        colour_set_destroy(set);
        return 0;
    }
    for (size_t i = 0; i < texels; ++i) {
        const float *c = rgb + 3 * i;
        size_t slot = (size_t)colour_hash(c) & (slots - 1);
        for (;;) {
            uint32_t id = table[slot];
            if (id == 0) {
                set->first[set->count] = i;
                table[slot] = (uint32_t)(++set->count);
                set->of_texel[i] = (uint32_t)(set->count - 1);
                break;
            }
            if (memcmp(rgb + 3 * set->first[id - 1], c, 3 * sizeof *c) == 0) {
                set->of_texel[i] = id - 1;
                break;
            }
            slot = (slot + 1) & (slots - 1);
        }
    }
    free(table);
    return 1;
}

/* ---------------------------------------------------------------- images */

/* Solve every distinct colour in parallel (coef: set->count × 3); 0 when interrupted. */
static int invert_colours(skin_context_t *ctx, const skin_lut_inverse_t *inv, const skin_lut_invert_params_t *p,
                          const colour_set_t *set, const float *rgb, float *coef)
{
    _Atomic int stop = 0;
    const long long batch = 1024, batches = ((long long)set->count + batch - 1) / batch;
    skin_progress_begin(ctx->progress, "lut invert", (uint64_t)set->count);
#pragma omp parallel for schedule(dynamic, 1) num_threads(thread_count(p->threads))
    for (long long b = 0; b < batches; ++b) {
        if (stop || skin_context_interrupted(ctx)) {
            stop = 1;
            continue;
        }
        size_t end = (size_t)(b + 1) * (size_t)batch < set->count ? (size_t)(b + 1) * (size_t)batch : set->count;
        for (size_t k = (size_t)b * (size_t)batch; k < end; ++k) {
            const float *c = rgb + 3 * set->first[k];
            double in[3] = {c[0], c[1], c[2]}, out[3];
            if (p->method == SKIN_LUT_INVERT_NEAREST) {
                skin_lut_invert_texel_nearest(inv, in, out);
            } else if (p->method == SKIN_LUT_INVERT_MLP) {
                double lab[3];
                skin_colour_lab_from_linear(in, lab);
                skin_mlp_predict(p->mlp, lab, out);
            } else {
                skin_lut_invert_texel_fast(inv, p, in, out, NULL);
            }
            for (int a = 0; a < 3; ++a)
                coef[3 * k + (size_t)a] = (float)out[a];
        }
        skin_progress_add(ctx->progress, (uint64_t)(end - (size_t)b * (size_t)batch));
    }
    skin_progress_end(ctx->progress);
    return !stop;
}

/* ΔE00 between target colours (rgb, indexed through `first` when not NULL) and the forward
 * of their coefficients. */
static void residual_of(const skin_lut_t *lut, int threads, size_t count, const float *rgb, const size_t *first,
                        const float *coef, float *residual)
{
#pragma omp parallel for schedule(static) num_threads(thread_count(threads))
    for (long long i = 0; i < (long long)count; ++i) {
        const float *t = rgb + 3 * (first ? first[i] : (size_t)i);
        double in[3] = {t[0], t[1], t[2]};
        double c[3] = {coef[3 * i], coef[3 * i + 1], coef[3 * i + 2]}, out[3], lab_t[3], lab[3];
        skin_lut_forward(lut, c, out);
        skin_colour_lab_from_linear(in, lab_t);
        skin_colour_lab_from_linear(out, lab);
        residual[i] = (float)skin_colour_ciede2000(lab_t, lab);
    }
}

/* The sRGB transfer curve (as image.h's, kept here so the table library needs no image I/O). */
static float srgb_encode(float linear)
{
    float v = linear < 0.0f ? 0.0f : (linear > 1.0f ? 1.0f : linear);
    return v <= 0.0031308f ? 12.92f * v : 1.055f * powf(v, 1.0f / 2.4f) - 0.055f;
}

static skin_result_t smooth_guided(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *p,
                                   int width, int height, const float *rgb, float *coef)
{
    size_t count = (size_t)width * (size_t)height;
    float *guide = malloc(count * 3 * sizeof *guide);
    float *filtered = malloc(count * 3 * sizeof *filtered);
    if (!guide || !filtered) {
        free(guide);
        free(filtered);
        return skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for the guided filter");
    }
    for (size_t i = 0; i < 3 * count; ++i)
        guide[i] = srgb_encode(rgb[i]);
    skin_result_t r = skin_guided_filter(ctx, width, height, guide, coef, 3, p->guided_radius, p->guided_eps, filtered);
    if (r == SKIN_OK)
        for (size_t i = 0; i < count; ++i)
            for (int a = 0; a < 3; ++a) {
                float v = filtered[3 * i + (size_t)a];
                float lo = (float)lut->axis[a].lo, hi = (float)lut->axis[a].hi;
                coef[3 * i + (size_t)a] = v < lo ? lo : (v > hi ? hi : v);
            }
    free(guide);
    free(filtered);
    return r;
}

skin_result_t skin_lut_invert_image(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *p,
                                    int width, int height, const float *rgb, float *coef, float *residual,
                                    unsigned char *gamut, skin_lut_invert_stats_t *stats)
{
    double t0 = skin_seconds();
    skin_result_t r = skin_lut_invert_validate(ctx, p);
    if (r != SKIN_OK)
        return r;
    if (width < 1 || height < 1)
        return skin_error(ctx, SKIN_ERR_BAD_VALUE, "albedo: empty image (%d x %d)", width, height);
    size_t count = (size_t)width * (size_t)height;
    for (size_t i = 0; i < 3 * count; ++i)
        if (!isfinite(rgb[i]))
            return skin_error(ctx, SKIN_ERR_BAD_VALUE, "albedo: texel (%zu, %zu) is not finite",
                              (i / 3) % (size_t)width, (i / 3) / (size_t)width);
    float *own_residual = NULL;
    unsigned char *own_gamut = NULL;
    if (!residual)
        residual = own_residual = malloc(count * sizeof *own_residual);
    if (!gamut)
        gamut = own_gamut = malloc(count);
    if (!residual || !gamut) {
        free(own_residual);
        free(own_gamut);
        return skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for the residual map");
    }
    skin_lut_inverse_t inv;
    colour_set_t set = {0};
    float *colour_coef = NULL, *colour_residual = NULL;
    int smooth = effective_smooth(p) == SKIN_LUT_SMOOTH_GUIDED, joint = p->method == SKIN_LUT_INVERT_JOINT;
    r = skin_lut_inverse_build(ctx, lut, &inv);
    if (r == SKIN_OK && !colour_set_build(&set, rgb, count)) {
        skin_lut_inverse_destroy(&inv);
        r = skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for %zu texels", count);
    }
    if (r == SKIN_OK) {
        colour_coef = malloc(3 * set.count * sizeof *colour_coef);
        colour_residual = malloc(set.count * sizeof *colour_residual);
        if (!colour_coef || !colour_residual)
            r = skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for %zu colours", set.count);
        else if (!invert_colours(ctx, &inv, p, &set, rgb, colour_coef))
            r = skin_error(ctx, SKIN_ERR_INTERRUPTED, "lut invert: interrupted");
        skin_lut_inverse_destroy(&inv);
    }
    if (r == SKIN_OK) {
        /* per distinct colour unless the texels are refined (smoothing, the joint field) */
        int per_texel = smooth || joint;
        if (!per_texel)
            residual_of(lut, p->threads, set.count, rgb, set.first, colour_coef, colour_residual);
        for (size_t i = 0; i < count; ++i) {
            uint32_t k = set.of_texel[i];
            memcpy(coef + 3 * i, colour_coef + 3 * (size_t)k, 3 * sizeof *coef);
            if (!per_texel)
                residual[i] = colour_residual[k];
        }
        if (joint)
            r = skin_lut_invert_joint(ctx, lut, p, width, height, rgb, coef);
        if (r == SKIN_OK && smooth)
            r = smooth_guided(ctx, lut, p, width, height, rgb, coef);
        if (r == SKIN_OK && per_texel)
            residual_of(lut, p->threads, count, rgb, NULL, coef, residual);
    }
    size_t filled = 0;
    if (r == SKIN_OK && p->method != SKIN_LUT_INVERT_NEAREST)
        r = skin_lut_gamut_fallback(ctx, lut, p->gamut_threshold, width, height, rgb, coef, residual, gamut, &filled);
    else if (r == SKIN_OK)
        for (size_t i = 0; i < count; ++i)
            gamut[i] = residual[i] <= p->gamut_threshold ? SKIN_LUT_GAMUT_IN : SKIN_LUT_GAMUT_NEAREST;
    size_t colours = set.count;
    colour_set_destroy(&set);
    free(colour_coef);
    free(colour_residual);
    if (r == SKIN_OK) {
        if (stats) {
            memset(stats, 0, sizeof *stats);
            stats->texels = count;
            stats->colours = colours;
            stats->filled = filled;
            double sum = 0.0, sum_in = 0.0;
            for (size_t i = 0; i < count; ++i) {
                double d = residual[i];
                sum += d;
                stats->max_residual = d > stats->max_residual ? d : stats->max_residual;
                if (d > p->gamut_threshold)
                    stats->out_of_gamut++;
                else
                    sum_in += d;
            }
            stats->mean_residual = sum / (double)count;
            size_t in_gamut = count - stats->out_of_gamut;
            stats->mean_residual_in_gamut = in_gamut ? sum_in / (double)in_gamut : 0.0;
            stats->seconds = skin_seconds() - t0;
        }
    }
    free(own_residual);
    free(own_gamut);
    return r;
}
