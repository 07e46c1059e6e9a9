/* test_extract.c: frames to impulse signals (capture/extract.h): real clips
 * ($RT_SHARED/data/videos) give one finite sample per frame pair with the
 * documented columns, times and frame numbers; frame ranges and named
 * ROIs; a dropped frame is flagged; damaged MJPEG frames are skipped and
 * counted; a frame that decodes but is wrong on its own is told from
 * motion and dropped (vision/glitch.h); a synthetic stop lands on the
 * right samples; a source stuck on a bad frame ends, FIFOs and
 * directories are refused; errors. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cmocka.h>
#include <turbojpeg.h>

#include "base/rt_err.h"
#include "capture/extract.h"
#include "capture/rtv.h"
#include "rt_test_data.h"
#include "vision/glitch.h"

/* $RT_SHARED/data/videos/<name>; fails the test when it is missing. */
static const char *video(const char *name)
{
	static char path[4096];
	const char *root = getenv("RT_SHARED");

	snprintf(path, sizeof(path), "%s/data/videos/%s",
		 root && *root ? root : "../shared", name);
	if (access(path, R_OK) != 0)
		fail_msg("missing test data %s (set RT_SHARED)", path);
	return path;
}

static void check_table(const struct rt_extract_table *t)
{
	for (size_t i = 0; i < t->n; i++) {
		if (i)
			assert_true(t->t_s[i] > t->t_s[i - 1]);
		for (size_t c = 0; c < t->n_cols; c++)
			assert_true(isfinite(t->v[i * t->n_cols + c]));
		/* s is the whole frame's s_mag. */
		assert_true(t->v[i * t->n_cols] == t->v[i * t->n_cols + 1]);
	}
}

static void real_clip_default_setting(void **state)
{
	(void)state;
	static const char *names[] = {
		"s", "s_mag", "s_vy", "s_vx", "s_mag_left", "s_vy_left",
		"s_vx_left", "s_mag_right", "s_vy_right", "s_vx_right",
	};
	struct rt_extract_opts o;
	struct rt_extract_table t;
	double big = 0;

	rt_extract_opts_default(&o);
	assert_int_equal(rt_extract_file(video("plat.mp4"), &o, &t), 0);
	/* 109 frames: 108 pairs. */
	assert_int_equal(t.info.frames, 109);
	assert_int_equal(t.n, 108);
	assert_int_equal(t.n_cols, 10);
	for (size_t c = 0; c < 10; c++)
		assert_string_equal(t.names[c], names[c]);
	assert_int_equal(t.info.width, RT_EXTRACT_DEFAULT_WIDTH);
	assert_int_equal(t.info.height, RT_EXTRACT_DEFAULT_WIDTH * 9 / 16);
	assert_int_equal(t.info.preset, RT_EXTRACT_DEFAULT_PRESET);
	assert_int_equal(t.info.gaps, 0);
	assert_int_equal(t.info.skipped, 0);
	check_table(&t);
	/* Sample 0 sits between frames 0 and 1 (30 fps). */
	assert_true(fabs(t.t_s[0] - 0.5 / 30) < 0.002);
	for (size_t i = 0; i < t.n; i++) {
		assert_int_equal(t.frame[i], i);
		big = fmax(big, fabs(t.v[i * t.n_cols]));
	}
	/* The taps move the hand: a real impulse, not noise. */
	assert_true(big > 1.0);
	assert_int_equal(rt_extract_table_column(&t, "s_vy_right"), 8);
	assert_int_equal(rt_extract_table_column(&t, "nope"), -ENOENT);
	rt_extract_table_clear(&t);
}

static void frame_range_and_named_rois(void **state)
{
	(void)state;
	struct rt_extract_opts o;
	struct rt_extract_table t;

	rt_extract_opts_default(&o);
	o.preset = RT_FLOW_DIS_ULTRAFAST;
	o.width = 160;
	o.first_frame = 10;
	o.last_frame = 40;
	o.n_rois = 1;
	assert_int_equal(rt_extract_parse_roi("hand=0.25,0.1,0.5,0.6", &o.rois[0]), 0);
	assert_int_equal(rt_extract_file(video("plat.mp4"), &o, &t), 0);
	assert_int_equal(t.n, 30);
	assert_int_equal(t.n_cols, 7);
	assert_string_equal(t.names[4], "s_mag_hand");
	assert_string_equal(t.names[6], "s_vx_hand");
	assert_int_equal(t.info.height, 90);
	/* Times and frames count from the first frame used. */
	assert_true(fabs(t.t_s[0] - 0.5 / 30) < 0.002);
	assert_int_equal(t.frame[0], 0);
	assert_int_equal(t.frame[29], 29);
	check_table(&t);
	rt_extract_table_clear(&t);
}

