/* latency.c: frame-to-sample latency and drops of the live pipeline
 * (capture/live.h) over a real-time replay through the virtual V4L2
 * device (tests/vv4l2, LD_PRELOADed: the program re-execs itself under it).
 *
 * The replayed take is a synthetic 1280x720 MJPEG scene at 60 fps (a
 * textured background and a moving textured square, 4:2:2 JPEG like a
 * webcam's), written once to a temporary file and looped by the device,
 * or any .rtv given with --take, or the frames of a video (--video, e.g.
 * ../shared/data/videos/plat.mp4) encoded the same way, restamped at 60
 * fps. Latency is CLOCK_MONOTONIC when the
 * sample is handed out minus the frame's driver timestamp (the instant
 * the device made it ready), so it includes the wake-up, the copy into
 * the ring and the analysis at the default setting (analysis/analyser.h;
 * --preset and --analysis-width choose another), including the glitch
 * test's hold of one frame period.
 *
 *   latency [--seconds S] [--take FILE.rtv | --video CLIP] [--vv4l2 PATH.so]
 *           [--width W --height H] [--yuyv] [--rt-priority P]
 *   --seconds 600 is the 10-minute zero-drop run.
 * Prints one line of figures; exit status 1 when any frame was dropped
 * (ring or capture), the p99 latency exceeds three frame periods (issue
 * 15's budget: 50 ms at 60 fps) or the pipeline failed. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <turbojpeg.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "capture/capture.h"
#include "capture/extract.h"
#include "capture/live.h"
#include "capture/rtv.h"
#include "vision/video.h"

#define TAKE_FRAMES	240	/* 4 s, looped */

struct opts {
	double		seconds;
	const char	*take;
	const char	*video;	/* a clip to encode as the take instead */
	const char	*so;
	uint32_t	width;
	uint32_t	height;
	int		yuyv;
	int		rt_priority;
	enum rt_flow_preset preset;
	uint32_t	analysis_width;	/* 0 = the live default */
};

static uint32_t hash32(uint32_t x)
{
	x ^= x >> 16;
	x *= 0x7feb352dU;
	x ^= x >> 15;
	x *= 0x846ca68bU;
	x ^= x >> 16;
	return x;
}

static void render(unsigned k, uint32_t w, uint32_t h, uint8_t *y)
{
	int sx = (int)(w / 8 + (k * 7) % (w / 2)), sy = (int)(h / 3);
	int side = (int)(h / 4);

	for (uint32_t r = 0; r < h; r++)
		for (uint32_t c = 0; c < w; c++) {
			double v = 110 + 40 * sin(c * 0.07) * cos(r * 0.05) +
				   (double)(hash32(r * w + c) & 31);
			int dx = (int)c - sx, dy = (int)r - sy;

			if (dx >= 0 && dx < side && dy >= 0 && dy < side)
				v = (dx / 12 + dy / 12) % 2 ? 230 : 25;
			y[(size_t)r * w + c] = (uint8_t)v;
		}
}

static int encode(tjhandle tj, const uint8_t *y, uint8_t *chroma, uint32_t w,
		  uint32_t h, unsigned char **out, unsigned long *n)
{
	const unsigned char *planes[3] = { y, chroma, chroma };

	return tjCompressFromYUVPlanes(tj, planes, (int)w, NULL, (int)h,
				       TJSAMP_422, out, n, 85, 0) ? -EIO : 0;
}

static void to_yuyv(const uint8_t *y, size_t n, uint8_t *out)
{
	for (size_t i = 0; i < n; i++) {
		out[2 * i] = y[i];
		out[2 * i + 1] = 128;
	}
}

static int append_frame(rt_rtv_writer *wr, tjhandle tj, const struct opts *o,
			unsigned k, uint8_t *y, uint8_t *aux)
{
	struct rt_frame f = { 0 };
	unsigned char *jpg = NULL;
	unsigned long n = 0;
	int r;

	render(k, o->width, o->height, y);
	f.width = o->width;
	f.height = o->height;
	f.fmt = o->yuyv ? RT_PIX_YUYV : RT_PIX_MJPEG;
	f.ts_us = (int64_t)k * 1000000 / 60;
	f.sequence = k;
	if (o->yuyv) {
		to_yuyv(y, (size_t)o->width * o->height, aux);
		f.data = aux;
		f.size = (size_t)o->width * o->height * 2;
		f.stride = o->width * 2;
	} else {
		memset(aux, 128, (size_t)o->width / 2 * o->height);
		r = encode(tj, y, aux, o->width, o->height, &jpg, &n);
		if (r < 0)
			return r;
		f.data = jpg;
		f.size = n;
	}
	r = rt_rtv_append(wr, &f);
	tjFree(jpg);
	return r;
}

