/* video_take.c: takes given as videos. correspond, retime and plot accept
 * a video (or a recorded .rtv take) wherever they take a signal file: it
 * is told apart by its name or, failing that, by its first bytes, and its
 * impulse signals are extracted here (capture/extract.h: decode, optical
 * flow, derivatives) with the --roi/--size/--preset/--frames options;
 * --column picks the signal. Also the checks of those options for the
 * parser, so a bad value is a usage error before any work.
 *
 * This file and cmd_signal.c are retimectl's only users of capture/ and
 * vision/. Costs: one extraction per video take (about the flow's cost per
 * frame, docs/benchmarks-vision.md); the sniff reads 512 bytes. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "base/rt_err.h"
#include "base/rt_file.h"
#include "capture/extract.h"
#include "client/retimectl/cli.h"

#define SNIFF_BYTES 512

static int has_ext(const char *path, const char *const *exts)
{
	const char *dot = strrchr(path, '.'), *slash = strrchr(path, '/');

	if (!dot || (slash && dot < slash))
		return 0;
	for (size_t i = 0; exts[i]; i++)
		if (!strcasecmp(dot + 1, exts[i]))
			return 1;
	return 0;
}

/* Text (a CSV) or not: NUL bytes or many control bytes mean binary. */
static int looks_binary(const unsigned char *b, size_t n)
{
	size_t odd = 0;

	if (n >= 4 && !memcmp(b, "RTV1", 4))
		return 1;
	for (size_t i = 0; i < n; i++) {
		if (b[i] == 0)
			return 1;
		odd += b[i] < 0x20 && b[i] != '\n' && b[i] != '\r' &&
		       b[i] != '\t';
	}
	return odd * 20 > n;
}

int ctl_is_video(const char *path)
{
	static const char *const text[] = { "csv", "txt", "tsv", NULL };
	static const char *const video[] = {
		"mp4", "m4v", "mov", "mkv", "webm", "avi", "mpg", "mpeg",
		"ts", "mts", "mjpg", "mjpeg", "h264", "hevc", "y4m", "rtv",
		NULL,
	};
	unsigned char b[SNIFF_BYTES];
	FILE *f;
	size_t n;

	if (!strcmp(path, "-") || has_ext(path, text))
		return 0;
	if (has_ext(path, video))
		return 1;
	/* Not fopen: a FIFO would block the sniff before any reader refused it. */
	if (rt_file_fopen_read(path, &f) < 0)
		return 0;	/* the CSV reader says why it cannot open */
	n = fread(b, 1, sizeof(b), f);
	fclose(f);
	return looks_binary(b, n);
}

/* ---- option checks (for options.c) ---- */

int ctl_video_check_roi(const char *cmd, const char *text)
{
	struct rt_roi r;

	if (rt_extract_parse_roi(text, &r) < 0)
		return ctl_usage(cmd,
				 "--roi: '%s' is not valid: expected NAME=X,Y,W,H, a name of 1-15 characters [A-Za-z0-9_-] (not 'full' or 's') and a rectangle inside the frame in normalized coordinates (0-1, origin top-left, W and H > 0)",
				 text);
	return 0;
}

int ctl_video_check_preset(const char *cmd, const char *name)
{
	enum rt_flow_preset p;

	if (rt_flow_preset_parse(name, &p) < 0)
		return ctl_usage(cmd,
				 "--preset: '%s' is not a preset: expected ultrafast, fine, fast, medium or farneback",
				 name);
	return 0;
}

/* ---- extraction ---- */

int ctl_video_extract_opts(const struct ctl_opts *o,
			   struct rt_extract_opts *ret)
{
	const struct ctl_video_opts *v = &o->video;

	rt_extract_opts_default(ret);
	ret->width = v->width;
	ret->height = v->height;
	if (v->preset && rt_flow_preset_parse(v->preset, &ret->preset) < 0)
		return -EINVAL;
	for (size_t i = 0; i < v->n_rois; i++)
		if (rt_extract_parse_roi(v->rois[i], &ret->rois[i]) < 0)
			return -EINVAL;
	ret->n_rois = v->n_rois;
	if (v->frames_given) {
		ret->first_frame = v->first_frame;
		ret->last_frame = v->last_frame;
	}
	return 0;
}

