/* test_decode.c: camera frames to the analysis image (vision/decode.h):
 * exact box averages, uneven ratios, YUYV taking luma only, MJPEG scaled
 * decoding to each size, and damaged JPEGs (truncated, corrupted, padded,
 * with extraneous bytes) refused or tolerated without crashing. JPEGs are
 * made here with tjCompress2. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <turbojpeg.h>

#include "base/rt_err.h"
#include "rt_test_data.h"
#include "vision/decode.h"

/* A smooth texture: JPEG-friendly, and without detail near the reduced
 * images' Nyquist limit, where a two-stage reduction (scaled IDCT, then
 * box) and a one-stage box would alias differently. */
static uint8_t texture(uint32_t x, uint32_t y)
{
	double v = 128 + 45 * sin(x * 0.05) * cos(y * 0.07) +
		   25 * sin((x + 2 * y) * 0.03);

	return (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
}

static uint8_t *gray_image(uint32_t w, uint32_t h)
{
	uint8_t *p = malloc((size_t)w * h);

	assert_non_null(p);
	for (uint32_t y = 0; y < h; y++)
		for (uint32_t x = 0; x < w; x++)
			p[(size_t)y * w + x] = texture(x, y);
	return p;
}

/* JPEG of a tinted copy of the texture whose luma is the texture:
 * 0.299 * 19 = 0.114 * 50, so the red and blue shifts cancel in Y. */
static uint8_t *make_jpeg(uint32_t w, uint32_t h, unsigned long *ret_size)
{
	uint8_t *rgb = malloc((size_t)w * h * 3), *jpeg = NULL;
	tjhandle tj = tjInitCompress();

	assert_non_null(rgb);
	assert_non_null(tj);
	for (size_t i = 0; i < (size_t)w * h; i++) {
		uint8_t g = texture((uint32_t)(i % w), (uint32_t)(i / w));

		rgb[3 * i] = (uint8_t)(g + 19);
		rgb[3 * i + 1] = g;
		rgb[3 * i + 2] = (uint8_t)(g - 50);
	}
	assert_int_equal(tjCompress2(tj, rgb, (int)w, 0, (int)h, TJPF_RGB,
				     &jpeg, ret_size, TJSAMP_422, 85, 0), 0);
	tjDestroy(tj);
	free(rgb);
	return jpeg;
}

static void gray_ratio_two_is_the_exact_block_average(void **state)
{
	(void)state;
	enum { W = 64, H = 32 };
	uint8_t src[W * H];
	const struct rt_gray *g;
	rt_decoder *d;

	rt_test_seed(1);
	for (size_t i = 0; i < sizeof(src); i++)
		src[i] = (uint8_t)(rt_test_urand() * 256);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, W, H, W / 2, H / 2, &d), 0);
	assert_int_equal(rt_decoder_run(d, src, sizeof(src), 0, &g), 0);
	assert_int_equal(g->width, W / 2);
	assert_int_equal(g->height, H / 2);
	for (uint32_t y = 0; y < H / 2; y++)
		for (uint32_t x = 0; x < W / 2; x++) {
			unsigned s = src[2 * y * W + 2 * x] + src[2 * y * W + 2 * x + 1] +
				     src[(2 * y + 1) * W + 2 * x] +
				     src[(2 * y + 1) * W + 2 * x + 1];

			assert_int_equal(g->data[y * (W / 2) + x], (s + 2) / 4);
		}
	rt_decoder_free(d);
}

/* 6 -> 4 per axis: output 1 covers source 1.5-3.0, i.e. half of pixel 1
 * and all of pixel 2. Uniform stays uniform; a ramp stays a ramp. */
