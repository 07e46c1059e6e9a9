/* test_flow.c: the flow means (vision/flow.h) on synthetic translations: a
 * textured image shifted by known pixels per frame gives vx, vy of the
 * right sign (vy up-positive) and size in ROI widths per second, each ROI
 * on its own motion; the frame interval divides; resolution does not
 * matter; and the API's refusals. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "rt_test_data.h"
#include "vision/flow.h"

#define TW 1024		/* texture, larger than any frame plus its motion */
#define TH 1024

static uint8_t tex[TH][TW];

/* Smoothed noise: blobs a few pixels wide, the kind of texture DIS tracks
 * (no periodic pattern it could alias on). */
static void make_texture(void)
{
	static float a[TH][TW];

	rt_test_seed(42);
	for (int y = 0; y < TH; y++)
		for (int x = 0; x < TW; x++)
			a[y][x] = (float)rt_test_urand();
	for (int pass = 0; pass < 2; pass++)
		for (int y = 1; y < TH - 1; y++)
			for (int x = 1; x < TW - 1; x++)
				a[y][x] = (a[y - 1][x] + a[y + 1][x] + a[y][x - 1] +
					   a[y][x + 1] + 4 * a[y][x]) / 8;
	for (int y = 0; y < TH; y++)
		for (int x = 0; x < TW; x++) {
			float v = 128 + 600 * (a[y][x] - 0.5f);

			tex[y][x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
		}
}

static int setup(void **state)
{
	(void)state;
	make_texture();
	return 0;
}

/* Frame k of a w x h view: the left part (x < split) moves by (lx, ly)
 * px per frame, the rest by (rx, ry). Image y grows downward. */
static void frame(uint8_t *img, int w, int h, int k, int split, int lx,
		  int ly, int rx, int ry)
{
	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++) {
			int dx = x < split ? lx : rx, dy = x < split ? ly : ry;

			/* Content moving by +d shows, at x, what was at x - d. */
			img[y * w + x] = tex[200 + y - k * dy][200 + x - k * dx];
		}
}

/* Means of the last pair after n frames at 60 fps. */
static void run(enum rt_flow_preset p, int w, int h, const struct rt_roi *rois,
		size_t n_rois, int split, int lx, int ly, int rx, int ry,
		int64_t dt_us, struct rt_flow_means *out)
{
	uint8_t *img = malloc((size_t)w * h);
	struct rt_gray g = { img, (uint32_t)w, (uint32_t)h };
	rt_flow *f = NULL;

	assert_non_null(img);
	assert_int_equal(rt_flow_new(p, (uint32_t)w, (uint32_t)h, rois, n_rois, &f), 0);
	for (int k = 0; k < 4; k++) {
		frame(img, w, h, k, split, lx, ly, rx, ry);
		assert_int_equal(rt_flow_push(f, &g, 1000 + k * dt_us, out), k ? 1 : 0);
	}
	rt_flow_free(f);
	free(img);
}

/* ROI widths per second for px pixels per frame. */
static double widths_per_s(double px, double roi_w_px, int64_t dt_us)
{
	return px / roi_w_px / ((double)dt_us * 1e-6);
}

static void near(double got, double want, double rel)
{
	if (fabs(got - want) > rel * fabs(want))
		fail_msg("%g is not within %.0f%% of %g", got, 100 * rel, want);
}

static void uniform_translation_every_preset(void **state)
{
	(void)state;
	const enum rt_flow_preset all[] = {
		RT_FLOW_DIS_ULTRAFAST, RT_FLOW_DIS_FAST, RT_FLOW_DIS_MEDIUM,
		RT_FLOW_DIS_FINE, RT_FLOW_FARNEBACK,
	};
	struct rt_roi full[3];
	struct rt_flow_means m;
	const int64_t dt = 16667;

	rt_flow_default_rois(full);	/* the first is the whole frame */
	for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++) {
		/* Right by 3 px and up by 2 px (image y -2) per frame. */
		run(all[i], 256, 144, full, 1, 256, 3, -2, 3, -2, dt, &m);
		near(m.vx, widths_per_s(3, 256, dt), 0.15);
		near(m.vy, widths_per_s(2, 256, dt), 0.15);
		near(m.m, widths_per_s(sqrt(13.0), 256, dt), 0.15);
		/* Left and down. */
		run(all[i], 256, 144, full, 1, 256, -2, 1, -2, 1, dt, &m);
		near(m.vx, widths_per_s(-2, 256, dt), 0.15);
		near(m.vy, widths_per_s(-1, 256, dt), 0.2);
	}
}

