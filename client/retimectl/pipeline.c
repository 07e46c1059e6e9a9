/* pipeline.c: what the offline subcommands compute, in order:
 *   1. read both takes (signal CSV, or a video whose signals are extracted
 *      here: video_take.c), estimate their rate (the median
 *      interval) unless --rate, resample each onto its own uniform grid from
 *      its first to its last sample at the common rate (the higher of the
 *      two estimates, so neither take loses detail);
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
