/*
 * microfacet.c — the rough dielectric interface BSDF of the skin (see microfacet.h).
 *
 * Walter et al. 2007, in pbrt's convention (wo and wi point away from the surface, the
 * local normal +z points out of the skin, eta = n_inside / n_outside):
 *   reflection    f_r = D(m) G(wo, wi) F(wo.m) / (4 |wo.z| |wi.z|),  m = normalize(wo + wi)
 *   transmission  f_t = D(m) G(wo, wi) (1 - F(wo.m)) |wi.m| |wo.m|
 *                       / (|wo.z| |wi.z| (wi.m + wo.m / etap)^2)       [/ etap^2, radiance]
 *                 m = normalize(wo + etap wi), etap = n_wi side / n_wo side  (Eq. 16, 21)
 * with m turned to +z, and both wo and wi required on the front of m (wo.m and wo.z of
 * one sign, wi.m and wi.z of one sign), which is Walter's chi+ and rules out the
 * back-facing microfacets. The Jacobians of the half-vector maps are
 * 1 / (4 |wo.m|) (reflection) and |wi.m| / (wi.m + wo.m / etap)^2 (refraction, Eq. 17).
 * On transmission 1 - F comes from both cosines of the refraction pair (1 - r^2 =
 * 4ab / (a + b)^2): the same value from either end, with nothing cancelling near the
 * critical angle of m, so eval is reciprocal to float precision.
 *
 * The sampling weight f |wi.z| / pdf simplifies, for both lobes, to
 * D(m) G |wo.m| / (|wo.z| pdf_m(m)) (times 1/etap^2 for radiance transmission): for GGX's
 * visible normals that is G / G1(wo), for Beckmann's D(m) m.z it is G |wo.m| / (|wo.z| m.z).
 * The test suite checks it against f |cos| / pdf and against an independent estimate.
 *
 * Multiple-scattering compensation (Kulla & Conty 2017, extended to refraction).
 * Notation: side o = outside (n = 1), side i = inside (n = eta); E_o(mu), E_i(mu) the
 * single-scattering albedos R + T (importance mode) for wo on that side at |wo.z| = mu;
 * L_s(mu) = 1 - E_s(mu) the lost part; Lavg_s = 2 ∫ L_s(mu) mu dmu = 1 - Eavg_s, so that
 * ∫ L_s(|w.z|) |w.z| dw over a hemisphere = pi Lavg_s. Importance-mode lobes
 *   f(wo, wi) = c_R[s] L_s(mu_o) L_s(mu_i)        wo, wi both on side s
 *   f(wo, wi) = c_T[s] L_s(mu_o) L_s'(mu_i)       wo on s, wi on the other side s'
 * (1) Energy, wo outside: ∫ f |wi.z| dwi = L_o(mu_o) [c_R[o] pi Lavg_o + c_T[o] pi Lavg_i],
 *     which must equal the missing L_o(mu_o) for every mu_o:
 *       c_R[o] pi Lavg_o + c_T[o] pi Lavg_i = 1;   inside:  c_R[i] pi Lavg_i + c_T[i] pi Lavg_o = 1.
 * (2) Reciprocity. Radiance mode is f_rad = f_imp n_wo^2 / n_wi^2 (the 1/etap^2 of a
 *     transmission), and f_rad(wo, wi) / n_wo^2 = f_rad(wi, wo) / n_wi^2 becomes
 *     f_imp(wo, wi) / n_wi^2 = f_imp(wi, wo) / n_wo^2; with wo outside, wi inside:
 *       c_T[o] / eta^2 = c_T[i].
 *     Reflection lobes are symmetric products, reciprocal as they stand.
 * (3) One free parameter is left: the transmitted share of the compensated energy from
 *     outside, t_o = c_T[o] pi Lavg_i. Physics: light that has bounced between microfacets
 *     leaves them in a spread of directions and crosses like diffuse light, so
 *     t_o = 1 - Favg, with Favg = 2 ∫ F(mu) mu dmu the smooth interface's hemispherical
 *     reflectance from outside (0.0768 for eta = 1.4). Then
 *       c_T[o] = t_o / (pi Lavg_i),  c_R[o] = (1 - t_o) / (pi Lavg_o),
 *       c_T[i] = c_T[o] / eta^2,     t_i = c_T[i] pi Lavg_o = t_o Lavg_o / (eta^2 Lavg_i),
 *       c_R[i] = (1 - t_i) / (pi Lavg_i).
 *     Signs: c_T, c_R[o] >= 0 for 0 <= t_o <= 1; c_R[i] >= 0 needs t_i <= 1, i.e.
 *     t_o <= eta^2 Lavg_i / Lavg_o. Skin has Lavg_i > Lavg_o (TIR makes the inside lose
 *     more), so it holds by far (t_i = 0.088 at the defaults); otherwise t_o is clamped
 *     there and the inside lobe is all transmission. A side that loses nothing (Lavg ~ 0:
 *     a nearly smooth interface) gets zero lobes towards it.
 * Both E tables are integrated once per interface (skin_interface_precompute) and
 * interpolated linearly; Lavg is the integral of that interpolant, so (1) holds for the
 * interpolated table exactly and the remaining error is the table's, ~2e-4.
 * Sampling mixes the two strategies with the probability 1 - E(wo) of the compensation,
 * which is its exact share of the albedo: the compensation then picks transmission with
 * probability t_s and a cosine-weighted direction, and pdf and weight are those of the
 * mixture, so sample, pdf and eval agree and MIS stays exact.
 *
 * Invariants: every returned weight, pdf and f is finite and >= 0; a sample with flags 0
 * has weight and pdf 0. No allocation, no I/O, no recursion.
 */
