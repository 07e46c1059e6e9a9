/* rtv_convert.c: build/tests/rtv-convert: any video OpenCV reads
 * (vision/video.h, e.g. the shared 1280x720 HEVC clips) to a recorded take
 * (.rtv, capture/rtv.h) of MJPEG (TurboJPEG, 4:2:2 like a webcam) or YUYV
 * frames at a chosen size and frame rate, so real clips can be replayed
 * through the virtual V4L2 device as if a camera filmed them.
 *
 *   rtv-convert IN.mp4 -o OUT.rtv [--size WxH] [--fps F]
 *               [--format mjpeg|yuyv] [--quality Q] [--start S] [--seconds S]
 *
 * Output frame k is stamped k / fps (sequence k) and shows the source frame
 * nearest in time to k / fps after --start (source times from the
 * container, vision/video.h). At the source's own rate (the default) that
 * is every frame once. At another rate frames repeat or drop: upsampling
 * 30 -> 60 fps repeats each frame, so every other flow pair sees no motion
 * (the tool warns); it converts what a camera would never produce.
 * Colour: the source's RGB through the JFIF matrix (gen_out.h).
 * Costs: the source's decode (HEVC 720p: several ms a frame), one resize
 * (gen_resize.h) and one encode per output frame; memory: two RGB source
 * frames, one output frame. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "capture/rtv.h"
#include "gen/gen_cli.h"
#include "gen/gen_out.h"
#include "gen/gen_resize.h"
#include "vision/video.h"

struct opts {
	const char	*in;
	const char	*out;
	int		w, h;		/* 0: the source's */
	double		fps;		/* 0: the source's */
	enum rt_pixfmt	fmt;
	int		quality;
	double		start_s;
	double		seconds;	/* 0: to the end */
};

/* The source, one frame ahead so the nearest frame can be chosen. */
struct src {
	rt_video	*v;
	int		w, h;
	uint8_t		*cur, *next;	/* RGB */
	int64_t		cur_us, next_us;
	int		have_next;
};

static void usage(FILE *f)
{
	fputs("usage: rtv-convert IN -o OUT.rtv [options]\n"
	      "  --size WxH          output size, W even     [the source's]\n"
	      "  --fps F             output rate, 59.94 ...   [the source's]\n"
	      "  --format mjpeg|yuyv                          [mjpeg]\n"
	      "  --quality Q         JPEG quality             [85]\n"
	      "  --start S           skip the first S seconds [0]\n"
	      "  --seconds S         at most S seconds        [to the end]\n",
	      f);
}

static int parse_opt(void *vo, int c, const char *arg)
{
	struct opts *o = vo;
	double v;
	char tail;
	int r;

	switch (c) {
	case 'S':
		if (sscanf(arg, "%dx%d%c", &o->w, &o->h, &tail) != 2 ||
		    o->w < 16 || o->h < 16 || o->w > 8192 || o->h > 8192 ||
		    o->w % 2)
			return -EINVAL;
		return 0;
	case 'f':
		return gen_parse_num(arg, 1, 1000, &o->fps);
	case 'F':
		if (strcmp(arg, "mjpeg") && strcmp(arg, "yuyv"))
			return -EINVAL;
		o->fmt = strcmp(arg, "mjpeg") ? RT_PIX_YUYV : RT_PIX_MJPEG;
		return 0;
	case 'q':
		r = gen_parse_num(arg, 1, 100, &v);
		o->quality = (int)v;
		return r;
	case 's':
		return gen_parse_num(arg, 0, 1e6, &o->start_s);
	case 't':
		return gen_parse_num(arg, 0.001, 1e6, &o->seconds);
	case 'o':
		o->out = arg;
		return 0;
	}
	return -EINVAL;
}

static int parse_args(int argc, char **argv, struct opts *o)
{
	static const struct option lo[] = {
		{ "size", 1, NULL, 'S' }, { "fps", 1, NULL, 'f' },
		{ "format", 1, NULL, 'F' }, { "quality", 1, NULL, 'q' },
		{ "start", 1, NULL, 's' }, { "seconds", 1, NULL, 't' },
		{ "help", 0, NULL, 'h' }, { NULL, 0, NULL, 0 },
	};
	int ind = gen_getopt(argc, argv, lo, "rtv-convert", parse_opt, usage, o);

	if (ind < 0)
		return ind;
	if (ind + 1 != argc || !o->out) {
		usage(stderr);
		return -EINVAL;
	}
	o->in = argv[ind];
	return 0;
}

/* ---- source ---- */

static int src_read(struct src *s, uint8_t *into, int64_t *ts)
{
	const uint8_t *rgb;
	int r = rt_video_next_rgb(s->v, &rgb, ts);

	if (r == 0)
		memcpy(into, rgb, (size_t)s->w * s->h * 3);
	return r;
}

static int src_open(struct src *s, const char *path)
{
	int r = rt_video_open(path, &s->v);

	if (r < 0)
		return r;
	s->w = (int)rt_video_width(s->v);
	s->h = (int)rt_video_height(s->v);
	s->cur = malloc((size_t)s->w * s->h * 3);
	s->next = malloc((size_t)s->w * s->h * 3);
	if (!s->cur || !s->next)
		return -ENOMEM;
	if ((r = src_read(s, s->cur, &s->cur_us)) < 0)
		return r == -EPIPE ? RT_EINPUT : r;	/* no frame at all */
	r = src_read(s, s->next, &s->next_us);
	s->have_next = r == 0;
	return r == -EPIPE ? 0 : r;
}

