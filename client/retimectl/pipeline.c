/* pipeline.c: what the offline subcommands compute, in order:
 *   1. read both takes (signal CSV), estimate their rate (the median
 *      interval) unless --rate, resample each onto its own uniform grid from
 *      its first to its last sample at the common rate (the higher of the
 *      two estimates, so neither take loses detail);
 *   2. rt_correspond();
 *   3. with curves: read them, select the channels, copy them and apply the
 *      correspondence's edits of the reference to the copy, convert every
 *      match to animation frames (frame = frame_at_t0 + t * fps), build the
 *      warp pairs (impulses, plus the path's end points when
 *      params.warp_anchors) and rt_retime().
 *
 * Edits and timelines: the correspondence's reference times live on the
 * edited signal's timeline; the curves' edits snap their boundaries to keys,
 * so after a repeat or removal the curves' keys past the edit move by the
 * snapped length, not the signal's. Each edit therefore records where the
 * signal's timeline split and by how much each side moved
 * (struct ctl_edit_map), and a reference time is carried through the edits
 * backwards to the matching frame of the edited curves (ctl_ref_frame).
 * Crops keep times on both sides and need no mapping.
 * Costs: those of the core calls; the mapping is O(edits) per time. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "client/retimectl/cli.h"

/* ---- takes ---- */

static int load_take(const struct ctl_opts *o, const char *path,
		     struct rt_csv_signal *raw)
{
	struct rt_csv_opts co = { .column = o->column,
				  .frame_rate_hz = o->rate_hz };
	struct rt_fmt_err e = { 0 };
	int r = rt_signal_csv_read(path, &co, raw, &e);

