/* extract.c: frames to impulse signals (extract.h): the one analyser
 * (analysis/analyser.h: decode, glitch hold, flow, per-ROI means, dates
 * and gaps) and its derivative stage (analysis/deriv.h) driven frame by
 * frame, and the whole-take driver that collects the samples into a
 * table. The live analysis thread (live.c) drives the same analyser, so a
 * replay and its file give the same samples.
 *
 * Layout: an extractor owns one analyser and one derivative stage, both
 * sized at creation; pushing a frame allocates nothing. Samples lag
 * frames by three: one for the glitch test, one for the flow pair, one
 * for the central difference.
 * Files are read through the capture file backend (capture.h, kind FILE:
 * recorded takes and any video OpenCV reads), the frames a camera or a
 * replay gives taking the same path as offline ones.
 * Costs: those of decode and flow per frame (docs/benchmarks-vision.md);
 * the table grows by doubling, offline only. Logs nothing itself (the
 * capture backend warns about frames it skips). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analyser.h"
#include "analysis/deriv.h"
#include "base/rt_err.h"
#include "base/rt_file.h"
#include "capture/capture.h"
#include "capture/extract.h"
#include "capture/rtv.h"
#include "vision/video.h"


struct rt_extractor {
	struct rt_extract_info info;
	rt_analyser	*an;
	struct rt_deriv	deriv;
	size_t		n_roi;
	size_t		n_cols;
	char		names[RT_EXTRACT_MAX_COLS][RT_EXTRACT_NAME_MAX];
	int		have_first;
	int64_t		t0_us;		/* first frame's timestamp */
	uint32_t	seq0;		/* first frame's sequence number */
};

void rt_extract_opts_default(struct rt_extract_opts *o)
{
	memset(o, 0, sizeof(*o));
	o->preset = RT_EXTRACT_DEFAULT_PRESET;
	o->last_frame = RT_EXTRACT_ALL_FRAMES;
}

/* ---- options ---- */

static int parse_rect(const char *s, struct rt_roi *r)
{
	double v[4];
	char *end;

	for (int i = 0; i < 4; i++) {
		v[i] = strtod(s, &end);
		if (end == s || (i < 3 && *end != ',') || (i == 3 && *end))
			return -EINVAL;
		s = end + 1;
	}
	r->x = v[0];
	r->y = v[1];
	r->w = v[2];
	r->h = v[3];
	return 0;
}

int rt_extract_parse_roi(const char *text, struct rt_roi *ret)
{
	const char *eq = text ? strchr(text, '=') : NULL;
	struct rt_roi r = { 0 };
	size_t len;

	if (!eq)
		return -EINVAL;
	len = (size_t)(eq - text);
	if (len == 0 || len >= sizeof(r.name))
		return -EINVAL;
	memcpy(r.name, text, len);
	if (!strcmp(r.name, "full") || !strcmp(r.name, "s") ||
	    parse_rect(eq + 1, &r) < 0 || rt_roi_check(&r) < 0)
		return -EINVAL;
	*ret = r;
	return 0;
}

/* ROI 0 is the whole frame; then the caller's, or the two halves. */
static size_t gather_rois(const struct rt_extract_opts *o,
			  struct rt_roi *rois)
{
	struct rt_roi def[3];
	size_t n;

	rt_flow_default_rois(def);
	rois[0] = def[0];
	if (o->n_rois == 0) {
		rois[1] = def[1];
		rois[2] = def[2];
		return 3;
	}
	n = o->n_rois < RT_FLOW_MAX_ROIS - 1 ? o->n_rois : RT_FLOW_MAX_ROIS - 1;
	memcpy(&rois[1], o->rois, n * sizeof(*rois));
	return n + 1;
}

static void name_columns(struct rt_extractor *x, const struct rt_roi *rois)
{
	static const char *const what[3] = { "s_mag", "s_vy", "s_vx" };

	snprintf(x->names[0], RT_EXTRACT_NAME_MAX, "s");
	for (size_t i = 0; i < x->n_roi; i++)
		for (size_t c = 0; c < 3; c++)
			snprintf(x->names[1 + 3 * i + c], RT_EXTRACT_NAME_MAX,
				 "%s%s%.15s", what[c], i ? "_" : "",
				 i ? rois[i].name : "");
	x->n_cols = 1 + 3 * x->n_roi;
}

