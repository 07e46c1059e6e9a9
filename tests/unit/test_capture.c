/* test_capture.c: the capture layer against the virtual V4L2 device
 * (tests/vv4l2, LD_PRELOADed), the file source, and the live pipeline.
 *
 * The virtual device reads its configuration from the environment once,
 * so each V4L2 case is a scenario run in a child: the test forks, sets the
 * RT_VV4L2_* variables and LD_PRELOAD=$RT_BUILD/libvv4l2.so, and re-execs
 * this binary (/proc/self/exe --scenario NAME); the child checks with
 * CHECK_* (which print both operands) and exits 0 or 1. The fixtures are
 * recorded takes (.rtv) of a synthetic scene written at group setup: a
 * textured background and a textured square that moves, stops and
 * reverses, as 640x360 MJPEG (4:2:2, like a webcam) or YUYV at 60 fps. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdatomic.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <turbojpeg.h>
#include <unistd.h>
#include <cmocka.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "capture/capture.h"
#include "capture/live.h"
#include "capture/rtv.h"

#define FIX_W		640
#define FIX_H		360
#define FIX_N		120
#define FIX_PERIOD_US	16667
#define FIX_T0_US	INT64_C(5000000)
/* Frame k's stamp: the same timeline the virtual device gives (whole µs,
 * floor(k * 10^6 / 60)), so the file and the device agree exactly. */
#define FIX_TS(k)	(FIX_T0_US + (int64_t)(k) * 1000000 / 60)

static char tmpdir[256];
static char fix_mjpeg[512];	/* clean MJPEG take */
static char fix_yuyv[512];	/* clean YUYV take */
static char fix_faulty[512];	/* MJPEG with recorded faults */

/* ---- the synthetic scene ---- */

static uint32_t hash32(uint32_t x)
{
	x ^= x >> 16;
	x *= 0x7feb352dU;
	x ^= x >> 15;
	x *= 0x846ca68bU;
	x ^= x >> 16;
	return x;
}

/* Square position: right at 5 px/frame, a pause, then back left fast. */
static int square_x(unsigned k)
{
	if (k < 40)
		return 100 + 5 * (int)k;
	if (k < 60)
		return 300;
	return 300 - 8 * (int)(k - 60) > 40 ? 300 - 8 * (int)(k - 60) : 40;
}

/* The background is the same in every frame: computed once. */
static const uint8_t *background(void)
{
	static uint8_t bg[FIX_W * FIX_H];
	static int done;

	for (int r = 0; !done && r < FIX_H; r++)
		for (int c = 0; c < FIX_W; c++)
			bg[r * FIX_W + c] = (uint8_t)(110 +
				40 * sin(c * 0.13) * cos(r * 0.11) +
				(double)(hash32((uint32_t)(r * FIX_W + c)) & 31));
	done = 1;
	return bg;
}

static void render_luma(unsigned k, uint8_t *y)
{
	int sx = square_x(k), sy = 140;

	memcpy(y, background(), (size_t)FIX_W * FIX_H);
	for (int r = sy; r < sy + 80; r++)
		for (int c = sx; c < sx + 80; c++)
			y[r * FIX_W + c] =
				((c - sx) / 8 + (r - sy) / 8) % 2 ? 235 : 20;
}

static unsigned char *encode_jpeg(const uint8_t *y, unsigned long *ret_size)
{
	static uint8_t chroma[FIX_W / 2 * FIX_H];
	const unsigned char *planes[3] = { y, chroma, chroma };
	unsigned char *out = NULL;
	tjhandle tj = tjInitCompress();

	memset(chroma, 128, sizeof(chroma));
	assert_non_null(tj);
	assert_int_equal(tjCompressFromYUVPlanes(tj, planes, FIX_W, NULL, FIX_H,
						 TJSAMP_422, &out, ret_size, 85,
						 0), 0);
	tjDestroy(tj);
	return out;
}

static void pack_yuyv(const uint8_t *y, uint8_t *out)
{
	for (size_t i = 0; i < (size_t)FIX_W * FIX_H; i++) {
		out[2 * i] = y[i];
		out[2 * i + 1] = 128;
	}
}

enum { FAULT_NONE = 0, FAULT_RECORDED = 1 };

/* Recorded faults: #10 missing (a gap), #20 flagged, #30 truncated, #40
 * stamped before #39. */
static void write_take(const char *path, enum rt_pixfmt fmt, int faults)
{
	struct rt_rtv_header h = { fmt, FIX_W, FIX_H, 60, 1, 0 };
	static uint8_t y[FIX_W * FIX_H], yuyv[FIX_W * FIX_H * 2];
	rt_rtv_writer *w = NULL;

	assert_int_equal(rt_rtv_create(path, &h, &w), 0);
	for (unsigned k = 0; k < FIX_N; k++) {
		struct rt_frame f = { 0 };
		unsigned char *jpg = NULL;
		unsigned long n = 0;

		if (faults && k == 10)
			continue;
		render_luma(k, y);
		f.width = FIX_W;
		f.height = FIX_H;
		f.fmt = fmt;
		f.ts_us = FIX_TS(k);
		f.sequence = k;
		if (fmt == RT_PIX_MJPEG) {
			jpg = encode_jpeg(y, &n);
			f.data = jpg;
			f.size = n;
		} else {
			pack_yuyv(y, yuyv);
			f.data = yuyv;
			f.size = sizeof(yuyv);
			f.stride = FIX_W * 2;
		}
		if (faults && k == 20)
			f.flags = RT_FRAME_ERROR;
		if (faults && k == 30)
			f.size /= 2;
		if (faults && k == 40)
			f.ts_us -= 2 * FIX_PERIOD_US;
		assert_int_equal(rt_rtv_append(w, &f), 0);
		tjFree(jpg);
	}
	assert_int_equal(rt_rtv_finish(w), 0);
}

