/* apply.h: a correspondence applied to animation curves, the whole step
 * between rt_correspond() and the retimed curves, shared by retimectl and
 * the daemon:
 *   1. copy the curves and apply the correspondence's edits of the
 *      reference to the copy (repeat, remove, crop; boundaries converted to
 *      animation frames with frame = frame_at_t0 + t * fps, then snapped to
 *      keys by the curve edits);
 *   2. carry every match's reference time through the edits to the edited
 *      curves' frames: curve edits snap to keys, so keys past an edit move
 *      by the snapped length, not the signal's; each edit records where the
 *      signal's timeline split and how far each side moved;
 *   3. warp pairs: the impulses, plus the path's end points when
 *      rt_params_warp_anchors() (the authors' mode; by default keys
 *      outside the matches follow the neighbouring interval's rate) and
 *      where they keep the order (never displacing
 *      an impulse); pairs that are not strictly increasing are dropped and
 *      counted;
 *   4. rt_retime(), then, with params.amplitude, the value gains of
 *      core/amplitude.h at the impulse pairs.
 * Costs: those of the calls; the frame mapping is O(edits) per time. */
#ifndef RT_CORE_APPLY_H
#define RT_CORE_APPLY_H

#include <stddef.h>

#include "core/correspond.h"
#include "core/curves.h"
#include "core/params.h"
#include "core/retime.h"

/* One correspondence edit as applied to the curves. */
struct rt_edit_frames {
	double	f0;		/* frames handed to the curve edit (the curves */
	double	f1;		/* snap them to keys) */
	double	shift_f;	/* signed shift of the keys after f1 */
	int	applied;	/* 0: the curves could not take it (warned) */
	double	split_f;	/* signal frame after which times moved */
	double	d_f;		/* signal shift, frames (>= 0) */
};

struct rt_applied {
	struct rt_curveset	edited;		/* the input with the edits */
	struct rt_edit_frames	*edits;		/* corr->n_edits */
	double			*pair_ref_f;	/* per corr pair: edited frame */
	double			*gain;		/* per corr pair: 1 unless
						 * params.amplitude */
	struct rt_frame_pair	*pairs;		/* handed to rt_retime */
	size_t			n_pairs;
	size_t			n_dropped;	/* not strictly increasing */
	size_t			n_edits_failed;
	struct rt_retime_out	out;		/* the retimed curves */
};

/* frame_at_t0: animation frame at t = 0 of each take; fps from the curves.
 * 0 (edits the curves cannot take are counted in n_edits_failed and the
 * run goes on), RT_ENOMATCH when the correspondence matched no impulse
 * (nothing is retimed: the curves are left to the caller as they were),
 * or rt_retime()'s and rt_amplitude_*'s codes. *ret is
 * filled even on failure and must be cleared. */
int rt_apply_corr(const struct rt_corr *c, const struct rt_curveset *in,
		  double ref_frame_at_t0, double new_frame_at_t0,
		  const struct rt_params *p, struct rt_applied *ret);
void rt_applied_clear(struct rt_applied *a);

/* Reference frame on the edited curves' timeline for a reference time on
 * the edited signal's timeline (after rt_apply_corr). */
double rt_applied_ref_frame(const struct rt_applied *a,
			    const struct rt_corr *c, double ref_frame_at_t0,
			    double fps, double ref_t_s);

#endif
