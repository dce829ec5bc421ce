/*
 * guide.c — the per-layer set-up of Dwivedi guiding (see guide.h for the sampling).
 *
 * The diffusion length nu solves (alpha nu / 2) ln((nu + 1) / (nu - 1)) = 1; with x = 1/nu
 * in (0, 1) that is alpha atanh(x) / x = 1, whose left side rises from alpha at x -> 0 to
 * infinity at x -> 1, so bisection on x brackets the one root. Once per layer, in double.
 */
#include "skin/guide.h"

skin_guide_t skin_guide_make(double alpha)
{
    skin_guide_t guide = {0.0f, 0.0f};
    if (!(alpha > 1e-6 && alpha < 1.0 - 1e-7))
        return guide;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 80; ++i) {
        double x = 0.5 * (lo + hi);
        if (alpha * atanh(x) / x > 1.0)
            hi = x;
        else
            lo = x;
    }
    /* L from nu as the kernel will read it (a float), so that p(mu) integrates to 1 exactly
     * for the nu it is evaluated with (near alpha = 0.2, nu - 1 is 1e-4 and float-rounded). */
    double nu = (float)(2.0 / (lo + hi));
    double log_term = log((nu + 1.0) / (nu - 1.0));
    if (!(nu > 1.0 + 1e-6) || !(log_term > 0.0) || !isfinite(log_term))
        return guide;
    guide.nu = (float)nu;
    guide.log_term = (float)log_term;
    return guide;
}
