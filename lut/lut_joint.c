/*
 * lut_joint.c — the joint inversion (SKIN_LUT_INVERT_JOINT, lut_invert.h): blend as a
 * smooth field over the texture, melanin and hemoglobin per texel.
 *
 * Why. Per texel the colour (3 numbers) does not identify (Cm, βm, Ch): blend and
 * hemoglobin trade off along a valley of nearly equal colour, so a per-texel fit finds an
 * exact colour far from the truth. Blend's effect on colour is subtle and, in skin, slowly
 * varying; melanin and hemoglobin carry the detail (freckles, flushes). So blend is one
 * smooth field β(x, y) shared by all texels, and each texel solves only (Cm, Ch) given
 * β there: two unknowns from three colour values, well determined. Where the valleys of
 * different texels cross, the field is pinned by the data; where no texel says anything
 * (low melanin: blend changes no colour) a weak prior pulls it to `blend_prior`.
 *
 * The field. Bilinear on a grid of `blend_cells` cells along the image's longer side
 * (square cells; nodes at cell corners, texel centres at ((x + 0.5) / W) cells_x).
 * Cost, over the texels (ΔE76 in CIELAB, as the fast method):
 *   E = Σ_i ρ_i |Lab(F(u_m,i, β(x_i), u_h,i)) - Lab_i|²  + w² Σ_i (β(x_i) - prior)²
 *       + s² n Σ_edges (B_k - B_l)²
 * with w = field_weight (ΔE per unit blend), s = blend_smooth (ΔE per unit blend step
 * between neighbouring nodes, per texel), n the texels per cell, and robust weights
 * ρ_i = 1 / (1 + |r_i|² / τ²) (τ = JOINT_ROBUST_DE, fixed per outer step) so that
 * out-of-gamut texels (hair) do not steer the field.
 *
 * Solve: variable projection (Golub & Pereyra). For a fixed field each texel's (u_m, u_h)
 * is a 2-D Levenberg-Marquardt fit (box-bounded); the field's Gauss-Newton step then uses
 * per texel the blend column of the Jacobian projected off the columns (Cm, Ch) that are
 * free — d|r|²/dβ after (Cm, Ch) re-fit — so the step sees the valley, not the raw
 * sensitivity. The field's normal equations (9-point stencil over the nodes) are solved
 * by Jacobi-preconditioned conjugate gradients with Levenberg damping; a step is kept
 * when the total cost (texels re-fitted) falls. The field is estimated on a regular
 * subsample of at most JOINT_SAMPLE_SIDE² texels, then every texel is fitted once.
 * Starts: the fast method's per-texel answers (lut_invert.c) for (Cm, Ch), the prior for
 * the field.
 *
 * Deterministic: fixed-order sums, per-texel work independent of the thread count.
 */
#include "skin/lut_invert.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "skin/colour.h"
#include "skin/progress.h"

#define JOINT_SAMPLE_SIDE 192   /* the field is estimated on at most this many texels squared */
#define JOINT_ROBUST_DE 3.0     /* τ of the robust weights, ΔE76 */
#define JOINT_GAMUT_DE 2.0      /* texels the fast fit leaves further off (ΔE76) do not steer the field */
#define JOINT_CG_STEPS 200
#define JOINT_FIT_STEPS 8       /* LM evaluations per texel and outer step */

/* ---------------------------------------------------------------- one texel */

/* Lab residual r = Lab(F(u)) - target and its Jacobian in u (columns m, b, h). */
static void texel_evaluate(const skin_lut_t *lut, const double u[3], const double lab_t[3], double r[3],
                           double jac[3][3])
{
    double rgb[3], j_rgb[3][3], lab[3], j_lab[3][3];
    skin_lut_forward_unit(lut, u, rgb, j_rgb);
    skin_colour_lab_from_linear_jacobian(rgb, lab, j_lab);
    for (int i = 0; i < 3; ++i) {
        r[i] = lab[i] - lab_t[i];
        for (int a = 0; a < 3; ++a)
            jac[i][a] = j_lab[i][0] * j_rgb[0][a] + j_lab[i][1] * j_rgb[1][a] + j_lab[i][2] * j_rgb[2][a];
    }
}

static double norm2(const double r[3]) { return r[0] * r[0] + r[1] * r[1] + r[2] * r[2]; }