/* Frames of a clip as 4:2:2 MJPEG, restamped at 60 fps. */
static int write_video_take(const char *path, struct opts *o)
{
	struct rt_rtv_header h = { RT_PIX_MJPEG, 0, 0, 60, 1, 0 };
	rt_rtv_writer *wr = NULL;
	rt_video *v = NULL;
	tjhandle tj = tjInitCompress();
	const uint8_t *rgb;
	int64_t ts;
	int r = tj ? rt_video_open(o->video, &v) : -ENOMEM;

	if (r == 0) {
		o->width = h.width = rt_video_width(v);
		o->height = h.height = rt_video_height(v);
		r = rt_rtv_create(path, &h, &wr);
	}
	for (uint32_t k = 0; r == 0 && k < TAKE_FRAMES * 2; k++) {
		struct rt_frame f = { 0 };
		unsigned char *jpg = NULL;
		unsigned long n = 0;

		if (rt_video_next_rgb(v, &rgb, &ts) < 0)
			break;
		if (tjCompress2(tj, rgb, (int)h.width, 0, (int)h.height, TJPF_RGB,
				&jpg, &n, TJSAMP_422, 85, 0)) {
			r = -EIO;
			break;
		}
		f.data = jpg;
		f.size = n;
		f.width = h.width;
		f.height = h.height;
		f.fmt = RT_PIX_MJPEG;
		f.ts_us = (int64_t)k * 1000000 / 60;
		f.sequence = k;
		r = rt_rtv_append(wr, &f);
		tjFree(jpg);
	}
	if (wr)
		r = r ? (rt_rtv_abort(wr), r) : rt_rtv_finish(wr);
	rt_video_free(v);
	if (tj)
		tjDestroy(tj);
	return r;
}

static int write_synth_take(const char *path, const struct opts *o)
{
	struct rt_rtv_header h = { o->yuyv ? RT_PIX_YUYV : RT_PIX_MJPEG,
				   o->width, o->height, 60, 1, 0 };
	size_t px = (size_t)o->width * o->height;
	uint8_t *y = malloc(px), *aux = malloc(2 * px);
	tjhandle tj = tjInitCompress();
	rt_rtv_writer *wr = NULL;
	int r = y && aux && tj ? rt_rtv_create(path, &h, &wr) : -ENOMEM;

	for (unsigned k = 0; r == 0 && k < TAKE_FRAMES; k++)
		r = append_frame(wr, tj, o, k, y, aux);
	if (wr)
		r = r ? (rt_rtv_abort(wr), r) : rt_rtv_finish(wr);
	if (tj)
		tjDestroy(tj);
	free(y);
	free(aux);
	return r;
}

static int write_take(const char *path, struct opts *o)
{
	return o->video ? write_video_take(path, o) : write_synth_take(path, o);
}

/* ---- the measurement, under the virtual device ---- */

struct tally {
	uint64_t	samples;
	uint64_t	gaps;
	int		failed;
};

static void on_sample(void *u, const struct rt_live_sample *s)
{
	struct tally *t = u;

	t->samples++;
	t->gaps += s->gap;
}

static void on_event(void *u, const struct rt_live_event *e)
{
	struct tally *t = u;

	if (e->kind == RT_LIVE_ERROR || e->kind == RT_LIVE_UNPLUG ||
	    e->kind == RT_LIVE_FPS_LOW)
		t->failed = 1;
	if (e->kind == RT_LIVE_FPS_LOW)
		fprintf(stderr, "latency: rate fell to %.1f fps\n", e->fps);
}

static double cpu_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + ts.tv_nsec / 1e9;
}

