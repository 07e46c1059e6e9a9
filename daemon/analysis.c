/* analysis.c: the correspondence and retime pipeline (analysis.h), step for
 * step what retimectl's pipeline does, so both give the same document.
 *
 * The step from a correspondence to retimed curves (edits, timelines,
 * warp pairs, rt_retime, amplitude gains) is core/apply.h's, shared with
 * retimectl; the resampling before it mirrors retimectl's pipeline. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/apply.h"
#include "core/correspond.h"
#include "core/curves.h"
#include "core/retime.h"
#include "core/signal.h"
#include "daemon/analysis.h"
#include "formats/curves_json.h"
#include "formats/params_text.h"
#include "formats/result_json.h"
#include "formats/signal_csv.h"

struct run {
	struct rt_series	ref;
	struct rt_series	new_;
	struct rt_corr		*corr;
	/* Retime only. */
	rt_curves_doc		*doc;
	struct rt_curveset	in;
	struct rt_applied	applied;
};

static void run_clear(struct run *r)
{
	rt_series_clear(&r->ref);
	rt_series_clear(&r->new_);
	rt_corr_free(r->corr);
	rt_curves_doc_free(r->doc);
	rt_curveset_clear(&r->in);
	rt_applied_clear(&r->applied);
}

/* ---- parameters ---- */

int rtd_analysis_params(const json_t *obj, struct rt_params *p,
			struct rt_rpc_err *err)
{
	struct rt_params q = *p;
	const char *name;
	const json_t *v;

	if (!obj)
		return 0;
	json_object_foreach((json_t *)obj, name, v) {
		struct rt_fmt_err fe = { 0 };
		char text[64], field[96];

		snprintf(field, sizeof(field), "params.%s", name);
		if (!rt_params_known(name)) {
			char list[RT_PARAMS_NAMES_MAX], expected[RT_PARAMS_NAMES_MAX + 16];

			rt_params_names(list, sizeof(list));
			snprintf(expected, sizeof(expected), "one of: %s", list);
			return rt_rpc_err_param(err, field, expected);
		}
		if (json_is_string(v))
			snprintf(text, sizeof(text), "%s", json_string_value(v));
		else if (json_is_integer(v))
			snprintf(text, sizeof(text), "%lld",
				 (long long)json_integer_value(v));
		else if (json_is_real(v))
			snprintf(text, sizeof(text), "%.17g", json_real_value(v));
		else if (json_is_boolean(v))
			snprintf(text, sizeof(text), "%d", json_is_true(v));
		else
			return rt_rpc_err_param(err, field, "a number, a boolean or a string");
		if (rt_params_set(&q, name, text, &fe) < 0)
			return rt_rpc_err_param(err, field, fe.msg);
	}
	*p = q;
	return 0;
}

/* ---- correspondence ---- */

/* The error of a failed rt_signal_resample_pair, naming the field. */
static void grid_error(const struct rtd_sig_in *s, int r,
		       const struct rt_pair_grid *g, struct rt_rpc_err *err)
{
	switch (g->stage) {
	case RT_GRID_LIMIT:
		rt_rpc_err_limit(err, "samples", RT_CSV_MAX_SAMPLES, g->want);
		return;
	case RT_GRID_RATE:
		if (s->n < 2)
			rt_rpc_err_msg(err, r, "%s: %zu sample%s: at least 2 are needed",
				       s->field, s->n, s->n == 1 ? "" : "s");
		else
			rt_rpc_err_msg(err, r, "%s: cannot estimate the sample rate",
				       s->field);
		break;
	case RT_GRID_RESAMPLE:
		rt_rpc_err_msg(err, r, "%s: cannot resample at %.6g Hz: %s",
			       s->field, g->rate_hz, rt_strerror(r));
		break;
	}
	rt_rpc_err_data(err, "field", json_string(s->field));
}

static int check_values(const struct rtd_sig_in *s, struct rt_rpc_err *err)
{
	size_t at = 0;
	int r = rt_signal_validate(s->t, s->v, s->n, &at);

	if (r == RT_ESHORT || r == 0)
		return 0;	/* estimate_rate says it better */
	rt_rpc_err_msg(err, r, "%s: sample %zu: %s", s->field, at,
		       r == RT_EORDER ? "times must strictly increase" :
				       "not a finite number");
	rt_rpc_err_data(err, "where", json_sprintf("params.%s", s->field));
	return r;
}

/* The size cap: the correspondence's cost grows with ref x new (the
 * DTW's grid, banded or not, and its tables), so one request cannot hold
 * the compute thread for minutes (200k x 200k: 216 s, 820 MB). */
static int check_cells(const struct rt_series *grid, size_t max_cells,
		       struct rt_rpc_err *err)
{
	double cells = (double)grid[0].n * (double)grid[1].n;

