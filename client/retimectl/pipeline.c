/* pipeline.c: what the offline subcommands compute, in order:
 *   1. read both takes (signal CSV, or a video whose signals are extracted
 *      here: video_take.c) and put both on uniform grids at one rate
 *      (rt_signal_resample_pair: --rate, or the faster take's estimate),
 *      as the daemon does;
 *   2. rt_correspond();
 *   3. with curves: read them, select the channels, and rt_apply_corr()
 *      (core/apply.h: the edits applied to a copy, the warp pairs in
 *      animation frames, rt_retime(), the amplitude gains).
 * Costs: those of the core calls. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "client/retimectl/cli.h"

/* ---- takes ---- */

/* A signal CSV or a video (video_take.c). */
static int load_take(const struct ctl_opts *o, const char *path,
		     struct rt_csv_signal *raw)
{
	return ctl_take_read(o, path, raw);
}

static void grid_error(const char *path, const struct rt_csv_signal *s,
		       int r, const struct rt_pair_grid *g)
{
	double span = s->n ? s->t_s[s->n - 1] - s->t_s[0] : 0;

	if (g->stage == RT_GRID_RATE)
		ctl_err("%s: cannot estimate the sample rate: %s", path,
			rt_strerror(r));
	else if (g->stage == RT_GRID_LIMIT)
		ctl_err("%s: resampling %.6g s at %.6g Hz gives more than %zu samples, the limit",
			path, span, g->rate_hz, (size_t)RT_CSV_MAX_SAMPLES);
	else
		ctl_err("%s: cannot resample at %.6g Hz: %s", path, g->rate_hz,
			rt_strerror(r));
}

/* Both takes on one grid: --rate, or the faster take's rate. A tiny
 * --rate on a long take, or a huge one, must not allocate without bound:
 * the grids obey the CSV sample limit. */
static int resample_pair(const struct ctl_opts *o, struct ctl_run *run)
{
	const struct rt_csv_signal *raw[2] = { &run->ref_raw, &run->new_raw };
	const char *path[2] = { o->ref, o->new_ };
	const struct rt_samples take[2] = {
		{ raw[0]->t_s, raw[0]->v, raw[0]->n },
		{ raw[1]->t_s, raw[1]->v, raw[1]->n } };
	struct rt_series grid[2];
	struct rt_pair_grid g;
	int r = rt_signal_resample_pair(take, o->rate_hz > 0 ? o->rate_hz : 0,
					RT_CSV_MAX_SAMPLES, grid, &g);

	if (r < 0) {
		grid_error(path[g.which], raw[g.which], r, &g);
		return CTL_EXIT_INPUT;
	}
	run->rate_hz = g.rate_hz;
	run->ref = grid[0];
	run->new_ = grid[1];
	if (o->rate_hz <= 0 && !o->quiet &&
	    fabs(g.est_hz[0] - g.est_hz[1]) > 0.01 * g.rate_hz)
		fprintf(stderr,
			"retimectl: note: the takes' rates differ (%.4g Hz and %.4g Hz): both resampled at %.4g Hz\n",
			g.est_hz[0], g.est_hz[1], g.rate_hz);
	return 0;
}

int ctl_run_correspond(const struct ctl_opts *o, struct ctl_run *run)
{
	int r;

	if (load_take(o, o->ref, &run->ref_raw) ||
	    load_take(o, o->new_, &run->new_raw) || resample_pair(o, run))
		return CTL_EXIT_INPUT;
	r = rt_correspond(&run->ref, &run->new_, &o->params, &run->corr);
	if (r == RT_ENOMATCH) {
		ctl_err("%s and %s: no impulse of one take matches one of the other "
			"(try another --column, or check the takes); nothing retimed",
			o->ref, o->new_);
		return CTL_EXIT_INPUT;
	}
	if (r < 0) {
		ctl_err("correspondence of %s and %s failed: %s", o->ref,
			o->new_, rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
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

/* The edits the curves could not take: the signal was edited all the
 * same, so its later times still move (core/apply.h). */
static void warn_edits(const struct ctl_run *run)
{
	const struct rt_corr *c = run->corr;

	for (size_t k = 0; k < c->n_edits; k++) {
		const struct rt_edit_frames *ef = &run->applied.edits[k];

		if (!ef->applied)
			fprintf(stderr,
				"retimectl: warning: could not %s frames %.2f-%.2f of the curves, ignoring\n",
				rt_edit_kind_name(c->edits[k].kind), ef->f0,
				ef->f1);
	}
}

void ctl_run_frame_defaults(struct ctl_opts *o, const struct ctl_run *run)
{
	if (!o->ref_at0_given && isfinite(run->ref_raw.meta.frame_at_t0))
		o->ref_frame_at_t0 = run->ref_raw.meta.frame_at_t0;
	if (!o->new_at0_given && isfinite(run->new_raw.meta.frame_at_t0))
		o->new_frame_at_t0 = run->new_raw.meta.frame_at_t0;
}

int ctl_run_retime(const struct ctl_opts *o, struct ctl_run *run)
{
	int r = rt_apply_corr(run->corr, &run->in, o->ref_frame_at_t0,
			      o->new_frame_at_t0, &o->params, &run->applied);

	warn_edits(run);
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
	rt_applied_clear(&run->applied);
	memset(run, 0, sizeof(*run));
}