static int group_setup(void **state)
{
	(void)state;
	/* tmpfs where there is one: the takes are fsynced when finished. */
	snprintf(tmpdir, sizeof(tmpdir), "%s/rt-test-capture.XXXXXX",
		 access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
	assert_non_null(mkdtemp(tmpdir));
	snprintf(fix_mjpeg, sizeof(fix_mjpeg), "%s/take.rtv", tmpdir);
	snprintf(fix_yuyv, sizeof(fix_yuyv), "%s/take-yuyv.rtv", tmpdir);
	snprintf(fix_faulty, sizeof(fix_faulty), "%s/faulty.rtv", tmpdir);
	write_take(fix_mjpeg, RT_PIX_MJPEG, FAULT_NONE);
	write_take(fix_yuyv, RT_PIX_YUYV, FAULT_NONE);
	write_take(fix_faulty, RT_PIX_MJPEG, FAULT_RECORDED);
	return 0;
}

static int group_teardown(void **state)
{
	char cmd[512];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", tmpdir);
	return system(cmd) == 0 ? 0 : -1;
}

/* ---- stderr capture, to check what the operator is told ---- */

struct errcap {
	int	saved;
	char	path[512];
	char	text[16384];
};

static void errcap_begin(struct errcap *e)
{
	int fd;

	snprintf(e->path, sizeof(e->path), "%s/stderr.XXXXXX",
		 tmpdir[0] ? tmpdir : "/tmp");
	fd = mkstemp(e->path);
	fflush(stderr);
	e->saved = dup(2);
	dup2(fd, 2);
	close(fd);
}

static const char *errcap_end(struct errcap *e)
{
	FILE *f;
	size_t n;

	fflush(stderr);
	dup2(e->saved, 2);
	close(e->saved);
	f = fopen(e->path, "r");
	n = f ? fread(e->text, 1, sizeof(e->text) - 1, f) : 0;
	e->text[n] = '\0';
	if (f)
		fclose(f);
	unlink(e->path);
	fputs(e->text, stderr);	/* still shown in the test log */
	return e->text;
}

/* ---- children: scenarios under the virtual device ---- */

static int child_failed;
static int in_child;	/* a scenario: failures exit; in cmocka: fail() */

#define CHECK_FAILED()                  \
	do {                            \
		if (in_child)           \
			exit(1);        \
		fail();                 \
	} while (0)
#define CHECK(c)                                                            \
	do {                                                                \
		if (!(c)) {                                                 \
			fprintf(stderr, "%s:%d: CHECK(%s) failed\n", __FILE__, \
				__LINE__, #c);                              \
			CHECK_FAILED();                                     \
		}                                                           \
	} while (0)
#define CHECK_OP(a, op, b)                                                   \
	do {                                                                 \
		long long a_ = (long long)(a), b_ = (long long)(b);          \
		if (!(a_ op b_)) {                                           \
			fprintf(stderr, "%s:%d: %s %s %s: %lld vs %lld\n",   \
				__FILE__, __LINE__, #a, #op, #b, a_, b_);    \
			CHECK_FAILED();                                      \
		}                                                            \
	} while (0)
#define CHECK_EQ(a, b) CHECK_OP(a, ==, b)

static void base_config(struct rt_capture_config *c, const char *dev)
{
	rt_capture_config_default(c);
	c->device = dev;
	c->width = FIX_W;
	c->height = FIX_H;
	c->timeout_ms = 300;
	c->sysfs_root = getenv("RT_VV4L2_SYSFS");
}

static rt_capture *open_started(const char *dev)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;

	base_config(&c, dev);
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	CHECK_EQ(rt_capture_start(cap), 0);
	return cap;
}

/* Reads n frames (or fewer on error), checking order; returns the count.
 * *ret_last gets the last sequence, *ret_r the error that stopped it. */
static unsigned read_frames(rt_capture *cap, unsigned n, int64_t *ts,
			    uint32_t *seq, int *ret_r)
{
	unsigned got = 0;

	*ret_r = 0;
	while (got < n) {
		const struct rt_frame *f;
		int r = rt_capture_grab(cap, &f);

		if (r < 0) {
			*ret_r = r;
			break;
		}
		if (got) {
			CHECK_OP(f->ts_us, >, ts[got - 1]);
			CHECK_OP(f->sequence, >, seq[got - 1]);
		}
		ts[got] = f->ts_us;
		seq[got] = f->sequence;
		got++;
		rt_capture_release(cap, f);
	}
	return got;
}

static int sc_open_by_path(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct rt_capture_info in;
	int64_t ts[FIX_N];
	uint32_t seq[FIX_N];
	int r;
	unsigned n = read_frames(cap, 30, ts, seq, &r);

	CHECK_EQ(n, 30);
	rt_capture_get_info(cap, &in);
	CHECK(!strcmp(in.device, "/dev/video0"));
	CHECK_EQ(in.kind, RT_CAPTURE_V4L2);
	CHECK_EQ(in.fmt, RT_PIX_MJPEG);
	CHECK_EQ(in.width, FIX_W);
	CHECK_EQ(in.height, FIX_H);
	CHECK_EQ(llround(in.fps), 60);
	CHECK_EQ(in.frames, 30);
	CHECK_EQ(in.dropped, 0);
	CHECK_EQ(in.errors, 0);
	CHECK_EQ(in.bad_timestamps, 0);
	CHECK(in.max_frame_size > 0);
	for (unsigned i = 1; i < n; i++) {
		CHECK_EQ(seq[i], seq[i - 1] + 1);
		/* Real time: one frame period apart, give or take 1 ms. */
		CHECK_OP(llabs(ts[i] - ts[i - 1] - FIX_PERIOD_US), <, 1000);
	}
	rt_capture_free(cap);
	return 0;
}

/* Every frame is the fixture's frame, byte for byte, in order. */
static int sc_frames_match_fixture(void)
{
	rt_capture *cap = open_started("/dev/video0");
	rt_rtv_reader *rd = NULL;
	struct rt_frame want;

	struct rt_capture_info in;
	int64_t t0 = 0;

	CHECK_EQ(rt_rtv_open(getenv("RT_VV4L2_SOURCE"), &rd), 0);
	for (unsigned k = 0; k < FIX_N; k++) {
		const struct rt_frame *f;

		CHECK_EQ(rt_capture_grab(cap, &f), 0);
		CHECK_EQ(rt_rtv_next(rd, &want), 0);
		CHECK_EQ(f->sequence, k);
		CHECK_EQ(f->size, want.size);
		CHECK(!memcmp(f->data, want.data, want.size));
		/* Fast mode runs ahead of the clock: the device's own timeline
		 * is kept, exactly (start + k * 10^6 / 60 µs). */
		if (k == 0)
			t0 = f->ts_us;
		CHECK_EQ(f->ts_us - t0, (int64_t)k * 1000000 / 60);
		rt_capture_release(cap, f);
	}
	rt_capture_get_info(cap, &in);
	CHECK_EQ(in.bad_timestamps, 0);
	rt_rtv_close(rd);
	rt_capture_free(cap);
	return 0;
}

static int sc_yuyv(void)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct rt_capture_info in;
	const struct rt_frame *f;

	base_config(&c, "/dev/video0");
	c.fmt = RT_PIX_YUYV;
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	rt_capture_get_info(cap, &in);
	CHECK_EQ(in.fmt, RT_PIX_YUYV);
	CHECK_EQ(rt_capture_start(cap), 0);
	CHECK_EQ(rt_capture_grab(cap, &f), 0);
	CHECK_EQ(f->fmt, RT_PIX_YUYV);
	CHECK_OP(f->stride, >=, FIX_W * 2);
	CHECK_OP(f->size, >=, (size_t)f->stride * FIX_H);
	/* One held at a time: a second grab is refused. */
	CHECK_EQ(rt_capture_grab(cap, &f), -EBUSY);
	rt_capture_release(cap, f);
	rt_capture_free(cap);
	return 0;
}

/* A camera without the requested format: the other one, warned once. */
static int sc_fmt_fallback(void)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct rt_capture_info in;
	struct errcap e;
	const char *log;
	int r;

	base_config(&c, "/dev/video0");
	c.fmt = RT_PIX_YUYV;
	c.width = 1920;
	c.height = 1080;
	errcap_begin(&e);
	r = rt_capture_open(&c, &cap);
	log = errcap_end(&e);
	CHECK_EQ(r, 0);
	CHECK(strstr(log, "no yuyv, using mjpeg") != NULL);
	CHECK(strstr(log, "1920x1080 requested, driver gives 640x360") != NULL);
	rt_capture_get_info(cap, &in);
	CHECK_EQ(in.fmt, RT_PIX_MJPEG);
	CHECK_EQ(in.width, FIX_W);
	rt_capture_free(cap);
	return 0;
}

static int sc_open_by_id(void)
{
	char path[256];
	rt_capture *cap;
	struct rt_capture_info in;
	int64_t ts[10];
	uint32_t seq[10];
	int r;

	snprintf(path, sizeof(path), "/dev/v4l/by-id/%s",
		 getenv("RT_VV4L2_BYID"));
	cap = open_started(path);
	CHECK_EQ(read_frames(cap, 10, ts, seq, &r), 10);
	rt_capture_get_info(cap, &in);
	CHECK(!strcmp(in.device, "/dev/video0"));	/* the link's target */
	rt_capture_free(cap);
	return 0;
}

