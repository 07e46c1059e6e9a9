/* cmd_correspond.c: "retimectl correspond REF NEW": the matched impulses of
 * two takes, as a table or (--json) as the result object of
 * docs/formats.md. No curves, no daemon. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client/retimectl/cli.h"
#include "formats/fmt_common.h"
#include "formats/result_json.h"

#define MASK (CTL_BIT(CTL_O_HELP) | CTL_BIT(CTL_O_REF) | CTL_BIT(CTL_O_NEW) | \
	      CTL_BIT(CTL_O_COLUMN) | CTL_BIT(CTL_O_RATE) |                 \
	      CTL_BIT(CTL_O_JSON) | CTL_BIT(CTL_O_PARAM) |                  \
	      CTL_BIT(CTL_O_SOCKET) | CTL_VIDEO_MASK)

void ctl_help_correspond(void)
{
	printf("Usage: retimectl correspond REF NEW [OPTIONS]\n"
	       "Matches the impulses of a reference take and a new take (signal CSVs,\n"
	       "or videos whose signals are extracted first: --roi, --size, --preset,\n"
	       "--frames; --column picks the signal, default s)\n"
	       "and prints them: reference and new time, frame (sample index at the\n"
	       "common rate), ΔE and detour area, then the impulses one take lacks\n"
	       "(with their height and the margin of the chosen hypothesis), what was\n"
	       "done about them, and warnings. With --json, the result object of\n"
	       "docs/formats.md.\n"
	       "REF and NEW may also be take ids of the daemon (retimectl takes): then\n"
	       "the daemon corresponds them (a file given with an id is sent along);\n"
	       "--socket asks the daemon even for two files.\n\nOptions:\n");
	ctl_print_options(MASK);
}

static void print_edit(const struct rt_edit *e)
{
	switch (e->kind) {
	case RT_EDIT_REPEAT:
		printf("  reference segment %.4f-%.4f s repeated\n", e->t0_s, e->t1_s);
		break;
	case RT_EDIT_REMOVE:
		printf("  reference segment %.4f-%.4f s removed\n", e->t0_s, e->t1_s);
		break;
	case RT_EDIT_CROP_AFTER:
		printf("  reference cropped after %.4f s\n", e->t0_s);
		break;
	case RT_EDIT_CROP_BEFORE:
		printf("  reference cropped before %.4f s\n", e->t1_s);
		break;
	}
}

static void print_warnings(const struct rt_corr *c)
{
	char w[8][RT_WARN_LEN];
	size_t n = rt_corr_warnings(c, w, 8);

	if (n)
		printf("\nwarnings:\n");
	for (size_t i = 0; i < n; i++)
		printf("  %s\n", w[i]);
}

void ctl_print_pair_header(int edited)
{
	printf("   #      ref t      new t  ref fr  new fr        ΔE    area %%%s\n",
	       edited ? "   ref t (edited)" : "");
}

void ctl_print_pair_row(size_t i, const struct ctl_pair_row *r)
{
	printf("%4zu %10.4f %10.4f %7.0f %7.0f %9.3f%s%8.4f", i + 1, r->ref_t,
	       r->new_t, r->ref_fr, r->new_fr, r->delta_e,
	       r->rescued ? "*" : " ", r->area_pct);
	if (!isnan(r->ref_t_edited))
		printf(" %17.4f", r->ref_t_edited);
	printf("\n");
}

/* Reference times are the original reference's; where edits moved one,
 * the edited timeline's time is its own column. */
static void print_pairs(const struct rt_corr *c)
{
	if (!c->n_pairs)
		return;
	ctl_print_pair_header(c->n_edits > 0);
	for (size_t i = 0; i < c->n_pairs; i++) {
		const struct rt_match *m = &c->pairs[i];
		double t = rt_corr_ref_time_original(c, m->ref_t_s, c->n_edits);
		int moved = c->n_edits && fabs(t - m->ref_t_s) > 1e-9;

		ctl_print_pair_row(i, &(struct ctl_pair_row){
			.ref_t = t, .new_t = m->new_t_s,
			.ref_fr = (double)m->ref_index,
			.new_fr = (double)m->new_index,
			.delta_e = m->delta_e, .area_pct = m->area_pct,
			.rescued = m->rescued,
			.ref_t_edited = moved ? m->ref_t_s : NAN });
	}
}