/* Two ROIs of one name would give two columns of one name. */
static int names_unique(const struct rt_roi *rois, size_t n)
{
	for (size_t i = 1; i < n; i++)
		for (size_t j = 1; j < i; j++)
			if (!strcmp(rois[i].name, rois[j].name))
				return 0;
	return 1;
}

/* ---- the extractor ---- */

static int check_opts(const struct rt_extract_opts *o,
		      const struct rt_extract_source *src)
{
	if (!o || !src || src->width == 0 || src->height == 0 ||
	    (src->fmt != RT_PIX_MJPEG && src->fmt != RT_PIX_YUYV &&
	     src->fmt != RT_PIX_GRAY) ||
	    !isfinite(src->fps) || src->fps < 0 ||
	    o->n_rois > RT_FLOW_MAX_ROIS - 1 || o->first_frame > o->last_frame ||
	    !rt_flow_preset_name(o->preset))
		return -EINVAL;
	for (size_t i = 0; i < o->n_rois; i++)
		if (rt_roi_check(&o->rois[i]) < 0 ||
		    !strcmp(o->rois[i].name, "full"))
			return -EINVAL;
	return 0;
}

static int build(struct rt_extractor *x, const struct rt_extract_opts *o,
		 const struct rt_extract_source *src)
{
	struct rt_analyser_config ac = {
		/* enum rt_decode_fmt has enum rt_pixfmt's values (decode.h). */
		.fmt = (enum rt_decode_fmt)src->fmt, .width = src->width,
		.height = src->height, .fps = src->fps,
		.analysis_width = o->width, .analysis_height = o->height,
		.preset = o->preset,
	};
	int r;

	x->n_roi = gather_rois(o, ac.rois);
	ac.n_rois = x->n_roi;
	if (!names_unique(ac.rois, x->n_roi))
		return -EINVAL;
	name_columns(x, ac.rois);
	x->info = (struct rt_extract_info){ .src = *src, .preset = o->preset };
	r = rt_analyser_size(&ac, &x->info.width, &x->info.height);
	if (r == 0)
		r = rt_analyser_new(&ac, &x->an);
	if (r == 0)
		r = rt_deriv_init(&x->deriv, x->n_roi);
	return r;
}

int rt_extractor_new(const struct rt_extract_opts *o,
		     const struct rt_extract_source *src, rt_extractor **ret)
{
	struct rt_extractor *x;
	int r = check_opts(o, src);

	if (r < 0)
		return r;
	x = calloc(1, sizeof(*x));
	if (!x)
		return -ENOMEM;
	r = build(x, o, src);
	if (r < 0) {
		rt_extractor_free(x);
		return r;
	}
	*ret = x;
	return 0;
}

void rt_extractor_free(rt_extractor *x)
{
	if (!x)
		return;
	rt_analyser_free(x->an);
	free(x);
}

size_t rt_extractor_columns(const rt_extractor *x,
			    const char (**ret_names)[RT_EXTRACT_NAME_MAX])
{
	*ret_names = (const char (*)[RT_EXTRACT_NAME_MAX])x->names;
	return x->n_cols;
}

void rt_extractor_get_info(const rt_extractor *x, struct rt_extract_info *ret)
{
	struct rt_analyser_stats st;

	rt_analyser_get_stats(x->an, &st);
	*ret = x->info;
	ret->frames = st.fed;
	ret->damaged = st.damaged;
	ret->gaps = x->deriv.gaps;
}

static int check_frame(const struct rt_extractor *x, const struct rt_frame *f)
{
	if (f->width != x->info.src.width || f->height != x->info.src.height ||
	    f->fmt != x->info.src.fmt || (f->flags & RT_FRAME_ERROR) ||
	    !f->data)
		return RT_EINPUT;
	return 0;
}

static void copy_sample(const struct rt_deriv_sample *d,
			struct rt_extract_sample *ret)
{
	ret->t_s = d->t_s;
	ret->frame = d->frame;
	ret->gap = d->gap;
	memcpy(ret->v, d->v, sizeof(ret->v));
}

/* A pair into the derivative stage, dated from the first frame and
 * numbered by the source's sequence numbers from the first frame's. */
static int to_deriv(struct rt_extractor *x, const struct rt_analysis_pair *p,
		    struct rt_extract_sample *ret)
{
	struct rt_deriv_sample d;
	int r = rt_deriv_push(&x->deriv, p, x->t0_us,
			      (uint64_t)(uint32_t)(p->first_sequence - x->seq0),
			      &d);

	if (r == 1)
		copy_sample(&d, ret);
	return r;
}

