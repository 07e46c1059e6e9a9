/* analyser.c: frames to dated flow pairs (analyser.h): decode, the glitch
 * hold, flow, per-ROI means, the midpoint date and the gap flag; the one
 * copy of this state machine, driven by capture/live.c's analysis thread
 * and capture/extract.c.
 *
 * Layout: one decoder, one flow and two analysis images, all sized at
 * rt_analyser_new: `held` (decoded, waiting for the next frame to tell a
 * glitch from motion) and `last` (the flow's previous image, what the
 * glitch test compares against); feeding the held image to the flow swaps
 * the two buffers, so a frame is copied once (out of the decoder's
 * image). Pushing allocates nothing.
 *
 * Costs per frame: the decode, the glitch test (0.02-0.04 ms), the flow
 * and the means (docs/benchmarks-vision.md), one image copy; a pair comes
 * out one frame later than its later frame was pushed (the hold). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analyser.h"
#include "base/rt_err.h"
#include "vision/glitch.h"

/* Frames in a row that decode with JPEG warnings before the warnings are
 * taken as this source's habit (some cameras pad their frames) rather
 * than as damage. */
#define WARN_HABIT	30

/* A decoded frame waiting for the next one. */
struct held {
	int64_t		ts_us;
	uint32_t	sequence;
	int64_t		tag;
	int		gap;		/* its pair spans a gap */
};

struct rt_analyser {
	struct rt_analyser_config cfg;
	rt_decoder	*dec;
	rt_flow		*flow;
	uint32_t	aw;
	uint32_t	ah;
	double		max_gap_us;
	double		gap_interval_us;	/* 1.5 periods; 0 = no rule */

	int		have_in;	/* a frame came since the restart */
	uint32_t	in_seq;		/* the last frame given */
	int64_t		in_ts_us;
	int64_t		decoded_ts_us;	/* the last frame decoded */
	int		have_decoded;

	struct rt_gray	last;		/* the flow's previous image */
	int64_t		last_ts_us;
	uint32_t	last_seq;
	int		have_last;
	struct rt_gray	img_held;
	struct held	held;
	int		have_held;
	int		gap_next;	/* the next frame held spans a gap */
	int		gap_out;	/* the next pair does */
	unsigned	warn_run;	/* frames in a row with JPEG warnings */

	struct rt_analyser_stats st;
};

int rt_analyser_size(const struct rt_analyser_config *c, uint32_t *ret_w,
		     uint32_t *ret_h)
{
	uint32_t w = c->analysis_width ? c->analysis_width
				       : RT_ANALYSIS_DEFAULT_WIDTH;
	uint32_t h = c->analysis_height;

	if (!c->width || !c->height)
		return -EINVAL;
	if (!c->analysis_width && w > c->width)
		w = c->width;
	if (!h)
		h = (uint32_t)llround((double)c->height * w / c->width);
	if (w == 0 || h == 0 || w > c->width || h > c->height)
		return -EINVAL;
	*ret_w = w;
	*ret_h = h;
	return 0;
}

int rt_analyser_new(const struct rt_analyser_config *c, rt_analyser **ret)
{
	struct rt_analyser *a;
	int r;

	if (!c || !ret || c->n_rois < 1 || c->n_rois > RT_FLOW_MAX_ROIS ||
	    !isfinite(c->fps) || c->fps < 0 || c->max_gap_s < 0 ||
	    !rt_flow_preset_name(c->preset))
		return -EINVAL;
	a = calloc(1, sizeof(*a));
	if (!a)
		return -ENOMEM;
	a->cfg = *c;
	r = rt_analyser_size(c, &a->aw, &a->ah);
	a->max_gap_us = (c->max_gap_s > 0 ? c->max_gap_s
					  : RT_ANALYSIS_MAX_GAP_S) * 1e6;
	a->gap_interval_us = c->fps > 0 ? 1.5e6 / c->fps : 0;
	if (r == 0)
		r = rt_decoder_new(c->fmt, c->width, c->height, a->aw, a->ah,
				   &a->dec);
	if (r == 0) {
		a->last = (struct rt_gray){ malloc((size_t)a->aw * a->ah),
					    a->aw, a->ah };
		a->img_held = (struct rt_gray){ malloc((size_t)a->aw * a->ah),
						a->aw, a->ah };
		if (!a->last.data || !a->img_held.data)
			r = -ENOMEM;
	}
	if (r == 0)
		r = rt_flow_new(c->preset, a->aw, a->ah, c->rois, c->n_rois,
				&a->flow);
	if (r < 0) {
		rt_analyser_free(a);
		return r;
	}
	*ret = a;
	return 0;
}

void rt_analyser_free(rt_analyser *a)
{
	if (!a)
		return;
	rt_flow_free(a->flow);
	rt_decoder_free(a->dec);
	free(a->last.data);
	free(a->img_held.data);
	free(a);
}

/* No pair across this point: the next one is a gap. */
static void restart_flow(struct rt_analyser *a)
{
	rt_flow_reset(a->flow);
	a->have_last = 0;
	a->gap_next = 1;
	a->st.restarts++;
}

/* A JPEG that decodes only with warnings is damaged (garbled entropy
 * data decodes into a false picture, and a false impulse): refused,
 * unless every frame of this source warns. */