#include "skin/microfacet.h"

/* ---------------------------------------------------------------- microfacet normals */

/* Heitz 2018: stretch wo to the alpha = 1 configuration, sample the projected hemisphere
 * as seen from it (a disk whose lower half is squashed), unstretch the normal. */
static skin_vec3_t sample_ggx_visible_normal(float alpha, skin_vec3_t wo, float u1, float u2)
{
    float side = wo.z < 0.0f ? -1.0f : 1.0f; /* look from wo's side: visible normals face it */
    skin_vec3_t v = skin_vec3_normalize(skin_vec3(side * alpha * wo.x, side * alpha * wo.y, side * wo.z));
    float len2 = v.x * v.x + v.y * v.y;
    skin_vec3_t t1 = len2 > 0.0f ? skin_vec3_scale(skin_vec3(-v.y, v.x, 0.0f), 1.0f / sqrtf(len2))
                                 : skin_vec3(1.0f, 0.0f, 0.0f);
    skin_vec3_t t2 = skin_vec3_cross(v, t1);
    float r = sqrtf(u1);
    float phi = 2.0f * SKIN_PI * u2;
    float p1 = r * cosf(phi);
    float p2 = r * sinf(phi);
    float blend = 0.5f * (1.0f + v.z);
    p2 = (1.0f - blend) * sqrtf(fmaxf(0.0f, 1.0f - p1 * p1)) + blend * p2;
    float p3 = sqrtf(fmaxf(0.0f, 1.0f - p1 * p1 - p2 * p2));
    skin_vec3_t h = skin_vec3_add(skin_vec3_add(skin_vec3_scale(t1, p1), skin_vec3_scale(t2, p2)),
                                  skin_vec3_scale(v, p3));
    return skin_vec3_normalize(skin_vec3(alpha * h.x, alpha * h.y, fmaxf(1e-6f, h.z)));
}

/* Walter et al. 2007, Eq. 28: tan^2(theta_m) = -alpha^2 ln(1 - u1), phi_m = 2 pi u2. */
static skin_vec3_t sample_beckmann_normal(float alpha, float u1, float u2)
{
    float tan2 = -alpha * alpha * logf(1.0f - u1);
    float cos_theta = 1.0f / sqrtf(1.0f + tan2);
    float sin_theta = sqrtf(tan2) * cos_theta;
    float phi = 2.0f * SKIN_PI * u2;
    return skin_vec3(sin_theta * cosf(phi), sin_theta * sinf(phi), cos_theta);
}

skin_vec3_t skin_microfacet_sample_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                          float u1, float u2)
{
    if (distribution == SKIN_MICROFACET_GGX)
        return sample_ggx_visible_normal(alpha, wo, u1, u2);
    return sample_beckmann_normal(alpha, u1, u2);
}