static void each_roi_sees_its_own_motion(void **state)
{
	(void)state;
	/* The left half moves right, the right half moves down; ROIs keep
	 * 16 px off the seam, where the flow of both mixes. */
	const struct rt_roi rois[3] = {
		{ "full", 0, 0, 1, 1 },
		{ "a", 0, 0, 112.0 / 256, 1 },
		{ "b", 144.0 / 256, 0.25, 112.0 / 256, 0.5 },
	};
	struct rt_flow_means m[3];
	const int64_t dt = 16667;

	run(RT_FLOW_DIS_MEDIUM, 256, 144, rois, 3, 128, 4, 0, 0, 3, dt, m);
	near(m[1].vx, widths_per_s(4, 112, dt), 0.15);
	assert_true(fabs(m[1].vy) < 0.1 * m[1].vx);
	near(m[2].vy, widths_per_s(-3, 112, dt), 0.15);
	assert_true(fabs(m[2].vx) < 0.1 * fabs(m[2].vy));
	/* The whole frame: half of each, in whole-frame widths. */
	near(m[0].vx, widths_per_s(2, 256, dt), 0.2);
	near(m[0].vy, widths_per_s(-1.5, 256, dt), 0.2);
}

/* Same images, twice the interval: half the speed, exactly. */
static void the_interval_divides(void **state)
{
	(void)state;
	struct rt_roi r[3];
	struct rt_flow_means a[3], b[3];

	rt_flow_default_rois(r);
	run(RT_FLOW_DIS_ULTRAFAST, 256, 144, r, 3, 256, 2, 1, 2, 1, 10000, a);
	run(RT_FLOW_DIS_ULTRAFAST, 256, 144, r, 3, 256, 2, 1, 2, 1, 20000, b);
	for (int i = 0; i < 3; i++) {
		assert_true(fabs(a[i].m - 2 * b[i].m) < 1e-9 * a[i].m);
		assert_true(fabs(a[i].vx - 2 * b[i].vx) < 1e-9 * fabs(a[i].vx));
	}
}

/* Half the resolution, half the pixels of motion: the same ROI widths
 * per second. */
static void independent_of_resolution(void **state)
{
	(void)state;
	struct rt_roi r[3];
	struct rt_flow_means big, small;

	rt_flow_default_rois(r);
	run(RT_FLOW_DIS_FINE, 320, 180, r, 1, 320, 4, 2, 4, 2, 16667, &big);
	run(RT_FLOW_DIS_FINE, 160, 90, r, 1, 160, 2, 1, 2, 1, 16667, &small);
	near(small.vx, big.vx, 0.15);
	near(small.vy, big.vy, 0.15);
}

static void still_images_give_almost_nothing(void **state)
{
	(void)state;
	struct rt_roi r[3];
	struct rt_flow_means still, moving;

	rt_flow_default_rois(r);
	run(RT_FLOW_DIS_MEDIUM, 256, 144, r, 1, 256, 0, 0, 0, 0, 16667, &still);
	run(RT_FLOW_DIS_MEDIUM, 256, 144, r, 1, 256, 2, 0, 2, 0, 16667, &moving);
	assert_true(still.m < 0.02 * moving.m);
}