int rt_extractor_push(rt_extractor *x, const struct rt_frame *f,
		      struct rt_extract_sample *ret)
{
	struct rt_analysis_pair p;
	struct rt_analysis_frame af;
	int r;

	if (!x || !f || !ret)
		return -EINVAL;
	r = check_frame(x, f);
	if (r < 0) {
		x->info.skipped++;
		return r;
	}
	af = (struct rt_analysis_frame){ .data = f->data, .size = f->size,
					 .stride = f->stride,
					 .ts_us = f->ts_us,
					 .sequence = f->sequence };
	r = rt_analyser_push(x->an, &af, &p);
	if (r == RT_EINPUT)
		x->info.skipped++;
	if (r < 0)
		return r;
	if (!x->have_first) {
		x->have_first = 1;
		x->t0_us = f->ts_us;
		x->seq0 = f->sequence;
	}
	return r == 1 ? to_deriv(x, &p, ret) : 0;
}

int rt_extractor_flush(rt_extractor *x, struct rt_extract_sample *ret)
{
	struct rt_analysis_pair p;
	struct rt_deriv_sample d;

	if (!x || !ret)
		return 0;
	/* The held frame first (no next frame to test it against). */
	if (rt_analyser_settle(x->an, &p) == 1 && to_deriv(x, &p, ret) == 1)
		return 1;
	if (rt_deriv_flush(&x->deriv, &d) != 1)
		return 0;
	copy_sample(&d, ret);
	return 1;
}

/* ---- tables ---- */

static int table_reserve(struct rt_extract_table *t, size_t *cap)
{
	size_t c = *cap ? 2 * *cap : 256;
	double *ts, *v;
	uint64_t *fr;
	uint8_t *gap;

	if (t->n < *cap)
		return 0;
	ts = realloc(t->t_s, c * sizeof(*ts));
	if (ts)
		t->t_s = ts;
	fr = realloc(t->frame, c * sizeof(*fr));
	if (fr)
		t->frame = fr;
	gap = realloc(t->gap, c);
	if (gap)
		t->gap = gap;
	v = realloc(t->v, c * t->n_cols * sizeof(*v));
	if (v)
		t->v = v;
	if (!ts || !fr || !gap || !v)
		return -ENOMEM;
	*cap = c;
	return 0;
}

static int table_add(struct rt_extract_table *t, size_t *cap,
		     const struct rt_extract_sample *s)
{
	int r = table_reserve(t, cap);

	if (r < 0)
		return r;
	t->t_s[t->n] = s->t_s;
	t->frame[t->n] = s->frame;
	t->gap[t->n] = (uint8_t)(s->gap != 0);
	memcpy(&t->v[t->n * t->n_cols], s->v, t->n_cols * sizeof(double));
	t->n++;
	return 0;
}

/* Frames of the source inside the range, through the extractor. A
 * source's RT_EINPUT is a frame it skipped (counted); next() must move on
 * with each (rt_extract_next_fn), and a run of RT_EXTRACT_MAX_BAD of them
 * without a frame ends the take as unreadable rather than trusting it. */
static int run_frames(rt_extract_next_fn next, void *ctx,
		      const struct rt_extract_opts *o, uint64_t total,
		      rt_extractor *x, struct rt_extract_table *t, size_t *cap)
{
	struct rt_extract_sample s;
	struct rt_frame f;
	uint64_t bad_run = 0;
	int r;

	for (uint64_t i = 0; i <= o->last_frame; i++) {
		if (o->progress && (r = o->progress(o->progress_ctx, i, total)) < 0)
			return r;
		r = next(ctx, &f);
		if (r == -EPIPE)
			break;
		if (r == RT_EINPUT) {
			x->info.skipped++;
			if (++bad_run >= RT_EXTRACT_MAX_BAD)
				return RT_EINPUT;
			continue;
		}
		bad_run = 0;
		if (r == 0 && i < o->first_frame)
			continue;
		if (r < 0)
			return r;
		r = rt_extractor_push(x, &f, &s);
		if (r == RT_EINPUT)
			continue;
		if (r < 0)
			return r;
		if (r == 1 && (r = table_add(t, cap, &s)) < 0)
			return r;
	}
	while (rt_extractor_flush(x, &s) == 1)
		if ((r = table_add(t, cap, &s)) < 0)
			return r;
	return 0;
}

