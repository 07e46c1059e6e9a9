/* overshoot.h: no new extrema (method.md §6.4). A retimed bezier segment
 * must not leave the value range its original segment covered: stretching
 * a hop with keep-angle handles lengthens them in value too, and the ball
 * then dips below its floor key or grows two humps around its top.
 *
 * A segment's range is the exact range of its cubic's value over the
 * parameter (the roots of the derivative), after the handle correction
 * Blender applies when it evaluates (a handle reaching past the other key
 * in time is shortened along its own direction to the segment's length),
 * so the range is the one the animator sees.
 *
 * The clamp scales the *value* offsets of both handles of a key by one
 * factor σ in [0, 1]: one factor keeps an aligned tangent aligned (both
 * slopes scale alike), and σ = 0 (flat handles, as Blender's auto-clamped
 * sets them at extremes) keeps any segment inside the range of its two key
 * values, so a valid σ always exists. Each overshooting segment takes the
 * largest common multiplier of its two keys' σ that fits (bisection, 40
 * steps), sweeping the channel until nothing overshoots; a segment still
 * over after 8 sweeps has its keys' σ set to 0 (each such step zeroes at
 * least one key, so it ends). Time components are never touched.
 * Costs: O(keys) per sweep, 40 range evaluations per clamped segment. */
#ifndef RT_CORE_OVERSHOOT_H
#define RT_CORE_OVERSHOOT_H

#include <stddef.h>

#include "core/curves.h"

/* Clamps c's handles (retimed from orig, key for key: the same keys in
 * the same order) so no bezier segment leaves the range of the same
 * segment of orig by more than 1e-6 of that range plus 1e-12 of the keys'
 * magnitude (a flat hold has range 0). sigma: n_keys entries, filled
 * with each key's factor (1 = untouched). Returns the number of keys
 * clamped (σ < 1). */
size_t rt_curve_clamp_overshoot(const struct rt_curve *orig,
				struct rt_curve *c, double *sigma);

#endif
