/* bench_vision.c: `make bench-vision`, the per-frame CPU cost of the live
 * signal's vision steps, written as docs/benchmarks-vision.md.
 *
 * Frames: 30 frames of a real clip ($RT_SHARED/data/videos,
 * 1280x720) as RGB, made into camera-like inputs at 640x480 (centre 4:3
 * crop, scaled down), 1280x720 and 1920x1080 (scaled up: smoother than a
 * real 1080p sensor, so its JPEGs are somewhat smaller and faster to
 * decode), then encoded as MJPEG (tjCompress2, 4:2:2, quality 80, like
 * UVC webcams) and as YUYV.
 * Measured per frame, with CLOCK_THREAD_CPUTIME_ID (OpenCV runs on this
 * thread: one OpenCV thread): decode to the analysis size (decode.h), the
 * glitch test of the frame before against its neighbours (glitch.h), the
 * flow (flow.h, profiled inside rt_flow_push) and the per-ROI reduction
 * (whole frame, left, right). Medians and 90th percentiles over many
 * frames (the clip's frames in order, looped). A second table gives the
 * cost of the other settings of docs/accuracy-signal.md from 720p MJPEG.
 *
 * Layout: all inputs are made before timing and kept as JPEG and YUYV
 * (30 frames per size: about 200 MB, mostly 1080p YUYV). Costs: about
 * half a minute.
 * Exit status: 0 when the report is written (with --check: 1 when the
 * 720p MJPEG total misses the 2 ms target), 2 on a usage or data error. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <turbojpeg.h>

#include "base/rt_err.h"
#include "capture/extract.h"
#include "synth/synth_machine.h"
#include "vision/decode.h"
#include "vision/flow.h"
#include "vision/glitch.h"
#include "vision/video.h"

#define N_SKIP		15	/* poing's gesture starts later */
#define N_SRC		30	/* source frames kept */
#define N_TIMED		600	/* timed frames per input (the source looped) */
#define JPEG_QUALITY	80
#define TARGET_MS	8.0	/* per 720p MJPEG frame, issue 15 */
#define STRETCH_MS	2.0	/* issue 6's, kept as the stretch goal */

#ifndef RT_TJ_VERSION
#define RT_TJ_VERSION "unknown"
#endif

struct input {
	uint32_t	w;
	uint32_t	h;
	uint8_t		*rgb[N_SRC];
	uint8_t		*jpeg[N_SRC];
	unsigned long	jpeg_size[N_SRC];
	uint8_t		*yuyv[N_SRC];
};

/* Medians and 90th percentiles of one input and format, ms. */
struct cost {
	double	decode[2];
	double	glitch[2];
	double	flow[2];
	double	reduce[2];
	double	total[2];
	double	jpeg_kib;	/* mean frame size, MJPEG only */
};

static int64_t thread_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

/* p50 and p90 of v (sorted in place). */
static void percentiles(double *v, size_t n, double *ret)
{
	qsort(v, n, sizeof(*v), cmp_double);
	ret[0] = v[n / 2];
	ret[1] = v[(n * 9) / 10];
}

/* ---- inputs ---- */

/* Bilinear resample of an RGB image's window (x0, y0, sw x sh) to dw x dh. */
static void resample_rgb(const uint8_t *src, uint32_t stride_px, uint32_t x0,
			 uint32_t y0, uint32_t sw, uint32_t sh, uint8_t *dst,
			 uint32_t dw, uint32_t dh)
{
	for (uint32_t y = 0; y < dh; y++) {
		double fy = ((double)y + 0.5) * sh / dh - 0.5;
		uint32_t iy = fy < 0 ? 0 : (uint32_t)fy;
		uint32_t iy1 = iy + 1 < sh ? iy + 1 : sh - 1;
		double ay = fy < 0 ? 0 : fy - iy;

		for (uint32_t x = 0; x < dw; x++) {
			double fx = ((double)x + 0.5) * sw / dw - 0.5;
			uint32_t ix = fx < 0 ? 0 : (uint32_t)fx;
			uint32_t ix1 = ix + 1 < sw ? ix + 1 : sw - 1;
			double ax = fx < 0 ? 0 : fx - ix;

			for (int c = 0; c < 3; c++) {
#define PX(xx, yy) src[((size_t)(y0 + (yy)) * stride_px + x0 + (xx)) * 3 + c]
				double v = (1 - ay) * ((1 - ax) * PX(ix, iy) + ax * PX(ix1, iy)) +
					   ay * ((1 - ax) * PX(ix, iy1) + ax * PX(ix1, iy1));
#undef PX
				dst[((size_t)y * dw + x) * 3 + c] = (uint8_t)(v + 0.5);
			}
		}
	}
}

