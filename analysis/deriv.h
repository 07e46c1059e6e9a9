/* deriv.h: the impulse signal of a stream of analysis pairs (method.md
 * §1): per ROI, d m / dt, d vy / dt, d vx / dt by central differences on
 * the pairs' midpoints (core/stream.h), the columns of a signal table
 * (capture/extract.h names them). Used by offline extraction; the daemon
 * differentiates on each take's own time base.
 *
 * Sample j comes from pair j and is known once pair j + 1 has arrived
 * (one-sided at both ends); its gap flag says that pair j - 1, j or
 * j + 1 is a gap (analysis/analyser.h's one definition), since a central
 * difference spans all three. The pairs' first-frame numbers and gaps
 * wait in a ring of 4. No allocation. */
#ifndef RT_ANALYSIS_DERIV_H
#define RT_ANALYSIS_DERIV_H

#include <stddef.h>
#include <stdint.h>

#include "analysis/analyser.h"
#include "core/stream.h"

#define RT_DERIV_MAX_COLS	(1 + 3 * RT_FLOW_MAX_ROIS)
#define RT_DERIV_RING		4

struct rt_deriv_sample {
	double		t_s;		/* the pair's midpoint, from t0 */
	uint64_t	frame;		/* the caller's number of the pair's
					 * first frame */
	int		gap;
	double		v[RT_DERIV_MAX_COLS];	/* `s` (= column 1), then
						 * m, vy, vx per ROI */
};

struct rt_deriv {
	struct rt_stream stream;
	size_t		n_rois;
	uint64_t	pair_frame[RT_DERIV_RING];
	uint8_t		pair_gap[RT_DERIV_RING];
	uint64_t	n_pairs;	/* pushed into the stream */
	uint64_t	n_out;		/* samples handed out */
	uint64_t	gaps;		/* samples flagged */
};

/* n_rois (1..RT_FLOW_MAX_ROIS) per pair. 0 or -EINVAL. */
int rt_deriv_init(struct rt_deriv *d, size_t n_rois);

/* Pair p, dated from t0_us, its first frame numbered frame. 1 with a
 * sample in *ret, 0, or RT_ENONFINITE (the stream refused it: a mean not
 * finite, or a time not after the last, which an analyser never gives). */
int rt_deriv_push(struct rt_deriv *d, const struct rt_analysis_pair *p,
		  int64_t t0_us, uint64_t frame, struct rt_deriv_sample *ret);

/* The last sample once the pairs are over: 1 with one, else 0. */
int rt_deriv_flush(struct rt_deriv *d, struct rt_deriv_sample *ret);

#endif
