/* cmd_plot.c: "retimectl plot REF NEW -o FILE.png|.svg": the figure of a
 * correspondence (and, with --curves, of the retiming), drawn by
 * rt_plot_write() (plot.c). Runs the same pipeline as correspond/retime. */
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "base/rt_err.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/plot.h"

#define MASK (CTL_BIT(CTL_O_HELP) | CTL_BIT(CTL_O_REF) | CTL_BIT(CTL_O_NEW) | \
	      CTL_BIT(CTL_O_CURVES) | CTL_BIT(CTL_O_OUT) |                  \
	      CTL_BIT(CTL_O_COLUMN) | CTL_BIT(CTL_O_RATE) |                 \
	      CTL_BIT(CTL_O_REF_AT0) | CTL_BIT(CTL_O_NEW_AT0) |             \
	      CTL_BIT(CTL_O_REGULARIZATION) | CTL_BIT(CTL_O_CHANNELS) |     \
	      CTL_BIT(CTL_O_TIME_ONLY) | CTL_BIT(CTL_O_AMPLITUDE) | CTL_BIT(CTL_O_PARAM) |             \
	      CTL_BIT(CTL_O_QUIET) | CTL_BIT(CTL_O_TITLE) | CTL_VIDEO_MASK)

void ctl_help_plot(void)
{
	printf("Usage: retimectl plot REF NEW [--curves IN.json ...] -o FILE.png|FILE.svg\n"
	       "Draws both signals with the matched impulses joined, the cost map with\n"
	       "the DTW path and the peaks, ΔE along the path and, with --curves, the\n"
	       "curves before and after retiming (same options as 'retime').\n"
	       "REF and NEW are signal CSVs or videos (see 'retimectl help signal').\n\n"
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

int ctl_cmd_plot(int argc, char **argv)
{
	struct ctl_opts o;
	struct ctl_run run = { 0 };
	int r = ctl_parse("plot", MASK, 2, argc, argv, &o);

	if (r == 0 && o.help) {
		ctl_help_plot();
		ctl_opts_clear(&o);
		return 0;
	}
	if (r == 0)
		r = check_args(&o);
	if (r == 0 && o.curves)
		r = ctl_run_load_curves(&o, &run);
	if (r == 0)
		r = ctl_run_correspond(&o, &run);
	if (r == 0 && o.curves)
		r = ctl_run_retime(&o, &run);
	if (r == 0)
		r = draw(&o, &run);
	ctl_run_clear(&run);
	ctl_opts_clear(&o);
	return r;
}