/* pdf_normal from parts the caller already has: Λ(wo), D(m), wo.z and wo.m. */
static float pdf_normal(skin_microfacet_distribution_t distribution, float lambda_o, float d, float cos_o, float dot_o,
                        skin_vec3_t m)
{
    if (distribution == SKIN_MICROFACET_GGX)
        return fabsf(dot_o) * d / ((1.0f + lambda_o) * fabsf(cos_o));
    return d * m.z;
}

float skin_microfacet_pdf_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                 skin_vec3_t m)
{
    return pdf_normal(distribution, skin_microfacet_lambda(distribution, alpha, wo),
                      skin_microfacet_d(distribution, alpha, m), wo.z, skin_vec3_dot(wo, m), m);
}

/* ---------------------------------------------------------------- scattering about m */

/* Mirror wo about the microfacet normal m (dot_o = wo.m). */
static skin_vec3_t reflect_about(skin_vec3_t wo, skin_vec3_t m, float dot_o)
{
    return skin_vec3_madd(skin_vec3_neg(wo), m, 2.0f * dot_o);
}

/* Snell about m: wi = -wo / etap + (|wo.m| / etap - cos_t) (+-m), on the far side of m;
 * cos_t from skin_fresnel_dielectric_cos_t, *etap = n on the far side / n on wo's side. */
static skin_vec3_t refract_about(skin_vec3_t wo, skin_vec3_t m, float dot_o, float cos_t, float eta, float *etap)
{
    float side = dot_o > 0.0f ? 1.0f : -1.0f;
    *etap = dot_o > 0.0f ? eta : 1.0f / eta;
    return skin_vec3_madd(skin_vec3_scale(wo, -1.0f / *etap), m, side * (fabsf(dot_o) / *etap - cos_t));
}

/* ---------------------------------------------------------------- set-up */

skin_interface_t skin_interface_make(skin_microfacet_distribution_t distribution, float roughness, float ior_inside,
                                     float ior_outside, skin_interface_mode_t mode)
{
    skin_interface_t bsdf;
    SKIN_ASSERT(roughness >= 0.0f && roughness <= 1.0f);
    SKIN_ASSERT(ior_inside > 0.0f && ior_outside > 0.0f);
    bsdf.distribution = distribution;
    bsdf.alpha = roughness;
    bsdf.eta = ior_inside / ior_outside;
    bsdf.mode = mode;
    bsdf.multiscatter = 1;
    skin_interface_precompute(&bsdf);
    return bsdf;
}

skin_interface_t skin_interface_default(void)
{
    return skin_interface_make(SKIN_MICROFACET_BECKMANN, SKIN_INTERFACE_DEFAULT_ROUGHNESS, SKIN_INTERFACE_DEFAULT_IOR,
                               1.0f, SKIN_INTERFACE_RADIANCE);
}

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

/* Linear interpolation of a table at mu = |cos|, in the node variable
 * x = acos(1 - 2 mu) / pi (mu = sin^2(pi x / 2)). */
static float albedo_lookup(const float *table, float mu)
{
    float x = acosf(fminf(1.0f, fmaxf(-1.0f, 1.0f - 2.0f * mu))) * ((ALBEDO_NODES - 1) * SKIN_INV_PI);
    int k = (int)x;
    k = k < 0 ? 0 : (k > ALBEDO_NODES - 2 ? ALBEDO_NODES - 2 : k);
    float t = fminf(1.0f, fmaxf(0.0f, x - (float)k));
    return table[k] + t * (table[k + 1] - table[k]);
}


/* ---------------------------------------------------------------- evaluation */

/* Fresnel transmittance 1 - F of a refraction pair about m from both cosines, |wo.m| and
 * |wi.m| (etap = n_wi side / n_wo side), written as 1 - r^2 = 4ab / (a + b)^2 so nothing
 * cancels where F -> 1. Symmetric in the pair, so eval stays reciprocal where the
 * one-cosine form is ill-conditioned: from inside near the critical angle of m. */
static float transmittance_refraction_pair(float cos_o, float cos_i, float etap)
{
    float parallel = etap * cos_o + cos_i, perpendicular = cos_o + etap * cos_i;
    return 2.0f * etap * cos_o * cos_i * (1.0f / (parallel * parallel) + 1.0f / (perpendicular * perpendicular));
}