static uint8_t clamp_u8(double v)
{
	return v < 0 ? 0 : v > 255 ? 255 : (uint8_t)(v + 0.5);
}

/* RGB to packed YUYV (BT.601, studio range as UVC cameras send it). */
static void rgb_to_yuyv(const uint8_t *rgb, uint32_t w, uint32_t h,
			uint8_t *out)
{
	for (size_t i = 0; i < (size_t)w * h; i += 2) {
		const uint8_t *a = rgb + 3 * i, *b = a + 3;
		double ya = 16 + 0.257 * a[0] + 0.504 * a[1] + 0.098 * a[2];
		double yb = 16 + 0.257 * b[0] + 0.504 * b[1] + 0.098 * b[2];
		double r = (a[0] + b[0]) / 2.0, g = (a[1] + b[1]) / 2.0,
		       bl = (a[2] + b[2]) / 2.0;

		out[2 * i] = clamp_u8(ya);
		out[2 * i + 1] = clamp_u8(128 - 0.148 * r - 0.291 * g + 0.439 * bl);
		out[2 * i + 2] = clamp_u8(yb);
		out[2 * i + 3] = clamp_u8(128 + 0.439 * r - 0.368 * g - 0.071 * bl);
	}
}

static int make_frame(struct input *in, size_t k, const uint8_t *src,
		      tjhandle tj)
{
	size_t n = (size_t)in->w * in->h;

	in->rgb[k] = malloc(3 * n);
	in->yuyv[k] = malloc(2 * n);
	if (!in->rgb[k] || !in->yuyv[k])
		return -ENOMEM;
	if (in->w * 9 == in->h * 16)
		resample_rgb(src, 1280, 0, 0, 1280, 720, in->rgb[k], in->w, in->h);
	else	/* 4:3: the centre 960x720 */
		resample_rgb(src, 1280, 160, 0, 960, 720, in->rgb[k], in->w, in->h);
	rgb_to_yuyv(in->rgb[k], in->w, in->h, in->yuyv[k]);
	if (tjCompress2(tj, in->rgb[k], (int)in->w, 0, (int)in->h, TJPF_RGB,
			&in->jpeg[k], &in->jpeg_size[k], TJSAMP_422,
			JPEG_QUALITY, 0) < 0)
		return RT_EINPUT;
	free(in->rgb[k]);	/* only the encoded frames are timed */
	in->rgb[k] = NULL;
	return 0;
}

static int load_inputs(const char *path, struct input *in, size_t n_in)
{
	rt_video *v = NULL;
	tjhandle tj = tjInitCompress();
	const uint8_t *rgb;
	int64_t ts;
	int r = tj ? rt_video_open(path, &v) : -ENOMEM;

	if (r == 0 && (rt_video_width(v) != 1280 || rt_video_height(v) != 720))
		r = RT_EINPUT;
	for (size_t k = 0; r == 0 && k < N_SKIP; k++)
		r = rt_video_next_rgb(v, &rgb, &ts);
	for (size_t k = 0; r == 0 && k < N_SRC; k++) {
		r = rt_video_next_rgb(v, &rgb, &ts);
		for (size_t i = 0; r == 0 && i < n_in; i++)
			r = make_frame(&in[i], k, rgb, tj);
	}
	rt_video_free(v);
	if (tj)
		tjDestroy(tj);
	return r;
}

static void free_inputs(struct input *in, size_t n_in)
{
	for (size_t i = 0; i < n_in; i++)
		for (size_t k = 0; k < N_SRC; k++) {
			free(in[i].rgb[k]);
			tjFree(in[i].jpeg[k]);
			free(in[i].yuyv[k]);
		}
}

/* ---- timing ---- */

struct samples {
	double	decode[N_TIMED];
	double	glitch[N_TIMED];
	double	flow[N_TIMED];
	double	reduce[N_TIMED];
	double	total[N_TIMED];
};

