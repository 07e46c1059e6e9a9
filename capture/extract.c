/* extract.c: frames to impulse signals (extract.h): decode (vision/decode)
 * -> flow means per ROI (vision/flow) -> derivatives on timestamps
 * (core/stream) -> samples, and the whole-take driver that collects them
 * into a table.
 *
 * Layout: an extractor owns one decoder, one flow and one stream, all
 * sized at creation; pushing a frame allocates nothing. Stream channels
 * are, per ROI, (m, vy, vx), so channel 3i + c is column 1 + 3i + c and
 * column 0 (`s`) repeats channel 0. Samples lag frames by three: one for
 * the glitch test (vision/glitch.h: a decoded frame waits for the next
 * one, which tells a damaged picture from motion; a glitch is dropped,
 * counted in info.damaged, and the pair across it flagged as a gap), one
 * for the flow pair, one for the central difference; the pair each
 * pending sample came from is kept in a ring of 4.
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

#include "base/rt_err.h"
#include "base/rt_file.h"
#include "capture/capture.h"
#include "capture/extract.h"
#include "capture/rtv.h"
#include "core/stream.h"
#include "vision/decode.h"
#include "vision/glitch.h"
#include "vision/video.h"

#define PAIR_RING 4

struct rt_extractor {
	struct rt_extract_info info;
	rt_decoder	*dec;
	rt_flow		*flow;
	struct rt_stream stream;
	size_t		n_roi;
	size_t		n_cols;
	char		names[RT_EXTRACT_MAX_COLS][RT_EXTRACT_NAME_MAX];
	int		have_first;
	int64_t		t0_us;		/* first frame's timestamp */
	int64_t		last_in_us;	/* the last frame given, for order */
	int64_t		prev_us;	/* the flow's previous image's */
	struct rt_gray	last;		/* the flow's previous image */
	struct rt_gray	held;		/* decoded, waiting for the next */
	int		have_last;
	int		have_held;
	int64_t		held_us;
	uint64_t	held_frame;
	uint32_t	seq0;		/* first frame's sequence number */
	uint64_t	prev_frame;	/* previous frame's number */
	uint64_t	pair_frame[PAIR_RING];
	uint8_t		pair_gap[PAIR_RING];	/* interval > 1.5 periods */
	uint64_t	n_pairs;	/* pushed into the stream */
	uint64_t	n_out;		/* samples handed out */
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

/* The analysis size for a source, per extract.h. */
static int analysis_size(const struct rt_extract_opts *o,
			 const struct rt_extract_source *src, uint32_t *ret_w,
			 uint32_t *ret_h)
{
	uint32_t w = o->width ? o->width : RT_EXTRACT_DEFAULT_WIDTH;
	uint32_t h = o->height;

	if (!o->width && w > src->width)
		w = src->width;
	if (!h)
		h = (uint32_t)llround((double)src->height * w / src->width);
	if (w == 0 || h == 0 || w > src->width || h > src->height)
		return -EINVAL;
	*ret_w = w;
	*ret_h = h;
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
	struct rt_roi rois[RT_FLOW_MAX_ROIS];
	uint32_t w, h;
	int r = analysis_size(o, src, &w, &h);

	if (r < 0)
		return r;
	x->n_roi = gather_rois(o, rois);
	if (!names_unique(rois, x->n_roi))
		return -EINVAL;
	name_columns(x, rois);
	x->info = (struct rt_extract_info){ .src = *src, .width = w,
					    .height = h, .preset = o->preset };
	/* enum rt_decode_fmt has enum rt_pixfmt's values (decode.h). */
	r = rt_decoder_new((enum rt_decode_fmt)src->fmt, src->width,
			   src->height, w, h, &x->dec);
	x->last = (struct rt_gray){ malloc((size_t)w * h), w, h };
	x->held = (struct rt_gray){ malloc((size_t)w * h), w, h };
	if (r == 0 && (!x->last.data || !x->held.data))
		r = -ENOMEM;
	if (r == 0)
		r = rt_flow_new(o->preset, w, h, rois, x->n_roi, &x->flow);
	if (r == 0)	/* gaps come from the pairs, see to_sample() */
		r = rt_stream_init(&x->stream, 3 * x->n_roi, 0);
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
	rt_decoder_free(x->dec);
	rt_flow_free(x->flow);
	free(x->last.data);
	free(x->held.data);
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
	*ret = x->info;
}

/* 1 when pair i exists and spans more than 1.5 nominal periods. */
static int pair_gap(const struct rt_extractor *x, uint64_t i)
{
	return i < x->n_pairs && x->pair_gap[i % PAIR_RING];
}

/* A derivative sample of the stream to an extract sample. Sample j is
 * computed from pairs j - 1, j and j + 1 (all still in the ring), so a
 * drop in any of them flags it. The stream's own flag is not used: it
 * sees the pairs' midpoints, whose spacing a single drop only stretches
 * to 1.5 periods, the threshold itself. */
static void to_sample(struct rt_extractor *x,
		      const struct rt_stream_sample *s,
		      struct rt_extract_sample *ret)
{
	uint64_t j = x->n_out;