/* The single-scattering lobes (Walter et al.): f, and the pdf of sample_single. */
static float eval_single(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi, float *pdf)
{
    *pdf = 0.0f;
    float cos_o = wo.z, cos_i = wi.z;
    int reflect = (cos_o > 0.0f) == (cos_i > 0.0f);
    float etap = reflect ? 1.0f : (cos_o > 0.0f ? bsdf->eta : 1.0f / bsdf->eta);

    /* the (generalised) half vector, turned to the outside */
    skin_vec3_t m = skin_vec3_madd(wo, wi, etap);
    float len2 = skin_vec3_dot(m, m);
    if (len2 <= 0.0f)
        return 0.0f;
    m = skin_vec3_scale(m, (m.z < 0.0f ? -1.0f : 1.0f) / sqrtf(len2));
    float dot_o = skin_vec3_dot(wo, m), dot_i = skin_vec3_dot(wi, m);
    if (dot_o * cos_o <= 0.0f || dot_i * cos_i <= 0.0f)
        return 0.0f; /* back-facing microfacet */

    float d = skin_microfacet_d(bsdf->distribution, bsdf->alpha, m);
    float lambda_o = skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wo);
    float g = 1.0f / (1.0f + lambda_o + skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wi));
    float pdf_m = pdf_normal(bsdf->distribution, lambda_o, d, cos_o, dot_o, m);
    if (reflect) {
        float fresnel = skin_fresnel_dielectric(dot_o, bsdf->eta);
        *pdf = pdf_m / (4.0f * fabsf(dot_o)) * fresnel;
        return d * g * fresnel / (4.0f * fabsf(cos_o * cos_i));
    }
    float denom = dot_i + dot_o / etap;
    float denom2 = denom * denom;
    if (denom2 <= 0.0f)
        return 0.0f;
    float transmit = transmittance_refraction_pair(fabsf(dot_o), fabsf(dot_i), etap);
    *pdf = pdf_m * fabsf(dot_i) / denom2 * transmit;
    float f = d * g * transmit * fabsf(dot_i * dot_o) / (fabsf(cos_o * cos_i) * denom2);
    return bsdf->mode == SKIN_INTERFACE_RADIANCE ? f / (etap * etap) : f;
}

/* E(wo), the albedo of the single-scattering lobes: the probability with which the
 * sampler takes them, 1 - E(wo) that of the compensation. */
static float albedo_at(const skin_interface_t *bsdf, float cos_o)
{
    return albedo_lookup(bsdf->energy.albedo[cos_o > 0.0f ? 0 : 1], fabsf(cos_o));
}

/* The compensation lobes from the two cosines and albedo_o = E(wo): f (radiance
 * transmission / etap^2), and the pdf of sample_compensation times its selection
 * probability 1 - E(wo). */
static float eval_compensation(const skin_interface_t *bsdf, float cos_o, float albedo_o, float cos_i, float *pdf)
{
    const skin_interface_energy_t *e = &bsdf->energy;
    int side_o = cos_o > 0.0f ? 0 : 1, side_i = cos_i > 0.0f ? 0 : 1;
    float loss_o = 1.0f - albedo_o, loss_i = 1.0f - albedo_lookup(e->albedo[side_i], fabsf(cos_i));
    float f, share;
    if (side_o == side_i) {
        f = e->reflect[side_o] * loss_o * loss_i;
        share = 1.0f - e->transmit_share[side_o];
    } else {
        float etap = side_o == 0 ? bsdf->eta : 1.0f / bsdf->eta;
        f = e->transmit[side_o] * loss_o * loss_i;
        share = e->transmit_share[side_o];
        if (bsdf->mode == SKIN_INTERFACE_RADIANCE)
            f /= etap * etap;
    }
    *pdf = loss_o * share * fabsf(cos_i) * SKIN_INV_PI;
    return f;
}

float skin_interface_single_albedo(const skin_interface_t *bsdf, float cos_o)
{
    return skin_interface_is_specular(bsdf) ? 1.0f : albedo_at(bsdf, cos_o);
}

