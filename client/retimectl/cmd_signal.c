/* cmd_signal.c: "retimectl signal VIDEO -o OUT.csv": a video's (or a
 * recorded take's) impulse signals as a signal CSV, offline, for a user
 * with two clips and no daemon (docs/formats.md, "Signals of a video").
 *
 * Layout of the output: '#' comment lines (the input, the setting, the
 * ROIs, what was skipped), then the header t, s, s_mag, s_vy, s_vx and the
 * same per ROI, then gap; one row per frame pair, numbers in %.17g (they
 * read back to the same doubles), like the daemon's take.export, so the
 * file goes to correspond, retime, plot or take.import as it is.
 * Written to a temporary file beside OUT and renamed: never half a file.
 * Costs: the extraction (video_take.c); writing is O(samples x columns). */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "capture/extract.h"
#include "client/retimectl/cli.h"

#define MASK (CTL_BIT(CTL_O_HELP) | CTL_BIT(CTL_O_REF) | CTL_BIT(CTL_O_OUT) | \
	      CTL_BIT(CTL_O_QUIET) | CTL_VIDEO_MASK)

void ctl_help_signal(void)
{
	printf("Usage: retimectl signal VIDEO [--roi NAME=X,Y,W,H]... [--size WxH]\n"
	       "                        [--preset NAME] [--frames A:B] -o OUT.csv\n"
	       "Extracts the impulse signals of a video (any file OpenCV reads, or a\n"
	       "recorded .rtv take) and writes them as a signal CSV (docs/formats.md):\n"
	       "t (seconds from the first frame, at each frame pair's middle), s (the\n"
	       "default signal: s_mag of the whole frame), s_mag, s_vy, s_vx (d/dt of\n"
	       "the mean flow magnitude and of its vertical (up) and horizontal\n"
	       "components, in ROI widths per second squared), the same for each ROI\n"
	       "with the suffix _NAME (default ROIs: left, right), and gap (1 where a\n"
	       "frame was missing). Default analysis: DIS %s at %u wide.\n"
	       "-o - writes to standard output.\n\nOptions:\n",
	       rt_flow_preset_name(RT_EXTRACT_DEFAULT_PRESET),
	       RT_EXTRACT_DEFAULT_WIDTH);
	ctl_print_options(MASK);
}

static void roi_line(FILE *f, const struct rt_extract_opts *eo)
{
	fputs("# rois: full=0,0,1,1", f);
	if (eo->n_rois == 0)
		fputs(" left=0,0,0.5,1 right=0.5,0,0.5,1", f);
	for (size_t i = 0; i < eo->n_rois; i++)
		fprintf(f, " %s=%g,%g,%g,%g", eo->rois[i].name, eo->rois[i].x,
			eo->rois[i].y, eo->rois[i].w, eo->rois[i].h);
	fputc('\n', f);
}

static void comments(FILE *f, const char *path,
		     const struct rt_extract_opts *eo,
		     const struct rt_extract_table *t)
{
	const struct rt_extract_info *in = &t->info;

	fprintf(f, "# retimectl signal %s: impulse signals (docs/formats.md)\n", path);
	fprintf(f, "# flow: DIS %s at %ux%u, from %ux%u %s at %.6g fps; %llu frames",
		rt_flow_preset_name(in->preset), in->width, in->height,
		in->src.width, in->src.height, rt_pixfmt_name(in->src.fmt),
		in->src.fps, (unsigned long long)in->frames);
	if (eo->last_frame != RT_EXTRACT_ALL_FRAMES)
		fprintf(f, " (--frames %llu:%llu)",
			(unsigned long long)eo->first_frame,
			(unsigned long long)eo->last_frame);
	else if (eo->first_frame > 0)
		fprintf(f, " (--frames %llu:)",
			(unsigned long long)eo->first_frame);
	fprintf(f, ", %llu undecodable and %llu damaged skipped, %llu samples across a drop\n",
		(unsigned long long)in->skipped, (unsigned long long)in->damaged,
		(unsigned long long)in->gaps);
	fputs("# t: seconds from the first frame, at the middle of each frame pair; "
	      "s_*: ROI widths per second squared; s = s_mag\n", f);
	roi_line(f, eo);
}