static void uneven_ratio_weighs_partial_pixels(void **state)
{
	(void)state;
	uint8_t src[6 * 6], flat[6 * 6];
	const struct rt_gray *g;
	rt_decoder *d;

	for (int y = 0; y < 6; y++)
		for (int x = 0; x < 6; x++) {
			src[y * 6 + x] = (uint8_t)(30 * x);
			flat[y * 6 + x] = 77;
		}
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, 6, 6, 4, 4, &d), 0);
	assert_int_equal(rt_decoder_run(d, src, sizeof(src), 0, &g), 0);
	/* Area means of 0, 30, ..., 150: (0 + 30 / 2) / 1.5, (30 / 2 + 60)
	 * / 1.5, (90 + 120 / 2) / 1.5, (120 / 2 + 150) / 1.5. */
	{
		const int want[4] = { 10, 50, 100, 140 };

		for (int y = 0; y < 4; y++)
			for (int x = 0; x < 4; x++)
				assert_true(abs(g->data[y * 4 + x] - want[x]) <= 1);
	}
	assert_int_equal(rt_decoder_run(d, flat, sizeof(flat), 0, &g), 0);
	for (int i = 0; i < 16; i++)
		assert_int_equal(g->data[i], 77);
	rt_decoder_free(d);
}

static void identity_copies_rows_past_the_stride(void **state)
{
	(void)state;
	enum { W = 20, H = 5, STRIDE = 32 };
	uint8_t src[STRIDE * H];
	const struct rt_gray *g;
	rt_decoder *d;

	memset(src, 0xee, sizeof(src));
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++)
			src[y * STRIDE + x] = (uint8_t)(y * W + x);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, W, H, W, H, &d), 0);
	assert_int_equal(rt_decoder_run(d, src, sizeof(src), STRIDE, &g), 0);
	for (int i = 0; i < W * H; i++)
		assert_int_equal(g->data[i], i);
	/* One byte short of the last row. */
	assert_int_equal(rt_decoder_run(d, src, STRIDE * (H - 1) + W - 1,
					STRIDE, &g), RT_EINPUT);
	assert_int_equal(rt_decoder_run(d, src, sizeof(src), W - 1, &g),
			 RT_EINPUT);
	rt_decoder_free(d);
}

/* YUYV gives exactly what GRAY gives on its Y plane, whatever U and V. */
static void yuyv_takes_luma_only(void **state)
{
	(void)state;
	enum { W = 1280, H = 720, OW = 320, OH = 180 };
	uint8_t *y = gray_image(W, H), *yuyv = malloc((size_t)W * H * 2);
	uint8_t out_gray[OW * OH];
	const struct rt_gray *g;
	rt_decoder *dg, *dy;

	assert_non_null(yuyv);
	rt_test_seed(2);
	for (size_t i = 0; i < (size_t)W * H; i++) {
		yuyv[2 * i] = y[i];
		yuyv[2 * i + 1] = (uint8_t)(rt_test_urand() * 256);
	}
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, W, H, OW, OH, &dg), 0);
	assert_int_equal(rt_decoder_new(RT_DECODE_YUYV, W, H, OW, OH, &dy), 0);
	assert_int_equal(rt_decoder_run(dg, y, (size_t)W * H, 0, &g), 0);
	memcpy(out_gray, g->data, sizeof(out_gray));
	assert_int_equal(rt_decoder_run(dy, yuyv, (size_t)W * H * 2, 0, &g), 0);
	assert_memory_equal(out_gray, g->data, sizeof(out_gray));
	assert_int_equal(rt_decoder_run(dy, yuyv, (size_t)W * H * 2 - 1, 0, &g),
			 RT_EINPUT);
	rt_decoder_free(dg);
	rt_decoder_free(dy);
	free(y);
	free(yuyv);
}

/* Mean |a - b| of the decoded JPEG against the box-reduced original. */
static double jpeg_error(uint32_t w, uint32_t h, uint32_t ow, uint32_t oh,
			 uint32_t want_sw, uint32_t want_sh)
{
	unsigned long size;
	uint8_t *jpeg = make_jpeg(w, h, &size), *src = gray_image(w, h);
	uint8_t *ref = malloc((size_t)ow * oh);
	const struct rt_gray *g;
	rt_decoder *dj, *dg;
	uint32_t sw, sh;
	double err = 0;

	assert_non_null(ref);
	assert_int_equal(rt_decoder_new(RT_DECODE_MJPEG, w, h, ow, oh, &dj), 0);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, w, h, ow, oh, &dg), 0);
	rt_decoder_scaled_size(dj, &sw, &sh);
	assert_int_equal(sw, want_sw);
	assert_int_equal(sh, want_sh);
	assert_int_equal(rt_decoder_run(dg, src, (size_t)w * h, 0, &g), 0);
	memcpy(ref, g->data, (size_t)ow * oh);
	assert_int_equal(rt_decoder_run(dj, jpeg, size, 0, &g), 0);
	assert_int_equal(g->width, ow);
	assert_int_equal(g->height, oh);
	for (size_t i = 0; i < (size_t)ow * oh; i++)
		err += abs(g->data[i] - ref[i]);
	assert_int_equal(rt_decoder_warnings(dj), 0);
	rt_decoder_free(dj);
	rt_decoder_free(dg);
	tjFree(jpeg);
	free(src);
	free(ref);
	return err / ((double)ow * oh);
}

