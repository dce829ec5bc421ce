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
 * D(m) G |wo.m| / (|wo.z| pdf_m(m)) (times 1/etap^2 for radiance transmission), which for
 * visible-normal sampling (both distributions) is G / G1(wo) ≤ 1.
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

/* erf⁻¹ in single precision (Giles 2010's polynomial fits, relative error ~1e-6 for
 * |x| < 1 - 1e-6; the caller keeps x inside that). */
static float erfinv_approx(float x)
{
    float w = -logf((1.0f - x) * (1.0f + x)), p;
    if (w < 5.0f) {
        w -= 2.5f;
        p = 2.81022636e-08f;
        p = 3.43273939e-07f + p * w;
        p = -3.5233877e-06f + p * w;
        p = -4.39150654e-06f + p * w;
        p = 0.00021858087f + p * w;
        p = -0.00125372503f + p * w;
        p = -0.00417768164f + p * w;
        p = 0.246640727f + p * w;
        p = 1.50140941f + p * w;
    } else {
        w = sqrtf(w) - 3.0f;
        p = -0.000200214257f;
        p = 0.000100950558f + p * w;
        p = 0.00134934322f + p * w;
        p = -0.00367342844f + p * w;
        p = 0.00573950773f + p * w;
        p = -0.0076224613f + p * w;
        p = 0.00943887047f + p * w;
        p = 1.00167406f + p * w;
        p = 2.83297682f + p * w;
    }
    return p * x;
}

#define SQRT_PI_F 1.77245385f

/*
 * Beckmann's visible normals (the idea of Heitz & d'Eon 2014): in the stretched alpha = 1
 * configuration, seen from a direction at angle theta in the xz plane, the microfacet
 * slopes (x, y) have the density (cot theta - x) e^(-x² - y²) on x < cot theta: y is an
 * independent Gaussian and x has, in the variable b = erf(x) ∈ [-1, erf(cot theta)],
 *   C(b) = (1 + b + tan theta e^(-x²) / sqrt(pi)) / (1 + erf(cot theta) + tan theta e^(-cot² theta) / sqrt(pi)),
 *   dC/db = (1 - x tan theta) / norm ≥ 0,
 * inverted by Newton steps kept inside a bisection bracket.
 */
static void sample_beckmann_slopes(float cos_theta, float u1, float u2, float *slope_x, float *slope_y)
{
    const float edge = 1.0f - 1e-6f;
    float b_y = fminf(fmaxf(2.0f * u2 - 1.0f, -edge), edge);
    *slope_y = erfinv_approx(b_y);
    if (cos_theta > 0.9999f) { /* seen from the normal: the slopes are a 2D Gaussian */
        float b_x = fminf(fmaxf(2.0f * u1 - 1.0f, -edge), edge);
        *slope_x = erfinv_approx(b_x);
        return;
    }
    float sin_theta = sqrtf(fmaxf(0.0f, 1.0f - cos_theta * cos_theta));
    float tan_theta = sin_theta / cos_theta, cot_theta = cos_theta / sin_theta;
    float lo = -edge, hi = fminf(erff(cot_theta), edge);
    float norm = 1.0f / (1.0f + erff(cot_theta) + tan_theta * expf(-cot_theta * cot_theta) / SQRT_PI_F);
    float target = fminf(fmaxf(u1, 1e-6f), 1.0f - 1e-6f);
    /* start from the normal-incidence answer, inside the bracket */
    float b = fminf(fmaxf(2.0f * target - 1.0f, lo), hi);
    for (int it = 0; it < 16; ++it) {
        float x = erfinv_approx(b);
        float value = norm * (1.0f + b + tan_theta * expf(-x * x) / SQRT_PI_F) - target;
        if (fabsf(value) < 1e-6f)
            break;
        if (value > 0.0f)
            hi = b;
        else
            lo = b;
        float slope = norm * (1.0f - x * tan_theta);
        float next = slope > 0.0f ? b - value / slope : 0.5f * (lo + hi);
        b = next > lo && next < hi ? next : 0.5f * (lo + hi);
    }
    *slope_x = erfinv_approx(b);
}

/* Stretch wo to alpha = 1, sample the visible slopes there, rotate and unstretch them. */
static skin_vec3_t sample_beckmann_visible_normal(float alpha, skin_vec3_t wo, float u1, float u2)
{
    float side = wo.z < 0.0f ? -1.0f : 1.0f;
    skin_vec3_t v = skin_vec3_normalize(skin_vec3(side * alpha * wo.x, side * alpha * wo.y, side * wo.z));
    float len = sqrtf(v.x * v.x + v.y * v.y);
    float cos_phi = len > 0.0f ? v.x / len : 1.0f, sin_phi = len > 0.0f ? v.y / len : 0.0f;
    float sx, sy;
    sample_beckmann_slopes(fmaxf(v.z, 1e-6f), u1, u2, &sx, &sy);
    float rx = cos_phi * sx - sin_phi * sy, ry = sin_phi * sx + cos_phi * sy;
    return skin_vec3_normalize(skin_vec3(-alpha * rx, -alpha * ry, 1.0f));
}

skin_vec3_t skin_microfacet_sample_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                          float u1, float u2)
{
    if (distribution == SKIN_MICROFACET_GGX)
        return sample_ggx_visible_normal(alpha, wo, u1, u2);
    return sample_beckmann_visible_normal(alpha, wo, u1, u2);
}

/* pdf_normal from parts the caller already has: Λ(wo), D(m), wo.z and wo.m. */
static float pdf_normal(float lambda_o, float d, float cos_o, float dot_o)
{
    return fabsf(dot_o) * d / ((1.0f + lambda_o) * fabsf(cos_o));
}

float skin_microfacet_pdf_normal(skin_microfacet_distribution_t distribution, float alpha, skin_vec3_t wo,
                                 skin_vec3_t m)
{
    return pdf_normal(skin_microfacet_lambda(distribution, alpha, wo), skin_microfacet_d(distribution, alpha, m), wo.z,
                      skin_vec3_dot(wo, m));
}

#include "kernel/microfacet_internal.h"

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

/* ---------------------------------------------------------------- albedo tables (lookup) */

#define ALBEDO_NODES SKIN_INTERFACE_ALBEDO_NODES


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
    float pdf_m = pdf_normal(lambda_o, d, cos_o, dot_o);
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
        return s; /* float rounding at grazing wo: a normal wo cannot see */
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
    float pdf_m = pdf_normal(lambda_o, d, cos_o, dot_o);
    /* D G |wo.m| / (|wo.z| pdf_m) = G / G1(wo) for visible-normal sampling: at most 1 */
    float weight = g * (1.0f + lambda_o);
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
