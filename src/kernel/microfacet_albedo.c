/*
 * microfacet_albedo.c — the energy-compensation data of the rough dielectric interface:
 * the single-scattering directional albedo E(mu) for wo outside and inside, integrated by
 * deterministic quadrature over microfacet normals, their cosine-weighted averages and the
 * compensation-lobe constants (the derivation is at the top of microfacet.c). Runs once per
 * interface (skin_interface_make), about 30 ms; no allocation.
 */
#include <math.h>

#include "kernel/microfacet_internal.h"
/* ---------------------------------------------------------------- albedo tables */

#define ALBEDO_NODES SKIN_INTERFACE_ALBEDO_NODES
#define ALBEDO_MAX_BREAKS 12 /* polar break points of one albedo integral */
#define ALBEDO_MAX_SPLITS 5  /* azimuthal ends and split points of one row */
#define ALBEDO_SCAN_STEPS 256 /* polar steps of the search for refraction-horizon breaks */

/* Gauss-Legendre rules on [-1, 1], positive abscissae and their weights (symmetric). */
static const double gauss16_x[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274, 0.6178762444026438,
                                    0.7554044083550030, 0.8656312023878318, 0.9445750230732326, 0.9894009349916499};
static const double gauss16_w[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025, 0.1495959888165767,
                                    0.1246289712555339, 0.0951585116824928, 0.0622535239386479, 0.0271524594117541};
static const double gauss8_x[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
static const double gauss8_w[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};

/* Node i of the n-point rule (n = 16 or 8) on [a, b] after the substitution
 * t -> 3 t^2 - 2 t^3, which turns a square-root kink at either end (Fresnel at the
 * critical angle, a split point moving as a square root) into a smooth integrand. */
static void gauss_node(int n, int i, double a, double b, double *x, double *w)
{
    const double *gx = n == 16 ? gauss16_x : gauss8_x, *gw = n == 16 ? gauss16_w : gauss8_w;
    int half = n / 2, k = i < half ? half - 1 - i : i - half;
    double t = 0.5 * (1.0 + (i < half ? -gx[k] : gx[k]));
    *x = a + (b - a) * t * t * (3.0 - 2.0 * t);
    *w = 0.5 * gw[k] * (b - a) * 6.0 * t * (1.0 - t);
}

static void sort_ascending(double *v, int n)
{
    for (int i = 1; i < n; i++) {
        double x = v[i];
        int j = i;
        for (; j > 0 && v[j - 1] > x; j--)
            v[j] = v[j - 1];
        v[j] = x;
    }
}

/* One incident direction of an albedo integral: wo = (sin_o, 0, sigma mu). A normal m at
 * polar angle theta_m and azimuth phi has c = sigma (wo.m) = mu cos theta_m +
 * sigma sin_o sin theta_m cos phi, which is monotonic in phi; c > 0 where wo sees m. */
typedef struct albedo_setup {
    skin_vec3_t wo;
    float lambda_o;      /* Smith Λ(wo) */
    double mu, sin_o;    /* |wo.z| and wo.x */
    double sigma;        /* +1: wo outside, -1: inside */
    double eta_t;        /* n on the far side / n on wo's side */
    double cos_critical; /* c below which m reflects totally; 0 when it never does */
} albedo_setup_t;

/* The single-scattering weight of the normal m averaged over the Fresnel choice,
 * [F G(wo, wr) + (1 - F) G(wo, wt)] |wo.m| / (|wo.z| m.z), each term where its direction
 * lands on its side: the weight of a sample drawn from D(m) m.z, so that the albedo is
 * E(wo) = ∫ D(m) m.z weight dm for either distribution (GGX's visible-normal sampler has
 * the same mean). */
static double albedo_weight(const skin_interface_t *bsdf, const albedo_setup_t *a, skin_vec3_t m)
{
    skin_vec3_t wo = a->wo;
    float dot_o = skin_vec3_dot(wo, m);
    if (dot_o * wo.z <= 0.0f)
        return 0.0;
    float cos_t, etap;
    float fresnel = skin_fresnel_dielectric_cos_t(dot_o, bsdf->eta, &cos_t);
    double sum = 0.0;
    skin_vec3_t wr = reflect_about(wo, m, dot_o);
    if (wr.z * wo.z > 0.0f)
        sum += fresnel / (1.0f + a->lambda_o + skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wr));
    if (fresnel < 1.0f) {
        skin_vec3_t wt = refract_about(wo, m, dot_o, cos_t, bsdf->eta, &etap);
        if (wt.z * wo.z < 0.0f) {
            float lambda_t = skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wt);
            sum += (1.0f - fresnel) / (1.0f + a->lambda_o + lambda_t);
        }
    }
    return sum * fabsf(dot_o) / (fabsf(wo.z) * m.z);
}