static void mjpeg_scales_then_reduces_to_each_size(void **state)
{
	(void)state;
	/* 1/4 is exactly the analysis size: no box pass. */
	assert_true(jpeg_error(1280, 720, 320, 180, 320, 180) < 1.5);
	/* 1/4 (320x180), then a 1.25 box reduction. */
	assert_true(jpeg_error(1280, 720, 256, 144, 320, 180) < 1.5);
	/* 1/2 for 4:3. */
	assert_true(jpeg_error(640, 480, 320, 240, 320, 240) < 1.5);
	/* 1/8 would be 240 wide: 1/4 (480x270), then 1.5. */
	assert_true(jpeg_error(1920, 1080, 320, 180, 480, 270) < 1.5);
	/* No reduction at all. */
	assert_true(jpeg_error(320, 240, 320, 240, 320, 240) < 1.5);
}

/* A damaged frame is refused or decoded, never a crash. */
static void damaged_jpegs_are_refused_or_tolerated(void **state)
{
	(void)state;
	unsigned long size;
	uint8_t *jpeg = make_jpeg(640, 480, &size), *buf;
	const struct rt_gray *g;
	rt_decoder *d;
	int r;

	buf = malloc(size + 64);
	assert_non_null(buf);
	assert_int_equal(rt_decoder_new(RT_DECODE_MJPEG, 640, 480, 320, 240, &d), 0);
	/* Cut anywhere: no end-of-image marker. */
	for (unsigned long cut = 0; cut < size; cut += size / 7 + 1)
		assert_int_equal(rt_decoder_run(d, jpeg, cut, 0, &g), RT_EINPUT);
	assert_int_equal(rt_decoder_run(d, jpeg, size - 1, 0, &g), RT_EINPUT);
	/* Zero padding after the EOI is what some cameras send. */
	memcpy(buf, jpeg, size);
	memset(buf + size, 0, 64);
	assert_int_equal(rt_decoder_run(d, buf, size + 64, 0, &g), 0);
	/* A broken header: a fatal error. */
	memcpy(buf, jpeg, size);
	memset(buf + 2, 0x55, 40);
	assert_int_equal(rt_decoder_run(d, buf, size, 0, &g), RT_EINPUT);
	/* Garbage in the entropy-coded data: decoded or refused. */
	rt_test_seed(3);
	for (int k = 0; k < 20; k++) {
		memcpy(buf, jpeg, size);
		for (int i = 0; i < 30; i++)
			buf[size / 2 + (size_t)(rt_test_urand() * (size / 3))] =
				(uint8_t)(rt_test_urand() * 256);
		r = rt_decoder_run(d, buf, size, 0, &g);
		assert_true(r == 0 || r == RT_EINPUT);
	}
	/* Still decodes a good frame afterwards. */
	assert_int_equal(rt_decoder_run(d, jpeg, size, 0, &g), 0);
	rt_decoder_free(d);
	free(buf);
	tjFree(jpeg);
}

/* Bytes between the scan's end and EOI (more than the entropy decoder
 * reads ahead): libjpeg warns ("extraneous bytes before marker 0xd9");
 * the image is whole, so it is kept. */
static void extraneous_bytes_warn_and_decode(void **state)
{
	(void)state;
	enum { EXTRA = 200 };
	unsigned long size;
	uint8_t *jpeg = make_jpeg(320, 240, &size), *buf = malloc(size + EXTRA);
	const struct rt_gray *g;
	rt_decoder *d;

	assert_non_null(buf);
	memcpy(buf, jpeg, size - 2);
	memset(buf + size - 2, 0x12, EXTRA);
	memcpy(buf + size - 2 + EXTRA, "\xff\xd9", 2);
	assert_int_equal(rt_decoder_new(RT_DECODE_MJPEG, 320, 240, 160, 120, &d), 0);
	assert_int_equal(rt_decoder_run(d, buf, size + EXTRA, 0, &g), 0);
	assert_int_equal(rt_decoder_warnings(d), 1);
	rt_decoder_free(d);
	free(buf);
	tjFree(jpeg);
}