static void report(const char *path, const struct ctl_opts *o, int r)
{
	const struct ctl_video_opts *v = &o->video;

	if (r == RT_EINPUT)
		ctl_err("%s: not a video OpenCV can read, nor a recorded take (.rtv); a signal CSV should be named .csv",
			path);
	else if (r == RT_ESHORT)
		ctl_err("%s: too few frames%s: expected at least 3 (2 samples)",
			path, v->frames_given ? " in --frames" : "");
	else if (r == -EINVAL)
		ctl_err("%s: cannot analyse it with these options (--size %ux%u larger than the video, or --frames past its end?)",
			path, v->width, v->height);
	else
		ctl_err("%s: %s", path, rt_strerror(r));
}

static int show_progress(void *ctx, uint64_t done, uint64_t total)
{
	ctl_progress_show(ctx, done, total, 0);
	return 0;
}

int ctl_video_extract(const struct ctl_opts *o, const char *path,
		      struct rt_extract_table *ret)
{
	struct rt_extract_opts eo;
	struct ctl_progress pr;
	int r = ctl_video_extract_opts(o, &eo);

	ctl_progress_init(&pr, path, o->quiet);
	eo.progress = show_progress;
	eo.progress_ctx = &pr;
	if (r == 0)
		r = rt_extract_file(path, &eo, ret);
	ctl_progress_end(&pr);
	if (r < 0) {
		report(path, o, r);
		return CTL_EXIT_INPUT;
	}
	if (!o->quiet && (ret->info.gaps || ret->info.skipped ||
			  ret->info.damaged))
		fprintf(stderr,
			"retimectl: note: %s: %llu undecodable and %llu damaged frame%s skipped, %llu sample%s computed across a dropped frame\n",
			path, (unsigned long long)ret->info.skipped,
			(unsigned long long)ret->info.damaged,
			ret->info.skipped + ret->info.damaged == 1 ? "" : "s",
			(unsigned long long)ret->info.gaps,
			ret->info.gaps == 1 ? "" : "s");
	return 0;
}

/* "'s', 's_mag', ..." for messages. */
static void list_columns(const struct rt_extract_table *t, char *buf,
			 size_t size)
{
	size_t len = 0;

	buf[0] = '\0';
	for (size_t i = 0; i < t->n_cols && len < size; i++)
		len += (size_t)snprintf(buf + len, size - len, "%s'%s'",
					i ? ", " : "", t->names[i]);
}

static int take_column(const struct ctl_opts *o, const char *path,
		       const struct rt_extract_table *t,
		       struct rt_csv_signal *ret)
{
	const char *name = o->column ? o->column : "s";
	int k = rt_extract_table_column(t, name);
	char cols[1024];

	if (k < 0) {
		list_columns(t, cols, sizeof(cols));
		ctl_err("%s: no signal '%s' (choose one with --column NAME); the video gives %s",
			path, name, cols);
		return CTL_EXIT_INPUT;
	}
	ret->t_s = malloc(t->n * sizeof(double));
	ret->v = malloc(t->n * sizeof(double));
	if (!ret->t_s || !ret->v) {
		rt_csv_signal_clear(ret);
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	for (size_t i = 0; i < t->n; i++) {
		ret->t_s[i] = t->t_s[i];
		ret->v[i] = t->v[i * t->n_cols + (size_t)k];
	}
	ret->n = t->n;
	ret->from_frame = 0;
	return 0;
}

static int read_csv(const struct ctl_opts *o, const char *path,
		    struct rt_csv_signal *ret)
{
	struct rt_csv_opts co = { .column = o->column,
				  .frame_rate_hz = o->rate_hz };
	struct rt_fmt_err e = { 0 };
	int r = rt_signal_csv_read(path, &co, ret, &e);

	if (r < 0) {
		ctl_err("%s", e.msg[0] ? e.msg : rt_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

int ctl_take_read(const struct ctl_opts *o, const char *path,
		  struct rt_csv_signal *ret)
{
	struct rt_extract_table t = { 0 };
	int r;

	if (!ctl_is_video(path))
		return read_csv(o, path, ret);
	r = ctl_video_extract(o, path, &t);
	if (r == 0)
		r = take_column(o, path, &t, ret);
	rt_extract_table_clear(&t);
	return r;
}
