/* amplitude.h: "bigger" as well as "later" (the authors' report §6.2):
 * a harder tap for a higher bounce. At each matched impulse a gain, the
 * ratio of the new take's impulse to the reference's, measured robustly as
 * the peak-to-peak of the unnormalized signal over ±params.amplitude_window
 * samples around each matched instant (a raw windowed sum would cancel an
 * impulse's two lobes and follow noise), clamped to [gain_min, gain_max].
 * The gain is piecewise linear in reference time between impulses,
 * constant outside them. Values are scaled about a pivot that keeps what
 * must not move: the curve's own value at the matched impulse keys (a
 * ball's contact stays on the floor while its arcs grow or shrink),
 * linear between them; a key's handles move with it and their value
 * offsets scale by its gain, so tangents stay coherent. Stepped channels
 * (every key constant) and channels with no_amplitude are never scaled.
 * With every gain exactly 1 the curves are returned bit for bit. */
#ifndef RT_CORE_AMPLITUDE_H
#define RT_CORE_AMPLITUDE_H

#include <stddef.h>

#include "core/correspond.h"
#include "core/curves.h"
#include "core/params.h"

/* Gains at c's pairs (c->n_pairs values). 0 or -EINVAL. */
int rt_amplitude_gains(const struct rt_corr *c, const struct rt_params *p,
		       double *ret_gain);

/* Scales the values of out (the retimed copy of in: same curves, same keys
 * in the same order) with gains gain[i] at reference frames knot_f[i]
 * (increasing; the keys' reference frames are in's times). 0, -EINVAL. */
int rt_amplitude_apply(const struct rt_curveset *in, struct rt_curveset *out,
		       const double *knot_f, const double *gain, size_t n);

#endif
