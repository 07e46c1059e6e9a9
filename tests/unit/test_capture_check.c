/* test_capture_check.c: the per-frame checks every capture backend
 * applies (capture/check.c): whole-JPEG test, raw frame sizes, sequence
 * gaps across a wrap, and the timestamp guard's rules (backwards, future,
 * a stepped clock, a source running ahead of the clock). */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "capture/check.h"

#define P 16667	/* 60 fps period, µs */

static void jpeg_whole_truncated_padded(void **state)
{
	static uint8_t j[4096];

	(void)state;
	memset(j, 0x55, sizeof(j));
	j[0] = 0xff;
	j[1] = 0xd8;
	j[3000] = 0xff;
	j[3001] = 0xd9;
	assert_int_equal(rt_jpeg_check(j, 3002), 0);
	/* Zero padding after EOI, as some cameras send: still whole. */
	memset(j + 3002, 0, 500);
	assert_int_equal(rt_jpeg_check(j, 3502), 0);
	/* Cut before EOI, or EOI too far back to be this frame's end. */
	assert_int_equal(rt_jpeg_check(j, 2000), -EBADMSG);
	assert_int_equal(rt_jpeg_check(j, 3002 + RT_JPEG_EOI_WINDOW + 10),
			 -EBADMSG);
	/* No SOI, or too small to hold the headers. */
	j[1] = 0x00;
	assert_int_equal(rt_jpeg_check(j, 3002), -EBADMSG);
	j[1] = 0xd8;
	j[60] = 0xff;
	j[61] = 0xd9;
	assert_int_equal(rt_jpeg_check(j, 62), -EBADMSG);
}

static void raw_sizes_and_flags(void **state)
{
	static uint8_t buf[64 * 48 * 2];
	struct rt_frame f = { buf, sizeof(buf), 64, 48, 128, RT_PIX_YUYV,
			      0, 0, 0 };

	(void)state;
	assert_int_equal(rt_frame_check(&f), 0);
	f.size--;
	assert_int_equal(rt_frame_check(&f), -EBADMSG);
	f.size++;
	f.flags = RT_FRAME_ERROR;
	assert_int_equal(rt_frame_check(&f), -EBADMSG);
	f.flags = 0;
	f.fmt = RT_PIX_GRAY;
	f.stride = 0;
	f.size = 64 * 48;
	assert_int_equal(rt_frame_check(&f), 0);
	f.size = 64 * 47;
	assert_int_equal(rt_frame_check(&f), -EBADMSG);
}

static void sequence_gaps_wrap(void **state)
{
	struct rt_seq_track t = { 0 };

	(void)state;
	assert_int_equal(rt_seq_gap(&t, UINT32_MAX - 1), 0);	/* first */
	assert_int_equal(rt_seq_gap(&t, UINT32_MAX), 0);
	assert_int_equal(rt_seq_gap(&t, 2), 2);		/* 0 and 1 lost */
	assert_int_equal(rt_seq_gap(&t, 3), 0);
	assert_int_equal(rt_seq_gap(&t, 0), 0);		/* restarted: resync */
	assert_int_equal(rt_seq_gap(&t, 5), 4);
}

/* One stamp through the guard. */
static int64_t feed(struct rt_ts_guard *g, uint32_t seq, int64_t raw,
		    int64_t now, int *bad)
{
	return rt_ts_guard_apply(g, raw, seq, now, bad);
}