/* close_startup has no frame at 33 ms: frames 0 and 1 are 67 ms apart. */
static void a_dropped_frame_is_flagged(void **state)
{
	(void)state;
	struct rt_extract_opts o;
	struct rt_extract_table t;

	rt_extract_opts_default(&o);
	o.preset = RT_FLOW_DIS_ULTRAFAST;
	o.width = 160;
	o.last_frame = 20;
	assert_int_equal(rt_extract_file(video("close_startup.mp4"), &o, &t), 0);
	assert_int_equal(t.n, 20);
	/* Sample 0 is that pair; sample 1's derivative uses it. */
	assert_int_equal(t.gap[0], 1);
	assert_int_equal(t.gap[1], 1);
	assert_int_equal(t.gap[2], 0);
	assert_int_equal(t.info.gaps, 2);
	/* The pair's midpoint, on the real times. */
	assert_true(fabs(t.t_s[0] - 1.0 / 30) < 0.003);
	rt_extract_table_clear(&t);
}

static void roi_syntax(void **state)
{
	(void)state;
	struct rt_roi r;

	assert_int_equal(rt_extract_parse_roi("a=0,0,1,1", &r), 0);
	assert_string_equal(r.name, "a");
	assert_int_equal(rt_extract_parse_roi("left_hand=0.5,0.25,0.5,0.75", &r), 0);
	assert_true(r.x == 0.5 && r.y == 0.25 && r.w == 0.5 && r.h == 0.75);
	assert_int_equal(rt_extract_parse_roi("=0,0,1,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a=0,0,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a=0,0,1,1,", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a=0,0,1,x", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a=0.6,0,0.5,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a=0,0,0,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("full=0,0,1,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a,b=0,0,1,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("abcdefghijklmnop=0,0,1,1", &r), -EINVAL);
	assert_int_equal(rt_extract_parse_roi("a", &r), -EINVAL);
}

/* ---- synthetic frames ---- */

enum { W = 192, H = 108, TW = 512 };

static uint8_t tex[TW][TW];

/* The view at offset off (px) into the texture. */
static void view(uint8_t *img, int off)
{
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++)
			img[y * W + x] = tex[100 + y][100 + x - off];
}

/* Moves 3 px a frame for frames 0..9, then stands still: the magnitude
 * drops between pairs 8 and 9, so the largest |s| is at sample 8 or 9,
 * negative, about -m / (2 h). */
static void a_stop_lands_on_its_samples(void **state)
{
	(void)state;
	const double h = 1.0 / 60;
	struct rt_extract_source src = { RT_PIX_GRAY, W, H, 60, 0 };
	struct rt_extract_opts o;
	struct rt_extract_sample s[32];
	static uint8_t img[W * H];
	struct rt_frame f = { .data = img, .size = sizeof(img), .width = W,
			      .height = H, .fmt = RT_PIX_GRAY };
	rt_extractor *x = NULL;
	size_t n = 0, lo = 0;
	int r;

	rt_test_texture(&tex[0][0], TW, 5);
	rt_extract_opts_default(&o);
	o.preset = RT_FLOW_DIS_FINE;
	assert_int_equal(rt_extractor_new(&o, &src, &x), 0);
	for (int k = 0; k < 20; k++) {
		view(img, 3 * (k < 10 ? k : 9));
		f.ts_us = 1000000 + (int64_t)llround(k * h * 1e6);
		f.sequence = (uint32_t)(7 + k);
		r = rt_extractor_push(x, &f, &s[n]);
		/* Three frames before the first sample. */
		assert_int_equal(r, k < 3 ? 0 : 1);
		n += (size_t)r;
	}
	assert_int_equal(rt_extractor_flush(x, &s[n]), 1);
	assert_int_equal(rt_extractor_flush(x, &s[n + 1]), 1);
	assert_int_equal(rt_extractor_flush(x, &s[n + 2]), 0);
	n += 2;
	assert_int_equal(n, 19);
	for (size_t i = 0; i < n; i++) {
		assert_int_equal(s[i].frame, i);
		assert_int_equal(s[i].gap, 0);
		if (fabs(s[i].v[0]) > fabs(s[lo].v[0]))
			lo = i;
	}
	assert_true(lo == 8 || lo == 9);
	/* m before the stop: 3 px / frame in 192-px widths. */
	assert_true(s[lo].v[0] < 0);
	assert_true(fabs(s[lo].v[0] + (3.0 / W / h) / (2 * h)) <
		    0.2 * (3.0 / W / h) / (2 * h));
	rt_extractor_free(x);
}