static int measure(const struct opts *o)
{
	struct rt_capture_config cc;
	struct rt_live_config lc;
	struct rt_live_stats st;
	double budget_us;
	struct tally t = { 0 };
	rt_capture *cap = NULL;
	rt_live *l = NULL;
	double cpu0;
	int r;

	rt_capture_config_default(&cc);
	cc.device = "/dev/video0";
	cc.width = o->width;
	cc.height = o->height;
	cc.fmt = o->yuyv ? RT_PIX_YUYV : RT_PIX_MJPEG;
	cc.timeout_ms = 200;
	rt_live_config_default(&lc);
	lc.on_sample = on_sample;
	lc.on_event = on_event;
	lc.user = &t;
	lc.rt_priority = o->rt_priority;
	lc.preset = o->preset;
	lc.analysis_width = o->analysis_width;
	r = rt_capture_open(&cc, &cap);
	if (r == 0)
		r = rt_live_new(cap, &lc, &l);
	if (r < 0) {
		fprintf(stderr, "latency: %s\n", rt_strerror(r));
		rt_capture_free(cap);
		return 1;
	}
	cpu0 = cpu_s();
	r = rt_live_start(l);
	if (r == 0) {
		struct timespec d = { (time_t)o->seconds,
				      (long)(fmod(o->seconds, 1) * 1e9) };

		nanosleep(&d, NULL);
		rt_live_stop(l);
	}
	rt_live_get_stats(l, &st);
	printf("latency: %ux%u %s%s, %.0f s real time: %llu frames, %llu samples, "
	       "fps %.2f of %.0f, latency p50 %.2f ms p99 %.2f ms max %.2f ms, "
	       "ring drops %llu, capture drops %llu, errors %llu; CPU per "
	       "frame: capture thread %.3f ms, analysis thread %.3f ms, "
	       "process %.2f ms (with the virtual device)\n",
	       o->width, o->height, o->yuyv ? "YUYV" : "MJPEG",
	       o->rt_priority ? " (SCHED_FIFO)" : "", o->seconds,
	       (unsigned long long)st.frames, (unsigned long long)st.samples,
	       st.fps, st.fps_negotiated, st.latency_p50_us / 1e3,
	       st.latency_p99_us / 1e3, st.latency_max_us / 1e3,
	       (unsigned long long)st.ring_drops,
	       (unsigned long long)st.capture_drops,
	       (unsigned long long)st.errors,
	       st.frames ? st.cpu_capture_ns / 1e6 / (double)st.frames : 0,
	       st.analysed ? st.cpu_analysis_ns / 1e6 / (double)st.analysed : 0,
	       st.frames ? (cpu_s() - cpu0) * 1e3 / (double)st.frames : 0);
	budget_us = st.fps_negotiated > 0 ? 3e6 / st.fps_negotiated : 0;
	if (budget_us > 0 && (double)st.latency_p99_us > budget_us)
		printf("latency: p99 %.2f ms over the budget of 3 frame periods (%.2f ms)\n",
		       st.latency_p99_us / 1e3, budget_us / 1e3);
	rt_live_free(l);
	rt_capture_free(cap);
	return r < 0 || t.failed || st.ring_drops || st.capture_drops ||
	       st.errors || !st.samples ||
	       (budget_us > 0 && (double)st.latency_p99_us > budget_us);
}

/* ---- command line, re-exec under the device ---- */

static int parse(int argc, char **argv, struct opts *o)
{
	o->seconds = 20;
	o->so = "build/libvv4l2.so";
	o->width = 1280;
	o->height = 720;
	o->preset = RT_EXTRACT_DEFAULT_PRESET;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;

		if (!strcmp(a, "--yuyv")) {
			o->yuyv = 1;
			continue;
		}
		if (!v)
			return -EINVAL;
		if (!strcmp(a, "--seconds"))
			o->seconds = atof(v);
		else if (!strcmp(a, "--take"))
			o->take = v;
		else if (!strcmp(a, "--video"))
			o->video = v;
		else if (!strcmp(a, "--rt-priority"))
			o->rt_priority = atoi(v);
		else if (!strcmp(a, "--vv4l2"))
			o->so = v;
		else if (!strcmp(a, "--width"))
			o->width = (uint32_t)atoi(v);
		else if (!strcmp(a, "--height"))
			o->height = (uint32_t)atoi(v);
		else if (!strcmp(a, "--analysis-width"))
			o->analysis_width = (uint32_t)atoi(v);
		else if (!strcmp(a, "--preset")) {
			if (rt_flow_preset_parse(v, &o->preset) < 0)
				return -EINVAL;
		} else
			return -EINVAL;
		i++;
	}
	return o->seconds > 0 && o->width >= 64 && o->height >= 64 ? 0 : -EINVAL;
}

static int reexec(char **argv, struct opts *o)
{
	static char take[64];
	char so[4096];

	if (!realpath(o->so, so)) {
		fprintf(stderr, "latency: %s missing (make %s)\n", o->so, o->so);
		return 1;
	}
	if (!o->take) {
		snprintf(take, sizeof(take), "/tmp/rt-bench-capture-%d.rtv",
			 (int)getpid());
		if (write_take(take, o) < 0) {
			fprintf(stderr, "latency: cannot write %s\n", take);
			return 1;
		}
	}
	setenv("RT_VV4L2_SOURCE", o->take ? o->take : take, 1);
	setenv("RT_VV4L2_REALTIME", "1", 1);
	setenv("RT_VV4L2_LOOP", "1", 1);
	setenv("RT_BENCH_TAKE_TMP", o->take ? "" : take, 1);
	setenv("LD_PRELOAD", so, 1);
	execv("/proc/self/exe", argv);
	perror("latency: exec");
	return 1;
}

int main(int argc, char **argv)
{
	struct opts o = { 0 };
	const char *tmp;
	int r;

	if (parse(argc, argv, &o) < 0) {
		fprintf(stderr, "usage: latency [--seconds S] [--take FILE.rtv | --video CLIP] "
				"[--vv4l2 PATH.so] [--width W --height H] [--yuyv] "
				"[--rt-priority P] [--preset NAME] "
				"[--analysis-width W]\n");
		return 2;
	}
	if (!getenv("RT_VV4L2_SOURCE"))
		return reexec(argv, &o);
	r = measure(&o);
	tmp = getenv("RT_BENCH_TAKE_TMP");
	if (tmp && *tmp)
		unlink(tmp);
	return r;
}