static void ts_isolated_glitches(void **state)
{
	struct rt_ts_guard g;
	int64_t t0 = 1000000, out;
	int bad;

	(void)state;
	rt_ts_guard_init(&g, 60, 1);
	for (uint32_t k = 0; k < 10; k++) {
		out = feed(&g, k, t0 + k * P, t0 + k * P + 2000, &bad);
		assert_int_equal(bad, 0);
		assert_int_equal(out, t0 + k * P);
	}
	/* 100 ms backwards: replaced by where it should be. */
	out = feed(&g, 10, t0 + 10 * P - 100000, t0 + 10 * P + 2000, &bad);
	assert_int_equal(bad, 1);
	assert_int_equal(out, t0 + 10 * P);
	/* 100 ms into the future (later than now): replaced, never past now. */
	out = feed(&g, 11, t0 + 11 * P + 100000, t0 + 11 * P + 500, &bad);
	assert_int_equal(bad, 1);
	assert_true(out <= t0 + 11 * P + 500 && out > t0 + 10 * P);
	/* Back to normal, trusted again; a dropped frame counts periods. */
	out = feed(&g, 12, t0 + 12 * P, t0 + 12 * P + 2000, &bad);
	assert_int_equal(bad, 0);
	out = feed(&g, 15, t0 + 14 * P, t0 + 15 * P, &bad);	/* late stamp */
	assert_int_equal(bad, 0);
	/* An equal stamp is not later: replaced, order strict. */
	out = feed(&g, 16, t0 + 14 * P, t0 + 16 * P, &bad);
	assert_int_equal(bad, 1);
	assert_true(out > t0 + 14 * P);
}

static void ts_clock_step_rebases(void **state)
{
	struct rt_ts_guard g;
	int64_t t0 = 5000000, prev = 0, out;
	unsigned n_bad = 0;
	int bad;

	(void)state;
	rt_ts_guard_init(&g, 60, 1);
	for (uint32_t k = 0; k < 40; k++) {
		int64_t real = t0 + k * P;
		int64_t raw = k >= 10 ? real - 250000 : real;	/* steps back */

		out = feed(&g, k, raw, real + 1000, &bad);
		n_bad += bad;
		if (k)
			assert_true(out - prev > P - 1500 && out - prev < P + 1500);
		prev = out;
	}
	assert_int_equal(n_bad, RT_TS_REBASE);
	assert_int_equal(g.n_rebases, 1);
	assert_int_equal(g.rebased_by_us / 1000, 250);
}

static void ts_source_ahead_of_clock(void **state)
{
	struct rt_ts_guard g;
	int64_t t0 = 7000000, out;
	int bad;

	(void)state;
	/* A replay read as fast as it goes: stamps one period apart, the
	 * clock hardly moving. Kept as they are, order still checked. */
	rt_ts_guard_init(&g, 60, 1);
	for (uint32_t k = 0; k < 30; k++) {
		out = feed(&g, k, t0 + k * P, t0 + k * 100, &bad);
		assert_int_equal(bad, 0);
		assert_int_equal(out, t0 + k * P);
	}
	assert_int_equal(g.ahead_mode, 1);
	out = feed(&g, 30, t0 + 20 * P, t0 + 3000, &bad);
	assert_int_equal(bad, 1);
	assert_true(out > t0 + 29 * P);
	/* A camera glitching ahead after its first frames is not a replay. */
	rt_ts_guard_init(&g, 60, 1);
	for (uint32_t k = 0; k < 20; k++)
		feed(&g, k, t0 + k * P, t0 + k * P + 1000, &bad);
	feed(&g, 20, t0 + 21 * P, t0 + 20 * P + 1000, &bad);
	assert_int_equal(bad, 1);
	assert_int_equal(g.ahead_mode, 0);
}

static void ts_files_check_order_only(void **state)
{
	struct rt_ts_guard g;
	int bad;

	(void)state;
	rt_ts_guard_init(&g, 60, 0);
	/* Stamps from another boot, far "in the future" of now = 0. */
	assert_int_equal(feed(&g, 0, INT64_C(900000000000), 0, &bad),
			 INT64_C(900000000000));
	assert_int_equal(bad, 0);
	feed(&g, 1, INT64_C(900000000000) - 5, 0, &bad);
	assert_int_equal(bad, 1);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(jpeg_whole_truncated_padded),
		cmocka_unit_test(raw_sizes_and_flags),
		cmocka_unit_test(sequence_gaps_wrap),
		cmocka_unit_test(ts_isolated_glitches),
		cmocka_unit_test(ts_clock_step_rebases),
		cmocka_unit_test(ts_source_ahead_of_clock),
		cmocka_unit_test(ts_files_check_order_only),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