/* The small extractor of the skipped-frame tests: ultrafast, 96 wide. */
static rt_extractor *small_extractor(enum rt_pixfmt fmt)
{
	struct rt_extract_source src = { fmt, W, H, 60, 0 };
	struct rt_extract_opts o;
	rt_extractor *x = NULL;

	rt_test_texture(&tex[0][0], TW, 5);
	rt_extract_opts_default(&o);
	o.preset = RT_FLOW_DIS_ULTRAFAST;
	o.width = 96;
	assert_int_equal(rt_extractor_new(&o, &src, &x), 0);
	return x;
}

/* 12 frames, frame 6 skipped: 11 used, 10 samples, the pair 5 -> 7 is
 * sample 5 (frame 5), and samples 4 to 6 (which use it) are gaps. */
static void check_frame_6_skipped(rt_extractor *x,
				  const struct rt_extract_sample *s, size_t n)
{
	struct rt_extract_info info;

	rt_extractor_get_info(x, &info);
	assert_int_equal(info.frames, 11);
	assert_int_equal(n, 10);
	assert_int_equal(s[5].frame, 5);
	assert_int_equal(s[6].frame, 7);
	for (size_t i = 0; i < n; i++)
		assert_int_equal(s[i].gap, i >= 4 && i <= 6);
	assert_int_equal(info.gaps, 3);
}

/* MJPEG frames; frame 6 arrives truncated and is skipped: the pair
 * around it spans two periods and is flagged. */
static void damaged_mjpeg_frames_are_skipped(void **state)
{
	(void)state;
	struct rt_extract_sample s[16];
	struct rt_extract_info info;
	static uint8_t img[W * H];
	tjhandle tj = tjInitCompress();
	rt_extractor *x = small_extractor(RT_PIX_MJPEG);
	size_t n = 0;

	for (int k = 0; k < 12; k++) {
		unsigned char *jpeg = NULL;
		unsigned long size = 0;
		struct rt_frame f = { .width = W, .height = H,
				      .fmt = RT_PIX_MJPEG,
				      .ts_us = 16667 * (int64_t)k,
				      .sequence = (uint32_t)k };
		int r;

		view(img, 2 * k);
		assert_int_equal(tjCompress2(tj, img, W, 0, H, TJPF_GRAY, &jpeg,
					     &size, TJSAMP_GRAY, 80, 0), 0);
		f.data = jpeg;
		f.size = k == 6 ? size / 2 : size;
		r = rt_extractor_push(x, &f, &s[n]);
		if (k == 6)
			assert_int_equal(r, RT_EINPUT);
		else
			n += (size_t)(r == 1);
		tjFree(jpeg);
	}
	while (rt_extractor_flush(x, &s[n]) == 1)
		n++;
	rt_extractor_get_info(x, &info);
	assert_int_equal(info.skipped, 1);
	check_frame_6_skipped(x, s, n);
	rt_extractor_free(x);
	tjDestroy(tj);
}

/* img plus d grey levels from row y0 down (clamped): the brightness a
 * garbled JPEG's wrong DC gives every block after the damage. */
static void shift_from(uint8_t *img, int y0, int d)
{
	for (int y = y0; y < H; y++)
		for (int x = 0; x < W; x++) {
			int v = img[y * W + x] + d;

			img[y * W + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
		}
}

/* vision/glitch.h on its own: damage is told from motion, flicker and a
 * fast jump. */
static void glitch_test_tells_damage_from_motion(void **state)
{
	(void)state;
	static uint8_t a[W * H], b[W * H], c[W * H];
	struct rt_gray p = { a, W, H }, k = { b, W, H }, n = { c, W, H };

	rt_test_texture(&tex[0][0], TW, 5);
	view(a, 0);
	view(b, 3);
	view(c, 6);
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 0);	/* motion */
	view(b, 30);
	view(c, 60);
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 0);	/* a jump */
	view(b, 0);
	view(c, 0);
	shift_from(b, 0, 40);
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 0);	/* flicker */
	view(b, 0);
	shift_from(b, H / 2, 40);
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 1);	/* wrong DC */
	view(b, 0);
	shift_from(b, H * 3 / 4, 40);	/* a quarter of the picture: too little */
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 0);
	for (int i = W * H / 3; i < W * H; i++)		/* scrambled */
		b[i] = (uint8_t)(rt_test_urand() * 255);
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 1);
	k.width = W - 8;	/* sizes differ: never */
	assert_int_equal(rt_glitch_frame(&p, &k, &n), 0);
}