/* Stale bytes after the EOI (a camera's reused buffer): capture's check
 * (capture/check.c) hands such a frame on as whole, so the decoder takes
 * it too; it used to take zero padding only, and refused every frame of
 * such a camera (found by fuzz_jpeg). Past the window it is refused. */
static void stale_bytes_after_eoi_are_kept(void **state)
{
	enum { STALE = 37, FAR = 1100 };
	unsigned long size;
	uint8_t *jpeg = make_jpeg(320, 240, &size), *buf = malloc(size + FAR);
	const struct rt_gray *g;
	rt_decoder *d;

	(void)state;
	assert_non_null(buf);
	assert_int_equal(rt_decoder_new(RT_DECODE_MJPEG, 320, 240, 160, 120, &d), 0);
	memcpy(buf, jpeg, size);
	for (size_t i = 0; i < FAR; i++)
		buf[size + i] = (uint8_t)(0x11 + i % 200);
	assert_int_equal(rt_decoder_run(d, buf, size + STALE, 0, &g), 0);
	/* Stale bytes then zeros: the zeros do not count. */
	memset(buf + size + STALE, 0, FAR - STALE);
	assert_int_equal(rt_decoder_run(d, buf, size + FAR, 0, &g), 0);
	for (size_t i = STALE; i < FAR; i++)
		buf[size + i] = 0x42;
	assert_int_equal(rt_decoder_run(d, buf, size + FAR, 0, &g), RT_EINPUT);
	rt_decoder_free(d);
	free(buf);
	tjFree(jpeg);
}

static void a_jpeg_of_another_size_is_refused(void **state)
{
	(void)state;
	unsigned long size;
	uint8_t *jpeg = make_jpeg(640, 480, &size);
	const struct rt_gray *g = NULL;
	rt_decoder *d;

	assert_int_equal(rt_decoder_new(RT_DECODE_MJPEG, 1280, 720, 320, 180, &d), 0);
	assert_int_equal(rt_decoder_run(d, jpeg, size, 0, &g), RT_EINPUT);
	assert_null(g);
	rt_decoder_free(d);
	tjFree(jpeg);
}

static void bad_arguments(void **state)
{
	(void)state;
	rt_decoder *d = NULL;
	const struct rt_gray *g;
	uint8_t b[4] = { 0 };

	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, 100, 100, 101, 50, &d), -EINVAL);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, 100, 100, 50, 101, &d), -EINVAL);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, 0, 100, 0, 50, &d), -EINVAL);
	assert_int_equal(rt_decoder_new((enum rt_decode_fmt)7, 100, 100, 50, 50, &d), -EINVAL);
	assert_int_equal(rt_decoder_new(RT_DECODE_YUYV, 20000, 100, 50, 50, &d), -EINVAL);
	assert_null(d);
	assert_int_equal(rt_decoder_new(RT_DECODE_GRAY, 2, 2, 1, 1, &d), 0);
	assert_int_equal(rt_decoder_run(d, NULL, 4, 0, &g), -EINVAL);
	assert_int_equal(rt_decoder_run(d, b, 4, 0, &g), 0);
	rt_decoder_free(d);
	rt_decoder_free(NULL);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(gray_ratio_two_is_the_exact_block_average),
		cmocka_unit_test(uneven_ratio_weighs_partial_pixels),
		cmocka_unit_test(identity_copies_rows_past_the_stride),
		cmocka_unit_test(yuyv_takes_luma_only),
		cmocka_unit_test(mjpeg_scales_then_reduces_to_each_size),
		cmocka_unit_test(damaged_jpegs_are_refused_or_tolerated),
		cmocka_unit_test(extraneous_bytes_warn_and_decode),
		cmocka_unit_test(stale_bytes_after_eoi_are_kept),
		cmocka_unit_test(a_jpeg_of_another_size_is_refused),
		cmocka_unit_test(bad_arguments),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