static int sc_open_by_usb(void)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct rt_capture_info in;
	int64_t ts[10];
	uint32_t seq[10];
	int r;

	cap = open_started("usb:1d6b:0102:RT-TEST-7");
	CHECK_EQ(read_frames(cap, 10, ts, seq, &r), 10);
	rt_capture_get_info(cap, &in);
	CHECK(!strcmp(in.device, "/dev/video2"));
	rt_capture_free(cap);
	/* Without the serial, the VID:PID alone finds it. */
	cap = open_started("usb:1d6b:0102");
	rt_capture_free(cap);
	/* Another serial, or another product, is not this camera. */
	base_config(&c, "usb:1d6b:0102:SOMEONE-ELSE");
	CHECK_EQ(rt_capture_open(&c, &cap), -ENOENT);
	base_config(&c, "usb:1d6b:0103");
	CHECK_EQ(rt_capture_open(&c, &cap), -ENOENT);
	return 0;
}

static int sc_missing_node(void)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;

	base_config(&c, "/dev/video7");
	CHECK_EQ(rt_capture_open(&c, &cap), -ENOENT);
	CHECK(cap == NULL);
	return 0;
}

/* The driver gives 30 fps: warned once, info.fps tells, timing follows. */
static int sc_fps_coerced(void)
{
	struct errcap e;
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct rt_capture_info in;
	int64_t ts[20];
	uint32_t seq[20];
	const char *log;
	int r;

	base_config(&c, "/dev/video0");
	errcap_begin(&e);
	r = rt_capture_open(&c, &cap);
	log = errcap_end(&e);
	CHECK_EQ(r, 0);
	CHECK(strstr(log, "60 fps requested, driver gives 30 fps") != NULL);
	rt_capture_get_info(cap, &in);
	CHECK_EQ(llround(in.fps), 30);
	CHECK_EQ(rt_capture_start(cap), 0);
	CHECK_EQ(read_frames(cap, 20, ts, seq, &r), 20);
	for (unsigned i = 1; i < 20; i++)
		CHECK_OP(llabs(ts[i] - ts[i - 1] - 33333), <, 1500);
	rt_capture_free(cap);
	return 0;
}

/* Dropped frames show as sequence gaps, counted; the rest in order. */
static int sc_drops(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct rt_capture_info in;
	int64_t ts[FIX_N];
	uint32_t seq[FIX_N];
	unsigned gaps = 0;
	int r;
	unsigned n = read_frames(cap, 50, ts, seq, &r);

	CHECK_EQ(n, 50);
	for (unsigned i = 1; i < n; i++)
		gaps += seq[i] - seq[i - 1] - 1;
	rt_capture_get_info(cap, &in);
	CHECK_EQ(gaps, 4);		/* RT_VV4L2_DROP=5,10-12 */
	CHECK_EQ(in.dropped, 4);
	CHECK_EQ(in.errors, 0);
	rt_capture_free(cap);
	return 0;
}

/* Flagged and truncated frames are skipped and counted, never returned. */
static int sc_bad_frames(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct rt_capture_info in;
	unsigned n = 0;

	while (n < 40) {
		const struct rt_frame *f;

		CHECK_EQ(rt_capture_grab(cap, &f), 0);
		CHECK(f->sequence != 5 && f->sequence != 9 &&
		      f->sequence != 15);
		CHECK(f->size > 2 && f->data[f->size - 2] == 0xff);
		n++;
		rt_capture_release(cap, f);
	}
	rt_capture_get_info(cap, &in);
	CHECK_EQ(in.errors, 3);		/* TRUNCATE=5,9 ERROR=15 */
	CHECK_EQ(in.dropped, 0);	/* skipped frames are not gaps */
	rt_capture_free(cap);
	return 0;
}

/* A stamp that jumps backwards or into the future is replaced and
 * counted; order is kept. */
static int sc_ts_backwards(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct rt_capture_info in;
	int64_t ts[40];
	uint32_t seq[40];
	int r;

	CHECK_EQ(read_frames(cap, 40, ts, seq, &r), 40);
	rt_capture_get_info(cap, &in);
	/* TS_JUMP=20 by -100 ms or +100 ms: that frame alone is replaced
	 * (backwards, or later than the clock); the next is fine again. */
	CHECK_EQ(in.bad_timestamps, 1);
	/* The estimate sits where the frame should have been. */
	CHECK_OP(llabs(ts[20] - ts[19] - FIX_PERIOD_US), <, 2000);
	rt_capture_free(cap);
	return 0;
}

/* A clock that steps back 100 ms for good: the first stamps after the
 * step are estimated, then the stamps are rebased and trusted again; the
 * timeline stays one period per frame throughout. */
static int sc_ts_step(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct rt_capture_info in;
	int64_t ts[50];
	uint32_t seq[50];
	int r;

	CHECK_EQ(read_frames(cap, 50, ts, seq, &r), 50);
	rt_capture_get_info(cap, &in);
	CHECK_EQ(in.bad_timestamps, 8);		/* RT_TS_REBASE */
	for (unsigned i = 1; i < 50; i++)
		CHECK_OP(llabs(ts[i] - ts[i - 1] - FIX_PERIOD_US), <, 2000);
	rt_capture_free(cap);
	return 0;
}

/* Unplug mid-stream: -ENODEV, torn down; reopen finds the camera again
 * under another node once it is back, and frames continue. */
static int unplug_then_back(const char *dev, const char *back_node)
{
	rt_capture *cap = open_started(dev);
	struct rt_capture_info in;
	int64_t ts[FIX_N], t0;
	uint32_t seq[FIX_N];
	unsigned tries = 0;
	int r;
	unsigned n = read_frames(cap, FIX_N, ts, seq, &r);

	CHECK_EQ(r, -ENODEV);
	CHECK_OP(n, >=, 25);		/* UNPLUG_AT=30 */
	CHECK_OP(n, <=, 31);
	CHECK_EQ(rt_capture_grab(cap, &(const struct rt_frame *){ 0 }),
		 -ENODEV);
	t0 = ts[n - 1];
	while ((r = rt_capture_reopen(cap)) == -ENODEV && tries++ < 400)
		usleep(10000);
	CHECK_EQ(r, 0);
	CHECK_OP(tries, >, 5);		/* REPLUG_MS=300: it was away a while */
	rt_capture_get_info(cap, &in);
	CHECK(!strcmp(in.device, back_node));
	CHECK_EQ(in.reopens, 1);
	n = read_frames(cap, 20, ts, seq, &r);
	CHECK_EQ(n, 20);
	CHECK_OP(ts[0], >, t0 + 250000);
	rt_capture_free(cap);
	return 0;
}

static int sc_unplug_usb(void)
{
	return unplug_then_back("usb:1d6b:0102:RT-TEST-7", "/dev/video3");
}

static int sc_unplug_path(void)
{
	/* Opened by node: the identity learned from sysfs finds it again. */
	return unplug_then_back("/dev/video0", "/dev/video3");
}

static int sc_unplug_caps(void)
{
	/* No sysfs, no by-id: the same card on the same bus, any node. */
	return unplug_then_back("/dev/video0", "/dev/video3");
}

static int sc_unplug_byid(void)
{
	char path[256];

	snprintf(path, sizeof(path), "/dev/v4l/by-id/%s",
		 getenv("RT_VV4L2_BYID"));
	return unplug_then_back(path, "/dev/video3");
}

/* Controls are set when the driver has them: with manual exposure the
 * dim room keeps 60 fps; with auto exposure the rate halves. */
