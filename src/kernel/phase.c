/*
 * phase.c — constructing phase functions (see phase.h for the functions themselves).
 *
 * Everything evaluated per sample lives in phase.h as SKIN_DEVICE code; this file holds
 * the set-up a medium does once per layer. The anisotropy g is unitless, the mean cosine
 * of the deflection in the travel-direction convention of phase.h (g > 0 forward).
 * Invariant of every skin_phase_t made here: kind == SKIN_PHASE_ISOTROPIC exactly when
 * g == 0, and |g| < 1.
 */
#include "skin/phase.h"

skin_phase_t skin_phase_make(float g)
{
    skin_phase_t phase;
    SKIN_ASSERT(g > -1.0f && g < 1.0f);
    phase.kind = g == 0.0f ? SKIN_PHASE_ISOTROPIC : SKIN_PHASE_HG;
    phase.g = g;
    return phase;
}