	if (r < 0) {
		ctl_err("%s", e.msg[0] ? e.msg : rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static int estimate_rate(const char *path, const struct rt_csv_signal *s,
			 double *ret)
{
	int r = rt_signal_rate(s->t_s, s->n, ret);

	if (r < 0) {
		ctl_err("%s: cannot estimate the sample rate: %s", path,
			rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static int common_rate(const struct ctl_opts *o, struct ctl_run *run)
{
	double rr, rn;

	if (o->rate_hz > 0) {
		run->rate_hz = o->rate_hz;
		return 0;
	}
	if (estimate_rate(o->ref, &run->ref_raw, &rr) ||
	    estimate_rate(o->new_, &run->new_raw, &rn))
		return CTL_EXIT_INPUT;
	run->rate_hz = rr > rn ? rr : rn;
	if (fabs(rr - rn) > 0.01 * run->rate_hz && !o->quiet)
		fprintf(stderr,
			"retimectl: note: the takes' rates differ (%.4g Hz and %.4g Hz): both resampled at %.4g Hz\n",
			rr, rn, run->rate_hz);
	return 0;
}

static int resample(const char *path, const struct rt_csv_signal *s,
		    double rate_hz, struct rt_series *out)
{
	double span = s->t_s[s->n - 1] - s->t_s[0];
	int r;

	/* A tiny --rate on a long take, or a huge one, must not allocate
	 * without bound: the grid obeys the CSV sample limit. */
	if (span * rate_hz + 1 > (double)RT_CSV_MAX_SAMPLES) {
		ctl_err("%s: resampling %.6g s at %.6g Hz gives more than %zu samples, the limit",
			path, span, rate_hz, RT_CSV_MAX_SAMPLES);
		return CTL_EXIT_INPUT;
	}
	r = rt_signal_resample(s->t_s, s->v, s->n, s->t_s[0], s->t_s[s->n - 1],
			       rate_hz, out);
	if (r < 0) {
		ctl_err("%s: cannot resample at %.6g Hz: %s", path, rate_hz,
			rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

int ctl_run_correspond(const struct ctl_opts *o, struct ctl_run *run)
{
	int r;

	if (load_take(o, o->ref, &run->ref_raw) ||
	    load_take(o, o->new_, &run->new_raw) || common_rate(o, run) ||
	    resample(o->ref, &run->ref_raw, run->rate_hz, &run->ref) ||
	    resample(o->new_, &run->new_raw, run->rate_hz, &run->new_))
		return CTL_EXIT_INPUT;
	r = rt_correspond(&run->ref, &run->new_, &o->params, &run->corr);
	if (r < 0) {
		ctl_err("correspondence of %s and %s failed: %s", o->ref,
			o->new_, rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

/* ---- timelines ---- */

/* Carries frame f of the signal's timeline after the first n edits to the
 * curves' timeline after the same edits. */
static double map_frame(const struct ctl_run *run, size_t n, double f)
{
	double off = 0;

	for (size_t k = n; k-- > 0;) {
		const struct ctl_edit_map *m = &run->edit_map[k];

		if (!(f > m->split_f))
			continue;
		if (m->kind == RT_EDIT_REPEAT) {
			f -= m->d_f;
			off += m->shift_f;
		} else if (m->kind == RT_EDIT_REMOVE) {
			f += m->d_f;
			off += m->shift_f;
		}
	}
	return f + off;
}

double ctl_ref_frame(const struct ctl_opts *o, const struct ctl_run *run,
		     double ref_t_s)
{
	double f = o->ref_frame_at_t0 + ref_t_s * run->in.fps;

	return run->edit_map ? map_frame(run, run->corr->n_edits, f) : f;
}

/* ---- curves ---- */

int ctl_run_load_curves(const struct ctl_opts *o, struct ctl_run *run)
{
	struct rt_fmt_err e = { 0 };
	size_t n_on = 0;
	int r;

	r = rt_curves_json_read(o->curves, &run->in, &run->doc, &e);
	if (r < 0) {
		ctl_err("%s", e.msg[0] ? e.msg : rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	r = rt_curves_json_select(&run->in, run->doc, o->channels,
				  o->n_channels, &e);
	if (r < 0) {
		ctl_err("%s", e.msg);
		return CTL_EXIT_INPUT;
	}
	for (size_t i = 0; i < run->in.n; i++)
		n_on += (size_t)run->in.curves[i].retime;
	if (n_on == 0) {
		ctl_err("%s: no curves to retime", o->curves);
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static int edit_curves(struct rt_curveset *s, const struct rt_edit *e,
		       double f0, double f1, double *ret_shift)
{
	*ret_shift = 0;
	switch (e->kind) {
	case RT_EDIT_REPEAT:
		return rt_curveset_repeat(s, f0, f1, ret_shift);
	case RT_EDIT_REMOVE:
		return rt_curveset_remove(s, f0, f1, ret_shift);
	case RT_EDIT_CROP_AFTER:
		return rt_curveset_crop_after(s, f0);
	case RT_EDIT_CROP_BEFORE:
		return rt_curveset_crop_before(s, f1);
	}
	return -EINVAL;
}

/* Applies edit k to run->edited and records how it moved both timelines. */
static void apply_edit(const struct ctl_opts *o, struct ctl_run *run, size_t k)
{
	const struct rt_edit *e = &run->corr->edits[k];
	double fps = run->in.fps;
	double f0 = o->ref_frame_at_t0 + e->t0_s * fps;
	double f1 = o->ref_frame_at_t0 + e->t1_s * fps;
	struct rt_edit_frames *ef = &run->edit_f[k];
	double shift;
	int r;

	ef->f0 = map_frame(run, k, f0);
	ef->f1 = map_frame(run, k, f1);
	r = edit_curves(&run->edited, e, ef->f0, ef->f1, &shift);
	if (r < 0) {
		/* The signal was edited all the same: its later times still
		 * move, so the mapping keeps the signal's side. */
		fprintf(stderr,
			"retimectl: warning: could not %s frames %.2f-%.2f of the curves: %s, ignoring\n",
			rt_edit_kind_name(e->kind), ef->f0, ef->f1,
			rt_strerror(r));
		shift = 0;
	}
	ef->shift_f = shift;
	ef->applied = r == 0;
	run->edit_map[k] = (struct ctl_edit_map){
		.kind = e->kind,
		.split_f = e->kind == RT_EDIT_REPEAT ? f1 : f0,
		.d_f = f1 - f0,
		.shift_f = shift,
	};
}

static int apply_edits(const struct ctl_opts *o, struct ctl_run *run)
{
	size_t n = run->corr->n_edits;

	run->edit_f = calloc(n ? n : 1, sizeof(*run->edit_f));
	run->edit_map = calloc(n ? n : 1, sizeof(*run->edit_map));
	if (!run->edit_f || !run->edit_map ||
	    rt_curveset_copy(&run->in, &run->edited) < 0) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	for (size_t k = 0; k < n; k++)
		apply_edit(o, run, k);
	return 0;
}

/* Appends (r, n) when it keeps the pairs strictly increasing. */
static int push_pair(struct ctl_run *run, double ref_f, double new_f)
{
	const struct rt_frame_pair *last =
		run->n_pairs ? &run->pairs[run->n_pairs - 1] : NULL;

	if (!isfinite(ref_f) || !isfinite(new_f) ||
	    (last && !(ref_f > last->ref_f && new_f > last->new_f))) {
		run->n_dropped++;
		return 0;
	}
	run->pairs[run->n_pairs++] = (struct rt_frame_pair){ ref_f, new_f };
	return 1;
}

/* Anchor, impulses, anchor; an anchor joins only where it keeps the order,
 * so it never displaces an impulse. */
static int build_pairs(const struct ctl_opts *o, struct ctl_run *run)
{
	const struct rt_corr *c = run->corr;
	double fps = run->in.fps;
	const struct rt_match *a0 = &c->anchors[0], *a1 = &c->anchors[1];
	double f;

	run->pairs = calloc(c->n_pairs + 2, sizeof(*run->pairs));
	run->pair_ref_f = calloc(c->n_pairs ? c->n_pairs : 1,
				 sizeof(*run->pair_ref_f));
	if (!run->pairs || !run->pair_ref_f) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	if (o->params.warp_anchors) {
		f = ctl_ref_frame(o, run, a0->ref_t_s);
		if (c->n_pairs == 0 ||
		    (f < ctl_ref_frame(o, run, c->pairs[0].ref_t_s) &&
		     a0->new_t_s < c->pairs[0].new_t_s))
			push_pair(run, f, o->new_frame_at_t0 + a0->new_t_s * fps);
	}
	for (size_t i = 0; i < c->n_pairs; i++) {
		run->pair_ref_f[i] = ctl_ref_frame(o, run, c->pairs[i].ref_t_s);
		push_pair(run, run->pair_ref_f[i],
			  o->new_frame_at_t0 + c->pairs[i].new_t_s * fps);
	}
	if (o->params.warp_anchors)
		push_pair(run, ctl_ref_frame(o, run, a1->ref_t_s),
			  o->new_frame_at_t0 + a1->new_t_s * fps);
	return 0;
}

int ctl_run_retime(const struct ctl_opts *o, struct ctl_run *run)
{
	int r;

	if (apply_edits(o, run) || build_pairs(o, run))
		return CTL_EXIT_INPUT;
	r = rt_retime(&run->edited, run->pairs, run->n_pairs, &o->params,
		      &run->out);
	if (r < 0) {
		ctl_err("%s: retiming failed: %s", o->curves, rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	run->retimed = 1;
	return 0;
}

void ctl_run_clear(struct ctl_run *run)
{
	rt_csv_signal_clear(&run->ref_raw);
	rt_csv_signal_clear(&run->new_raw);
	rt_series_clear(&run->ref);
	rt_series_clear(&run->new_);
	rt_corr_free(run->corr);
	rt_curves_doc_free(run->doc);
	rt_curveset_clear(&run->in);
	rt_curveset_clear(&run->edited);
	free(run->edit_f);
	free(run->edit_map);
	free(run->pair_ref_f);
	free(run->pairs);
	if (run->retimed)
		rt_retime_out_clear(&run->out);
	memset(run, 0, sizeof(*run));
}
