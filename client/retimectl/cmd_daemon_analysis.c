/* cmd_daemon_analysis.c: "retimectl correspond" and "retimectl retime" when
 * a take is a daemon's take id (or --socket is given): the same options
 * as offline, sent as the daemon's params (only the --param values that
 * differ from the defaults, so the daemon's own defaults stand), files
 * among REF/NEW read here and sent inline, the curves file sent as its
 * JSON object. Output as offline: a table or --json for correspond, the
 * retime document written to -o with a summary for retime.
 * Costs: reading the files, one call; the daemon does the work. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "client/lib/retime.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "formats/curves_json.h"
#include "formats/fmt_common.h"
#include "formats/params_text.h"
#include "formats/signal_csv.h"

/* Correspondence and retime may take a while on long takes. */
#define ANALYSIS_TIMEOUT_MS (10 * 60 * 1000)

int ctl_is_file_arg(const char *w)
{
	struct stat st;

	return !strcmp(w, "-") || strchr(w, '/') || strchr(w, '.') ||
	       stat(w, &st) == 0;
}

/* The fields of p that differ from the defaults, or NULL when none. */
static json_t *params_diff(const struct rt_params *p)
{
	struct rt_params d;
	json_t *a, *b, *out, *v;
	const char *key;

	rt_params_default(&d);
	a = rt_params_json(p);
	b = rt_params_json(&d);
	out = json_object();
	if (a && b && out)
		json_object_foreach(a, key, v)
			if (!json_equal(v, json_object_get(b, key)))
				json_object_set(out, key, v);
	json_decref(a);
	json_decref(b);
	if (out && json_object_size(out) == 0) {
		json_decref(out);
		out = NULL;
	}
	return out;
}

/* A take argument: an id as it is, a file (signal CSV or video, whose
 * signals are extracted here) read and made inline. */
static int take_arg(const struct ctl_opts *o, const char *w,
		    struct rt_client_take_ref *ret, json_t **owned)
{
	struct rt_csv_signal s = { 0 };
	int r;

	*owned = NULL;
	if (!ctl_is_file_arg(w)) {
		ret->id = w;
		return 0;
	}
	r = ctl_take_read(o, w, &s);
	if (r)
		return r;
	*owned = rt_client_signal_json(s.t_s, s.v, s.n, o->column);
	rt_csv_signal_clear(&s);
	if (!*owned) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	ret->signal = *owned;
	return 0;
}

struct dcall {
	rt_client	*c;
	json_t		*ref_sig;
	json_t		*new_sig;
	json_t		*params;
	struct rt_client_take_ref ref;
	struct rt_client_take_ref new_;
};

static int dcall_open(const struct ctl_opts *o, struct dcall *d)
{
	int r;

	memset(d, 0, sizeof(*d));
	if (o->rate_hz > 0 && !ctl_is_file_arg(o->ref) && !ctl_is_file_arg(o->new_))
		return ctl_usage(NULL, "--rate applies to signal files, not to take ids");
	r = take_arg(o, o->ref, &d->ref, &d->ref_sig);
	if (r == 0)
		r = take_arg(o, o->new_, &d->new_, &d->new_sig);
	if (r == 0)
		d->params = params_diff(&o->params);
	if (r == 0)
		r = ctl_connect(o->socket, 0, o->json, &d->c);
	if (r == 0)
		rt_client_set_timeout(d->c, ANALYSIS_TIMEOUT_MS);
	return r;
}

static void dcall_close(struct dcall *d)
{
	rt_client_free(d->c);
	json_decref(d->ref_sig);
	json_decref(d->new_sig);
	json_decref(d->params);
}

/* ---- correspond ---- */

static void print_corr(const json_t *res)
{
	const json_t *pairs = json_object_get(res, "pairs");
	const json_t *um = json_object_get(res, "unmatched"), *p;
	size_t i;

	printf("%zu matched impulse%s; DTW cost %.3f (%.0f reference and %.0f new samples)\n\n",
	       json_array_size(pairs), json_array_size(pairs) == 1 ? "" : "s",
	       ctl_jnum(res, "dtw_cost"), ctl_jnum(res, "n_ref"),
	       ctl_jnum(res, "n_new"));
	if (json_array_size(pairs))
		ctl_print_pair_header(0);
	json_array_foreach(pairs, i, p)
		ctl_print_pair_row(i, &(struct ctl_pair_row){
			.ref_t = ctl_jnum(p, "ref_t"),
			.new_t = ctl_jnum(p, "new_t"),
			.ref_fr = ctl_jnum(p, "ref_index"),
			.new_fr = ctl_jnum(p, "new_index"),
			.delta_e = ctl_jnum(p, "delta_e"),
			.area_pct = ctl_jnum(p, "area_pct"),
			.rescued = json_is_true(json_object_get(p, "rescued")),
			.ref_t_edited = NAN });
	if (json_array_size(um))
		printf("\nunmatched impulses:\n  take      t (s)  action\n");
	json_array_foreach(um, i, p)
		printf("  %-4s %10.4f  %s\n", ctl_jstr(p, "take"),
		       ctl_jnum(p, "t"), ctl_jstr(p, "action"));
	if (json_array_size(json_object_get(res, "warnings")))
		printf("\nwarnings:\n");
	json_array_foreach(json_object_get(res, "warnings"), i, p)
		printf("  %s\n", json_is_string(p) ? json_string_value(p) : "?");
}