static int sc_dim_manual_keeps_rate(void)
{
	rt_capture *cap = open_started("/dev/video0");
	int64_t ts[20];
	uint32_t seq[20];
	int r;

	CHECK_EQ(read_frames(cap, 20, ts, seq, &r), 20);
	CHECK_OP(llabs((ts[19] - ts[0]) / 19 - FIX_PERIOD_US), <, 1000);
	rt_capture_free(cap);
	return 0;
}

/* ---- live pipeline, shared by file and V4L2 cases ---- */

struct collect {
	struct rt_live_sample s[FIX_N * 2];
	_Atomic size_t n;
	int events[16];
	_Atomic size_t n_events;
	unsigned sleep_every;	/* slow callback: sleep each Nth sample */
	unsigned sleep_ms;
	int bad_order;
	size_t want;		/* stop once this many samples came, 0: wait */
	size_t want_after_replug;	/* ... or this many after a REPLUG */
	size_t at_replug;
	double fps_window_s;	/* 0: the default */
	struct frames_seen *frames;	/* on_frame too, when set */
};

/* What on_frame saw: each frame's stamp, size, a hash of its bytes, and
 * how many samples had been handed out before it. */
struct frames_seen {
	uint32_t	seq[FIX_N * 2];
	int64_t		ts[FIX_N * 2];
	size_t		size[FIX_N * 2];
	uint64_t	hash[FIX_N * 2];
	size_t		samples_before[FIX_N * 2];
	size_t		n;
	int		wrong_thread;
};

static uint64_t fnv1a(const uint8_t *p, size_t n)
{
	uint64_t h = 1469598103934665603ull;

	for (size_t i = 0; i < n; i++)
		h = (h ^ p[i]) * 1099511628211ull;
	return h;
}

static void on_sample(void *u, const struct rt_live_sample *s)
{
	struct collect *c = u;

	if (c->n && s->ts_us <= c->s[c->n - 1].ts_us)
		c->bad_order = 1;
	if (c->n < RT_ARRAY_SIZE(c->s))
		c->s[c->n++] = *s;
	if (c->sleep_every && c->n % c->sleep_every == 0)
		usleep(c->sleep_ms * 1000);
}

static void on_event(void *u, const struct rt_live_event *e)
{
	struct collect *c = u;

	if (e->kind == RT_LIVE_REPLUG)
		c->at_replug = c->n;
	if (c->n_events < RT_ARRAY_SIZE(c->events))
		c->events[c->n_events++] = (int)e->kind;
}

static void on_frame(void *u, const struct rt_frame *f)
{
	struct collect *c = u;
	struct frames_seen *fs = c->frames;
	char name[16] = "";

	pthread_getname_np(pthread_self(), name, sizeof(name));
	if (strcmp(name, "rt-analysis"))
		fs->wrong_thread = 1;
	if (fs->n == RT_ARRAY_SIZE(fs->seq))
		return;
	fs->seq[fs->n] = f->sequence;
	fs->ts[fs->n] = f->ts_us;
	fs->size[fs->n] = f->size;
	fs->hash[fs->n] = fnv1a(f->data, f->size);
	fs->samples_before[fs->n] = c->n;
	fs->n++;
}

static int count_events(const struct collect *c, int kind)
{
	int n = 0;

	for (size_t i = 0; i < c->n_events; i++)
		n += c->events[i] == kind;
	return n;
}

static int collected_enough(const struct collect *c)
{
	if (c->want && c->n >= c->want)
		return 1;
	return c->want_after_replug && c->at_replug &&
	       c->n >= c->at_replug + c->want_after_replug;
}

/* Runs a live pipeline over cap until the source ends, the collector has
 * what it wants, or ms pass. */
static void run_live(rt_capture *cap, struct collect *col, unsigned ring,
		     int ms, struct rt_live_stats *ret)
{
	struct rt_live_config lc;
	rt_live *l = NULL;

	rt_live_config_default(&lc);
	lc.ring_slots = ring;
	lc.on_sample = on_sample;
	lc.on_event = on_event;
	if (col->frames)
		lc.on_frame = on_frame;
	lc.user = col;
	if (col->fps_window_s > 0)
		lc.fps_window_s = col->fps_window_s;
	CHECK_EQ(rt_live_new(cap, &lc, &l), 0);
	CHECK_EQ(rt_live_start(l), 0);
	for (int t = 0; t < ms; t += 20)
		if (rt_live_wait(l, 20) == 0 || collected_enough(col))
			break;
	rt_live_stop(l);
	rt_live_get_stats(l, ret);
	rt_live_free(l);
}

static void check_motion(const struct collect *col)
{
	double moving = 0, still = 0;

	/* The square moves for frames 1..39 and rests for 41..59. */
	for (size_t i = 0; i < col->n; i++) {
		uint32_t k = col->s[i].sequence;

		CHECK(isfinite(col->s[i].means[0].m));
		if (k >= 5 && k < 35)
			moving += col->s[i].means[0].m;
		if (k >= 45 && k < 58)
			still += col->s[i].means[0].m;
	}
	CHECK(moving / 30 > 3 * (still / 13 + 1e-3));
}

static rt_capture *open_file(const char *path, int realtime)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;

	rt_capture_config_default(&c);
	c.device = path;
	c.realtime = realtime;
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	return cap;
}

/* Through the virtual device, the same clip gives the same signal as read
 * from the file: the same frames, pairs and means. */
static int sc_live_matches_file(void)
{
	static struct collect dev = { .want = FIX_N - 1 }, file;
	struct rt_live_stats st;
	rt_capture *cap = open_started("/dev/video0");

	rt_capture_stop(cap);
	run_live(cap, &dev, 16, 3000, &st);
	rt_capture_free(cap);
	CHECK_EQ(dev.bad_order, 0);
	CHECK_EQ(st.ring_drops, 0);
	CHECK_EQ(st.capture_drops, 0);
	CHECK_EQ(dev.n, FIX_N - 1);
	cap = open_file(getenv("RT_VV4L2_SOURCE"), 0);
	run_live(cap, &file, 16, 10000, &st);
	rt_capture_free(cap);
	CHECK_EQ(file.n, FIX_N - 1);
	for (size_t i = 0; i < dev.n && i + 1 < FIX_N; i++) {
		const struct rt_live_sample *a = &dev.s[i], *b = &file.s[i];

		CHECK_EQ(a->sequence, b->sequence);
		CHECK_EQ(a->ts_us - dev.s[0].ts_us, b->ts_us - file.s[0].ts_us);
		/* Same images, same intervals: the same numbers, exactly. */
		CHECK(!memcmp(a->means, b->means,
			      a->n_rois * sizeof(a->means[0])));
	}
	check_motion(&dev);
	/* Latency is measured on the device's monotonic stamps. */
	return 0;
}

/* Slow frames from the device come in bursts; a tiny ring and a slow
 * analysis drop the oldest waiting frames, counted, with gaps flagged and
 * timing intact. */
static int sc_live_ring_drops(void)
{
	static struct collect col = { .sleep_every = 5, .sleep_ms = 60,
				      .want = 40 };
	struct rt_live_stats st;
	rt_capture *cap = open_started("/dev/video0");
	size_t gaps = 0;

	rt_capture_stop(cap);
	run_live(cap, &col, 2, 1800, &st);
	rt_capture_free(cap);
	CHECK_OP(st.ring_drops, >, 0);
	CHECK_EQ(col.bad_order, 0);
	for (size_t i = 0; i < col.n; i++)
		gaps += col.s[i].gap;
	CHECK_OP(gaps, >, 0);
	CHECK_EQ(st.frames, st.analysed + st.ring_drops);
	CHECK_EQ(st.capture_drops, 0);
	return 0;
}