/* A still background and a 32-px patch of another part of the texture
 * moving 3 px a frame: a hand before a wall. */
static void scene(uint8_t *img, int k)
{
	view(img, 0);
	for (int y = 30; y < 62; y++)
		for (int x = 0; x < 32; x++)
			img[y * W + 20 + 3 * k + x] = tex[300 + y][300 + x];
}

/* Gray frames of scene(); frame 6 decodes but its lower half is 40 grey
 * levels too bright: dropped as damaged, the pair around it spans two
 * periods and is flagged, as for a frame that never came. (A glitch while
 * the whole picture moves, a pan, is not seen: glitch.h.) */
static void a_damaged_frame_is_dropped(void **state)
{
	(void)state;
	struct rt_extract_sample s[16];
	struct rt_extract_info info;
	static uint8_t img[W * H];
	struct rt_frame f = { .data = img, .size = sizeof(img), .width = W,
			      .height = H, .fmt = RT_PIX_GRAY };
	rt_extractor *x = small_extractor(RT_PIX_GRAY);
	size_t n = 0;

	for (int k = 0; k < 12; k++) {
		scene(img, k);
		if (k == 6)
			shift_from(img, H / 2, 40);
		f.ts_us = 16667 * (int64_t)k;
		f.sequence = (uint32_t)k;
		n += (size_t)(rt_extractor_push(x, &f, &s[n]) == 1);
	}
	while (rt_extractor_flush(x, &s[n]) == 1)
		n++;
	rt_extractor_get_info(x, &info);
	assert_int_equal(info.damaged, 1);
	assert_int_equal(info.skipped, 0);
	check_frame_6_skipped(x, s, n);
	rt_extractor_free(x);
}

/* A recorded take (.rtv) read back through the capture file backend: its
 * stored stamps and sequence numbers; the truncated frame is skipped by
 * the backend and counted. */
static void recorded_take_through_the_file_backend(void **state)
{
	(void)state;
	const char *dir = getenv("TMPDIR");
	char path[4096];
	struct rt_rtv_header h = { RT_PIX_MJPEG, W, H, 60, 1, 0 };
	struct rt_extract_opts o;
	struct rt_extract_table t;
	static uint8_t img[W * H];
	tjhandle tj = tjInitCompress();
	rt_rtv_writer *w = NULL;
	int fd;

	snprintf(path, sizeof(path), "%s/rt-test-extract-XXXXXX",
		 dir && *dir ? dir : "/tmp");
	fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	rt_test_texture(&tex[0][0], TW, 5);
	assert_int_equal(rt_rtv_create(path, &h, &w), 0);
	for (int k = 0; k < 12; k++) {
		unsigned char *jpeg = NULL;
		unsigned long size = 0;
		struct rt_frame f = { .width = W, .height = H,
				      .fmt = RT_PIX_MJPEG,
				      .ts_us = 5000000 + 16667 * (int64_t)k,
				      .sequence = (uint32_t)(100 + k) };

		view(img, 2 * k);
		assert_int_equal(tjCompress2(tj, img, W, 0, H, TJPF_GRAY, &jpeg,
					     &size, TJSAMP_GRAY, 80, 0), 0);
		f.data = jpeg;
		f.size = k == 6 ? size / 2 : size;
		assert_int_equal(rt_rtv_append(w, &f), 0);
		tjFree(jpeg);
	}
	assert_int_equal(rt_rtv_finish(w), 0);
	rt_extract_opts_default(&o);
	o.preset = RT_FLOW_DIS_ULTRAFAST;
	o.width = 96;
	assert_int_equal(rt_extract_file(path, &o, &t), 0);
	unlink(path);
	assert_int_equal(t.info.src.fmt, RT_PIX_MJPEG);
	assert_int_equal(t.info.skipped, 1);
	assert_int_equal(t.n, 10);
	assert_true(fabs(t.t_s[0] - 0.5 / 60) < 1e-6);
	assert_int_equal(t.frame[5], 5);
	assert_int_equal(t.frame[6], 7);
	assert_int_equal(t.gap[5], 1);
	check_table(&t);
	rt_extract_table_clear(&t);
	tjDestroy(tj);
}