static uint32_t analysis_height(uint32_t w, uint32_t h, uint32_t aw)
{
	return (uint32_t)(((uint64_t)h * aw * 2 + w) / (2 * (uint64_t)w));
}

/* The two images decoded before, for the glitch test. */
struct history {
	struct rt_gray	img[2];		/* [0] the older */
	size_t		n;
};

/* The glitch test as the live pipeline runs it (the frame before, between
 * the one before it and this one); ms. */
static double time_glitch(struct history *h, const struct rt_gray *img)
{
	size_t bytes = (size_t)img->width * img->height;
	struct rt_gray t = h->img[0];
	int64_t t0 = thread_ns();
	volatile int g = h->n >= 2 ? rt_glitch_frame(&h->img[0], &h->img[1], img) : 0;
	double ms = (double)(thread_ns() - t0) * 1e-6;

	(void)g;
	h->img[0] = h->img[1];
	h->img[1] = t;
	memcpy(h->img[1].data, img->data, bytes);
	h->n++;
	return ms;
}

/* One frame: decode, the glitch test, then flow and reduction from the
 * profiled push. */
static int time_frame(const struct input *in, enum rt_decode_fmt fmt,
		      size_t i, rt_decoder *d, rt_flow *f, struct history *h,
		      struct samples *s, size_t *m)
{
	size_t k = i % N_SRC;
	const uint8_t *data = fmt == RT_DECODE_MJPEG ? in->jpeg[k] : in->yuyv[k];
	size_t size = fmt == RT_DECODE_MJPEG ? in->jpeg_size[k]
					     : (size_t)in->w * in->h * 2;
	struct rt_flow_means means[3];
	struct rt_flow_costs c;
	const struct rt_gray *img;
	int64_t t0 = thread_ns();
	int r = rt_decoder_run(d, data, size, 0, &img);
	double dec = (double)(thread_ns() - t0) * 1e-6, gl;

	if (r < 0)
		return r;
	gl = time_glitch(h, img);
	r = rt_flow_push(f, img, (int64_t)i * 16667 + 1, means);
	if (r != 1)
		return r;	/* the first frame has no pair */
	rt_flow_last_costs(f, &c);
	s->decode[*m] = dec;
	s->glitch[*m] = gl;
	s->flow[*m] = (double)c.flow_ns * 1e-6;
	s->reduce[*m] = (double)c.reduce_ns * 1e-6;
	s->total[*m] = dec + gl + s->flow[*m] + s->reduce[*m];
	(*m)++;
	return 0;
}

static int bench_input(const struct input *in, enum rt_decode_fmt fmt,
		       enum rt_flow_preset preset, uint32_t aw, struct cost *ret)
{
	static struct samples s;
	struct rt_roi rois[3];
	uint32_t ah = analysis_height(in->w, in->h, aw);
	rt_decoder *d = NULL;
	rt_flow *f = NULL;
	struct history h = { { { malloc((size_t)aw * ah), aw, ah },
			       { malloc((size_t)aw * ah), aw, ah } }, 0 };
	size_t m = 0;
	int r = h.img[0].data && h.img[1].data ? 0 : -ENOMEM;

	if (r == 0)
		r = rt_decoder_new(fmt, in->w, in->h, aw, ah, &d);
	rt_flow_default_rois(rois);
	if (r == 0)
		r = rt_flow_new(preset, aw, ah, rois, 3, &f);
	if (r == 0)
		rt_flow_set_profiling(f, 1);
	for (size_t i = 0; r == 0 && i <= N_TIMED; i++)
		r = time_frame(in, fmt, i, d, f, &h, &s, &m);
	rt_flow_free(f);
	rt_decoder_free(d);
	free(h.img[0].data);
	free(h.img[1].data);
	if (r < 0 || m == 0)
		return r < 0 ? r : -EINVAL;
	percentiles(s.decode, m, ret->decode);
	percentiles(s.glitch, m, ret->glitch);
	percentiles(s.flow, m, ret->flow);
	percentiles(s.reduce, m, ret->reduce);
	percentiles(s.total, m, ret->total);
	ret->jpeg_kib = 0;
	for (size_t k = 0; fmt == RT_DECODE_MJPEG && k < N_SRC; k++)
		ret->jpeg_kib += (double)in->jpeg_size[k] / 1024.0 / N_SRC;
	return 0;
}