static void src_close(struct src *s)
{
	rt_video_free(s->v);
	free(s->cur);
	free(s->next);
}

/* Advances until the current frame is the one nearest to t_us. 0, or
 * -EPIPE when t_us lies beyond the last frame by more than half a gap. */
static int src_seek(struct src *s, int64_t t_us, int64_t half_period_us)
{
	while (s->have_next && s->next_us - t_us <= t_us - s->cur_us) {
		uint8_t *tmp = s->cur;
		int r;

		s->cur = s->next;
		s->next = tmp;
		s->cur_us = s->next_us;
		r = src_read(s, s->next, &s->next_us);
		if (r < 0 && r != -EPIPE)
			return r;
		s->have_next = r == 0;
	}
	return !s->have_next && t_us - s->cur_us > half_period_us ? -EPIPE : 0;
}

/* ---- conversion ---- */

struct job {
	struct src	src;
	struct gen_resizer rs;
	struct gen_enc	enc;
	uint8_t		*out_rgb;
	uint32_t	num, den;
	rt_rtv_writer	*w;
};

static int write_one(struct job *j, const struct opts *o, uint64_t k)
{
	struct rt_frame fr = { 0 };
	int r;

	gen_resize(&j->rs, j->src.cur, j->out_rgb);
	if ((r = gen_enc_rgb(&j->enc, j->out_rgb, &fr.data, &fr.size)) < 0)
		return r;
	fr.width = (uint32_t)o->w;
	fr.height = (uint32_t)o->h;
	fr.stride = o->fmt == RT_PIX_YUYV ? 2 * fr.width : 0;
	fr.fmt = o->fmt;
	fr.ts_us = gen_frame_ts_us(k, j->num, j->den);
	fr.sequence = (uint32_t)k;
	return rt_rtv_append(j->w, &fr);
}

static int convert(struct job *j, const struct opts *o, uint64_t *ret_n)
{
	int64_t t0 = j->src.cur_us + (int64_t)llround(o->start_s * 1e6);
	int64_t half = gen_frame_ts_us(1, j->num, j->den) / 2;
	uint64_t max = o->seconds > 0 ?
		(uint64_t)llround(o->seconds * j->num / j->den) : UINT64_MAX;
	uint64_t k;
	int r = 0;

	for (k = 0; k < max; k++) {
		r = src_seek(&j->src, t0 + gen_frame_ts_us(k, j->num, j->den),
			     half);
		if (r < 0 || (r = write_one(j, o, k)) < 0)
			break;
	}
	*ret_n = k;
	return r == -EPIPE ? 0 : r;
}

static int setup(struct job *j, struct opts *o)
{
	struct rt_rtv_header h;
	int r;

	if (!o->w) {
		o->w = j->src.w & ~1;
		o->h = j->src.h;
	}
	if (!o->fps)	/* a container's 30.0007 is a camera's 30 */
		o->fps = fabs(rt_video_fps(j->src.v) -
			      round(rt_video_fps(j->src.v))) < 0.01 ?
			 round(rt_video_fps(j->src.v)) : rt_video_fps(j->src.v);
	if ((r = gen_fps_fraction(o->fps, &j->num, &j->den)) < 0)
		return r;
	if (o->fps > rt_video_fps(j->src.v) * 1.01)
		fprintf(stderr, "rtv-convert: %.3f fps from a %.3f fps source "
			"repeats frames: some flow pairs will see no motion\n",
			o->fps, rt_video_fps(j->src.v));
	if ((r = gen_resizer_init(&j->rs, j->src.w, j->src.h, o->w, o->h, 3)) < 0 ||
	    (r = gen_enc_init(&j->enc, o->fmt, o->w, o->h, o->quality)) < 0)
		return r;
	if (!(j->out_rgb = malloc((size_t)o->w * o->h * 3)))
		return -ENOMEM;
	h = (struct rt_rtv_header){ .fmt = o->fmt, .width = (uint32_t)o->w,
				    .height = (uint32_t)o->h,
				    .fps_num = j->num, .fps_den = j->den };
	return rt_rtv_create(o->out, &h, &j->w);
}

int main(int argc, char **argv)
{
	struct opts o = { .fmt = RT_PIX_MJPEG, .quality = 85 };
	struct job j;
	uint64_t n = 0;
	int r;

	memset(&j, 0, sizeof(j));
	if (parse_args(argc, argv, &o) < 0)
		return 2;
	r = src_open(&j.src, o.in);
	if (r == 0)
		r = setup(&j, &o);
	if (r == 0)
		r = convert(&j, &o, &n);
	if (r == 0 && n == 0) {
		fprintf(stderr, "rtv-convert: %s: no frame after %.3f s\n",
			o.in, o.start_s);
		r = RT_ESHORT;
	}
	if (j.w && r == 0)
		r = rt_rtv_finish(j.w);
	else if (j.w)
		rt_rtv_abort(j.w);
	if (r < 0 && r != RT_ESHORT)
		fprintf(stderr, "rtv-convert: %s -> %s: %s\n", o.in, o.out,
			rt_strerror(r));
	else if (r == 0)
		printf("rtv-convert: %s: %llu frames %dx%d %s at %u/%u fps\n",
		       o.out, (unsigned long long)n, o.w, o.h,
		       rt_pixfmt_name(o.fmt), j.num, j.den);
	gen_enc_free(&j.enc);
	gen_resizer_free(&j.rs);
	free(j.out_rgb);
	src_close(&j.src);
	return r < 0 ? 1 : 0;
}