/* Every damaged frame through the live pipeline: truncated and flagged
 * ones skipped by the capture, garbled ones (whole JPEG, wrong data) by
 * the analysis; each counted, none gives a sample, the next is a gap. */
static int sc_live_bad_frames(void)
{
	static struct collect col = { .want = 60 };
	struct rt_live_stats st;
	rt_capture *cap = open_started("/dev/video0");
	size_t gaps = 0;

	rt_capture_stop(cap);
	run_live(cap, &col, 16, 3000, &st);
	rt_capture_free(cap);
	CHECK_EQ(st.errors, 4);		/* CORRUPT=10,20 TRUNCATE=30 ERROR=40 */
	CHECK_EQ(st.decode_errors, 2);
	CHECK_EQ(st.capture_drops, 0);
	for (size_t i = 0; i < col.n; i++) {
		uint32_t k = col.s[i].sequence;

		CHECK(k != 10 && k != 20 && k != 30 && k != 40);
		gaps += col.s[i].gap;
	}
	CHECK_EQ(gaps, 4);
	return 0;
}

/* Unplug and replug through the live pipeline: events in order, samples
 * on both sides, and no pair across the hole. */
static int sc_live_unplug(void)
{
	static struct collect col = { .want_after_replug = 10 };
	struct rt_live_stats st;
	rt_capture *cap = open_started("usb:1d6b:0102:RT-TEST-7");
	int seen_unplug = 0;

	rt_capture_stop(cap);
	run_live(cap, &col, 16, 2000, &st);
	rt_capture_free(cap);
	CHECK_EQ(count_events(&col, RT_LIVE_UNPLUG), 1);
	CHECK_EQ(count_events(&col, RT_LIVE_REPLUG), 1);
	CHECK_EQ(st.unplugs, 1);
	CHECK_EQ(st.reopens, 1);
	for (size_t i = 1; i < col.n; i++)
		if (col.s[i].sequence < col.s[i - 1].sequence) {
			seen_unplug = 1;	/* numbering restarted */
			CHECK_EQ(col.s[i].gap, 1);
		}
	CHECK_EQ(seen_unplug, 1);
	CHECK_EQ(col.bad_order, 0);
	return 0;
}

/* A dim room with auto exposure halves the rate: an FPS_LOW event. */
static int sc_live_fps_low(void)
{
	static struct collect col = { .fps_window_s = 1, .want = 40 };
	struct rt_capture_config c;
	struct rt_live_stats st;
	rt_capture *cap = NULL;

	base_config(&c, "/dev/video0");
	c.controls.auto_exposure_off = 0;
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	run_live(cap, &col, 16, 3000, &st);
	rt_capture_free(cap);
	CHECK_EQ(count_events(&col, RT_LIVE_FPS_LOW), 1);
	CHECK_OP(st.fps, <, 40);
	return 0;
}

/* Every frame reaches on_frame on the analysis thread, byte for byte as
 * the take holds it, before the sample it ends; each sample names its
 * pair's earlier frame. */
static int sc_live_frames(void)
{
	static struct frames_seen fs;
	static struct collect col = { .want = FIX_N - 1, .frames = &fs };
	struct rt_live_stats st;
	rt_capture *cap = open_started("/dev/video0");
	rt_rtv_reader *rd;
	struct rt_frame f;

	rt_capture_stop(cap);
	run_live(cap, &col, 16, 3000, &st);
	rt_capture_free(cap);
	CHECK_EQ(st.ring_drops, 0);
	CHECK_EQ(fs.wrong_thread, 0);
	CHECK_EQ(fs.n, FIX_N);
	CHECK_EQ(col.n, FIX_N - 1);
	CHECK_EQ(rt_rtv_open(getenv("RT_VV4L2_SOURCE"), &rd), 0);
	for (size_t k = 0; k < fs.n; k++) {
		CHECK_EQ(rt_rtv_next(rd, &f), 0);
		CHECK_EQ(fs.seq[k], k);
		CHECK_EQ(fs.size[k], f.size);
		CHECK(fs.hash[k] == fnv1a(f.data, f.size));
		if (k)
			CHECK_OP(fs.ts[k], >, fs.ts[k - 1]);
		/* Frame k ends sample k - 1: it came before that sample. */
		CHECK_OP(fs.samples_before[k], <=, k ? k - 1 : 0);
	}
	rt_rtv_close(rd);
	for (size_t i = 0; i < col.n; i++) {
		CHECK_EQ(col.s[i].ts_us, fs.ts[i + 1]);
		CHECK_EQ(col.s[i].first_ts_us, fs.ts[i]);
	}
	return 0;
}

/* The controls as the device holds them, read back: the daemon's
 * defaults (manual exposure at what auto exposure had chosen, 156, under
 * the 160 cap; focus locked), then a lower cap the device is set to, then
 * auto modes. The virtual camera keeps its state across opens, as a real
 * one does, and has no exposure_auto_priority control. */
static int sc_controls_readback(void)
{
	struct rt_capture_config c;
	struct rt_capture_readback rb;
	rt_capture *cap = NULL;

	base_config(&c, "/dev/video0");
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	CHECK_EQ(rt_capture_read_controls(cap, &rb), 0);
	CHECK_EQ(rb.auto_exposure_off, 1);
	CHECK_EQ(rb.exposure_100us, 156);
	CHECK_EQ(rb.focus_lock, 1);
	CHECK_EQ(rb.exposure_auto_priority, -1);
	rt_capture_free(cap);
	c.controls.exposure_max_100us = 100;
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	CHECK_EQ(rt_capture_read_controls(cap, &rb), 0);
	CHECK_EQ(rb.auto_exposure_off, 1);
	CHECK_EQ(rb.exposure_100us, 100);
	rt_capture_free(cap);
	c.controls.auto_exposure_off = 0;
	c.controls.focus_lock = 0;
	CHECK_EQ(rt_capture_open(&c, &cap), 0);
	CHECK_EQ(rt_capture_read_controls(cap, &rb), 0);
	CHECK_EQ(rb.auto_exposure_off, 0);
	CHECK_EQ(rb.focus_lock, 0);
	CHECK_EQ(rb.exposure_100us, 100);	/* inactive, still readable */
	rt_capture_free(cap);
	return 0;
}

struct reader {
	rt_capture	*cap;
	atomic_int	stop;
	int		ok;
	int		gone;
	int		other;
};

static void *reader_main(void *arg)
{
	struct reader *rd = arg;
	struct rt_capture_readback rb;

	while (!atomic_load(&rd->stop)) {
		int r = rt_capture_read_controls(rd->cap, &rb);

		rd->ok += r == 0;
		rd->gone += r == -ENODEV;
		rd->other += r != 0 && r != -ENODEV;
		usleep(300);
	}
	return NULL;
}

/* Another thread reads the controls while this one grabs, through the
 * unplug's teardown: answers until then, -ENODEV after, nothing else. */
static int sc_controls_concurrent(void)
{
	rt_capture *cap = open_started("/dev/video0");
	struct reader rd = { .cap = cap };
	struct rt_capture_readback rb;
	pthread_t t;
	int r = 0;

	CHECK_EQ(pthread_create(&t, NULL, reader_main, &rd), 0);
	for (int i = 0; i < 400; i++) {
		const struct rt_frame *f;

		r = rt_capture_grab(cap, &f);
		if (r == 0)
			rt_capture_release(cap, f);
		else if (r != -EAGAIN)
			break;
	}
	CHECK_EQ(r, -ENODEV);
	usleep(20000);
	atomic_store(&rd.stop, 1);
	pthread_join(t, NULL);
	CHECK_OP(rd.ok, >, 0);
	CHECK_OP(rd.gone, >, 0);
	CHECK_EQ(rd.other, 0);
	CHECK_EQ(rt_capture_read_controls(cap, &rb), -ENODEV);
	rt_capture_free(cap);
	return 0;
}

