/* test_stream.c: the incremental derivative (core/stream.h): exact on
 * polynomials it should be exact on, at uniform and irregular times; the
 * same numbers as the batch rt_signal_derivative on a uniform grid; lag,
 * flush, gap flags and refusals. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <cmocka.h>

#include "core/signal.h"
#include "core/stream.h"
#include "rt_test_data.h"

#define N 40

/* Pushes every (t[i], channels) and collects the samples, flush last. */
static size_t run(struct rt_stream *s, const double *t, double (*v)[3],
		  size_t n, struct rt_stream_sample *out)
{
	size_t m = 0;

	for (size_t i = 0; i < n; i++) {
		int r = rt_stream_push(s, t[i], v[i], &out[m]);

		assert_true(r == 0 || r == 1);
		m += (size_t)r;
	}
	m += (size_t)rt_stream_flush(s, &out[m]);
	return m;
}

/* Irregular but increasing: 10 ms +- 4 ms. */
static void irregular_times(double *t, size_t n)
{
	t[0] = 0.25;
	for (size_t i = 1; i < n; i++)
		t[i] = t[i - 1] + 0.006 + 0.008 * rt_test_urand();
}

static void quadratic_is_exact_on_irregular_times(void **state)
{
	(void)state;
	double t[N], v[N][3];
	struct rt_stream s;
	struct rt_stream_sample out[N + 1];
	size_t m;

	rt_test_seed(6);
	irregular_times(t, N);
	for (size_t i = 0; i < N; i++) {
		v[i][0] = 3.0;				/* d = 0 */
		v[i][1] = 2.0 * t[i] - 1.0;		/* d = 2 */
		v[i][2] = 5.0 * t[i] * t[i] - t[i];	/* d = 10 t - 1 */
	}
	assert_int_equal(rt_stream_init(&s, 3, 0), 0);
	m = run(&s, t, v, N, out);
	assert_int_equal(m, N);
	for (size_t i = 0; i < N; i++) {
		assert_true(out[i].t_s == t[i]);
		assert_int_equal(out[i].n, 3);
		assert_true(fabs(out[i].d[0]) < 1e-9);
		assert_true(fabs(out[i].d[1] - 2.0) < 1e-9);
		/* One-sided ends are exact for lines only: for the
		 * quadratic they are off by 5 h. */
		if (i > 0 && i + 1 < N)
			assert_true(fabs(out[i].d[2] - (10.0 * t[i] - 1.0)) < 1e-8);
	}
	assert_true(fabs(out[0].d[2] - (5.0 * (t[0] + t[1]) - 1.0)) < 1e-9);
}

/* A cubic is not exact with three points; the error must be the known
 * second-order term, +f''' h0 h1 / 6, not something larger. */
static void cubic_error_is_second_order(void **state)
{
	(void)state;
	double t[3] = { 0.0, 0.01, 0.025 }, v[3][3];
	struct rt_stream s;
	struct rt_stream_sample out[4];
	double h0 = 0.01, h1 = 0.015, exact, want_err;

	for (size_t i = 0; i < 3; i++)
		v[i][0] = v[i][1] = v[i][2] = t[i] * t[i] * t[i];
	assert_int_equal(rt_stream_init(&s, 3, 0), 0);
	assert_int_equal(run(&s, t, v, 3, out), 3);
	exact = 3 * t[1] * t[1];
	want_err = 6.0 * h0 * h1 / 6.0;	/* f''' = 6 */
	assert_true(fabs((out[1].d[0] - exact) - want_err) < 1e-9);
}

static void uniform_grid_matches_batch_derivative(void **state)
{
	(void)state;
	double t[N], v[N][3], x[N], dx[N];
	struct rt_stream s;
	struct rt_stream_sample out[N + 1];

	rt_test_seed(7);
	for (size_t i = 0; i < N; i++) {
		t[i] = 1.0 + (double)i / 60.0;
		x[i] = sin(7 * t[i]) + 0.2 * rt_test_urand();
		v[i][0] = v[i][1] = v[i][2] = x[i];
	}
	assert_int_equal(rt_signal_derivative(t, x, N, dx), 0);
	assert_int_equal(rt_stream_init(&s, 3, 1.0 / 60), 0);
	assert_int_equal(run(&s, t, v, N, out), N);
	for (size_t i = 0; i < N; i++) {
		assert_true(fabs(out[i].d[0] - dx[i]) < 1e-9 * (1 + fabs(dx[i])));
		assert_int_equal(out[i].gap, 0);
	}
}