static int decode(struct rt_analyser *a, const struct rt_analysis_frame *f,
		  const struct rt_gray **ret)
{
	uint64_t w0 = rt_decoder_warnings(a->dec);
	int r = rt_decoder_run(a->dec, f->data, f->size, f->stride, ret);

	if (r < 0 || a->st.warn_habit)
		return r;
	if (rt_decoder_warnings(a->dec) == w0) {
		a->warn_run = 0;
		return 0;
	}
	if (++a->warn_run < WARN_HABIT)
		return RT_EINPUT;
	a->st.warn_habit = 1;
	return 0;
}

/* The held frame into the flow; it becomes the flow's previous image.
 * 1 with a pair, 0, or the flow's error (the frame dropped, the flow
 * restarted). */
static int feed_held(struct rt_analyser *a, struct rt_analysis_pair *ret)
{
	struct rt_flow_means m[RT_FLOW_MAX_ROIS];
	struct rt_gray g;
	int r = rt_flow_push(a->flow, &a->img_held, a->held.ts_us, m);

	if (r < 0) {
		a->st.flow_errors++;
		restart_flow(a);
		return r;
	}
	a->st.fed++;
	/* A reset makes this push a first image again (r == 0): its gap
	 * goes to the next pair. */
	a->gap_out |= a->held.gap;
	if (r == 1) {
		*ret = (struct rt_analysis_pair){
			.first_ts_us = a->last_ts_us,
			.ts_us = a->held.ts_us,
			.first_sequence = a->last_seq,
			.sequence = a->held.sequence,
			.mid_us = a->last_ts_us +
				  (a->held.ts_us - a->last_ts_us) / 2,
			.tag = a->held.tag,
			.gap = a->gap_out ||
			       (a->gap_interval_us > 0 &&
				(double)(a->held.ts_us - a->last_ts_us) >
					a->gap_interval_us),
			.n_rois = a->cfg.n_rois,
		};
		memcpy(ret->means, m, a->cfg.n_rois * sizeof(*m));
		a->gap_out = 0;
		a->st.pairs++;
	}
	a->last_ts_us = a->held.ts_us;
	a->last_seq = a->held.sequence;
	g = a->last;		/* swap: no copy */
	a->last = a->img_held;
	a->img_held = g;
	a->have_last = 1;
	return r;
}

/* The held frame, now that next came (NULL: none to test it against):
 * dropped when it is a glitch between the flow's previous image and
 * next, else fed. */
static int settle(struct rt_analyser *a, const struct rt_gray *next,
		  struct rt_analysis_pair *ret)
{
	if (!a->have_held)
		return 0;
	a->have_held = 0;
	if (next && a->have_last &&
	    rt_glitch_frame(&a->last, &a->img_held, next)) {
		a->st.damaged++;
		a->gap_next = 1;	/* the next pair spans it */
		return 0;
	}
	return feed_held(a, ret);
}

int rt_analyser_push(rt_analyser *a, const struct rt_analysis_frame *f,
		     struct rt_analysis_pair *ret)
{
	const struct rt_gray *g;
	int pause = 0, r;

	if (!a || !f || !ret || (!f->data && f->size))
		return -EINVAL;
	if (a->have_in && f->ts_us <= a->in_ts_us) {
		a->st.out_of_order++;
		return -EINVAL;
	}
	a->st.frames++;
	/* Continuity against the last frame given, decoded or not. */
	if (a->have_in && f->sequence != a->in_seq + 1)
		a->gap_next = 1;
	if (a->have_decoded &&
	    (double)(f->ts_us - a->decoded_ts_us) > a->max_gap_us)
		pause = 1;
	a->have_in = 1;
	a->in_seq = f->sequence;
	a->in_ts_us = f->ts_us;
	r = decode(a, f, &g);
	if (r < 0) {
		a->st.undecodable++;
		a->gap_next = 1;
		return r == RT_EINPUT ? RT_EINPUT : r;
	}
	a->st.decoded++;
	a->have_decoded = 1;
	a->decoded_ts_us = f->ts_us;
	/* A pause too long to pair across: the held frame goes untested
	 * (nothing came after it in time) and the flow starts over. */
	r = settle(a, pause ? NULL : g, ret);
	if (pause)
		restart_flow(a);
	memcpy(a->img_held.data, g->data, (size_t)g->width * g->height);
	a->held = (struct held){ .ts_us = f->ts_us, .sequence = f->sequence,
				 .tag = f->tag, .gap = a->gap_next };
	a->gap_next = 0;
	a->have_held = 1;
	return r;
}

int rt_analyser_holding(const rt_analyser *a)
{
	return a && a->have_held;
}

int rt_analyser_settle(rt_analyser *a, struct rt_analysis_pair *ret)
{
	if (!a || !ret)
		return 0;
	return settle(a, NULL, ret);
}

void rt_analyser_reset(rt_analyser *a)
{
	if (!a)
		return;
	rt_flow_reset(a->flow);
	a->have_last = 0;
	a->have_held = 0;
	a->have_in = 0;
	a->have_decoded = 0;
	a->gap_next = 0;
	a->gap_out = 0;
}

void rt_analyser_restart(rt_analyser *a)
{
	if (!a)
		return;
	rt_analyser_reset(a);
	restart_flow(a);
}

void rt_analyser_get_stats(const rt_analyser *a, struct rt_analyser_stats *ret)
{
	*ret = a->st;
}

double rt_analysis_pair_s(const struct rt_analysis_pair *p, int64_t t0_us)
{
	return ((double)(p->first_ts_us - t0_us) +
		0.5 * (double)(p->ts_us - p->first_ts_us)) * 1e-6;
}