struct scenario {
	const char	*name;
	int		(*body)(void);
};

static const struct scenario scenarios[] = {
	{ "open_by_path", sc_open_by_path },
	{ "frames_match_fixture", sc_frames_match_fixture },
	{ "yuyv", sc_yuyv },
	{ "fmt_fallback", sc_fmt_fallback },
	{ "open_by_id", sc_open_by_id },
	{ "open_by_usb", sc_open_by_usb },
	{ "missing_node", sc_missing_node },
	{ "fps_coerced", sc_fps_coerced },
	{ "drops", sc_drops },
	{ "bad_frames", sc_bad_frames },
	{ "ts_backwards", sc_ts_backwards },
	{ "ts_step", sc_ts_step },
	{ "unplug_usb", sc_unplug_usb },
	{ "unplug_path", sc_unplug_path },
	{ "unplug_byid", sc_unplug_byid },
	{ "unplug_caps", sc_unplug_caps },
	{ "dim_manual", sc_dim_manual_keeps_rate },
	{ "live_matches_file", sc_live_matches_file },
	{ "live_ring_drops", sc_live_ring_drops },
	{ "live_unplug", sc_live_unplug },
	{ "live_bad_frames", sc_live_bad_frames },
	{ "live_fps_low", sc_live_fps_low },
	{ "live_frames", sc_live_frames },
	{ "controls_readback", sc_controls_readback },
	{ "controls_concurrent", sc_controls_concurrent },
};

static int run_child_scenario(const char *name)
{
	in_child = 1;
	for (size_t i = 0; i < RT_ARRAY_SIZE(scenarios); i++)
		if (!strcmp(scenarios[i].name, name))
			return scenarios[i].body() || child_failed;
	fprintf(stderr, "no scenario '%s'\n", name);
	return 2;
}

/* ---- parent side: spawn a scenario under the virtual device ---- */

static const char *preload_path(void)
{
	static char path[4096];
	const char *b = getenv("RT_BUILD");
	char rel[4096];

	snprintf(rel, sizeof(rel), "%s/libvv4l2.so", b && *b ? b : "build");
	if (!realpath(rel, path))
		fail_msg("%s missing: build it (make %s)", rel, rel);
	return path;
}

/* env: NULL-terminated "NAME=value" list; RT_VV4L2_SOURCE defaults to the
 * clean MJPEG take. */
static void run_scenario(const char *name, const char *const *env)
{
	const char *so = preload_path();
	pid_t pid = fork();
	int status = 0;

	assert_true(pid >= 0);
	if (pid == 0) {
		setenv("RT_VV4L2_SOURCE", fix_mjpeg, 1);
		setenv("RT_VV4L2_REALTIME", "1", 1);
		for (size_t i = 0; env && env[i]; i++)
			putenv((char *)env[i]);
		setenv("LD_PRELOAD", so, 1);
		/* Sanitized builds: the preload comes before the runtime. */
		setenv("ASAN_OPTIONS", "verify_asan_link_order=0", 0);
		execl("/proc/self/exe", "test_capture", "--scenario", name,
		      (char *)NULL);
		_exit(127);
	}
	for (int waited = 0; waitpid(pid, &status, WNOHANG) == 0; waited++) {
		if (waited > 600) {	/* 60 s */
			kill(pid, SIGKILL);
			waitpid(pid, &status, 0);
			fail_msg("scenario %s timed out", name);
		}
		usleep(100000);
	}
	if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
		fail_msg("scenario %s failed (status %d)", name, status);
}

#define ENV(...) ((const char *const[]){ __VA_ARGS__, NULL })

/* A fresh fake sysfs tree for each scenario. */
static const char *sysfs_var(void)
{
	static char env[600];
	static unsigned n;

	snprintf(env, sizeof(env), "RT_VV4L2_SYSFS=%s/sys%u", tmpdir, n++);
	return env;
}

static void v4l2_open_by_path(void **state)
{
	(void)state;
	run_scenario("open_by_path", NULL);
}

static void v4l2_every_frame_in_order(void **state)
{
	(void)state;
	run_scenario("frames_match_fixture", ENV("RT_VV4L2_REALTIME=0"));
}

static void v4l2_yuyv(void **state)
{
	static char src[600];

	(void)state;
	snprintf(src, sizeof(src), "RT_VV4L2_SOURCE=%s", fix_yuyv);
	run_scenario("yuyv", ENV(src));
}

static void v4l2_format_fallback(void **state)
{
	(void)state;
	run_scenario("fmt_fallback", NULL);
}

static void v4l2_open_by_id(void **state)
{
	(void)state;
	run_scenario("open_by_id",
		     ENV("RT_VV4L2_BYID=usb-RT_Test_Camera_RT-TEST-7-video-index0"));
}

static void v4l2_open_by_usb_identity(void **state)
{
	(void)state;
	run_scenario("open_by_usb", ENV(sysfs_var(), "RT_VV4L2_PATH=/dev/video2",
					"RT_VV4L2_USB=1d6b:0102:RT-TEST-7"));
}

static void v4l2_missing_node(void **state)
{
	(void)state;
	run_scenario("missing_node", NULL);
}

static void v4l2_fps_coerced_to_30(void **state)
{
	(void)state;
	run_scenario("fps_coerced", ENV("RT_VV4L2_MAX_FPS=30"));
}

static void v4l2_drops_counted(void **state)
{
	(void)state;
	run_scenario("drops", ENV("RT_VV4L2_REALTIME=0",
				  "RT_VV4L2_DROP=5,10-12"));
}

static void v4l2_bad_frames_skipped(void **state)
{
	(void)state;
	run_scenario("bad_frames", ENV("RT_VV4L2_REALTIME=0",
				       "RT_VV4L2_TRUNCATE=5,9",
				       "RT_VV4L2_ERROR=15"));
}

static void v4l2_ts_backwards(void **state)
{
	(void)state;
	run_scenario("ts_backwards", ENV("RT_VV4L2_TS_JUMP=20",
					 "RT_VV4L2_TS_JUMP_MS=-100"));
}

static void v4l2_ts_forward(void **state)
{
	(void)state;
	run_scenario("ts_backwards", ENV("RT_VV4L2_TS_JUMP=20",
					 "RT_VV4L2_TS_JUMP_MS=100"));
}

static void v4l2_ts_clock_step(void **state)
{
	(void)state;
	run_scenario("ts_step", ENV("RT_VV4L2_TS_JUMP=20-1000",
				    "RT_VV4L2_TS_JUMP_MS=-100"));
}

static void v4l2_unplug_usb(void **state)
{
	(void)state;
	run_scenario("unplug_usb", ENV(sysfs_var(), "RT_VV4L2_PATH=/dev/video0",
				       "RT_VV4L2_REPLUG_PATH=/dev/video3",
				       "RT_VV4L2_USB=1d6b:0102:RT-TEST-7",
				       "RT_VV4L2_UNPLUG_AT=30",
				       "RT_VV4L2_REPLUG_MS=300"));
}

static void v4l2_unplug_path(void **state)
{
	(void)state;
	run_scenario("unplug_path", ENV(sysfs_var(),
					"RT_VV4L2_REPLUG_PATH=/dev/video3",
					"RT_VV4L2_UNPLUG_AT=30",
					"RT_VV4L2_REPLUG_MS=300"));
}

