/* retime.h: semantic-preserving retiming of keyframed curves (method.md §6).
 *
 * Input: matched (reference frame, new frame) pairs in animation frames,
 * strictly increasing in both, on the reference's (possibly edited)
 * timeline. The caller decides which pairs to pass (the path's end points
 * only with rt_params_warp_anchors()); that switch is not read here.
 * Steps:
 * 1. snap each reference frame to the nearest key time of the retimed
 *    channels (rt_curveset_key_times; at equal distance the key shared by
 *    more channels, then the earlier key), within params.snap_max_frames.
 *    Matches snap closest first (at equal distance the earlier match);
 *    each takes its nearest key strictly between its neighbours' current
 *    frames (snapped or not yet), so two matches never share a key (the
 *    closer keeps it, the other takes its nearest free key that keeps the
 *    order) and frames stay strictly increasing; a match left without such
 *    a key stays where it was (snapped = 0).
 *    Snap by offset (the default): a snapped key keeps its offset from its
 *    impulse, converted by the local rate: its new frame is the input
 *    pairs' own piecewise-linear map (step 2's rule) at the key, so a key
 *    one frame after the reference impulse lands one frame times the rate
 *    after the new impulse, and equal takes move nothing. With
 *    params.authors_compat the key lands on the new impulse itself (the
 *    authors' code: a take retimed against itself moved its keys).
 * 2. warp: piecewise-linear through the snapped pairs, strictly increasing,
 *    extrapolated outside with the first/last interval's slope (one pair: a
 *    shift; none: identity), never clamped; matched keys land exactly (to
 *    the bit) on their pairs' new frames. Invariants (tests/unit/
 *    test_retime_props.c): pairs on the identity change nothing, pairs
 *    shifted by d shift every key and handle by d, pairs on a line of slope
 *    k scale key times and handle time offsets by k.
 * 3. tangent scales λk-, λk+ per pair by the exact least squares of §6,
 *    on x = [λ0-, λ0+, λ1-, λ1+, ...]:
 *      E = Σ_i (x_i - b_i)^2 + Σ_k (r·w_k)^2 (λk- - λk+)^2
 *                            + Σ_k (r·w_n)^2 (λk+ - λk+1-)^2
 *    with r = params.regularization, w_k = params.w_aligned at a smooth key
 *    and params.w_broken at a broken one, w_n = params.w_neighbour. The w
 *    are ROW weights of the least-squares system (the authors' code built
 *    its matrix that way and solved it with lsqr), hence squared in E: with
 *    the defaults 1, 0.2, 0.2 the energy weights are r^2, 0.04 r^2, 0.04 r^2.
 *    Targets b: λk- the slope of interval k-1, λk+ that of interval k; λ0-
 *    and λn-1+ the extrapolation slope, or 1 with rt_params_ends_unit_scale
 *    (the authors' choice). One pair: both 1. The normal equations are
 *    tridiagonal, solved exactly in O(pairs) (Thomas); r = 0 gives the
 *    plain piecewise ratios.
 *    A snapped pair's key is smooth when rt_key_is_smooth() holds for the
 *    key at that frame in ANY retimed channel (the authors' union); an
 *    unsnapped pair sits inside segments, where the curve is smooth, and
 *    counts as smooth.
 * 4. handles: each handle vector (handle minus key point) is scaled by λ at
 *    its key: on a matched key the left handle by λk-, the right by λk+;
 *    strictly between matched keys k and k+1 both handles by λ linear in
 *    reference time from λk+ (at k) to λk+1- (at k+1) (the authors ran this
 *    backwards for left handles, we do not); before the first match λ0-,
 *    after the last λn-1+. RT_HANDLES_KEEP_ANGLE scales both components,
 *    RT_HANDLES_TIME_ONLY only the time one. Values never change. A handle
 *    of a constant (stepped) segment - the right handle of a constant key,
 *    the left one of a key after a constant key - moves with its key
 *    unscaled, so stepped channels (sprite frames) only move.
 * 5. no new extrema (rt_params_no_overshoot): handles whose value offsets
 *    would take a bezier segment outside its original value range are
 *    clamped (core/overshoot.h) and listed in clamped[].
 * Channels with retime = 0 are copied untouched.
 * Cost O(keys + pairs log pairs + K log K), K the retimed key times, plus
 * the clamp's bisections on the segments it clamps.
 * Allocates the outputs and O(pairs + K) scratch, nothing per key. */
#ifndef RT_CORE_RETIME_H
#define RT_CORE_RETIME_H

#include <stddef.h>

#include "core/curves.h"
#include "core/params.h"

struct rt_frame_pair {
	double	ref_f;
	double	new_f;
};

/* A key whose handles' value offsets the overshoot clamp scaled. */
struct rt_clamped {
	size_t	curve;		/* index in the curve set */
	size_t	key;
	double	t;		/* its retimed frame */
	double	factor;		/* σ applied to both value offsets, [0, 1) */
};

struct rt_retime_out {
	struct rt_frame_pair *warp;	/* pairs after snapping: the warp */
	int		*snapped;	/* per pair: 1 if ref_f sits on a key */
	double		*lambda_left;	/* per pair */
	double		*lambda_right;
	size_t		n;
	struct rt_curveset curves;	/* the retimed curves */
	struct rt_clamped *clamped;	/* keys whose handles were clamped */
	size_t		n_clamped;
};

/* 0; -EINVAL (pairs not finite or not strictly increasing in both, bad
 * params: negative or non-finite weights, NaN or negative snap limit,
 * unknown handle mode); the rt_curveset_validate codes (RT_ENOKEYS, ...);
 * RT_EORDER if rounding ever let two warped keys cross; -ENOMEM. *out is
 * overwritten on success only; free it with rt_retime_out_clear(). */
int rt_retime(const struct rt_curveset *in, const struct rt_frame_pair *pairs,
	      size_t n_pairs, const struct rt_params *p,
	      struct rt_retime_out *out);
void rt_retime_out_clear(struct rt_retime_out *out);

/* The warp alone: frame f of the reference to the new timeline, w the
 * (snapped) pairs as in rt_retime_out.warp. O(log n). */
double rt_warp_eval(const struct rt_frame_pair *w, size_t n, double f);

/* Solves the §6 least squares above for λ-/λ+ given the pairs and per-pair
 * smoothness (smooth[k] != 0: w_aligned; NULL: every key broken); exposed
 * for tests. lambda arrays have n entries. 0, -EINVAL (pairs not strictly
 * increasing, weights negative or not finite), -ENOMEM. */
int rt_tangent_scales(const struct rt_frame_pair *w, size_t n,
		      const int *smooth, const struct rt_params *p,
		      double *ret_left, double *ret_right);

#endif
