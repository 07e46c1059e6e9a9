/* cmd_plot.c: "retimectl plot REF NEW -o FILE.png|.svg": the figure of a
 * correspondence (and, with --curves, of the retiming), drawn by
 * rt_plot_write() (plot.c). Runs the same pipeline as correspond/retime. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "client/lib/retime.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "client/retimectl/plot.h"

#define MASK (CTL_BIT(CTL_O_HELP) | CTL_BIT(CTL_O_REF) | CTL_BIT(CTL_O_NEW) | \
	      CTL_BIT(CTL_O_CURVES) | CTL_BIT(CTL_O_OUT) |                  \
	      CTL_BIT(CTL_O_COLUMN) | CTL_BIT(CTL_O_RATE) |                 \
	      CTL_BIT(CTL_O_REF_AT0) | CTL_BIT(CTL_O_NEW_AT0) |             \
	      CTL_BIT(CTL_O_REGULARIZATION) | CTL_BIT(CTL_O_CHANNELS) |     \
	      CTL_BIT(CTL_O_TIME_ONLY) | CTL_BIT(CTL_O_AMPLITUDE) | CTL_BIT(CTL_O_PARAM) |             \
	      CTL_BIT(CTL_O_QUIET) | CTL_BIT(CTL_O_TITLE) | CTL_BIT(CTL_O_SOCKET) | \
	      CTL_VIDEO_MASK)

void ctl_help_plot(void)
{
	printf("Usage: retimectl plot REF NEW [--curves IN.json ...] -o FILE.png|FILE.svg\n"
	       "Draws both signals with the matched impulses joined, the cost map with\n"
	       "the DTW path and the peaks, ΔE along the path and, with --curves, the\n"
	       "curves before and after retiming (same options as 'retime').\n"
	       "REF and NEW are signal CSVs or videos (see 'retimectl help signal'),\n"
	       "or take ids of the daemon (their signals are fetched with take.export;\n"
	       "the frames at t0 default to the takes' own).\n\n"
	       "Options:\n");
	ctl_print_options(MASK);
}

static int has_ext(const char *path, const char *ext)
{
	size_t n = strlen(path), m = strlen(ext);

	return n > m && strcasecmp(path + n - m, ext) == 0;
}

static int check_args(const struct ctl_opts *o)
{
	if (!o->ref || !o->new_)
		return ctl_usage("plot", "expected two signal files, REF and NEW");
	if (!o->out)
		return ctl_usage("plot", "expected an output file (-o FILE.png or FILE.svg)");
	if (!has_ext(o->out, ".png") && !has_ext(o->out, ".svg"))
		return ctl_usage("plot", "'%s': expected a .png or .svg file name", o->out);
	if ((!strcmp(o->ref, "-") + !strcmp(o->new_, "-") +
	     (o->curves && !strcmp(o->curves, "-"))) > 1)
		return ctl_usage("plot", "only one input can come from standard input");
	return 0;
}

/* The last two components of path ("scene/ref.csv"), or path itself. */
static const char *tail2(const char *path)
{
	const char *last = strrchr(path, '/'), *prev = last;

	if (!last)
		return path;
	while (prev > path && prev[-1] != '/')
		prev--;
	return prev > path || path[0] != '/' ? prev : last + 1;
}

static const char *base(const char *path)
{
	const char *slash = strrchr(path, '/');

	return slash ? slash + 1 : path;
}