static void refusals_and_reset(void **state)
{
	(void)state;
	struct rt_roi r[RT_FLOW_MAX_ROIS + 1], def[3], bad;
	uint8_t img[64 * 32] = { 0 };
	struct rt_gray g = { img, 64, 32 }, wrong = { img, 32, 32 };
	struct rt_flow_means m[RT_FLOW_MAX_ROIS];
	rt_flow *f = NULL;

	rt_flow_default_rois(def);
	for (int i = 0; i <= RT_FLOW_MAX_ROIS; i++)
		r[i] = def[0];
	assert_int_equal(rt_flow_new(RT_FLOW_DIS_FAST, 64, 32, r, 0, &f), -EINVAL);
	assert_int_equal(rt_flow_new(RT_FLOW_DIS_FAST, 64, 32, r,
				     RT_FLOW_MAX_ROIS + 1, &f), -EINVAL);
	assert_int_equal(rt_flow_new(RT_FLOW_DIS_FAST, 8, 32, r, 1, &f), -EINVAL);
	assert_int_equal(rt_flow_new((enum rt_flow_preset)9, 64, 32, r, 1, &f), -EINVAL);
	bad = r[0];
	bad.w = 1.5;
	assert_int_equal(rt_flow_new(RT_FLOW_DIS_FAST, 64, 32, &bad, 1, &f), -EINVAL);
	bad = r[0];
	bad.x = NAN;
	assert_int_equal(rt_roi_check(&bad), -EINVAL);
	bad = r[0];
	strcpy(bad.name, "a b");
	assert_int_equal(rt_roi_check(&bad), -EINVAL);
	assert_null(f);

	assert_int_equal(rt_flow_new(RT_FLOW_DIS_FAST, 64, 32, r, 1, &f), 0);
	assert_int_equal(rt_flow_push(f, &g, 100, m), 0);
	assert_int_equal(rt_flow_push(f, &g, 100, m), -EINVAL);
	assert_int_equal(rt_flow_push(f, &g, 50, m), -EINVAL);
	assert_int_equal(rt_flow_push(f, &wrong, 200, m), -EINVAL);
	assert_int_equal(rt_flow_push(f, &g, 200, m), 1);
	rt_flow_reset(f);
	/* After a reset the next image starts a new pair, even if older. */
	assert_int_equal(rt_flow_push(f, &g, 150, m), 0);
	assert_int_equal(rt_flow_push(f, &g, 160, m), 1);
	rt_flow_free(f);
	rt_flow_free(NULL);
}

/* A one-pixel-wide ROI still covers a pixel; tiny ROIs are not empty. */
static void tiny_roi_covers_one_pixel(void **state)
{
	(void)state;
	const struct rt_roi r[1] = { { "dot", 0.5, 0.5, 1e-6, 1e-6 } };
	struct rt_flow_means m;

	run(RT_FLOW_DIS_ULTRAFAST, 64, 64, r, 1, 64, 1, 0, 1, 0, 16667, &m);
	assert_true(isfinite(m.m) && isfinite(m.vx) && isfinite(m.vy));
}

static void presets_by_name(void **state)
{
	(void)state;
	enum rt_flow_preset p;

	assert_int_equal(rt_flow_preset_parse("medium", &p), 0);
	assert_int_equal(p, RT_FLOW_DIS_MEDIUM);
	assert_int_equal(rt_flow_preset_parse("fine", &p), 0);
	assert_int_equal(p, RT_FLOW_DIS_FINE);
	assert_int_equal(rt_flow_preset_parse("Medium", &p), -EINVAL);
	assert_int_equal(rt_flow_preset_parse(NULL, &p), -EINVAL);
	assert_string_equal(rt_flow_preset_name(RT_FLOW_FARNEBACK), "farneback");
	assert_null(rt_flow_preset_name((enum rt_flow_preset)42));
	assert_int_equal(rt_flow_set_threads(0), -EINVAL);
	assert_int_equal(rt_flow_set_threads(1), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(uniform_translation_every_preset),
		cmocka_unit_test(each_roi_sees_its_own_motion),
		cmocka_unit_test(the_interval_divides),
		cmocka_unit_test(independent_of_resolution),
		cmocka_unit_test(still_images_give_almost_nothing),
		cmocka_unit_test(refusals_and_reset),
		cmocka_unit_test(tiny_roi_covers_one_pixel),
		cmocka_unit_test(presets_by_name),
	};

	return cmocka_run_group_tests(tests, setup, NULL);
}
