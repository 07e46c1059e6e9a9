/* cmd_retime.c: "retimectl retime": retimes curves JSON to a new take and
 * writes the retime document of docs/formats.md (the curves plus matches,
 * edits, warp and tangent scales), with a short summary on stdout. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client/retimectl/cli.h"
#include "formats/fmt_common.h"
#include "formats/result_json.h"

#define MASK (CTL_BIT(CTL_O_HELP) | CTL_BIT(CTL_O_REF) | CTL_BIT(CTL_O_NEW) | \
	      CTL_BIT(CTL_O_CURVES) | CTL_BIT(CTL_O_OUT) |                  \
	      CTL_BIT(CTL_O_COLUMN) | CTL_BIT(CTL_O_RATE) |                 \
	      CTL_BIT(CTL_O_REF_AT0) | CTL_BIT(CTL_O_NEW_AT0) |             \
	      CTL_BIT(CTL_O_REGULARIZATION) | CTL_BIT(CTL_O_CHANNELS) |     \
	      CTL_BIT(CTL_O_TIME_ONLY) | CTL_BIT(CTL_O_AMPLITUDE) | CTL_BIT(CTL_O_PARAM) |             \
	      CTL_BIT(CTL_O_QUIET) | CTL_BIT(CTL_O_SOCKET) | CTL_VIDEO_MASK)

/* Keys listed per curve in the summary before "…". */
#define SHOW_KEYS 12

void ctl_help_retime(void)
{
	printf("Usage: retimectl retime --ref REF --new NEW --curves IN.json -o OUT.json [OPTIONS]\n"
	       "Matches the takes' impulses, edits the curves as the correspondence\n"
	       "edited the reference (a repeated bounce gets its keys), and retimes the\n"
	       "curves: the key nearest each matched impulse keeps its offset from it\n"
	       "(converted by the local rate), keys outside the matches follow the\n"
	       "neighbouring interval's rate, and handles that would take a segment\n"
	       "outside its value range are clamped; with no matched impulse nothing\n"
	       "is retimed (exit 1). OUT.json is a curves document (it can be read\n"
	       "back) with the matches, edits, warp, tangent scales and clamped\n"
	       "handles added. --param authors_compat=1 retimes as the authors did.\n"
	       "Take time t is animation frame\n"
	       "F + t * fps (F from --ref-frame-at-t0 / --new-frame-at-t0, fps from\n"
	       "IN.json). REF and NEW may also be given as the two first arguments.\n"
	       "REF and NEW are signal CSVs or videos (their signals are extracted\n"
	       "first: --roi, --size, --preset, --frames; --column picks one).\n"
	       "REF and NEW may be take ids of the daemon: then the daemon retimes\n"
	       "(the frames at t0 default to the takes' own); --socket forces it.\n\n"
	       "Options:\n");
	ctl_print_options(MASK);
}

static void print_edits(FILE *f, const struct ctl_run *run)
{
	const struct rt_corr *c = run->corr;

	for (size_t i = 0; i < c->n_edits; i++) {
		const struct rt_edit *e = &c->edits[i];
		const struct rt_edit_frames *ef = &run->applied.edits[i];

		fprintf(f, "edit: %s of the reference %.3f-%.3f s, curve frames %.1f-%.1f",
			rt_edit_kind_name(e->kind), e->t0_s, e->t1_s, ef->f0, ef->f1);
		if (!ef->applied)
			fprintf(f, " (not applied to the curves)\n");
		else if (ef->shift_f != 0)
			fprintf(f, ", later keys %+.1f frames\n", ef->shift_f);
		else
			fprintf(f, "\n");
	}
	for (size_t i = 0; i < c->n_unmatched; i++)
		fprintf(f, "unmatched: %s impulse at %.3f s: %s\n",
			rt_result_take_name(c->unmatched[i].take), c->unmatched[i].t_s,
			rt_unmatched_action(c, &c->unmatched[i]));
}

static void print_warp(FILE *f, const struct ctl_run *run)
{
	const struct rt_retime_out *out = &run->applied.out;

	fprintf(f, "warp (ref frame -> new frame, * = on a key, tangent scales left/right):\n");
	for (size_t i = 0; i < out->n; i++)
		fprintf(f, "  %8.2f -> %8.2f %c  %.3f / %.3f\n", out->warp[i].ref_f,
			out->warp[i].new_f, out->snapped[i] ? '*' : ' ',
			out->lambda_left[i], out->lambda_right[i]);
	if (run->applied.n_dropped)
		fprintf(f, "  (%zu pair%s left out: not strictly increasing)\n",
			run->applied.n_dropped, run->applied.n_dropped == 1 ? "" : "s");
	for (size_t i = 0; i < out->n_clamped; i++)
		fprintf(f, "clamped: %s key at frame %.2f, handle values x %.3f "
			"(its segment would leave its value range)\n",
			out->curves.curves[out->clamped[i].curve].name,
			out->clamped[i].t, out->clamped[i].factor);
}