int rt_extract_frames(rt_extract_next_fn next, void *ctx,
		      const struct rt_extract_source *src,
		      const struct rt_extract_opts *o,
		      struct rt_extract_table *ret)
{
	struct rt_extract_table t = { 0 };
	const char (*names)[RT_EXTRACT_NAME_MAX];
	rt_extractor *x = NULL;
	size_t cap = 0;
	int r;

	if (!next || !ret)
		return -EINVAL;
	r = rt_extractor_new(o, src, &x);
	if (r < 0)
		return r;
	t.n_cols = rt_extractor_columns(x, &names);
	memcpy(t.names, names, sizeof(t.names));
	r = run_frames(next, ctx, o, src->n_frames, x, &t, &cap);
	rt_extractor_get_info(x, &t.info);
	rt_extractor_free(x);
	if (r == 0 && t.n < 2)
		r = RT_ESHORT;
	if (r < 0) {
		rt_extract_table_clear(&t);
		return r;
	}
	*ret = t;
	return 0;
}

/* ---- files, through the capture file backend ---- */

struct file_src {
	rt_capture		*cap;
	const struct rt_frame	*held;	/* borrowed until the next call */
};

static int capture_next(void *ctx, struct rt_frame *ret)
{
	struct file_src *fs = ctx;
	const struct rt_frame *f;
	int r;

	if (fs->held) {
		rt_capture_release(fs->cap, fs->held);
		fs->held = NULL;
	}
	r = rt_capture_grab(fs->cap, &f);
	if (r < 0)
		return r == -EAGAIN ? RT_EINPUT : r;
	fs->held = f;
	*ret = *f;
	return 0;
}

/* The file backend logs why it cannot open a file, but our callers
 * report errors themselves (once): so the file is tried here first, with
 * the readers that return codes only. 0, -errno, RT_EINPUT. */
static int probe(const char *path)
{
	char magic[4] = { 0 };
	FILE *f;
	size_t n;
	int r = rt_file_fopen_read(path, &f);

	if (r < 0)
		return r;
	n = fread(magic, 1, sizeof(magic), f);
	fclose(f);
	if (n == sizeof(magic) && !memcmp(magic, "RTV1", 4)) {
		rt_rtv_reader *rtv = NULL;

		r = rt_rtv_open(path, &rtv);
		rt_rtv_close(rtv);
	} else {
		rt_video *v = NULL;

		r = rt_video_open(path, &v);
		rt_video_free(v);
	}
	return r;
}

static int open_file(const char *path, rt_capture **ret,
		     struct rt_extract_source *src)
{
	struct rt_capture_config cfg;
	struct rt_capture_info info;
	int r = probe(path);

	if (r < 0)
		return r;
	rt_capture_config_default(&cfg);
	cfg.kind = RT_CAPTURE_FILE;
	cfg.device = path;
	cfg.realtime = 0;	/* as fast as we read */
	r = rt_capture_open(&cfg, ret);
	if (r < 0)
		return r;
	r = rt_capture_start(*ret);
	if (r < 0) {
		rt_capture_free(*ret);
		return r;
	}
	rt_capture_get_info(*ret, &info);
	*src = (struct rt_extract_source){ .fmt = info.fmt,
					   .width = info.width,
					   .height = info.height,
					   .fps = info.fps,
					   .n_frames = info.total_frames };
	return 0;
}

int rt_extract_file(const char *path, const struct rt_extract_opts *o,
		    struct rt_extract_table *ret)
{
	struct rt_extract_source src;
	struct rt_capture_info info;
	struct file_src fs = { 0 };
	int r;

	if (!path || !ret)
		return -EINVAL;
	r = open_file(path, &fs.cap, &src);
	if (r < 0)
		return r;
	r = rt_extract_frames(capture_next, &fs, &src, o, ret);
	if (fs.held)
		rt_capture_release(fs.cap, fs.held);
	/* Frames the backend skipped (flagged, truncated) count as ours. */
	rt_capture_get_info(fs.cap, &info);
	if (r == 0)
		ret->info.skipped += info.errors;
	rt_capture_stop(fs.cap);
	rt_capture_free(fs.cap);
	return r;
}

int rt_extract_table_column(const struct rt_extract_table *t,
			    const char *name)
{
	for (size_t i = 0; name && i < t->n_cols; i++)
		if (!strcmp(t->names[i], name))
			return (int)i;
	return -ENOENT;
}

void rt_extract_table_clear(struct rt_extract_table *t)
{
	free(t->t_s);
	free(t->frame);
	free(t->gap);
	free(t->v);
	memset(t, 0, sizeof(*t));
}