/* ---- report ---- */

/* The settings of docs/accuracy-signal.md, timed from 720p MJPEG. */
static const struct {
	enum rt_flow_preset p;
	uint32_t	w;
} others[] = {
	{ RT_FLOW_DIS_ULTRAFAST, 160 }, { RT_FLOW_DIS_ULTRAFAST, 320 },
	{ RT_FLOW_DIS_ULTRAFAST, 640 }, { RT_FLOW_DIS_FAST, 320 },
	{ RT_FLOW_DIS_MEDIUM, 256 }, { RT_FLOW_DIS_MEDIUM, 320 },
	{ RT_FLOW_DIS_FINE, 160 }, { RT_FLOW_DIS_FINE, 192 },
	{ RT_FLOW_DIS_FINE, 224 },
	{ RT_FLOW_DIS_FINE, 256 }, { RT_FLOW_DIS_FINE, 320 },
};
#define N_OTHERS (sizeof(others) / sizeof(others[0]))

static void report_head(FILE *o, const char *cmd, const char *clip)
{
	struct synth_machine m;

	synth_machine_get(&m);
	fprintf(o, "# Vision benchmarks: per-frame CPU cost of the live signal\n\n"
		   "Generated by `make bench-vision` (`%s`) on %s.\n"
		   "Machine: %s, %ld cores online, %.1f GiB, %s; %s; OpenCV %s (one\n"
		   "OpenCV thread), libjpeg-turbo %s.\n\n",
		cmd, m.date, m.cpu, m.cores, m.mem_gib, m.kernel, m.compiler,
		rt_flow_opencv_version(), RT_TJ_VERSION);
	fprintf(o, "Inputs: frames %d-%d of `%s` (1280x720, the fist's gesture), looped\n"
		   "to %d timed frames per row, as a camera would deliver them: MJPEG encoded with\n"
		   "tjCompress2 (4:2:2, quality %d) and YUYV (BT.601). 640x480 is the\n"
		   "centre 4:3 crop scaled down; 1920x1080 is scaled up, so smoother than a\n"
		   "real 1080p sensor and cheaper to decode than one. Times are thread CPU\n"
		   "time (CLOCK_THREAD_CPUTIME_ID) per frame, median (p50) and 90th\n"
		   "percentile; the machine is shared, so read ratios within one run.\n"
		   "*decode*: to the gray analysis image (TurboJPEG scaled decode + box\n"
		   "reduction, or Y + box reduction); *glitch*: the test of the frame before\n"
		   "against its neighbours (vision/glitch.h); *flow*: the dense flow;\n"
		   "*reduce*: mean magnitude, vx, vy over the whole frame, left and right\n"
		   "halves.\n\n",
		N_SKIP, N_SKIP + N_SRC - 1, clip, N_TIMED, JPEG_QUALITY);
}

static void report_row(FILE *o, const struct input *in, const char *fmt,
		       uint32_t aw, const struct cost *c)
{
	char kib[32] = "-";

	if (c->jpeg_kib > 0)
		snprintf(kib, sizeof(kib), "%.0f", c->jpeg_kib);
	fprintf(o, "| %ux%u | %s | %s | %ux%u | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | **%.3f** / %.3f |\n",
		in->w, in->h, fmt, kib, aw, analysis_height(in->w, in->h, aw),
		c->decode[0], c->decode[1], c->glitch[0], c->glitch[1],
		c->flow[0], c->flow[1],
		c->reduce[0], c->reduce[1], c->total[0], c->total[1]);
}