static void v4l2_unplug_byid(void **state)
{
	(void)state;
	run_scenario("unplug_byid",
		     ENV("RT_VV4L2_BYID=usb-RT_Test_Camera_RT-TEST-7-video-index0",
			 "RT_VV4L2_REPLUG_PATH=/dev/video3",
			 "RT_VV4L2_UNPLUG_AT=30", "RT_VV4L2_REPLUG_MS=300"));
}

static void v4l2_unplug_by_card(void **state)
{
	(void)state;
	run_scenario("unplug_caps", ENV("RT_VV4L2_REPLUG_PATH=/dev/video3",
					"RT_VV4L2_UNPLUG_AT=30",
					"RT_VV4L2_REPLUG_MS=300"));
}

static void v4l2_dim_room_manual_exposure(void **state)
{
	(void)state;
	run_scenario("dim_manual", ENV("RT_VV4L2_DIM=1"));
}

static void live_v4l2_matches_file(void **state)
{
	(void)state;
	run_scenario("live_matches_file", ENV("RT_VV4L2_LOOP=0"));
}

static void live_v4l2_ring_drops(void **state)
{
	(void)state;
	run_scenario("live_ring_drops", ENV("RT_VV4L2_SLOW=every:10",
					    "RT_VV4L2_SLOW_MS=80"));
}

static void live_v4l2_bad_frames(void **state)
{
	(void)state;
	run_scenario("live_bad_frames", ENV("RT_VV4L2_CORRUPT=10,20",
					    "RT_VV4L2_TRUNCATE=30",
					    "RT_VV4L2_ERROR=40"));
}

static void live_v4l2_unplug(void **state)
{
	(void)state;
	run_scenario("live_unplug", ENV(sysfs_var(),
					"RT_VV4L2_REPLUG_PATH=/dev/video3",
					"RT_VV4L2_USB=1d6b:0102:RT-TEST-7",
					"RT_VV4L2_UNPLUG_AT=30",
					"RT_VV4L2_REPLUG_MS=300"));
}

static void live_v4l2_fps_low(void **state)
{
	(void)state;
	run_scenario("live_fps_low", ENV("RT_VV4L2_DIM=1"));
}

static void live_v4l2_frames_hook(void **state)
{
	(void)state;
	run_scenario("live_frames", ENV("RT_VV4L2_LOOP=0"));
}

static void v4l2_controls_readback(void **state)
{
	(void)state;
	run_scenario("controls_readback", NULL);
}

static void v4l2_controls_concurrent(void **state)
{
	(void)state;
	run_scenario("controls_concurrent", ENV("RT_VV4L2_UNPLUG_AT=40"));
}

/* ---- in-process: the file source ---- */

/* A file has no controls to read back: -ENOTSUP, said, not faked. */
static void file_controls_not_readable(void **state)
{
	struct rt_capture_readback rb;
	rt_capture *cap = open_file(fix_mjpeg, 0);

	(void)state;
	assert_int_equal(rt_capture_read_controls(cap, &rb), -ENOTSUP);
	rt_capture_free(cap);
}

static void file_rtv_every_frame(void **state)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct rt_capture_info in;
	const struct rt_frame *f;
	unsigned k = 0;
	int r;

	(void)state;
	rt_capture_config_default(&c);
	c.device = fix_mjpeg;
	assert_int_equal(rt_capture_open(&c, &cap), 0);
	rt_capture_get_info(cap, &in);
	assert_int_equal(in.kind, RT_CAPTURE_FILE);
	assert_int_equal(in.fmt, RT_PIX_MJPEG);
	assert_int_equal(in.width, FIX_W);
	assert_int_equal(in.height, FIX_H);
	assert_int_equal(llround(in.fps), 60);
	assert_int_equal(rt_capture_grab(cap, &f), -EINVAL);	/* not started */
	assert_int_equal(rt_capture_start(cap), 0);
	while ((r = rt_capture_grab(cap, &f)) == 0) {
		assert_int_equal(f->sequence, k);
		assert_int_equal(f->ts_us, FIX_TS(k));
		assert_int_equal(f->fmt, RT_PIX_MJPEG);
		rt_capture_release(cap, f);
		k++;
	}
	assert_int_equal(r, -EPIPE);
	assert_int_equal(k, FIX_N);
	rt_capture_get_info(cap, &in);
	assert_int_equal(in.frames, FIX_N);
	assert_int_equal(in.dropped + in.errors + in.bad_timestamps, 0);
	assert_int_equal(rt_capture_reopen(cap), -ENOTSUP);
	rt_capture_free(cap);
}

static void file_rtv_faults_counted(void **state)
{
	rt_capture *cap;
	struct rt_capture_info in;
	const struct rt_frame *f;
	int64_t last = INT64_MIN;
	unsigned n = 0;
	int r;

	(void)state;
	cap = open_file(fix_faulty, 0);
	assert_int_equal(rt_capture_start(cap), 0);
	while ((r = rt_capture_grab(cap, &f)) == 0) {
		assert_true(f->sequence != 20 && f->sequence != 30);
		assert_true(f->ts_us > last);
		last = f->ts_us;
		rt_capture_release(cap, f);
		n++;
	}
	assert_int_equal(r, -EPIPE);
	rt_capture_get_info(cap, &in);
	assert_int_equal(in.dropped, 1);	/* #10; skipped ones are not gaps */
	assert_int_equal(in.errors, 2);
	assert_int_equal(in.bad_timestamps, 1);
	assert_int_equal(n, FIX_N - 3);
	rt_capture_free(cap);
}

static void file_realtime_pacing(void **state)
{
	rt_capture *cap = open_file(fix_yuyv, 1);
	const struct rt_frame *f;
	struct timespec a, b;
	double s;

	(void)state;
	assert_int_equal(rt_capture_start(cap), 0);
	clock_gettime(CLOCK_MONOTONIC, &a);
	for (int k = 0; k < 31; k++) {
		assert_int_equal(rt_capture_grab(cap, &f), 0);
		assert_int_equal(f->fmt, RT_PIX_YUYV);
		rt_capture_release(cap, f);
	}
	clock_gettime(CLOCK_MONOTONIC, &b);
	s = (double)(b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) / 1e9;
	assert_true(s > 0.49 && s < 0.65);	/* 30 periods of 16.7 ms */
	rt_capture_free(cap);
}

static void file_missing_and_garbage(void **state)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	char path[600];
	FILE *f;

	(void)state;
	rt_capture_config_default(&c);
	c.device = "/nonexistent/take.rtv";
	assert_int_equal(rt_capture_open(&c, &cap), -ENOENT);
	snprintf(path, sizeof(path), "%s/garbage.mp4", tmpdir);
	f = fopen(path, "w");
	assert_non_null(f);
	fputs("this is not a video\n", f);
	fclose(f);
	c.device = path;
	assert_int_equal(rt_capture_open(&c, &cap), RT_EINPUT);
	assert_null(cap);
}

