/* analyser.h: the one analyser from camera frames to flow samples, shared
 * by the live analysis thread (capture/live.c) and offline extraction
 * (capture/extract.c), so a replay and its file give the same samples
 * because they run the same code:
 *
 *   frame -> decode to the analysis size (vision/decode.h; a JPEG that
 *   decodes only with warnings is damaged, unless every frame of the
 *   source warns) -> held until the next frame is decoded, then dropped
 *   when it is a glitch (vision/glitch.h) -> dense flow against the
 *   previous kept image (vision/flow.h) -> per-ROI means -> one pair
 *   sample, dated at the pair's midpoint, with one definition of a gap.
 *
 * A gap (rt_analysis_pair.gap): frames are missing between the pair's two
 * frames, or the pair is the first after the flow restarted: a sequence
 * number skipped, a frame dropped here (undecodable, a glitch, a failed
 * flow), an interval over 1.5 nominal periods (a frame missing from a
 * file that numbers its frames itself), a pause over max_gap_s (the flow
 * restarts: no pair across it), or rt_analyser_restart (an unplug).
 *
 * The derivative stage (d/dt of the means on the pair times, the
 * columns of a signal table) is analysis/deriv.h.
 *
 * Threads: one analyser is used by one thread at a time. It logs nothing
 * (its callers say what they skip, once: the stats tell them); allocation
 * only in rt_analyser_new. */
#ifndef RT_ANALYSIS_ANALYSER_H
#define RT_ANALYSIS_ANALYSER_H

#include <stddef.h>
#include <stdint.h>

#include "vision/decode.h"
#include "vision/flow.h"

/* The default setting (live and offline): ULTRAFAST's patch search
 * carried down to the full analysis image ("fine") at 256 wide, the
 * cheapest setting measured to meet both correlation targets against DIS
 * MEDIUM at 1280x720 (docs/accuracy-signal.md: mean r 0.971, every clip
 * and ROI >= 0.910), at 4.2-7 ms CPU per 720p MJPEG frame, decode to
 * means (docs/benchmarks-vision.md; a quiet and a loaded run), under
 * issue 15's 8 ms. The low-cost setting for weak machines is
 * RT_ANALYSIS_LOWCOST_*, ULTRAFAST at 320 wide (1.2-1.7 ms a frame, mean
 * r 0.912, 0.486 on one half-frame ROI). retimectl's option help, the
 * daemon's config defaults and the docs quote these values. */
#define RT_ANALYSIS_DEFAULT_WIDTH	256
#define RT_ANALYSIS_DEFAULT_PRESET	RT_FLOW_DIS_FINE
#define RT_ANALYSIS_LOWCOST_WIDTH	320
#define RT_ANALYSIS_LOWCOST_PRESET	RT_FLOW_DIS_ULTRAFAST

/* A pause longer than this restarts the flow (no pair across it). */
#define RT_ANALYSIS_MAX_GAP_S		0.25

typedef struct rt_analyser rt_analyser;

struct rt_analyser_config {
	/* The frames: format (enum rt_pixfmt's values), size, nominal rate
	 * (0 = unknown: no interval rule). */
	enum rt_decode_fmt fmt;
	uint32_t	width;
	uint32_t	height;
	double		fps;
	/* Analysis size: width 0 = RT_ANALYSIS_DEFAULT_WIDTH, or the input's
	 * if smaller; height 0 = by the input's aspect ratio (rounded).
	 * An explicit size above the input is -EINVAL. */
	uint32_t	analysis_width;
	uint32_t	analysis_height;
	enum rt_flow_preset preset;
	size_t		n_rois;		/* 1..RT_FLOW_MAX_ROIS */
	struct rt_roi	rois[RT_FLOW_MAX_ROIS];
	double		max_gap_s;	/* 0 = RT_ANALYSIS_MAX_GAP_S */
};

/* One frame in: borrowed during the call only. */
struct rt_analysis_frame {
	const uint8_t	*data;
	size_t		size;
	uint32_t	stride;		/* 0 = packed */
	int64_t		ts_us;
	uint32_t	sequence;
	int64_t		tag;		/* the caller's, handed back with the
					 * pair this frame ends */
};

/* One frame pair out: the means of the flow from the earlier frame to
 * the later one. */
struct rt_analysis_pair {
	int64_t		first_ts_us;	/* the earlier frame */
	int64_t		ts_us;		/* the later frame */
	uint32_t	first_sequence;
	uint32_t	sequence;
	int64_t		mid_us;		/* the sample's date: the midpoint
					 * (rounded down; rt_analysis_pair_s
					 * has it exactly) */
	int64_t		tag;		/* the later frame's */
	int		gap;		/* see above */
	size_t		n_rois;
	struct rt_flow_means means[RT_FLOW_MAX_ROIS];	/* config order */
};

struct rt_analyser_stats {
	uint64_t	frames;		/* given to rt_analyser_push */
	uint64_t	out_of_order;	/* refused: not after the last */
	uint64_t	decoded;
	uint64_t	undecodable;	/* failed to decode, or with warnings */
	uint64_t	damaged;	/* glitches dropped */
	uint64_t	fed;		/* into the flow, successfully */
	uint64_t	flow_errors;	/* the flow failed on them: dropped */
	uint64_t	pairs;
	uint64_t	restarts;	/* pauses and rt_analyser_restart */
	int		warn_habit;	/* every frame warns: warnings taken
					 * as harmless */
};

/* The analysis size the config gives (what rt_analyser_new would use).
 * 0 or -EINVAL. */
int rt_analyser_size(const struct rt_analyser_config *c, uint32_t *ret_w,
		     uint32_t *ret_h);

/* 0, -EINVAL (bad sizes or ROIs), -ENOMEM, RT_EFLOW, or the decoder's. */
int rt_analyser_new(const struct rt_analyser_config *c, rt_analyser **ret);
void rt_analyser_free(rt_analyser *a);

/* The next frame. 1: the frame before it was settled and *ret holds the
 * pair it ended; 0: no pair (the first frame, a glitch dropped, a pause);
 * RT_EINPUT: the frame does not decode (skipped, counted, the next pair
 * is a gap); -EINVAL: a timestamp not after the last frame's (nothing
 * changed); the flow's error (the frame dropped, counted, the flow
 * restarted: the caller may go on). */
int rt_analyser_push(rt_analyser *a, const struct rt_analysis_frame *f,
		     struct rt_analysis_pair *ret);

/* 1 while a decoded frame waits for the next one. */
int rt_analyser_holding(const rt_analyser *a);

/* No next frame is coming soon (a pause, an event, the end): the held
 * frame goes to the flow untested. 1 with a pair in *ret, 0, or the
 * flow's error (as above). */
int rt_analyser_settle(rt_analyser *a, struct rt_analysis_pair *ret);

/* No pair across this point (an unplug, a new stream): the held frame is
 * forgotten (settle first to keep it), the flow starts over and the next
 * pair is a gap. */
void rt_analyser_restart(rt_analyser *a);

/* A fresh start, as after rt_analyser_new (the stats are kept): the
 * first pair after it is not a gap. */
void rt_analyser_reset(rt_analyser *a);

void rt_analyser_get_stats(const rt_analyser *a, struct rt_analyser_stats *ret);

/* The pair's midpoint in seconds from t0_us, exact (the mean velocity
 * over an interval estimates the velocity at its middle). */
double rt_analysis_pair_s(const struct rt_analysis_pair *p, int64_t t0_us);

#endif