static int draw(const struct ctl_opts *o, const struct ctl_run *run)
{
	char title[256];
	struct rt_plot_input in = {
		.corr = run->corr,
		.before = o->curves ? &run->applied.edited : NULL,
		.after = o->curves ? &run->applied.out : NULL,
		.title = title,
		.ref_frame_at_t0 = o->ref_frame_at_t0,
		.new_frame_at_t0 = o->new_frame_at_t0,
		.delta_e_min = o->params.delta_e_min,
	};
	int r;

	/* Default title: which takes these are ("scene/ref.csv vs new.csv"). */
	if (o->title)
		snprintf(title, sizeof(title), "%s", o->title);
	else
		snprintf(title, sizeof(title), "%s vs %s", tail2(o->ref),
			 base(o->new_));
	r = rt_plot_write(o->out, &in);
	if (r < 0) {
		ctl_err("%s: cannot draw the plot: %s", o->out, rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	if (!o->quiet)
		printf("wrote %s\n", o->out);
	return 0;
}

/* Take ids given as REF or NEW: their signals, fetched from the daemon
 * into dir/<id>.csv so the offline pipeline reads them as it reads any
 * CSV; the take's frame at t = 0 unless given. */
struct fetched {
	char	dir[64];
	char	path[2][160];
};

static int fetch_one(rt_client *c, const char *id, struct fetched *f, int k,
		     double *at0, int given, int json)
{
	struct rt_client_error err = { 0 };
	json_t *meta = NULL;
	char *csv = NULL;
	int r = rt_client_take_export(c, id, &csv, &meta, &err);

	if (r < 0) {
		r = ctl_fail_call(r, &err, json);
		rt_client_error_clear(&err);
		return r;
	}
	snprintf(f->path[k], sizeof(f->path[k]), "%s/%.64s.csv", f->dir, id);
	r = ctl_write_text(f->path[k], csv);
	if (r == 0 && !given &&
	    json_is_number(json_object_get(meta, "frame_at_t0")))
		*at0 = json_number_value(json_object_get(meta, "frame_at_t0"));
	free(csv);
	json_decref(meta);
	if (r < 0) {
		ctl_err("%s: cannot write: %s", f->path[k], strerror(-r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

static int fetch_takes(struct ctl_opts *o, struct fetched *f)
{
	const char **arg[2] = { &o->ref, &o->new_ };
	double *at0[2] = { &o->ref_frame_at_t0, &o->new_frame_at_t0 };
	int given[2] = { o->ref_at0_given, o->new_at0_given };
	rt_client *c = NULL;
	int r = 0;

	if (ctl_is_file_arg(o->ref) && ctl_is_file_arg(o->new_))
		return 0;
	snprintf(f->dir, sizeof(f->dir), "%s/retimectl-plot.XXXXXX",
		 getenv("TMPDIR") && strlen(getenv("TMPDIR")) < 32 ?
		 getenv("TMPDIR") : "/tmp");
	if (!mkdtemp(f->dir)) {
		ctl_err("%s: cannot make a directory: %s", f->dir, strerror(errno));
		f->dir[0] = '\0';
		return CTL_EXIT_INPUT;
	}
	r = ctl_connect(o->socket, 0, 0, &c);
	for (int k = 0; k < 2 && r == 0; k++) {
		if (ctl_is_file_arg(*arg[k]))
			continue;
		r = fetch_one(c, *arg[k], f, k, at0[k], given[k], 0);
		if (r == 0)
			*arg[k] = f->path[k];
	}
	rt_client_free(c);
	return r;
}

static void fetched_clear(const struct fetched *f)
{
	for (int k = 0; k < 2; k++)
		if (f->path[k][0])
			unlink(f->path[k]);
	if (f->dir[0])
		rmdir(f->dir);
}

int ctl_cmd_plot(int argc, char **argv)
{
	struct ctl_opts o;
	struct ctl_run run = { 0 };
	struct fetched f = { 0 };
	int r = ctl_parse("plot", MASK, 2, argc, argv, &o);

	if (r == 0 && o.help) {
		ctl_help_plot();
		ctl_opts_clear(&o);
		return 0;
	}
	if (r == 0)
		r = check_args(&o);
	if (r == 0)
		r = fetch_takes(&o, &f);
	if (r == 0 && o.curves)
		r = ctl_run_load_curves(&o, &run);
	if (r == 0)
		r = ctl_run_correspond(&o, &run);
	if (r == 0)
		ctl_run_frame_defaults(&o, &run);
	if (r == 0 && o.curves)
		r = ctl_run_retime(&o, &run);
	if (r == 0)
		r = draw(&o, &run);
	fetched_clear(&f);
	ctl_run_clear(&run);
	ctl_opts_clear(&o);
	return r;
}