/* The azimuth in (0, pi) where sigma (wo.m) = c on the row (cos_m, sin_m); 0 if none. */
static int albedo_phi_at(const albedo_setup_t *a, double cos_m, double sin_m, double c, double *phi)
{
    if (!(a->sin_o > 0.0 && sin_m > 0.0))
        return 0;
    double x = a->sigma * (c - a->mu * cos_m) / (a->sin_o * sin_m);
    if (!(x > -1.0 && x < 1.0))
        return 0;
    *phi = acos(x);
    return 1;
}

/* The c of a normal on the row cos_m whose refracted direction is grazing: solving
 * (c / e - cos_t(c)) cos_m = mu / e for c (e = eta_t < 1, from the denser side). */
static int albedo_transmission_horizon(const albedo_setup_t *a, double cos_m, double *c)
{
    double e = a->eta_t, q = a->mu / (e * cos_m);
    double v = e * (q * q - 1.0 + 1.0 / (e * e)) / (2.0 * q);
    if (!(v > 0.0 && v < 1.0 && v / e - q >= 0.0))
        return 0;
    *c = v;
    return 1;
}

/* (1/pi) ∫ weight dphi over phi in [0, pi] (the integrand is even in phi) for normals at
 * tan(theta_m) = tan_m: over the azimuths wo sees, split where the integrand has a kink —
 * the critical angle of m, and the reflected and the refracted direction crossing the
 * horizon, where G goes to 0 linearly. */
static double albedo_row(const skin_interface_t *bsdf, const albedo_setup_t *a, double tan_m)
{
    double cos_m = 1.0 / sqrt(1.0 + tan_m * tan_m), sin_m = tan_m * cos_m;
    double lo = 0.0, hi = SKIN_PI;
    if (a->sin_o > 0.0 && sin_m > 0.0) {
        double x = fmin(1.0, a->mu * cos_m / (a->sin_o * sin_m)); /* visible: sigma cos(phi) > -x */
        if (a->sigma > 0.0)
            hi = acos(-x);
        else
            lo = acos(x);
    }
    double split[ALBEDO_MAX_SPLITS], phi, c;
    int n = 0;
    split[n++] = lo;
    split[n++] = hi;
    if (albedo_phi_at(a, cos_m, sin_m, a->mu / (2.0 * cos_m), &phi))
        split[n++] = phi; /* reflection horizon: sigma wr.z = 2 c cos_m - mu */
    if (a->cos_critical > 0.0) {
        if (albedo_phi_at(a, cos_m, sin_m, a->cos_critical, &phi))
            split[n++] = phi;
        if (albedo_transmission_horizon(a, cos_m, &c) && albedo_phi_at(a, cos_m, sin_m, c, &phi))
            split[n++] = phi;
    }
    sort_ascending(split, n);
    double sum = 0.0;
    for (int k = 0; k + 1 < n; k++) {
        double p0 = fmax(split[k], lo), p1 = fmin(split[k + 1], hi);
        for (int i = 0; p1 > p0 && i < 8; i++) {
            double w;
            gauss_node(8, i, p0, p1, &phi, &w);
            skin_vec3_t m = skin_vec3((float)(sin_m * cos(phi)), (float)(sin_m * sin(phi)), (float)cos_m);
            sum += w * albedo_weight(bsdf, a, m);
        }
    }
    return sum * (1.0 / SKIN_PI);
}

/* The polar variable s in [0, 1) of the integral over normals, with P(s), the D(m) m.z
 * probability of theta_m below theta(s), smooth in s: GGX tan = alpha s / (1 - s),
 * P = s^2 / (s^2 + (1 - s)^2); Beckmann tan^2 = -2 alpha^2 ln(1 - s), P = 1 - (1 - s)^2.
 * Returns tan(theta_m), writes dP/ds. */
static double albedo_polar(const skin_interface_t *bsdf, double s, double *dp_ds)
{
    if (bsdf->distribution == SKIN_MICROFACET_GGX) {
        double r = s / (1.0 - s);
        *dp_ds = 2.0 * r / ((1.0 + r * r) * (1.0 + r * r) * (1.0 - s) * (1.0 - s));
        return bsdf->alpha * r;
    }
    *dp_ds = 2.0 * (1.0 - s);
    return bsdf->alpha * sqrt(-2.0 * log(1.0 - s));
}