/* Any other video goes through OpenCV as gray frames. */
static void file_video_gray(void **state)
{
	const char *root = getenv("RT_SHARED");
	char path[4096];
	rt_capture *cap;
	struct rt_capture_info in;
	const struct rt_frame *f;
	int64_t last = INT64_MIN;

	(void)state;
	snprintf(path, sizeof(path), "%s/data/videos/plat.mp4",
		 root && *root ? root : "../shared");
	if (access(path, R_OK) != 0)
		fail_msg("missing test data %s (set RT_SHARED)", path);
	cap = open_file(path, 0);
	rt_capture_get_info(cap, &in);
	assert_int_equal(in.fmt, RT_PIX_GRAY);
	assert_true(in.width > 0 && in.height > 0 && in.fps > 0);
	assert_int_equal(rt_capture_start(cap), 0);
	for (uint32_t k = 0; k < 10; k++) {
		assert_int_equal(rt_capture_grab(cap, &f), 0);
		assert_int_equal(f->sequence, k);
		assert_int_equal(f->stride, in.width);
		assert_int_equal(f->size, (size_t)in.width * in.height);
		assert_true(f->ts_us > last);
		last = f->ts_us;
		rt_capture_release(cap, f);
	}
	rt_capture_free(cap);
}

static void dispatch_by_device_string(void **state)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;

	(void)state;
	assert_int_equal(rt_capture_backend_available(RT_CAPTURE_V4L2), 1);
	assert_int_equal(rt_capture_backend_available(RT_CAPTURE_FILE), 1);
	assert_string_equal(rt_capture_kind_name(RT_CAPTURE_V4L2), "v4l2");
	rt_capture_config_default(&c);
	assert_int_equal(c.n_buffers, 16);
	assert_int_equal(llround(c.fps), 60);
	/* No V4L2 here without the virtual device: a node is simply absent. */
	c.device = "/dev/video9";
	assert_int_equal(rt_capture_open(&c, &cap), -ENOENT);
	c.device = "usb:zz:01";
	assert_int_equal(rt_capture_open(&c, &cap), -EINVAL);
	c.device = "usb:1d6b:0102";
	c.sysfs_root = "/nonexistent";
	assert_int_equal(rt_capture_open(&c, &cap), -ENOENT);
	c.device = "";
	c.kind = RT_CAPTURE_FILE;
	assert_int_equal(rt_capture_open(&c, &cap), -EINVAL);
	assert_null(cap);
}

/* ---- in-process: the live pipeline over the file source ---- */

static void live_file_samples(void **state)
{
	static struct collect col;
	struct rt_live_stats st;
	rt_capture *cap = open_file(fix_mjpeg, 0);

	(void)state;
	run_live(cap, &col, 16, 20000, &st);
	rt_capture_free(cap);
	assert_int_equal(col.n, FIX_N - 1);
	assert_int_equal(col.bad_order, 0);
	assert_int_equal(count_events(&col, RT_LIVE_END), 1);
	assert_int_equal(st.frames, FIX_N);
	assert_int_equal(st.samples, FIX_N - 1);
	assert_int_equal(st.ring_drops + st.errors + st.capture_drops, 0);
	for (size_t i = 0; i < col.n; i++) {
		assert_int_equal(col.s[i].sequence, i + 1);
		assert_int_equal(col.s[i].gap, 0);
		assert_int_equal(col.s[i].n_rois, 3);
	}
	check_motion(&col);
	/* The square moves right, then left: vx changes sign, on the left
	 * half (where it is) much more than on the right. */
	assert_true(col.s[20].means[0].vx > 0);
	assert_true(col.s[70].means[0].vx < 0);
	assert_true(st.latency_p50_us > 0 && st.latency_p99_us >= st.latency_p50_us);
}

/* YUYV frames take the other decoder path to the same kind of signal. */
static void live_file_yuyv(void **state)
{
	static struct collect col;
	struct rt_live_stats st;
	rt_capture *cap = open_file(fix_yuyv, 0);

	(void)state;
	run_live(cap, &col, 4, 20000, &st);
	rt_capture_free(cap);
	assert_int_equal(col.n, FIX_N - 1);
	assert_int_equal(st.ring_drops + st.errors, 0);
	check_motion(&col);
	assert_true(col.s[20].means[0].vx > 0);
	assert_true(col.s[70].means[0].vx < 0);
}

static void live_file_faults(void **state)
{
	static struct collect col;
	struct rt_live_stats st;
	rt_capture *cap = open_file(fix_faulty, 0);
	size_t gaps = 0;

	(void)state;
	run_live(cap, &col, 16, 20000, &st);
	rt_capture_free(cap);
	assert_int_equal(st.capture_drops, 1);
	assert_int_equal(st.errors, 2);
	assert_int_equal(st.bad_timestamps, 1);
	assert_int_equal(col.bad_order, 0);
	for (size_t i = 0; i < col.n; i++)
		gaps += col.s[i].gap;
	assert_int_equal(gaps, 3);	/* after #10, #20 and #30 */
}

static void live_file_slow_analysis_drops(void **state)
{
	static struct collect col = { .sleep_every = 1, .sleep_ms = 3 };
	struct rt_live_stats st;
	rt_capture *cap = open_file(fix_mjpeg, 1);

	(void)state;
	/* Paced at 60 fps into a 2-slot ring, analysed at < 1/3 of that. */
	col.sleep_ms = 40;
	run_live(cap, &col, 2, 20000, &st);
	rt_capture_free(cap);
	assert_true(st.ring_drops > 0);
	assert_int_equal(st.frames, FIX_N);
	assert_int_equal(st.analysed + st.ring_drops, FIX_N);
	assert_int_equal(col.bad_order, 0);
}

int main(int argc, char **argv)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(dispatch_by_device_string),
		cmocka_unit_test(file_rtv_every_frame),
		cmocka_unit_test(file_rtv_faults_counted),
		cmocka_unit_test(file_realtime_pacing),
		cmocka_unit_test(file_missing_and_garbage),
		cmocka_unit_test(file_video_gray),
		cmocka_unit_test(live_file_samples),
		cmocka_unit_test(live_file_yuyv),
		cmocka_unit_test(live_file_faults),
		cmocka_unit_test(live_file_slow_analysis_drops),
		cmocka_unit_test(v4l2_open_by_path),
		cmocka_unit_test(v4l2_every_frame_in_order),
		cmocka_unit_test(v4l2_yuyv),
		cmocka_unit_test(v4l2_format_fallback),
		cmocka_unit_test(v4l2_open_by_id),
		cmocka_unit_test(v4l2_open_by_usb_identity),
		cmocka_unit_test(v4l2_missing_node),
		cmocka_unit_test(v4l2_fps_coerced_to_30),
		cmocka_unit_test(v4l2_drops_counted),
		cmocka_unit_test(v4l2_bad_frames_skipped),
		cmocka_unit_test(v4l2_ts_backwards),
		cmocka_unit_test(v4l2_ts_forward),
		cmocka_unit_test(v4l2_ts_clock_step),
		cmocka_unit_test(v4l2_unplug_usb),
		cmocka_unit_test(v4l2_unplug_path),
		cmocka_unit_test(v4l2_unplug_byid),
		cmocka_unit_test(v4l2_unplug_by_card),
		cmocka_unit_test(v4l2_dim_room_manual_exposure),
		cmocka_unit_test(live_v4l2_matches_file),
		cmocka_unit_test(live_v4l2_ring_drops),
		cmocka_unit_test(live_v4l2_bad_frames),
		cmocka_unit_test(live_v4l2_unplug),
		cmocka_unit_test(live_v4l2_fps_low),
		cmocka_unit_test(live_v4l2_frames_hook),
		cmocka_unit_test(v4l2_controls_readback),
		cmocka_unit_test(v4l2_controls_concurrent),
		cmocka_unit_test(file_controls_not_readable),
	};

	if (argc == 3 && !strcmp(argv[1], "--scenario"))
		return run_child_scenario(argv[2]);
	if (getenv("RT_TEST_FILTER"))	/* e.g. "live_*" */
		cmocka_set_test_filter(getenv("RT_TEST_FILTER"));
	return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