static int write_rows(FILE *f, const struct rt_extract_table *t)
{
	fputc('t', f);
	for (size_t c = 0; c < t->n_cols; c++)
		fprintf(f, ",%s", t->names[c]);
	fputs(",gap\n", f);
	for (size_t i = 0; i < t->n; i++) {
		const double *row = &t->v[i * t->n_cols];

		fprintf(f, "%.17g", t->t_s[i]);
		for (size_t c = 0; c < t->n_cols; c++)
			fprintf(f, ",%.17g", row[c]);
		if (fprintf(f, ",%d\n", t->gap[i]) < 0)
			return -EIO;
	}
	return 0;
}

/* Writes all of it through f; 0 or -errno. */
static int write_csv(FILE *f, const char *path,
		     const struct rt_extract_opts *eo,
		     const struct rt_extract_table *t)
{
	int r;

	comments(f, path, eo, t);
	r = write_rows(f, t);
	if (fflush(f) != 0 || ferror(f))
		r = errno ? -errno : -EIO;
	return r;
}

/* "OUT.tmp.PID.N", created exclusively beside the target. */
static FILE *open_temp(const char *out, char *tmp, size_t size)
{
	for (unsigned k = 0; k < 100; k++) {
		int fd;

		snprintf(tmp, size, "%s.tmp.%ld.%u", out, (long)getpid(), k);
		fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
		if (fd >= 0)
			return fdopen(fd, "w");
		if (errno != EEXIST)
			return NULL;
	}
	return NULL;
}

static int write_file(const char *out, const char *in,
		      const struct rt_extract_opts *eo,
		      const struct rt_extract_table *t)
{
	char tmp[4096 + 32];
	FILE *f;
	int r;

	if (!strcmp(out, "-"))
		return write_csv(stdout, in, eo, t);
	f = open_temp(out, tmp, sizeof(tmp));
	if (!f)
		return -errno;
	r = write_csv(f, in, eo, t);
	if (r == 0 && fsync(fileno(f)) < 0)
		r = -errno;
	if (fclose(f) != 0 && r == 0)
		r = -errno;
	if (r == 0 && rename(tmp, out) < 0)
		r = -errno;
	if (r < 0)
		unlink(tmp);
	return r;
}

static int run(const struct ctl_opts *o)
{
	struct rt_extract_opts eo;
	struct rt_extract_table t = { 0 };
	int r;

	if (ctl_video_extract_opts(o, &eo) < 0)
		return ctl_usage("signal", "bad video options");
	r = ctl_video_extract(o, o->ref, &t);
	if (r)
		return r;
	r = write_file(o->out, o->ref, &eo, &t);
	if (r < 0) {
		ctl_err("%s: cannot write: %s", o->out, rt_strerror(r));
		r = CTL_EXIT_INPUT;
	} else if (!o->quiet && strcmp(o->out, "-")) {
		printf("wrote %s: %zu samples of %zu signals from %llu frames\n",
		       o->out, t.n, t.n_cols, (unsigned long long)t.info.frames);
	}
	rt_extract_table_clear(&t);
	return r;
}

int ctl_cmd_signal(int argc, char **argv)
{
	struct ctl_opts o;
	int r = ctl_parse("signal", MASK, 1, argc, argv, &o);

	if (r == 0 && o.help)
		ctl_help_signal();
	else if (r == 0 && !o.ref)
		r = ctl_usage("signal", "expected a video file");
	else if (r == 0 && !strcmp(o.ref, "-"))
		r = ctl_usage("signal", "a video cannot come from standard input");
	else if (r == 0 && !o.out)
		r = ctl_usage("signal", "expected an output file (-o OUT.csv, or -o - for standard output)");
	else if (r == 0)
		r = run(&o);
	if (fflush(stdout) != 0 && r == 0) {
		ctl_err("writing the output failed");
		r = CTL_EXIT_INPUT;
	}
	ctl_opts_clear(&o);
	return r;
}