int ctl_daemon_correspond(const struct ctl_opts *o)
{
	struct rt_client_correspond a = { 0 };
	struct rt_client_error err = { 0 };
	struct dcall d;
	json_t *res = NULL;
	int r = dcall_open(o, &d);

	if (r == 0) {
		a.ref = d.ref;
		a.new_ = d.new_;
		a.column = o->column;
		a.params = d.params;
		r = rt_client_correspond(d.c, &a, &res, &err);
		if (r < 0)
			r = ctl_fail_call(r, &err, o->json);
		else if (o->json)
			r = ctl_print_json(res);
		else
			print_corr(res);
	}
	json_decref(res);
	rt_client_error_clear(&err);
	dcall_close(&d);
	return r;
}

/* ---- retime ---- */

static int load_curves(const char *path, json_t **ret)
{
	struct rt_fmt_err e = { 0 };
	json_error_t je;
	char *text = NULL;
	size_t len;
	int r = rt_fmt_slurp_path(path, RT_CURVES_MAX_BYTES, &text, &len, &e);

	if (r < 0) {
		ctl_err("%s", e.msg[0] ? e.msg : path);
		return CTL_EXIT_INPUT;
	}
	*ret = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
	free(text);
	if (!*ret) {
		ctl_err("%s:%d:%d: %s", path, je.line, je.column, je.text);
		return CTL_EXIT_INPUT;
	}
	if (!json_is_object(*ret)) {
		json_decref(*ret);
		ctl_err("%s: expected a curves document (a JSON object)", path);
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static void print_retime_summary(FILE *f, const struct ctl_opts *o,
				 const json_t *doc)
{
	const json_t *m = json_object_get(doc, "matches");
	const json_t *um = json_object_get(doc, "unmatched"), *p;
	size_t i;

	fprintf(f, "%zu matched impulse%s (DTW cost %.3f)\n", json_array_size(m),
		json_array_size(m) == 1 ? "" : "s", ctl_jnum(doc, "dtw_cost"));
	json_array_foreach(m, i, p)
		fprintf(f, "  ref %8.4f s (frame %7.2f) -> new %8.4f s (frame %7.2f)  ΔE %.2f\n",
			ctl_jnum(p, "ref_t"), ctl_jnum(p, "ref_frame"),
			ctl_jnum(p, "new_t"), ctl_jnum(p, "new_frame"),
			ctl_jnum(p, "delta_e"));
	json_array_foreach(um, i, p)
		fprintf(f, "unmatched: %s impulse at %.3f s: %s\n",
			ctl_jstr(p, "take"), ctl_jnum(p, "t"), ctl_jstr(p, "action"));
	if (strcmp(o->out, "-"))
		fprintf(f, "wrote %s\n", o->out);
}

static int retime_call(const struct ctl_opts *o, struct dcall *d,
		       json_t *curves, json_t **ret, struct rt_client_error *err)
{
	static const int yes = 1;
	struct rt_client_retime a = { 0 };

	a.ref = d->ref;
	a.new_ = d->new_;
	a.curves = curves;
	a.column = o->column;
	a.ref_frame_at_t0 = o->ref_at0_given ? &o->ref_frame_at_t0 : NULL;
	a.new_frame_at_t0 = o->new_at0_given ? &o->new_frame_at_t0 : NULL;
	a.channels = o->n_channels ? o->channels : NULL;
	a.n_channels = o->n_channels;
	a.amplitude = o->params.amplitude ? &yes : NULL;
	a.params = d->params;
	return rt_client_retime(d->c, &a, ret, err);
}

int ctl_daemon_retime(const struct ctl_opts *o)
{
	struct rt_client_error err = { 0 };
	struct rt_fmt_err fe = { 0 };
	json_t *curves = NULL, *doc = NULL;
	struct dcall d = { 0 };
	int r = load_curves(o->curves, &curves);

	if (r == 0)
		r = dcall_open(o, &d);
	if (r == 0 && (r = retime_call(o, &d, curves, &doc, &err)) < 0) {
		ctl_err_rename(&err, "params.curves", o->curves);
		r = ctl_fail_call(r, &err, 0);
	}
	if (r == 0 && rt_json_write_path(o->out, doc, 1, &fe) < 0) {
		ctl_err("%s", fe.msg[0] ? fe.msg : "writing the output failed");
		r = CTL_EXIT_INPUT;
	}
	/* With the document on stdout, the summary goes to stderr. */
	if (r == 0 && !o->quiet)
		print_retime_summary(strcmp(o->out, "-") ? stdout : stderr, o, doc);
	json_decref(doc);
	json_decref(curves);
	rt_client_error_clear(&err);
	dcall_close(&d);
	return r;
}