	if (!max_cells || cells <= (double)max_cells)
		return 0;
	rt_rpc_err_msg(err, RT_ETOOBIG, "limit exceeded: max_correspond_cells is %zu, "
		       "got %zu x %zu = %.0f samples (ref x new at %.6g Hz)",
		       max_cells, grid[0].n, grid[1].n, cells, grid[0].rate_hz);
	rt_rpc_err_data(err, "limit", json_string("max_correspond_cells"));
	rt_rpc_err_data(err, "max", json_integer((json_int_t)max_cells));
	rt_rpc_err_data(err, "value", json_integer((json_int_t)cells));
	rt_rpc_err_data(err, "ref_samples", json_integer((json_int_t)grid[0].n));
	rt_rpc_err_data(err, "new_samples", json_integer((json_int_t)grid[1].n));
	return RT_ETOOBIG;
}

static int correspond(const struct rtd_sig_in *ref,
		      const struct rtd_sig_in *new_, const struct rt_params *p,
		      size_t max_cells, struct run *run,
		      struct rt_rpc_err *err)
{
	const struct rt_samples take[2] = { { ref->t, ref->v, ref->n },
					    { new_->t, new_->v, new_->n } };
	struct rt_series grid[2];
	struct rt_pair_grid g;
	int r;

	if ((r = check_values(ref, err)) < 0 || (r = check_values(new_, err)) < 0)
		return r;
	/* The grids obey the CSV sample limit, as retimectl's do. */
	r = rt_signal_resample_pair(take, 0, RT_CSV_MAX_SAMPLES, grid, &g);
	if (r < 0) {
		grid_error(g.which ? new_ : ref, r, &g, err);
		return r;
	}
	run->ref = grid[0];
	run->new_ = grid[1];
	if ((r = check_cells(grid, max_cells, err)) < 0)
		return r;
	r = rt_correspond(&run->ref, &run->new_, p, &run->corr);
	/* No pair at all is refused here, for correspond and retime alike:
	 * the curves are never warped by the path's end points alone. */
	if (r == RT_ENOMATCH)
		rt_rpc_err_msg(err, r, "no impulse of the reference matched one "
			       "of the new take (nothing was retimed)");
	else if (r < 0)
		rt_rpc_err_msg(err, r, "correspondence failed: %s", rt_strerror(r));
	return r;
}

int rtd_analysis_correspond(const struct rtd_sig_in *ref,
			    const struct rtd_sig_in *new_,
			    const struct rt_params *p, size_t max_cells,
			    json_t **ret, struct rt_rpc_err *err)
{
	struct run run = { 0 };
	int r = correspond(ref, new_, p, max_cells, &run, err);

	if (r == 0)
		r = rt_result_corr_json(run.corr, ret);
	run_clear(&run);
	return r;
}

/* ---- retime ---- */

static int load_curves(const struct rtd_retime_in *in, struct run *run,
		       struct rt_rpc_err *err)
{
	struct rt_fmt_err fe = { 0 };
	size_t n_on = 0;
	int r;

	r = rt_curves_json_parse(in->curves, in->curves_len, "params.curves",
				 &run->in, &run->doc, &fe);
	if (r < 0)
		return rt_rpc_err_fmt(err, r, &fe);
	r = rt_curves_json_select(&run->in, run->doc, in->channels,
				  in->n_channels, &fe);
	if (r < 0)
		return rt_rpc_err_fmt(err, r, &fe);
	for (size_t i = 0; i < run->in.n; i++)
		n_on += (size_t)run->in.curves[i].retime;
	if (n_on == 0) {
		rt_rpc_err_msg(err, RT_EINPUT, "no curves to retime");
		rt_rpc_err_data(err, "where", json_string("params.curves"));
		return RT_EINPUT;
	}
	return 0;
}

static int retime_doc(const struct rtd_retime_in *in,
		      const struct rt_params *p, struct run *run,
		      json_t **ret)
{
	struct rt_retime_report rep = {
		.corr = run->corr,
		.out = &run->applied.out,
		.params = p,
		.ref_frame_at_t0 = in->ref_frame_at_t0,
		.new_frame_at_t0 = in->new_frame_at_t0,
		.pair_ref_f = run->applied.pair_ref_f,
		.edits = run->applied.edits,
		.gain = p->amplitude ? run->applied.gain : NULL,
	};

	return rt_result_retime_json(run->doc, &rep, ret);
}

int rtd_analysis_retime(const struct rtd_sig_in *ref,
			const struct rtd_sig_in *new_,
			const struct rt_params *p, size_t max_cells,
			const struct rtd_retime_in *in, json_t **ret,
			struct rt_rpc_err *err)
{
	struct run run = { 0 };
	int r;

	/* Curves first: a bad document is reported without waiting for the
	 * correspondence. */
	r = load_curves(in, &run, err);
	if (r == 0)
		r = correspond(ref, new_, p, max_cells, &run, err);
	if (r == 0) {
		/* Edits the curves cannot take are counted, not fatal: the
		 * document says applied: false, as retimectl's does. */
		r = rt_apply_corr(run.corr, &run.in, in->ref_frame_at_t0,
				  in->new_frame_at_t0, p, &run.applied);
		if (r < 0)
			rt_rpc_err_msg(err, r, "retiming failed: %s", rt_strerror(r));
	}
	if (r == 0)
		r = retime_doc(in, p, &run, ret);
	run_clear(&run);
	return r;
}
