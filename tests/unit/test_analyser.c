/* test_analyser.c: the one analyser (analysis/analyser.h) on synthetic
 * gray frames: one pair per consecutive frame pair, out one frame late
 * (the glitch hold), dated at the midpoint; each kind of gap in its one
 * definition (a sequence skip, an interval over 1.5 periods, an
 * undecodable frame, a pause over max_gap_s, a restart) flags exactly the
 * pair it concerns; reset does not flag; a timestamp out of order changes
 * nothing; the size rule. And the derivative stage (analysis/deriv.h):
 * a sample is a gap when its pair or a neighbour is. Costs: ~150 flows of
 * 96x54 images, well under a second. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "analysis/analyser.h"
#include "analysis/deriv.h"
#include "base/rt_err.h"
#include "rt_test_data.h"

#define W	96
#define H	54
#define TW	256
#define PERIOD	16667

static uint8_t tex[TW][TW];
static uint8_t img[W * H];

/* The view moves 2 px a frame: steady motion, no glitch. */
static void view(int k)
{
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++)
			img[y * W + x] = tex[60 + y][120 + x - 2 * (k % 40)];
}

static rt_analyser *make(void)
{
	struct rt_analyser_config c = {
		.fmt = RT_DECODE_GRAY, .width = W, .height = H, .fps = 60,
		.analysis_width = W, .preset = RT_FLOW_DIS_ULTRAFAST,
	};
	rt_analyser *a = NULL;

	c.n_rois = rt_flow_default_rois(c.rois);
	assert_int_equal(rt_analyser_new(&c, &a), 0);
	return a;
}

struct run {
	struct rt_analysis_pair p[64];
	size_t n;
};

/* Frame k (its picture), stamped ts, numbered seq; a short frame when
 * broken (it does not decode). */
static int push(rt_analyser *a, struct run *R, int k, int64_t ts,
		uint32_t seq, int broken)
{
	struct rt_analysis_frame f = { .data = img,
				       .size = broken ? 10 : sizeof(img),
				       .ts_us = ts, .sequence = seq, .tag = k };
	int r;

	view(k);
	r = rt_analyser_push(a, &f, &R->p[R->n]);
	if (r == 1)
		R->n++;
	return r;
}

static void settle(rt_analyser *a, struct run *R)
{
	if (rt_analyser_settle(a, &R->p[R->n]) == 1)
		R->n++;
}

static size_t count_gaps(const struct run *R)
{
	size_t g = 0;

	for (size_t i = 0; i < R->n; i++)
		g += (size_t)(R->p[i].gap != 0);
	return g;
}

static void pairs_dated_one_frame_late(void **state)
{
	static struct run R;
	rt_analyser *a = make();

	(void)state;
	rt_test_texture(&tex[0][0], TW, 7);
	for (int k = 0; k < 10; k++)
		assert_int_equal(push(a, &R, k, 1000000 + k * PERIOD, 50 + k, 0),
				 k < 2 ? 0 : 1);
	assert_true(rt_analyser_holding(a));
	settle(a, &R);
	assert_false(rt_analyser_holding(a));
	assert_int_equal(R.n, 9);
	for (size_t i = 0; i < R.n; i++) {
		const struct rt_analysis_pair *p = &R.p[i];

		assert_int_equal(p->first_sequence, 50 + i);
		assert_int_equal(p->sequence, 51 + i);
		assert_int_equal(p->first_ts_us, 1000000 + (int64_t)i * PERIOD);
		assert_int_equal(p->ts_us, p->first_ts_us + PERIOD);
		assert_int_equal(p->mid_us, p->first_ts_us + PERIOD / 2);
		assert_int_equal(p->tag, (int64_t)i + 1);
		assert_int_equal(p->gap, 0);
		assert_int_equal(p->n_rois, 3);
		/* 2 px a frame to the right, in 96-px widths a second. */
		assert_true(p->means[0].vx > 0.5 * 2.0 / W * 60);
	}
	/* Exact to the half microsecond the integer mid_us rounds away. */
	assert_true(fabs(rt_analysis_pair_s(&R.p[1], 1000000) -
			 (PERIOD + PERIOD / 2.0) * 1e-6) < 1e-12);
	rt_analyser_free(a);
}