/* Fit (u[0], u[2]) with u[1] (blend) held: box-bounded LM, at most `evaluations` forward
 * evaluations; returns |r|². */
static double texel_fit(const skin_lut_t *lut, const double lab_t[3], double u[3], int evaluations)
{
    const int free_axis[2] = {0, 2};
    double r[3], jac[3][3];
    texel_evaluate(lut, u, lab_t, r, jac);
    double cost = norm2(r), mu = 1e-3;
    for (int it = 1; it < evaluations && cost > 1e-16; ++it) {
        double h[2][2] = {{0, 0}, {0, 0}}, g[2] = {0, 0};
        for (int a = 0; a < 2; ++a) {
            for (int i = 0; i < 3; ++i)
                g[a] += jac[i][free_axis[a]] * r[i];
            for (int b = 0; b < 2; ++b)
                for (int i = 0; i < 3; ++i)
                    h[a][b] += jac[i][free_axis[a]] * jac[i][free_axis[b]];
        }
        int held[2];
        for (int a = 0; a < 2; ++a) {
            double v = u[free_axis[a]];
            held[a] = (v <= 0.0 && g[a] > 0.0) || (v >= 1.0 && g[a] < 0.0);
        }
        if ((held[0] || fabs(g[0]) < 1e-12) && (held[1] || fabs(g[1]) < 1e-12))
            break;
        double m00 = held[0] ? 1.0 : h[0][0] * (1.0 + mu) + 1e-12;
        double m11 = held[1] ? 1.0 : h[1][1] * (1.0 + mu) + 1e-12;
        double m01 = held[0] || held[1] ? 0.0 : h[0][1];
        double b0 = held[0] ? 0.0 : -g[0], b1 = held[1] ? 0.0 : -g[1];
        double det = m00 * m11 - m01 * m01;
        if (!(fabs(det) > 1e-300))
            break;
        double step[2] = {(b0 * m11 - m01 * b1) / det, (m00 * b1 - m01 * b0) / det};
        double trial[3] = {u[0], u[1], u[2]};
        for (int a = 0; a < 2; ++a) {
            double v = trial[free_axis[a]] + step[a];
            trial[free_axis[a]] = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
        }
        double tr[3], tj[3][3];
        texel_evaluate(lut, trial, lab_t, tr, tj);
        double tc = norm2(tr);
        if (tc < cost) {
            int stalled = cost - tc < 1e-10 * cost;
            memcpy(u, trial, sizeof trial);
            memcpy(r, tr, sizeof tr);
            memcpy(jac, tj, sizeof tj);
            cost = tc;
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

/* The blend column of the Jacobian projected off the free (Cm, Ch) columns at u. */
static void projected_blend(const skin_lut_t *lut, const double lab_t[3], const double u[3], double r[3],
                            double jb[3])
{
    double jac[3][3];
    texel_evaluate(lut, u, lab_t, r, jac);
    for (int i = 0; i < 3; ++i)
        jb[i] = jac[i][1];
    /* Gram-Schmidt against the free columns (a column on its bound cannot compensate). */
    double basis[2][3];
    int nb = 0;
    for (int a = 0; a < 3; a += 2) {
        if (u[a] <= 0.0 || u[a] >= 1.0)
            continue;
        double v[3] = {jac[0][a], jac[1][a], jac[2][a]};
        for (int k = 0; k < nb; ++k) {
            double d = v[0] * basis[k][0] + v[1] * basis[k][1] + v[2] * basis[k][2];
            for (int i = 0; i < 3; ++i)
                v[i] -= d * basis[k][i];
        }
        double len = sqrt(norm2(v));
        if (len < 1e-12)
            continue;
        for (int i = 0; i < 3; ++i)
            basis[nb][i] = v[i] / len;
        ++nb;
    }
    for (int k = 0; k < nb; ++k) {
        double d = jb[0] * basis[k][0] + jb[1] * basis[k][1] + jb[2] * basis[k][2];
        for (int i = 0; i < 3; ++i)
            jb[i] -= d * basis[k][i];
    }
}

/* ---------------------------------------------------------------- the field */

typedef struct joint_field {
    int cells_x, cells_y;   /* cells along x and y */
    int nodes_x, nodes_y;   /* cells + 1 */
    double *node;           /* nodes_x × nodes_y blend coordinates, row-major */
} joint_field_t;

/* The 4 nodes and bilinear weights at texel (x, y) of a width × height image. */
static void field_weights(const joint_field_t *f, int width, int height, int x, int y, int idx[4], double w[4])
{
    double fx = ((double)x + 0.5) / (double)width * (double)f->cells_x;
    double fy = ((double)y + 0.5) / (double)height * (double)f->cells_y;
    int cx = (int)fx, cy = (int)fy;
    cx = cx > f->cells_x - 1 ? f->cells_x - 1 : cx;
    cy = cy > f->cells_y - 1 ? f->cells_y - 1 : cy;
    double tx = fx - cx, ty = fy - cy;
    idx[0] = cy * f->nodes_x + cx;
    idx[1] = idx[0] + 1;
    idx[2] = idx[0] + f->nodes_x;
    idx[3] = idx[2] + 1;
    w[0] = (1 - tx) * (1 - ty);
    w[1] = tx * (1 - ty);
    w[2] = (1 - tx) * ty;
    w[3] = tx * ty;
}

static double field_value(const joint_field_t *f, const double *node, const int idx[4], const double w[4])
{
    return w[0] * node[idx[0]] + w[1] * node[idx[1]] + w[2] * node[idx[2]] + w[3] * node[idx[3]];
}

/* Offset slot (0..8) of node l in node k's 3 × 3 stencil. */
static int stencil_slot(const joint_field_t *f, int k, int l)
{
    int dx = l % f->nodes_x - k % f->nodes_x, dy = l / f->nodes_x - k / f->nodes_x;
    return (dy + 1) * 3 + (dx + 1);
}

/* y = A x for a stencil matrix A (nodes × 9). */
static void stencil_apply(const joint_field_t *f, const double *a, const double *x, double *y)
{
    int n = f->nodes_x * f->nodes_y;
    for (int k = 0; k < n; ++k) {
        int kx = k % f->nodes_x, ky = k / f->nodes_x;
        double s = 0.0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int lx = kx + dx, ly = ky + dy;
                if (lx < 0 || ly < 0 || lx >= f->nodes_x || ly >= f->nodes_y)
                    continue;
                s += a[9 * k + (dy + 1) * 3 + (dx + 1)] * x[ly * f->nodes_x + lx];
            }
        y[k] = s;
    }
}

/* Solve A x = b (A symmetric positive definite, stencil form) by Jacobi-preconditioned
 * conjugate gradients; work holds 4 n doubles. */
static void stencil_solve(const joint_field_t *f, const double *a, const double *b, double *x, double *work)
{
    int n = f->nodes_x * f->nodes_y;
    double *r = work, *z = work + n, *p = work + 2 * n, *q = work + 3 * n;
    double rz = 0.0, b2 = 0.0;
    for (int k = 0; k < n; ++k) {
        x[k] = 0.0;
        r[k] = b[k];
        z[k] = r[k] / a[9 * k + 4];
        p[k] = z[k];
        rz += r[k] * z[k];
        b2 += b[k] * b[k];
    }
    for (int it = 0; it < JOINT_CG_STEPS && rz > 1e-24 * (b2 > 0 ? 1.0 : 0.0) && b2 > 0.0; ++it) {
        stencil_apply(f, a, p, q);
        double pq = 0.0;
        for (int k = 0; k < n; ++k)
            pq += p[k] * q[k];
        if (!(pq > 0.0))
            break;
        double alpha = rz / pq, r2 = 0.0, rz_new = 0.0;
        for (int k = 0; k < n; ++k) {
            x[k] += alpha * p[k];
            r[k] -= alpha * q[k];
            r2 += r[k] * r[k];
        }
        if (r2 < 1e-20 * b2)
            break;
        for (int k = 0; k < n; ++k) {
            z[k] = r[k] / a[9 * k + 4];
            rz_new += r[k] * z[k];
        }
        for (int k = 0; k < n; ++k)
            p[k] = z[k] + rz_new / rz * p[k];
        rz = rz_new;
    }
}

/* ---------------------------------------------------------------- the subsample */

typedef struct joint_sample {
    int count;
    int *x, *y;          /* texel coordinates */
    double *lab;         /* count × 3 targets */
    double *u, *u_trial; /* count × 3 coordinates (blend from the field) */
    double *weight;      /* robust weights ρ (0 out of gamut) */
    double *cost;        /* per-texel cost of the last fit */
    unsigned char *in_gamut; /* the fast per-texel fit matched it within JOINT_GAMUT_DE */
    int (*idx)[4];       /* field nodes */
    double (*w)[4];      /* bilinear weights */
} joint_sample_t;

static void sample_free(joint_sample_t *s)
{
    free(s->x);
    free(s->y);
    free(s->lab);
    free(s->u);
    free(s->u_trial);
    free(s->weight);
    free(s->in_gamut);
    free(s->cost);
    free(s->idx);
    free(s->w);
    memset(s, 0, sizeof *s);
}

/* Fit every sample texel for the field `node` (into u), return the total cost E. */
static double sample_fit(const skin_lut_t *lut, const skin_lut_invert_params_t *p, const joint_field_t *f,
                         const double *node, const joint_sample_t *s, double *u, double smooth_weight, int threads)
{
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int i = 0; i < s->count; ++i) {
        double *ui = u + 3 * (size_t)i;
        ui[1] = field_value(f, node, s->idx[i], s->w[i]);
        double c = texel_fit(lut, s->lab + 3 * (size_t)i, ui, JOINT_FIT_STEPS);
        double d = ui[1] - p->blend_prior;
        s->cost[i] = s->weight[i] * c + p->blend_weight * p->blend_weight * d * d;
    }
    double data = 0.0; /* summed in texel order: the same for any thread count */
    for (int i = 0; i < s->count; ++i)
        data += s->cost[i];
    double smooth = 0.0;
    for (int k = 0; k < f->nodes_x * f->nodes_y; ++k) {
        int kx = k % f->nodes_x, ky = k / f->nodes_x;
        if (kx + 1 < f->nodes_x)
            smooth += (node[k] - node[k + 1]) * (node[k] - node[k + 1]);
        if (ky + 1 < f->nodes_y)
            smooth += (node[k] - node[k + f->nodes_x]) * (node[k] - node[k + f->nodes_x]);
    }
    return data + smooth_weight * smooth;
}

/* The damped Gauss-Newton system of the field at the samples' current fit. */
static void field_system(const skin_lut_t *lut, const skin_lut_invert_params_t *p, const joint_field_t *f,
                         const double *node, const joint_sample_t *s, double smooth_weight, double *a, double *g)
{
    int n = f->nodes_x * f->nodes_y;
    memset(a, 0, sizeof *a * 9 * (size_t)n);
    memset(g, 0, sizeof *g * (size_t)n);
    double w2 = p->blend_weight * p->blend_weight;
    for (int i = 0; i < s->count; ++i) {
        const double *ui = s->u + 3 * (size_t)i;
        double r[3], jb[3];
        projected_blend(lut, s->lab + 3 * (size_t)i, ui, r, jb);
        double hb = s->weight[i] * norm2(jb) + w2;
        double gb = s->weight[i] * (jb[0] * r[0] + jb[1] * r[1] + jb[2] * r[2]) + w2 * (ui[1] - p->blend_prior);
        for (int k = 0; k < 4; ++k) {
            int nk = s->idx[i][k];
            g[nk] += s->w[i][k] * gb;
            for (int l = 0; l < 4; ++l)
                a[9 * nk + stencil_slot(f, nk, s->idx[i][l])] += s->w[i][k] * s->w[i][l] * hb;
        }
    }
    for (int k = 0; k < n; ++k) {
        int kx = k % f->nodes_x, ky = k / f->nodes_x;
        const int nbr[2] = {kx + 1 < f->nodes_x ? k + 1 : -1, ky + 1 < f->nodes_y ? k + f->nodes_x : -1};
        for (int e = 0; e < 2; ++e) {
            int l = nbr[e];
            if (l < 0)
                continue;
            double d = node[k] - node[l];
            a[9 * k + 4] += smooth_weight;
            a[9 * l + 4] += smooth_weight;
            a[9 * k + stencil_slot(f, k, l)] -= smooth_weight;
            a[9 * l + stencil_slot(f, l, k)] -= smooth_weight;
            g[k] += smooth_weight * d;
            g[l] -= smooth_weight * d;
        }
    }
}

/* ---------------------------------------------------------------- the image */

skin_result_t skin_lut_invert_joint(skin_context_t *ctx, const skin_lut_t *lut, const skin_lut_invert_params_t *p,
                                    int width, int height, const float *rgb, float *coef)
{
    int threads = p->threads > 0 ? p->threads : omp_get_num_procs();
    joint_field_t f;
    int longer = width > height ? width : height;
    double cell = (double)longer / (double)p->blend_cells;
    f.cells_x = (int)ceil((double)width / cell - 1e-9);
    f.cells_y = (int)ceil((double)height / cell - 1e-9);
    f.cells_x = f.cells_x < 1 ? 1 : f.cells_x;
    f.cells_y = f.cells_y < 1 ? 1 : f.cells_y;
    f.nodes_x = f.cells_x + 1;
    f.nodes_y = f.cells_y + 1;
    int n = f.nodes_x * f.nodes_y;
    int stride = (longer + JOINT_SAMPLE_SIDE - 1) / JOINT_SAMPLE_SIDE;
    int sx = (width + stride - 1) / stride, sy = (height + stride - 1) / stride;
    joint_sample_t s = {0};
    s.count = sx * sy;
    f.node = malloc(sizeof *f.node * (size_t)n);
    double *trial_node = malloc(sizeof *trial_node * (size_t)n), *a = malloc(sizeof *a * 9 * (size_t)n);
    double *g = malloc(sizeof *g * (size_t)n), *step = malloc(sizeof *step * (size_t)n);
    double *work = malloc(sizeof *work * 4 * (size_t)n), *a_damped = malloc(sizeof *a_damped * 9 * (size_t)n);
    s.x = malloc(sizeof *s.x * (size_t)s.count);
    s.y = malloc(sizeof *s.y * (size_t)s.count);
    s.lab = malloc(sizeof *s.lab * 3 * (size_t)s.count);
    s.u = malloc(sizeof *s.u * 3 * (size_t)s.count);
    s.u_trial = malloc(sizeof *s.u_trial * 3 * (size_t)s.count);
    s.weight = malloc(sizeof *s.weight * (size_t)s.count);
    s.in_gamut = malloc((size_t)s.count);
    s.cost = malloc(sizeof *s.cost * (size_t)s.count);
    s.idx = malloc(sizeof *s.idx * (size_t)s.count);
    s.w = malloc(sizeof *s.w * (size_t)s.count);
    skin_result_t r = SKIN_OK;
    if (!f.node || !trial_node || !a || !g || !step || !work || !a_damped || !s.x || !s.y || !s.lab || !s.u ||
        !s.u_trial || !s.weight || !s.in_gamut || !s.cost || !s.idx || !s.w)
        r = skin_error(ctx, SKIN_ERR_NOMEM, "albedo: out of memory for the joint inversion");
    /* the subsample, started from the per-texel answers in coef */
    for (int j = 0, i = 0; r == SKIN_OK && j < sy; ++j)
        for (int k = 0; k < sx; ++k, ++i) {
            int x = k * stride + stride / 2, y = j * stride + stride / 2;
            x = x < width ? x : width - 1;
            y = y < height ? y : height - 1;
            size_t t = (size_t)y * (size_t)width + (size_t)x;
            s.x[i] = x;
            s.y[i] = y;
            double c[3] = {rgb[3 * t], rgb[3 * t + 1], rgb[3 * t + 2]};
            skin_colour_lab_from_linear(c, s.lab + 3 * (size_t)i);
            for (int ax = 0; ax < 3; ++ax)
                s.u[3 * (size_t)i + (size_t)ax] = skin_lut_unit_from_value(&lut->axis[ax], coef[3 * t + (size_t)ax]);
            /* a texel the per-texel fit cannot match says nothing about blend */
            double rr[3], jac[3][3];
            texel_evaluate(lut, s.u + 3 * (size_t)i, s.lab + 3 * (size_t)i, rr, jac);
            s.in_gamut[i] = norm2(rr) <= JOINT_GAMUT_DE * JOINT_GAMUT_DE;
            s.weight[i] = s.in_gamut[i] ? 1.0 : 0.0;
            field_weights(&f, width, height, x, y, s.idx[i], s.w[i]);
        }
    if (r == SKIN_OK) {
        double per_cell = (double)s.count / ((double)f.cells_x * f.cells_y);
        double smooth_weight = p->blend_smooth * p->blend_smooth * per_cell;
        double prior_u = skin_lut_unit_from_value(&lut->axis[SKIN_LUT_BLEND], p->blend_prior);
        skin_lut_invert_params_t q = *p;
        q.blend_prior = prior_u;
        q.blend_weight = p->field_weight;
        for (int k = 0; k < n; ++k)
            f.node[k] = prior_u;
        double cost = sample_fit(lut, &q, &f, f.node, &s, s.u, smooth_weight, threads);
        double mu = 1e-3;
        skin_progress_begin(ctx->progress, "lut invert: blend field", (uint64_t)p->field_iterations);
        for (int it = 0; it < p->field_iterations && !skin_context_interrupted(ctx); ++it) {
            /* robust weights from the current fit, fixed for this step */
            for (int i = 0; i < s.count; ++i) {
                double rr[3], jb[3];
                if (!s.in_gamut[i])
                    continue;
                projected_blend(lut, s.lab + 3 * (size_t)i, s.u + 3 * (size_t)i, rr, jb);
                s.weight[i] = 1.0 / (1.0 + norm2(rr) / (JOINT_ROBUST_DE * JOINT_ROBUST_DE));
            }
            cost = sample_fit(lut, &q, &f, f.node, &s, s.u, smooth_weight, threads);
            field_system(lut, &q, &f, f.node, &s, smooth_weight, a, g);
            int accepted = 0;
            for (int attempt = 0; attempt < 6 && !accepted; ++attempt) {
                memcpy(a_damped, a, sizeof *a * 9 * (size_t)n);
                for (int k = 0; k < n; ++k) {
                    a_damped[9 * k + 4] = a[9 * k + 4] * (1.0 + mu) + 1e-12;
                    g[k] = -g[k];
                }
                stencil_solve(&f, a_damped, g, step, work);
                for (int k = 0; k < n; ++k) {
                    g[k] = -g[k];
                    double v = f.node[k] + step[k];
                    trial_node[k] = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
                }
                memcpy(s.u_trial, s.u, sizeof *s.u * 3 * (size_t)s.count);
                double trial_cost = sample_fit(lut, &q, &f, trial_node, &s, s.u_trial, smooth_weight, threads);
                if (trial_cost < cost) {
                    accepted = 1;
                    cost = trial_cost;
                    memcpy(f.node, trial_node, sizeof *f.node * (size_t)n);
                    double *t = s.u;
                    s.u = s.u_trial;
                    s.u_trial = t;
                    mu = mu * 0.3 > 1e-6 ? mu * 0.3 : 1e-6;
                } else {
                    mu *= 10.0;
                }
            }
            skin_progress_add(ctx->progress, 1);
            if (!accepted)
                break;
        }
        skin_progress_end(ctx->progress);
        if (skin_context_interrupted(ctx))
            r = skin_error(ctx, SKIN_ERR_INTERRUPTED, "lut invert: interrupted");
    }
    if (r == SKIN_OK) {
        /* every texel: its (Cm, Ch) given the field there */
#pragma omp parallel for schedule(static) num_threads(threads)
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                size_t t = (size_t)y * (size_t)width + (size_t)x;
                int idx[4];
                double w[4], lab_t[3], u[3];
                double c[3] = {rgb[3 * t], rgb[3 * t + 1], rgb[3 * t + 2]};
                skin_colour_lab_from_linear(c, lab_t);
                field_weights(&f, width, height, x, y, idx, w);
                for (int ax = 0; ax < 3; ++ax)
                    u[ax] = skin_lut_unit_from_value(&lut->axis[ax], coef[3 * t + (size_t)ax]);
                u[1] = field_value(&f, f.node, idx, w);
                texel_fit(lut, lab_t, u, p->iterations);
                for (int ax = 0; ax < 3; ++ax)
                    coef[3 * t + (size_t)ax] = (float)skin_lut_value_from_unit(&lut->axis[ax], u[ax]);
            }
    }
    sample_free(&s);
    free(f.node);
    free(trial_node);
    free(a);
    free(a_damped);
    free(g);
    free(step);
    free(work);
    return r;
}