static int default_table(FILE *o, struct input *in, double *ret_720)
{
	int r = 0;

	fprintf(o, "## The default setting (%s, %u wide)\n\n"
		   "| input | format | KiB/frame | analysis | decode ms p50 / p90 | glitch | flow | reduce | total |\n"
		   "|---|---|---|---|---|---|---|---|---|\n",
		rt_flow_preset_name(RT_EXTRACT_DEFAULT_PRESET),
		RT_EXTRACT_DEFAULT_WIDTH);
	for (size_t i = 0; r == 0 && i < 3; i++)
		for (int fmt = RT_DECODE_MJPEG; r == 0 && fmt <= RT_DECODE_YUYV; fmt++) {
			struct cost c;

			r = bench_input(&in[i], (enum rt_decode_fmt)fmt,
					RT_EXTRACT_DEFAULT_PRESET,
					RT_EXTRACT_DEFAULT_WIDTH, &c);
			if (r < 0)
				break;
			report_row(o, &in[i], fmt == RT_DECODE_MJPEG ? "MJPEG" : "YUYV",
				   RT_EXTRACT_DEFAULT_WIDTH, &c);
			if (i == 1 && fmt == RT_DECODE_MJPEG)
				*ret_720 = c.total[0];
		}
	fprintf(o, "\nTarget (issue 15): <= %.1f ms CPU per 720p MJPEG frame (decode,\n"
		   "glitch test, flow, means) at the default setting: **%s** (%.3f ms);\n"
		   "stretch goal <= %.1f ms: %s.\n\n", TARGET_MS,
		*ret_720 <= TARGET_MS ? "met" : "missed", *ret_720, STRETCH_MS,
		*ret_720 <= STRETCH_MS ? "met" : "not met");
	return r;
}

static int others_table(FILE *o, const struct input *in720)
{
	int r = 0;

	fprintf(o, "## Other settings, from 720p MJPEG\n\n"
		   "The settings compared in docs/accuracy-signal.md, same inputs.\n\n"
		   "| setting | analysis | decode ms p50 / p90 | glitch | flow | reduce | total |\n"
		   "|---|---|---|---|---|---|---|\n");
	for (size_t i = 0; r == 0 && i < N_OTHERS; i++) {
		struct cost c;
		uint32_t ah = analysis_height(in720->w, in720->h, others[i].w);

		r = bench_input(in720, RT_DECODE_MJPEG, others[i].p,
				others[i].w, &c);
		if (r == 0)
			fprintf(o, "| %s | %ux%u | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | %.3f / %.3f | **%.3f** / %.3f |\n",
				rt_flow_preset_name(others[i].p), others[i].w, ah,
				c.decode[0], c.decode[1], c.glitch[0], c.glitch[1],
				c.flow[0], c.flow[1],
				c.reduce[0], c.reduce[1], c.total[0], c.total[1]);
	}
	fprintf(o, "\n");
	return r;
}

int main(int argc, char **argv)
{
	static struct input in[3] = { { .w = 640, .h = 480 }, { .w = 1280, .h = 720 },
				      { .w = 1920, .h = 1080 } };
	const char *shared = getenv("RT_SHARED"), *out = NULL;
	int check = 0;
	char clip[4096], cmd[512];
	size_t len = 0;
	double total720 = 0;
	FILE *o;
	int r;

	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--out") && i + 1 < argc)
			out = argv[++i];
		else if (!strcmp(argv[i], "--check"))
			check = 1;
		else {
			fprintf(stderr, "usage: bench_vision [--out FILE.md] [--check]\n");
			return 2;
		}
	}
	for (int i = 0; i < argc && len < sizeof(cmd); i++)
		len += (size_t)snprintf(cmd + len, sizeof(cmd) - len, "%s%s",
					i ? " " : "", argv[i]);
	snprintf(clip, sizeof(clip), "%s/data/videos/poing.mp4",
		 shared && *shared ? shared : "../shared");
	r = load_inputs(clip, in, 3);
	if (r < 0) {
		fprintf(stderr, "bench-vision: %s: %s\n", clip, rt_strerror(r));
		free_inputs(in, 3);
		return 2;
	}
	o = out ? fopen(out, "w") : stdout;
	if (!o) {
		perror(out);
		free_inputs(in, 3);
		return 2;
	}
	report_head(o, cmd, "poing.mp4");
	r = default_table(o, in, &total720);
	if (r == 0)
		r = others_table(o, &in[1]);
	if ((out ? fclose(o) : fflush(o)) != 0 && r == 0)
		r = -EIO;
	free_inputs(in, 3);
	if (r < 0) {
		fprintf(stderr, "bench-vision: %s\n", rt_strerror(r));
		return 2;
	}
	fprintf(stderr, "bench-vision: 720p MJPEG %.3f ms per frame (target %.1f)\n",
		total720, TARGET_MS);
	return check && total720 > TARGET_MS ? 1 : 0;
}