	ret->t_s = s->t_s;
	ret->frame = x->pair_frame[j % PAIR_RING];
	ret->gap = pair_gap(x, j) || (j > 0 && pair_gap(x, j - 1)) ||
		   pair_gap(x, j + 1);
	ret->v[0] = s->d[0];
	memcpy(&ret->v[1], s->d, 3 * x->n_roi * sizeof(double));
	x->info.gaps += (uint64_t)(ret->gap != 0);
	x->n_out++;
}

/* Flow means of one pair into the stream. */
static int push_pair(struct rt_extractor *x, const struct rt_flow_means *m,
		     int64_t ts_us, uint64_t frame,
		     struct rt_extract_sample *ret)
{
	double v[RT_STREAM_MAX_CHANNELS];
	double t_s = ((double)(x->prev_us - x->t0_us) +
		      0.5 * (double)(ts_us - x->prev_us)) * 1e-6;
	struct rt_stream_sample s;
	int r;

	for (size_t i = 0; i < x->n_roi; i++) {
		v[3 * i] = m[i].m;
		v[3 * i + 1] = m[i].vy;
		v[3 * i + 2] = m[i].vx;
	}
	x->pair_frame[x->n_pairs % PAIR_RING] = x->prev_frame;
	x->pair_gap[x->n_pairs % PAIR_RING] = (uint8_t)(
		x->info.src.fps > 0 &&
		(double)(ts_us - x->prev_us) * 1e-6 > 1.5 / x->info.src.fps);
	r = rt_stream_push(&x->stream, t_s, v, &s);
	if (r < 0)
		return r == -EINVAL ? RT_ENONFINITE : r;
	x->n_pairs++;
	x->prev_frame = frame;
	if (r == 1)
		to_sample(x, &s, ret);
	return r;
}

static int check_frame(const struct rt_extractor *x, const struct rt_frame *f)
{
	if (f->width != x->info.src.width || f->height != x->info.src.height ||
	    f->fmt != x->info.src.fmt || (f->flags & RT_FRAME_ERROR) ||
	    !f->data)
		return RT_EINPUT;
	if (x->have_first && f->ts_us <= x->last_in_us)
		return -EINVAL;
	return 0;
}

/* The held image into the flow, and the pair it ends into the stream;
 * it becomes the flow's previous image. 1 with a sample, 0, or < 0. */
static int feed_held(struct rt_extractor *x, struct rt_extract_sample *ret)
{
	struct rt_flow_means m[RT_FLOW_MAX_ROIS];
	struct rt_gray g;
	int r = rt_flow_push(x->flow, &x->held, x->held_us, m);

	x->have_held = 0;
	if (r == 1)
		r = push_pair(x, m, x->held_us, x->held_frame, ret);
	else if (r == 0)
		x->prev_frame = x->held_frame;
	if (r < 0)
		return r;
	x->info.frames++;
	x->prev_us = x->held_us;
	g = x->last;		/* swap: no copy */
	x->last = x->held;
	x->held = g;
	x->have_last = 1;
	return r;
}

/* The held image, now that next (NULL: none, the frames are over) came:
 * dropped when it is a glitch between the flow's previous image and
 * next, else fed. 1 with a sample, 0, or < 0. */
static int settle_held(struct rt_extractor *x, const struct rt_gray *next,
		       struct rt_extract_sample *ret)
{
	if (!x->have_held)
		return 0;
	if (next && x->have_last &&
	    rt_glitch_frame(&x->last, &x->held, next)) {
		x->have_held = 0;
		x->info.damaged++;
		return 0;
	}
	return feed_held(x, ret);
}

int rt_extractor_push(rt_extractor *x, const struct rt_frame *f,
		      struct rt_extract_sample *ret)
{
	const struct rt_gray *img;
	int r;

	if (!x || !f || !ret)
		return -EINVAL;
	r = check_frame(x, f);
	if (r == 0)
		r = rt_decoder_run(x->dec, f->data, f->size, f->stride, &img);
	if (r == RT_EINPUT)
		x->info.skipped++;
	if (r < 0)
		return r;
	if (!x->have_first) {
		x->have_first = 1;
		x->t0_us = f->ts_us;
		x->seq0 = f->sequence;
	}
	x->last_in_us = f->ts_us;
	r = settle_held(x, img, ret);
	if (r < 0)
		return r;
	memcpy(x->held.data, img->data, (size_t)img->width * img->height);
	x->held_us = f->ts_us;
	x->held_frame = (uint64_t)(uint32_t)(f->sequence - x->seq0);
	x->have_held = 1;
	return r;
}

int rt_extractor_flush(rt_extractor *x, struct rt_extract_sample *ret)
{
	struct rt_stream_sample s;

	if (!x || !ret)
		return 0;
	/* The held frame first (no next frame to test it against). */
	if (x->have_held && settle_held(x, NULL, ret) == 1)
		return 1;
	if (rt_stream_flush(&x->stream, &s) != 1)
		return 0;
	to_sample(x, &s, ret);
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