static double albedo_polar_inverse(const skin_interface_t *bsdf, double tan_m)
{
    double r = tan_m / bsdf->alpha;
    return bsdf->distribution == SKIN_MICROFACET_GGX ? r / (1.0 + r) : 1.0 - exp(-0.5 * r * r);
}

/* Where the refraction-horizon split of the row theta_m sits against the row's end
 * cos(phi) = edge: positive on one side, negative on the other; *ok = 0 where the row has
 * no refraction horizon. */
static double albedo_refraction_edge(const albedo_setup_t *a, double theta_m, double edge, int *ok)
{
    double c;
    *ok = albedo_transmission_horizon(a, cos(theta_m), &c);
    return *ok ? a->sigma * (c - a->mu * cos(theta_m)) / (a->sin_o * sin(theta_m)) - edge : 0.0;
}

/* Polar angles where a row's split points appear or vanish (the rows' integral has a
 * kink there): sigma (wo.m) = c touches phi = 0 or pi at theta_m = |theta_o -+ acos c|.
 * Visibility (c = 0) and the critical angle have that closed form, the reflection horizon
 * gives pi/4 -+ theta_o / 2; the refraction horizon is found by scan and bisection. */
static int albedo_polar_breaks(const albedo_setup_t *a, double *theta)
{
    double theta_o = acos(a->mu);
    int n = 0, ok;
    theta[n++] = 0.5 * SKIN_PI - theta_o;
    theta[n++] = 0.25 * SKIN_PI - 0.5 * theta_o;
    theta[n++] = 0.25 * SKIN_PI + 0.5 * theta_o;
    if (!(a->cos_critical > 0.0) || !(a->sin_o > 0.0))
        return n;
    double theta_c = acos(a->cos_critical);
    theta[n++] = fabs(theta_o - theta_c);
    theta[n++] = theta_o + theta_c;
    for (int edge = -1; edge <= 1; edge += 2) {
        double previous_theta = 0.0, previous = 0.0;
        int had = 0;
        for (int i = 1; i < ALBEDO_SCAN_STEPS && n < ALBEDO_MAX_BREAKS; i++) {
            double t = 0.5 * SKIN_PI * i / ALBEDO_SCAN_STEPS, g = albedo_refraction_edge(a, t, edge, &ok);
            if (ok && had && (g > 0.0) != (previous > 0.0)) {
                double t0 = previous_theta, t1 = t;
                for (int k = 0; k < 50; k++) { /* bisection; a row without a horizon counts as 0 */
                    double tm = 0.5 * (t0 + t1);
                    int ok_m;
                    if ((albedo_refraction_edge(a, tm, edge, &ok_m) > 0.0) == (previous > 0.0))
                        t0 = tm;
                    else
                        t1 = tm;
                }
                theta[n++] = 0.5 * (t0 + t1);
            }
            previous_theta = t;
            previous = g;
            had = ok;
        }
    }
    return n;
}

/* E(wo) of the single-scattering model for |wo.z| = mu on one side (importance mode):
 * ∫ ds dP/ds albedo_row over panels of width <= 0.25 (Beckmann) or 0.1 (GGX, whose long
 * tail puts more structure at grazing normals), split at the polar break points. */
static double albedo_integrate(const skin_interface_t *bsdf, double mu, int inside)
{
    albedo_setup_t a;
    a.mu = mu;
    a.sin_o = sqrt(fmax(0.0, 1.0 - mu * mu));
    a.sigma = inside ? -1.0 : 1.0;
    a.eta_t = inside ? 1.0 / bsdf->eta : bsdf->eta;
    a.cos_critical = a.eta_t < 1.0 ? sqrt(1.0 - a.eta_t * a.eta_t) : 0.0;
    a.wo = skin_vec3((float)a.sin_o, 0.0f, (float)(a.sigma * mu));
    a.lambda_o = skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, a.wo);

    double theta[ALBEDO_MAX_BREAKS], s[ALBEDO_MAX_BREAKS + 2];
    int n_theta = albedo_polar_breaks(&a, theta), n = 0;
    s[n++] = 0.0;
    s[n++] = 1.0;
    for (int i = 0; i < n_theta; i++)
        if (theta[i] > 0.0 && theta[i] < 0.5 * SKIN_PI)
            s[n++] = albedo_polar_inverse(bsdf, tan(theta[i]));
    sort_ascending(s, n);
    double width = bsdf->distribution == SKIN_MICROFACET_GGX ? 0.1 : 0.25, sum = 0.0;
    for (int k = 0; k + 1 < n; k++) {
        int panels = (int)ceil((s[k + 1] - s[k]) / width);
        double h = (s[k + 1] - s[k]) / (panels > 0 ? panels : 1);
        for (int j = 0; j < panels; j++)
            for (int i = 0; i < 16; i++) {
                double x, w, dp_ds;
                gauss_node(16, i, s[k] + j * h, s[k] + (j + 1) * h, &x, &w);
                double tan_m = albedo_polar(bsdf, x, &dp_ds);
                if (dp_ds > 0.0)
                    sum += w * dp_ds * albedo_row(bsdf, &a, tan_m);
            }
    }
    return sum;
}

