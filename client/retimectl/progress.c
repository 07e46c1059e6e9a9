/* progress.c: the progress line retimectl draws on a terminal while a
 * video is analysed (here: retimectl signal, correspond on videos; or by
 * the daemon: import, from its event.progress): "\r" and the line again,
 * at most 4 times a second, cleared at the end. Nothing at all when
 * stderr is not a terminal (logs and pipes stay clean) or with --quiet. */
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#include "client/retimectl/cli.h"

static double mono_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

void ctl_progress_init(struct ctl_progress *p, const char *what, int quiet)
{
	*p = (struct ctl_progress){ .what = what,
				    .on = !quiet && isatty(STDERR_FILENO),
				    .t0 = mono_s() };
}

void ctl_progress_show(struct ctl_progress *p, unsigned long long done,
		       unsigned long long total, double rate)
{
	double now = mono_s();

	if (!p->on || done == 0 || now - p->last < 0.25)
		return;
	p->last = now;
	if (!(rate > 0) && now > p->t0)
		rate = (double)done / (now - p->t0);
	if (total)
		fprintf(stderr, "\r%s: %llu / %llu frames (%.0f %%), %.0f frames/s ",
			p->what, done, total, 100.0 * (double)done / (double)total,
			rate);
	else
		fprintf(stderr, "\r%s: %llu frames, %.0f frames/s ", p->what,
			done, rate);
	p->shown = 1;
}

void ctl_progress_end(struct ctl_progress *p)
{
	if (p->shown)
		fprintf(stderr, "\r\033[K");
	p->shown = 0;
}