/* Each kind of gap flags the one pair it concerns. */
static void one_definition_of_a_gap(void **state)
{
	static struct run R;
	struct rt_analyser_stats st;
	rt_analyser *a = make();
	int64_t t = 1000000;
	uint32_t seq = 0;
	int k = 0;

	(void)state;
	rt_test_texture(&tex[0][0], TW, 7);
	for (; k < 5; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	/* A sequence skip, the stamps regular (a frame the backend lost). */
	seq++;
	for (; k < 10; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	/* An interval of two periods, the numbers continuous (a file that
	 * numbers its own frames). */
	t += PERIOD;
	for (; k < 15; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	/* An undecodable frame: skipped, the pair across it a gap. */
	assert_int_equal(push(a, &R, k++, t += PERIOD, seq++, 1), RT_EINPUT);
	for (; k < 20; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	settle(a, &R);
	assert_int_equal(count_gaps(&R), 3);
	for (size_t i = 0; i < R.n; i++) {
		const struct rt_analysis_pair *p = &R.p[i];
		int skip = p->sequence != p->first_sequence + 1;
		int wide = p->ts_us - p->first_ts_us > PERIOD;

		assert_int_equal(p->gap, skip || wide);
	}
	assert_int_equal(R.p[4].first_sequence, 4);	/* the skip */
	assert_int_equal(R.p[4].sequence, 6);
	assert_int_equal(R.p[4].gap, 1);
	rt_analyser_get_stats(a, &st);
	assert_int_equal(st.frames, 20);
	assert_int_equal(st.undecodable, 1);
	assert_int_equal(st.damaged, 0);
	assert_int_equal(st.fed, 19);
	assert_int_equal(st.pairs, R.n);
	assert_int_equal(R.n, 18);
	rt_analyser_free(a);
}

/* A pause over max_gap_s: no pair across it, the first after is a gap;
 * restart likewise; reset is a fresh start; order is checked. */
static void pauses_restarts_and_order(void **state)
{
	static struct run R;
	rt_analyser *a = make();
	int64_t t = 1000000;
	uint32_t seq = 0;
	int k = 0;

	(void)state;
	rt_test_texture(&tex[0][0], TW, 7);
	for (; k < 4; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	t += 300000;		/* 0.3 s: over RT_ANALYSIS_MAX_GAP_S */
	for (; k < 8; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	settle(a, &R);
	/* 3 pairs, then none across, then 3 more: the first of them a gap. */
	assert_int_equal(R.n, 6);
	assert_int_equal(count_gaps(&R), 1);
	assert_int_equal(R.p[3].gap, 1);
	assert_true(R.p[3].first_ts_us > R.p[2].ts_us);

	/* Out of order: refused, nothing changed. */
	assert_int_equal(push(a, &R, k, t, seq, 0), -EINVAL);
	assert_int_equal(R.n, 6);

	rt_analyser_restart(a);
	for (; k < 11; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	settle(a, &R);
	assert_int_equal(R.n, 8);
	assert_int_equal(R.p[6].gap, 1);
	assert_int_equal(R.p[7].gap, 0);

	rt_analyser_reset(a);
	for (; k < 14; k++)
		push(a, &R, k, t += PERIOD, seq++, 0);
	settle(a, &R);
	assert_int_equal(R.n, 10);
	assert_int_equal(R.p[8].gap, 0);
	assert_int_equal(R.p[9].gap, 0);
	rt_analyser_free(a);
}

/* A derivative sample is a gap when its pair or either neighbour is. */
static void derivative_gaps_span_neighbours(void **state)
{
	struct rt_deriv d;
	struct rt_deriv_sample s[16];
	struct rt_analysis_pair p = { .n_rois = 1 };
	size_t n = 0;

	(void)state;
	assert_int_equal(rt_deriv_init(&d, 1), 0);
	for (int i = 0; i < 10; i++) {
		p.first_ts_us = (int64_t)i * PERIOD;
		p.ts_us = p.first_ts_us + PERIOD;
		p.means[0].m = i * i;
		p.gap = i == 5;
		n += (size_t)rt_deriv_push(&d, &p, 0, (uint64_t)i, &s[n]);
	}
	n += (size_t)rt_deriv_flush(&d, &s[n]);
	assert_int_equal(n, 10);
	for (size_t i = 0; i < n; i++) {
		assert_int_equal(s[i].frame, i);
		assert_int_equal(s[i].gap, i >= 4 && i <= 6);
	}
	/* d(i^2)/dt on even times: 2 i / period, exact for quadratics. */
	assert_true(s[3].v[1] > 0.99 * 6 / (PERIOD * 1e-6) &&
		    s[3].v[1] < 1.01 * 6 / (PERIOD * 1e-6));
	assert_int_equal(d.gaps, 3);
}

static void size_rule(void **state)
{
	struct rt_analyser_config c = { .fmt = RT_DECODE_GRAY, .width = 1280,
					.height = 720 };
	uint32_t w, h;

	(void)state;
	assert_int_equal(rt_analyser_size(&c, &w, &h), 0);
	assert_int_equal(w, RT_ANALYSIS_DEFAULT_WIDTH);
	assert_int_equal(h, RT_ANALYSIS_DEFAULT_WIDTH * 9 / 16);
	c.width = 160;
	c.height = 120;
	assert_int_equal(rt_analyser_size(&c, &w, &h), 0);	/* never up */
	assert_int_equal(w, 160);
	assert_int_equal(h, 120);
	c.analysis_width = 200;		/* asked for more: refused */
	assert_int_equal(rt_analyser_size(&c, &w, &h), -EINVAL);
	c.analysis_width = 0;
	c.n_rois = 0;
	assert_int_equal(rt_analyser_new(&c, &(rt_analyser *){ NULL }), -EINVAL);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(pairs_dated_one_frame_late),
		cmocka_unit_test(one_definition_of_a_gap),
		cmocka_unit_test(pauses_restarts_and_order),
		cmocka_unit_test(derivative_gaps_span_neighbours),
		cmocka_unit_test(size_rule),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