static void print_keys(FILE *f, const struct ctl_run *run)
{
	const struct rt_curveset *a = &run->applied.edited, *b = &run->applied.out.curves;

	for (size_t i = 0; i < a->n && i < b->n; i++) {
		const struct rt_curve *ca = &a->curves[i], *cb = &b->curves[i];
		size_t n = ca->n_keys < cb->n_keys ? ca->n_keys : cb->n_keys;

		if (!ca->retime)
			continue;
		fprintf(f, "%s (%zu keys):", ca->name, cb->n_keys);
		for (size_t k = 0; k < n && k < SHOW_KEYS; k++)
			fprintf(f, " %.4g->%.4g", ca->keys[k].t, cb->keys[k].t);
		if (n > SHOW_KEYS)
			fprintf(f, " ... (%zu more)", n - SHOW_KEYS);
		fprintf(f, "\n");
	}
}

static void print_summary(FILE *f, const struct ctl_opts *o,
			  const struct ctl_run *run)
{
	const struct rt_corr *c = run->corr;

	fprintf(f, "%zu matched impulse%s at %.4f Hz (DTW cost %.3f)\n",
		c->n_pairs, c->n_pairs == 1 ? "" : "s", run->rate_hz,
		c->dtw_cost);
	for (size_t i = 0; i < c->n_pairs; i++)
		fprintf(f, "  ref %8.4f s (frame %7.2f) -> new %8.4f s (frame %7.2f)  ΔE %.2f\n",
			c->pairs[i].ref_t_s, run->applied.pair_ref_f[i],
			c->pairs[i].new_t_s,
			o->new_frame_at_t0 + c->pairs[i].new_t_s * run->in.fps,
			c->pairs[i].delta_e);
	print_edits(f, run);
	print_warp(f, run);
	fprintf(f, "keys moved (frame before -> after):\n");
	print_keys(f, run);
	if (strcmp(o->out, "-") != 0)
		fprintf(f, "wrote %s\n", o->out);
}

static int write_result(const struct ctl_opts *o, const struct ctl_run *run)
{
	struct rt_retime_report rep = {
		.corr = run->corr,
		.out = &run->applied.out,
		.params = &o->params,
		.ref_frame_at_t0 = o->ref_frame_at_t0,
		.new_frame_at_t0 = o->new_frame_at_t0,
		.pair_ref_f = run->applied.pair_ref_f,
		.edits = run->applied.edits,
		.gain = o->params.amplitude ? run->applied.gain : NULL,
	};
	struct rt_fmt_err e = { 0 };
	json_t *j = NULL;
	int r;

	if (rt_result_retime_json(run->doc, &rep, &j) < 0) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	r = rt_json_write_path(o->out, j, 1, &e);
	json_decref(j);
	if (r < 0) {
		ctl_err("%s", e.msg[0] ? e.msg : "writing the output failed");
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static int check_args(const struct ctl_opts *o)
{
	if (!o->ref || !o->new_)
		return ctl_usage("retime", "expected the two takes (--ref REF --new NEW)");
	if (!o->curves)
		return ctl_usage("retime", "expected the curves to retime (--curves IN.json)");
	if (!o->out)
		return ctl_usage("retime", "expected an output file (-o OUT.json)");
	if ((!strcmp(o->ref, "-") + !strcmp(o->new_, "-") +
	     !strcmp(o->curves, "-")) > 1)
		return ctl_usage("retime", "only one input can come from standard input");
	return 0;
}

int ctl_cmd_retime(int argc, char **argv)
{
	struct ctl_opts o;
	struct ctl_run run = { 0 };
	int r = ctl_parse("retime", MASK, 2, argc, argv, &o);

	if (r == 0 && o.help) {
		ctl_help_retime();
		ctl_opts_clear(&o);
		return 0;
	}
	if (r == 0)
		r = check_args(&o);
	if (r == 0 && (o.socket || !ctl_is_file_arg(o.ref) ||
		       !ctl_is_file_arg(o.new_))) {
		r = ctl_daemon_retime(&o);
		ctl_opts_clear(&o);
		return r;
	}
	if (r == 0)
		r = ctl_run_load_curves(&o, &run);
	if (r == 0)
		r = ctl_run_correspond(&o, &run);
	if (r == 0)
		ctl_run_frame_defaults(&o, &run);
	if (r == 0)
		r = ctl_run_retime(&o, &run);
	if (r == 0)
		r = write_result(&o, &run);
	/* With the document on stdout, the summary goes to stderr. */
	if (r == 0 && !o.quiet)
		print_summary(strcmp(o.out, "-") ? stdout : stderr, &o, &run);
	ctl_run_clear(&run);
	ctl_opts_clear(&o);
	return r;
}