float skin_interface_eval_pdf(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi, float *pdf)
{
    *pdf = 0.0f;
    if (skin_interface_is_specular(bsdf) || wo.z == 0.0f || wi.z == 0.0f)
        return 0.0f;
    float pdf_single, pdf_comp;
    float f = eval_single(bsdf, wo, wi, &pdf_single);
    if (!bsdf->multiscatter) {
        *pdf = pdf_single;
        return f;
    }
    float albedo_o = albedo_at(bsdf, wo.z);
    f += eval_compensation(bsdf, wo.z, albedo_o, wi.z, &pdf_comp);
    *pdf = albedo_o * pdf_single + pdf_comp;
    return f;
}

float skin_interface_eval(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi)
{
    float pdf;
    return skin_interface_eval_pdf(bsdf, wo, wi, &pdf);
}

float skin_interface_pdf(const skin_interface_t *bsdf, skin_vec3_t wo, skin_vec3_t wi)
{
    float pdf;
    skin_interface_eval_pdf(bsdf, wo, wi, &pdf);
    return pdf;
}

/* ---------------------------------------------------------------- sampling */

#define ONE_MINUS_ULP 0.99999994f /* the largest float below 1 */

static skin_interface_sample_t no_sample(void)
{
    skin_interface_sample_t s;
    s.wi = skin_vec3(0.0f, 0.0f, 0.0f);
    s.weight = 0.0f;
    s.pdf = 0.0f;
    s.eta = 1.0f;
    s.flags = 0u;
    return s;
}

/* Smooth interface: mirror reflection with probability F, Snell refraction otherwise. */
static skin_interface_sample_t sample_specular(const skin_interface_t *bsdf, skin_vec3_t wo, float u3)
{
    skin_interface_sample_t s = no_sample();
    float cos_t;
    float fresnel = skin_fresnel_dielectric_cos_t(wo.z, bsdf->eta, &cos_t);
    if (u3 < fresnel) {
        s.wi = skin_vec3(-wo.x, -wo.y, wo.z);
        s.weight = 1.0f;
        s.pdf = fresnel;
        s.flags = SKIN_INTERFACE_REFLECTION | SKIN_INTERFACE_SPECULAR;
        return s;
    }
    float etap = wo.z > 0.0f ? bsdf->eta : 1.0f / bsdf->eta;
    s.wi = skin_vec3(-wo.x / etap, -wo.y / etap, wo.z > 0.0f ? -cos_t : cos_t);
    s.weight = bsdf->mode == SKIN_INTERFACE_RADIANCE ? 1.0f / (etap * etap) : 1.0f;
    s.pdf = 1.0f - fresnel;
    s.eta = etap;
    s.flags = SKIN_INTERFACE_TRANSMISSION | SKIN_INTERFACE_SPECULAR;
    return s;
}

/* The single-scattering sampler: a microfacet normal, then reflection with probability
 * F(wo.m); weight and pdf of the single-scattering lobes alone. */
static skin_interface_sample_t sample_single(const skin_interface_t *bsdf, skin_vec3_t wo, float u1, float u2,
                                             float u3)
{
    skin_interface_sample_t s = no_sample();
    float cos_o = wo.z;
    skin_vec3_t m = skin_microfacet_sample_normal(bsdf->distribution, bsdf->alpha, wo, u1, u2);
    float dot_o = skin_vec3_dot(wo, m);
    if (dot_o * cos_o <= 0.0f)
        return s; /* Beckmann's D(m) m.z sampling can pick a normal wo cannot see */
    float cos_t;
    float fresnel = skin_fresnel_dielectric_cos_t(dot_o, bsdf->eta, &cos_t);
    float etap = 1.0f;
    skin_vec3_t wi;
    if (u3 < fresnel) {
        wi = reflect_about(wo, m, dot_o);
        if (wi.z * cos_o <= 0.0f)
            return s;
        s.flags = SKIN_INTERFACE_REFLECTION | SKIN_INTERFACE_GLOSSY;
    } else {
        wi = refract_about(wo, m, dot_o, cos_t, bsdf->eta, &etap);
        if (wi.z * cos_o >= 0.0f)
            return s;
        s.flags = SKIN_INTERFACE_TRANSMISSION | SKIN_INTERFACE_GLOSSY;
    }

    float d = skin_microfacet_d(bsdf->distribution, bsdf->alpha, m);
    float lambda_o = skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wo);
    float g = 1.0f / (1.0f + lambda_o + skin_microfacet_lambda(bsdf->distribution, bsdf->alpha, wi));
    float pdf_m = pdf_normal(bsdf->distribution, lambda_o, d, cos_o, dot_o, m);
    /* D G |wo.m| / (|wo.z| pdf_m), simplified per sampler */
    float weight = bsdf->distribution == SKIN_MICROFACET_GGX ? g * (1.0f + lambda_o)
                                                             : g * fabsf(dot_o) / (fabsf(cos_o) * m.z);
    if (s.flags & SKIN_INTERFACE_REFLECTION) {
        s.pdf = pdf_m / (4.0f * fabsf(dot_o)) * fresnel;
    } else {
        float dot_i = skin_vec3_dot(wi, m);
        float denom = dot_i + dot_o / etap;
        float transmit = transmittance_refraction_pair(fabsf(dot_o), fabsf(dot_i), etap); /* as eval */
        s.pdf = pdf_m * fabsf(dot_i) / (denom * denom) * transmit;
        if (bsdf->mode == SKIN_INTERFACE_RADIANCE)
            weight /= etap * etap;
    }
    if (!(s.pdf > 0.0f))
        return no_sample();
    s.wi = wi;
    s.weight = weight;
    s.eta = etap;
    return s;
}

