/* retime.h: semantic-preserving retiming of keyframed curves (method.md §6).
 *
 * Input: matched (reference frame, new frame) pairs in animation frames,
 * ordered, on the reference's (possibly edited) timeline. Steps:
 * 1. snap each reference frame to the nearest key time of the retimed
 *    channels (two matches never share a key; ties favour keys shared by
 *    more channels; beyond params.snap_max_frames a match stays unsnapped);
 * 2. warp: piecewise-linear through the snapped pairs, strictly increasing,
 *    extrapolated outside with the first/last interval's slope (one pair: a
 *    shift; none: identity), so matched keys land exactly on new frames;
 * 3. tangent scales λk-, λk+ per pair by the exact tridiagonal least-squares
 *    solve of §6 (regularization 0 = plain piecewise ratios);
 * 4. handles scaled by λ (left by the left scale, right by the right),
 *    λ linear in reference time between matched keys; values never change;
 *    constant (stepped) keys only move.
 * Cost O(keys + pairs). No allocation beyond the outputs. */
#ifndef RT_CORE_RETIME_H
#define RT_CORE_RETIME_H

#include <stddef.h>

#include "core/curves.h"
#include "core/params.h"

struct rt_frame_pair {
	double	ref_f;
	double	new_f;
};

struct rt_retime_out {
	struct rt_frame_pair *warp;	/* pairs after snapping: the warp */
	int		*snapped;	/* per pair: 1 if ref_f sits on a key */
	double		*lambda_left;	/* per pair */
	double		*lambda_right;
	size_t		n;
	struct rt_curveset curves;	/* the retimed curves */
};

/* 0, -EINVAL (pairs not increasing), RT_ENOKEYS, -ENOMEM. */
int rt_retime(const struct rt_curveset *in, const struct rt_frame_pair *pairs,
	      size_t n_pairs, const struct rt_params *p,
	      struct rt_retime_out *out);
void rt_retime_out_clear(struct rt_retime_out *out);

/* The warp alone: frame f of the reference to the new timeline. */
double rt_warp_eval(const struct rt_frame_pair *w, size_t n, double f);

/* Solves the §6 least squares for λ-/λ+ given the pairs and per-pair
 * smoothness; exposed for tests. lambda arrays have n entries. */
int rt_tangent_scales(const struct rt_frame_pair *w, size_t n,
		      const int *smooth, const struct rt_params *p,
		      double *ret_left, double *ret_right);

#endif