static const char *plain_action(const struct rt_corr *c,
				const struct rt_unmatched *u)
{
	const char *a = rt_unmatched_action(c, u);

	return strcmp(a, "none") ? a :
	       "left as it is (no matched impulse beside it to edit by)";
}

/* An impulse found unmatched by two passes is one impulse: printed once. */
static int seen_before(const struct rt_corr *c, size_t i, double t, double dt)
{
	for (size_t j = 0; j < i; j++) {
		const struct rt_unmatched *v = &c->unmatched[j];

		if (v->take == c->unmatched[i].take &&
		    fabs(rt_unmatched_time(c, v) - t) < dt)
			return 1;
	}
	return 0;
}

static void print_unmatched(const struct rt_corr *c, double rate_hz)
{
	if (!c->n_unmatched)
		return;
	printf("\nunmatched impulses (times on each take's own timeline):\n"
	       "  take      t (s)   height   margin  action\n");
	for (size_t i = 0; i < c->n_unmatched; i++) {
		const struct rt_unmatched *u = &c->unmatched[i];
		double t = rt_unmatched_time(c, u);
		char m[16] = "       -";	/* a bar: no hypothesis */

		if (seen_before(c, i, t, 1.5 / rate_hz))
			continue;
		if (!isnan(u->margin))
			snprintf(m, sizeof(m), "%8.3f", u->margin);
		printf("  %-4s %10.4f %8.2f %s  %s\n", rt_result_take_name(u->take), t,
		       u->cost, m, plain_action(c, u));
	}
}

static void print_table(const struct ctl_opts *o, const struct ctl_run *run)
{
	const struct rt_corr *c = run->corr;

	printf("reference %s: %zu samples, %.4f-%.4f s\n", o->ref,
	       run->ref_raw.n, run->ref_raw.t_s[0],
	       run->ref_raw.t_s[run->ref_raw.n - 1]);
	printf("new take  %s: %zu samples, %.4f-%.4f s\n", o->new_,
	       run->new_raw.n, run->new_raw.t_s[0],
	       run->new_raw.t_s[run->new_raw.n - 1]);
	printf("resampled at %.4f Hz; DTW cost %.3f; %zu matched impulse%s\n\n",
	       run->rate_hz, c->dtw_cost, c->n_pairs, c->n_pairs == 1 ? "" : "s");
	print_pairs(c);
	print_unmatched(c, run->rate_hz);
	if (c->n_edits) {
		printf("\nedits of the reference (each on the reference as the edits before it left it;\n"
		       "the matches above are on the original, the edited times in their own column):\n");
		for (size_t i = 0; i < c->n_edits; i++)
			print_edit(&c->edits[i]);
	}
	print_warnings(c);
}

static int print_json(const struct ctl_run *run)
{
	json_t *j = NULL;
	char *text;

	if (rt_result_corr_json(run->corr, &j) < 0 ||
	    !(text = rt_json_dumps(j, 2))) {
		json_decref(j);
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	puts(text);
	free(text);
	json_decref(j);
	return 0;
}

int ctl_cmd_correspond(int argc, char **argv)
{
	struct ctl_opts o;
	struct ctl_run run = { 0 };
	int r = ctl_parse("correspond", MASK, 2, argc, argv, &o);

	if (r == 0 && o.help) {
		ctl_help_correspond();
	} else if (r == 0 && (!o.ref || !o.new_)) {
		r = ctl_usage("correspond", "expected two signal files, REF and NEW");
	} else if (r == 0 && !strcmp(o.ref, "-") && !strcmp(o.new_, "-")) {
		r = ctl_usage("correspond", "only one take can come from standard input");
	} else if (r == 0 && (o.socket || !ctl_is_file_arg(o.ref) ||
			      !ctl_is_file_arg(o.new_))) {
		r = ctl_daemon_correspond(&o);
	} else if (r == 0) {
		r = ctl_run_correspond(&o, &run);
		if (r == 0)
			r = o.json ? print_json(&run) : (print_table(&o, &run), 0);
	}
	if (fflush(stdout) != 0 && r == 0) {
		ctl_err("writing the output failed");
		r = CTL_EXIT_INPUT;
	}
	ctl_run_clear(&run);
	ctl_opts_clear(&o);
	return r;
}