/* The compensation strategy: transmission with probability t_s (u3), a cosine-weighted
 * direction on the chosen side (u1, u2); weight and pdf of the full mixture. */
static skin_interface_sample_t sample_compensation(const skin_interface_t *bsdf, skin_vec3_t wo, float albedo_o,
                                                   float u1, float u2, float u3)
{
    skin_interface_sample_t s = no_sample();
    int transmit = u3 < bsdf->energy.transmit_share[wo.z > 0.0f ? 0 : 1];
    float r = sqrtf(u1), phi = 2.0f * SKIN_PI * u2, z = sqrtf(fmaxf(0.0f, 1.0f - u1));
    float side = (wo.z > 0.0f) != transmit ? 1.0f : -1.0f;
    skin_vec3_t wi = skin_vec3(r * cosf(phi), r * sinf(phi), side * z);
    if (wi.z == 0.0f)
        return s;
    float pdf_single, pdf_comp;
    float f = eval_single(bsdf, wo, wi, &pdf_single) + eval_compensation(bsdf, wo.z, albedo_o, wi.z, &pdf_comp);
    float pdf = albedo_o * pdf_single + pdf_comp;
    if (!(pdf > 0.0f))
        return s;
    s.wi = wi;
    s.weight = f * z / pdf;
    s.pdf = pdf;
    s.eta = transmit ? (wo.z > 0.0f ? bsdf->eta : 1.0f / bsdf->eta) : 1.0f;
    s.flags = (transmit ? SKIN_INTERFACE_TRANSMISSION : SKIN_INTERFACE_REFLECTION) | SKIN_INTERFACE_GLOSSY;
    return s;
}

skin_interface_sample_t skin_interface_sample(const skin_interface_t *bsdf, skin_vec3_t wo, float u1, float u2,
                                              float u3)
{
    if (wo.z == 0.0f)
        return no_sample();
    if (skin_interface_is_specular(bsdf))
        return sample_specular(bsdf, wo, u3);
    if (!bsdf->multiscatter)
        return sample_single(bsdf, wo, u1, u2, u3);

    /* u3 chooses the strategy, then (rescaled) what that strategy uses it for */
    float albedo_o = albedo_at(bsdf, wo.z), p_comp = 1.0f - albedo_o;
    if (u3 < p_comp)
        return sample_compensation(bsdf, wo, albedo_o, u1, u2, fminf(u3 / p_comp, ONE_MINUS_ULP));
    skin_interface_sample_t s = sample_single(bsdf, wo, u1, u2, fminf((u3 - p_comp) / albedo_o, ONE_MINUS_ULP));
    if (!s.flags)
        return s;
    float pdf_comp;
    float f_comp = eval_compensation(bsdf, wo.z, albedo_o, s.wi.z, &pdf_comp);
    float pdf = albedo_o * s.pdf + pdf_comp;
    if (!(pdf > 0.0f))
        return no_sample();
    s.weight = (s.weight * s.pdf + f_comp * fabsf(s.wi.z)) / pdf;
    s.pdf = pdf;
    return s;
}