/* A source stuck on one bad frame (RT_EINPUT without moving on): the
 * driver gives up after RT_EXTRACT_MAX_BAD of them instead of spinning. */
static int stuck_next(void *ctx, struct rt_frame *ret)
{
	(void)ret;
	++*(long *)ctx;
	return RT_EINPUT;
}

static void a_stuck_source_ends(void **state)
{
	(void)state;
	struct rt_extract_source src = { RT_PIX_GRAY, 64, 48, 30, 0 };
	struct rt_extract_opts o;
	struct rt_extract_table t = { 0 };
	long calls = 0;

	rt_extract_opts_default(&o);
	assert_int_equal(rt_extract_frames(stuck_next, &calls, &src, &o, &t),
			 RT_EINPUT);
	assert_int_equal(calls, RT_EXTRACT_MAX_BAD);
	assert_null(t.t_s);
}

/* A FIFO (a plain open waits for a writer forever) and a directory are
 * refused before anything reads them. */
static void not_regular_refused(void **state)
{
	(void)state;
	const char *dir = getenv("TMPDIR");
	char path[4096];
	struct rt_extract_opts o;
	struct rt_extract_table t = { 0 };

	snprintf(path, sizeof(path), "%s/rt-test-extract-fifo-%d.rtv",
		 dir && *dir ? dir : "/tmp", (int)getpid());
	assert_int_equal(mkfifo(path, 0600), 0);
	rt_extract_opts_default(&o);
	assert_int_equal(rt_extract_file(path, &o, &t), RT_ENOTREG);
	unlink(path);
	assert_int_equal(rt_extract_file("/", &o, &t), -EISDIR);
}

static void errors(void **state)
{
	(void)state;
	struct rt_extract_opts o;
	struct rt_extract_table t = { 0 };
	struct rt_extract_source src = { RT_PIX_GRAY, 100, 100, 30, 0 };
	rt_extractor *x = NULL;

	rt_extract_opts_default(&o);
	assert_int_equal(rt_extract_file("/nonexistent/clip.mp4", &o, &t), -ENOENT);
	/* Not a video. */
	assert_int_equal(rt_extract_file(video("plat.signals.csv"), &o, &t),
			 RT_EINPUT);
	/* Two frames make one sample: too short for a signal. */
	o.preset = RT_FLOW_DIS_ULTRAFAST;
	o.width = 160;
	o.last_frame = 1;
	assert_int_equal(rt_extract_file(video("plat.mp4"), &o, &t), RT_ESHORT);
	assert_null(t.t_s);
	/* Analysis larger than the input, bad range, reserved ROI name. */
	rt_extract_opts_default(&o);
	o.width = 200;
	assert_int_equal(rt_extractor_new(&o, &src, &x), -EINVAL);
	rt_extract_opts_default(&o);
	o.first_frame = 5;
	o.last_frame = 4;
	assert_int_equal(rt_extractor_new(&o, &src, &x), -EINVAL);
	rt_extract_opts_default(&o);
	o.n_rois = 2;
	o.rois[0] = (struct rt_roi){ "a", 0, 0, 1, 1 };
	o.rois[1] = (struct rt_roi){ "a", 0, 0, 0.5, 1 };
	assert_int_equal(rt_extractor_new(&o, &src, &x), -EINVAL);
	assert_null(x);
	rt_extractor_free(NULL);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(real_clip_default_setting),
		cmocka_unit_test(frame_range_and_named_rois),
		cmocka_unit_test(a_dropped_frame_is_flagged),
		cmocka_unit_test(roi_syntax),
		cmocka_unit_test(a_stop_lands_on_its_samples),
		cmocka_unit_test(damaged_mjpeg_frames_are_skipped),
		cmocka_unit_test(glitch_test_tells_damage_from_motion),
		cmocka_unit_test(a_damaged_frame_is_dropped),
		cmocka_unit_test(recorded_take_through_the_file_backend),
		cmocka_unit_test(a_stuck_source_ends),
		cmocka_unit_test(not_regular_refused),
		cmocka_unit_test(errors),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