/* mu at table node x = k / (N - 1): sin^2(pi x / 2), and its derivative in x. */
static double albedo_node_mu(double x, double *dmu_dx)
{
    *dmu_dx = 0.5 * SKIN_PI * sin(SKIN_PI * x);
    double r = sin(0.5 * SKIN_PI * x);
    return r * r;
}

/* Lavg = 2 ∫ (1 - E(mu)) mu dmu of the table as the kernel interpolates it (linear in x). */
static double albedo_loss_average(const float *table)
{
    double sum = 0.0, h = 1.0 / (ALBEDO_NODES - 1);
    for (int k = 0; k + 1 < ALBEDO_NODES; k++)
        for (int i = 0; i < 8; i++) {
            double x, w, dmu_dx;
            gauss_node(8, i, k * h, (k + 1) * h, &x, &w);
            double t = x / h - k, mu = albedo_node_mu(x, &dmu_dx);
            double albedo = (1.0 - t) * table[k] + t * table[k + 1];
            sum += w * 2.0 * (1.0 - albedo) * mu * dmu_dx;
        }
    return sum;
}

/* Favg = 2 ∫ F(mu) mu dmu for light from outside. */
static double fresnel_average(float eta)
{
    double sum = 0.0, h = 1.0 / (ALBEDO_NODES - 1);
    for (int k = 0; k + 1 < ALBEDO_NODES; k++)
        for (int i = 0; i < 8; i++) {
            double x, w, dmu_dx;
            gauss_node(8, i, k * h, (k + 1) * h, &x, &w);
            double mu = albedo_node_mu(x, &dmu_dx);
            sum += w * 2.0 * skin_fresnel_dielectric((float)mu, eta) * mu * dmu_dx;
        }
    return sum;
}

/* The lobe constants of the derivation at the top of this file from the two loss
 * averages. A side that loses (almost) nothing gets no lobes towards it. */
static void energy_constants(skin_interface_energy_t *e, double loss_out, double loss_in, double eta)
{
    const double tiny = 1e-7;
    double share_out = loss_in > tiny && loss_out > tiny ? 1.0 - e->fresnel_average : 0.0;
    if (share_out * loss_out > eta * eta * loss_in)
        share_out = eta * eta * loss_in / loss_out; /* keeps c_R[inside] >= 0 */
    double transmit_out = loss_in > tiny ? share_out / (SKIN_PI * loss_in) : 0.0;
    double transmit_in = transmit_out / (eta * eta);
    double share_in = transmit_in * SKIN_PI * loss_out;
    e->albedo_average[0] = (float)(1.0 - loss_out);
    e->albedo_average[1] = (float)(1.0 - loss_in);
    e->reflect[0] = loss_out > tiny ? (float)((1.0 - share_out) / (SKIN_PI * loss_out)) : 0.0f;
    e->reflect[1] = loss_in > tiny ? (float)(fmax(0.0, 1.0 - share_in) / (SKIN_PI * loss_in)) : 0.0f;
    e->transmit[0] = (float)transmit_out;
    e->transmit[1] = (float)transmit_in;
    e->transmit_share[0] = (float)share_out;
    e->transmit_share[1] = (float)fmin(1.0, share_in);
}

void skin_interface_precompute(skin_interface_t *bsdf)
{
    skin_interface_energy_t *e = &bsdf->energy;
    int smooth = skin_interface_is_specular(bsdf);
    e->fresnel_average = (float)fresnel_average(bsdf->eta);
    for (int side = 0; side < 2; side++)
        for (int k = 0; k < ALBEDO_NODES; k++) {
            double dmu_dx, mu = albedo_node_mu((double)k / (ALBEDO_NODES - 1), &dmu_dx);
            mu = fmin(1.0 - 1e-6, fmax(1e-5, mu)); /* wo neither grazing nor exactly normal */
            double albedo = smooth ? 1.0 : albedo_integrate(bsdf, mu, side);
            e->albedo[side][k] = (float)fmin(1.0, fmax(0.0, albedo));
        }
    energy_constants(e, albedo_loss_average(e->albedo[0]), albedo_loss_average(e->albedo[1]), bsdf->eta);
}