static void lags_by_one_and_flushes_the_last(void **state)
{
	(void)state;
	struct rt_stream s;
	struct rt_stream_sample o;
	double v[1];

	assert_int_equal(rt_stream_init(&s, 1, 0), 0);
	assert_int_equal(rt_stream_flush(&s, &o), 0);	/* nothing yet */
	v[0] = 1;
	assert_int_equal(rt_stream_push(&s, 0.0, v, &o), 0);
	assert_int_equal(rt_stream_flush(&s, &o), 0);	/* one sample: no slope */
	v[0] = 3;
	assert_int_equal(rt_stream_push(&s, 0.5, v, &o), 1);
	assert_true(o.t_s == 0.0 && o.d[0] == 4.0);
	v[0] = 4;
	assert_int_equal(rt_stream_push(&s, 1.0, v, &o), 1);
	assert_true(o.t_s == 0.5 && fabs(o.d[0] - 3.0) < 1e-12);
	assert_int_equal(rt_stream_flush(&s, &o), 1);
	assert_true(o.t_s == 1.0 && o.d[0] == 2.0);
	assert_int_equal(rt_stream_flush(&s, &o), 0);
}

static void gap_flags_the_samples_around_a_drop(void **state)
{
	(void)state;
	/* 10 ms period, the frame at 40 ms missing. */
	double t[] = { 0, 0.01, 0.02, 0.03, 0.05, 0.06, 0.07 }, v[7][3] = { 0 };
	int want[] = { 0, 0, 0, 1, 1, 0, 0 };
	struct rt_stream s;
	struct rt_stream_sample out[8];

	assert_int_equal(rt_stream_init(&s, 1, 0.01), 0);
	assert_int_equal(run(&s, t, v, 7, out), 7);
	for (size_t i = 0; i < 7; i++)
		assert_int_equal(out[i].gap, want[i]);
	/* Without a nominal period nothing is flagged. */
	assert_int_equal(rt_stream_init(&s, 1, 0), 0);
	assert_int_equal(run(&s, t, v, 7, out), 7);
	for (size_t i = 0; i < 7; i++)
		assert_int_equal(out[i].gap, 0);
}

static void refuses_bad_input(void **state)
{
	(void)state;
	struct rt_stream s;
	struct rt_stream_sample o;
	double v[2] = { 0, 0 };

	assert_int_equal(rt_stream_init(&s, 0, 0), -EINVAL);
	assert_int_equal(rt_stream_init(&s, RT_STREAM_MAX_CHANNELS + 1, 0),
			 -EINVAL);
	assert_int_equal(rt_stream_init(&s, 2, -1), -EINVAL);
	assert_int_equal(rt_stream_init(&s, 2, NAN), -EINVAL);
	assert_int_equal(rt_stream_init(&s, 2, 0.01), 0);
	assert_int_equal(rt_stream_push(&s, 1.0, v, &o), 0);
	assert_int_equal(rt_stream_push(&s, 1.0, v, &o), -EINVAL);
	assert_int_equal(rt_stream_push(&s, 0.5, v, &o), -EINVAL);
	assert_int_equal(rt_stream_push(&s, INFINITY, v, &o), -EINVAL);
	v[1] = NAN;
	assert_int_equal(rt_stream_push(&s, 2.0, v, &o), -EINVAL);
	/* A refused sample leaves the stream as it was. */
	v[1] = 4;
	assert_int_equal(rt_stream_push(&s, 2.0, v, &o), 1);
	assert_true(o.t_s == 1.0 && o.d[1] == 4.0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(quadratic_is_exact_on_irregular_times),
		cmocka_unit_test(cubic_error_is_second_order),
		cmocka_unit_test(uniform_grid_matches_batch_derivative),
		cmocka_unit_test(lags_by_one_and_flushes_the_last),
		cmocka_unit_test(gap_flags_the_samples_around_a_drop),
		cmocka_unit_test(refuses_bad_input),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
