/* test_dtw.c: the banded DTW, its tie-break, the exact ΔE against the naive
 * per-cell recomputation, detours and path areas. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "core/dtw.h"

static uint64_t rng_state;

static double urand(void)
{
	/* splitmix64: deterministic across libcs, unlike rand() */
	uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	z ^= z >> 31;
	return (double)(z >> 11) / 9007199254740992.0;
}

static void fill_random(double *v, size_t n)
{
	for (size_t i = 0; i < n; i++)
		v[i] = 2 * urand() - 1;
}

/* A quiet noisy baseline with a few sharp biphasic spikes. */
static void fill_impulses(double *v, size_t n, size_t n_spikes)
{
	for (size_t i = 0; i < n; i++)
		v[i] = 0.1 * (urand() - 0.5);
	for (size_t s = 0; s < n_spikes; s++) {
		size_t at = 2 + (size_t)(urand() * (double)(n - 4));
		double amp = 3 + 4 * urand();

		v[at] += amp;
		v[at + 1] -= 0.6 * amp;
	}
}

static double path_sum(const double *a, const double *b,
		       const struct rt_cell *p, size_t n)
{
	double s = 0;

	for (size_t k = 0; k < n; k++)
		s += fabs(a[p[k].x] - b[p[k].y]);
	return s;
}

static void assert_monotone_path(const struct rt_cell *p, size_t n,
				 size_t na, size_t nb)
{
	assert_int_equal(p[0].x, 0);
	assert_int_equal(p[0].y, 0);
	assert_int_equal(p[n - 1].x, na - 1);
	assert_int_equal(p[n - 1].y, nb - 1);
	for (size_t k = 1; k < n; k++) {
		unsigned dx = p[k].x - p[k - 1].x, dy = p[k].y - p[k - 1].y;

		assert_true(dx <= 1 && dy <= 1 && dx + dy >= 1);
	}
}

static void check_delta_e_against_naive(const double *a, size_t na,
					const double *b, size_t nb)
{
	rt_dtw *d = NULL;
	const struct rt_cell *p;
	size_t np;
	double *de;

	assert_int_equal(rt_dtw_new(a, na, b, nb, NULL, NULL, &d), 0);
	np = rt_dtw_path(d, &p);
	assert_monotone_path(p, np, na, nb);
	assert_true(fabs(path_sum(a, b, p, np) - rt_dtw_cost(d)) < 1e-9);
	assert_true(fabs(rt_dtw_plain_cost(a, na, b, nb) - rt_dtw_cost(d)) <
		    1e-9);
	de = malloc(np * sizeof(*de));
	assert_non_null(de);
	assert_int_equal(rt_dtw_delta_e(d, de), 0);
	for (size_t k = 0; k < np; k++) {
		double naive = rt_dtw_naive_blocked_cost(a, na, b, nb, p[k]) -
			       rt_dtw_cost(d);

		if (isinf(naive) || naive > 1e15) {
			/* only the end points cannot be avoided */
			assert_true(k == 0 || k == np - 1);
			assert_true(isinf(de[k]));
			continue;
		}
		if (naive < 0)
			naive = 0;
		if (fabs(de[k] - naive) > 1e-9 * (1 + rt_dtw_cost(d)))
			fail_msg("cell %zu (%u,%u): exact %.12g naive %.12g", k,
				 p[k].x, p[k].y, de[k], naive);
	}
	free(de);
	rt_dtw_free(d);
}

/* The 3x3 scale against blocking the whole square and recomputing. */
static void check_square_against_naive(const double *a, size_t na,
				       const double *b, size_t nb)
{
	rt_dtw *d = NULL;
	const struct rt_cell *p;
	size_t np;
	double *de;

	assert_int_equal(rt_dtw_new(a, na, b, nb, NULL, NULL, &d), 0);
	np = rt_dtw_path(d, &p);
	de = malloc(np * sizeof(*de));
	assert_int_equal(rt_dtw_delta_e_scale(d, 1, de), 0);
	for (size_t k = 0; k < np; k++) {
		double naive = rt_dtw_naive_blocked_square(a, na, b, nb, p[k], 1) -
			       rt_dtw_cost(d);
		struct rt_cell *q = NULL;
		size_t nq;

		if (isinf(naive) || naive > 1e15) {
			assert_true(isinf(de[k]));
			continue;
		}
		if (naive < 0)
			naive = 0;
		if (fabs(de[k] - naive) > 1e-9 * (1 + rt_dtw_cost(d)))
			fail_msg("3x3 at cell %zu (%u,%u): exact %.12g naive %.12g",
				 k, p[k].x, p[k].y, de[k], naive);
		/* its detour avoids the square and costs E + ΔE */
		assert_int_equal(rt_dtw_detour_scale(d, k, 1, &q, &nq), 0);
		assert_monotone_path(q, nq, na, nb);
		for (size_t j = 0; j < nq; j++)
			assert_false(q[j].x + 1 >= p[k].x && q[j].x <= p[k].x + 1 &&
				     q[j].y + 1 >= p[k].y && q[j].y <= p[k].y + 1);
		assert_true(fabs(path_sum(a, b, q, nq) -
				 (rt_dtw_cost(d) + de[k])) < 1e-9);
		free(q);
	}
	assert_int_equal(rt_dtw_delta_e_scale(d, 2, de), -EINVAL);
	free(de);
	rt_dtw_free(d);
}

static void square_delta_e_matches_naive(void **state)
{
	(void)state;
	static const size_t sizes[][2] = {
		{ 2, 2 }, { 3, 5 }, { 5, 3 }, { 4, 4 }, { 17, 13 }, { 30, 41 },
	};

	rng_state = 23;
	for (size_t s = 0; s < sizeof(sizes) / sizeof(sizes[0]); s++) {
		for (int rep = 0; rep < 3; rep++) {
			size_t na = sizes[s][0], nb = sizes[s][1];
			double *a = malloc(na * sizeof(*a));
			double *b = malloc(nb * sizeof(*b));

			fill_random(a, na);
			fill_random(b, nb);
			if (rep == 1 && na > 6 && nb > 6) {
				fill_impulses(a, na, 2);
				fill_impulses(b, nb, 2);
			}
			check_square_against_naive(a, na, b, nb);
			free(a);
			free(b);
		}
	}
}

static void delta_e_matches_naive_random(void **state)
{
	(void)state;
	static const size_t sizes[][2] = {
		{ 2, 2 }, { 2, 7 }, { 7, 2 }, { 3, 3 }, { 13, 17 }, { 40, 31 },
	};

	rng_state = 1;
	for (size_t s = 0; s < sizeof(sizes) / sizeof(sizes[0]); s++) {
		for (int rep = 0; rep < 4; rep++) {
			size_t na = sizes[s][0], nb = sizes[s][1];
			double *a = malloc(na * sizeof(*a));
			double *b = malloc(nb * sizeof(*b));

			fill_random(a, na);
			fill_random(b, nb);
			check_delta_e_against_naive(a, na, b, nb);
			free(a);
			free(b);
		}
	}
}

static void delta_e_matches_naive_impulses(void **state)
{
	(void)state;
	rng_state = 7;
	for (int rep = 0; rep < 5; rep++) {
		size_t na = 60 + 10 * (size_t)rep, nb = 90 - 7 * (size_t)rep;
		double *a = malloc(na * sizeof(*a));
		double *b = malloc(nb * sizeof(*b));

		fill_impulses(a, na, 4);
		fill_impulses(b, nb, 4);
		check_delta_e_against_naive(a, na, b, nb);
		free(a);
		free(b);
	}
}

/* All costs equal: every tie goes diagonal first, then the new take
 * (y - 1), then the reference (x - 1), walking back from the end. */
static void tie_break_order(void **state)
{
	(void)state;
	double a[5] = { 0 }, b[3] = { 0 };
	rt_dtw *d = NULL;
	const struct rt_cell *p;
	static const struct rt_cell want[] = {
		{ 0, 0 }, { 1, 0 }, { 2, 0 }, { 3, 1 }, { 4, 2 },
	};
	size_t np;

	assert_int_equal(rt_dtw_new(a, 5, b, 3, NULL, NULL, &d), 0);
	np = rt_dtw_path(d, &p);
	assert_int_equal(np, 5);
	for (size_t k = 0; k < np; k++) {
		assert_int_equal(p[k].x, want[k].x);
		assert_int_equal(p[k].y, want[k].y);
	}
	rt_dtw_free(d);

	/* taller than wide: after the diagonals, steps in y only */
	assert_int_equal(rt_dtw_new(b, 3, a, 5, NULL, NULL, &d), 0);
	np = rt_dtw_path(d, &p);
	assert_int_equal(np, 5);
	assert_int_equal(p[1].x, 0);
	assert_int_equal(p[1].y, 1);
	assert_int_equal(p[2].x, 0);
	assert_int_equal(p[2].y, 2);
	rt_dtw_free(d);
}

static void detour_avoids_cell_and_costs_delta(void **state)
{
	(void)state;
	size_t na = 50, nb = 64;
	double *a = malloc(na * sizeof(*a)), *b = malloc(nb * sizeof(*b));
	rt_dtw *d = NULL;
	const struct rt_cell *p;
	double *de;
	size_t np;

	rng_state = 3;
	fill_impulses(a, na, 3);
	fill_impulses(b, nb, 3);
	assert_int_equal(rt_dtw_new(a, na, b, nb, NULL, NULL, &d), 0);
	np = rt_dtw_path(d, &p);
	de = malloc(np * sizeof(*de));
	assert_int_equal(rt_dtw_delta_e(d, de), 0);
	for (size_t k = 1; k + 1 < np; k++) {
		struct rt_cell *q = NULL;
		size_t nq;

		assert_int_equal(rt_dtw_detour(d, k, &q, &nq), 0);
		assert_monotone_path(q, nq, na, nb);
		for (size_t j = 0; j < nq; j++)
			assert_false(q[j].x == p[k].x && q[j].y == p[k].y);
		assert_true(fabs(path_sum(a, b, q, nq) -
				 (rt_dtw_cost(d) + de[k])) < 1e-9);
		free(q);
	}
	assert_int_equal(rt_dtw_detour(d, 0, &(struct rt_cell *){ NULL },
				       &(size_t){ 0 }),
			 -ENOENT);
	free(de);
	free(a);
	free(b);
	rt_dtw_free(d);
}

static void area_between_paths(void **state)
{
	(void)state;
	/* Paths as polylines through cell centres; between columns x and x+1
	 * each is a segment from its last row in x to its first in x+1.
	 * diag vs low: |0->1| gives 0.5, then |1->2| gives 1.5: 2. */
	static const struct rt_cell diag[] = { { 0, 0 }, { 1, 1 }, { 2, 2 } };
	static const struct rt_cell low[] = {
		{ 0, 0 }, { 1, 0 }, { 2, 0 }, { 2, 1 }, { 2, 2 },
	};
	static const struct rt_cell up[] = {
		{ 0, 0 }, { 0, 1 }, { 0, 2 }, { 1, 2 }, { 2, 2 },
	};

	assert_true(fabs(rt_path_area(diag, 3, diag, 3)) < 1e-12);
	assert_true(fabs(rt_path_area(diag, 3, low, 5) - 2.0) < 1e-12);
	assert_true(fabs(rt_path_area(low, 5, diag, 3) - 2.0) < 1e-12);
	assert_true(fabs(rt_path_area(up, 5, low, 5) - 4.0) < 1e-12);
	/* zig crosses diag: d goes 1 -> 0 -> -1, the lobes add (0.5 + 0.5) */
	static const struct rt_cell zig[] = {
		{ 0, 0 }, { 0, 1 }, { 1, 1 }, { 2, 1 }, { 2, 2 },
	};
	assert_true(fabs(rt_path_area(zig, 5, diag, 3) - 1.0) < 1e-12);
}

/* A band that holds the optimal path gives the same path and cost. */
static void band_containing_path_is_exact(void **state)
{
	(void)state;
	size_t na = 80, nb = 120;
	double *a = malloc(na * sizeof(*a)), *b = malloc(nb * sizeof(*b));
	uint32_t *lo = malloc(na * sizeof(*lo)), *hi = malloc(na * sizeof(*hi));
	rt_dtw *full = NULL, *band = NULL;
	const struct rt_cell *p, *q;
	size_t np, nq;

	rng_state = 11;
	fill_impulses(a, na, 4);
	fill_impulses(b, nb, 4);
	assert_int_equal(rt_dtw_new(a, na, b, nb, NULL, NULL, &full), 0);
	np = rt_dtw_path(full, &p);
	for (size_t x = 0; x < na; x++) {
		lo[x] = UINT32_MAX;
		hi[x] = 0;
	}
	for (size_t k = 0; k < np; k++) {
		uint32_t y0 = p[k].y > 6 ? p[k].y - 6 : 0;
		uint32_t y1 = p[k].y + 6 < nb ? p[k].y + 6 : (uint32_t)nb - 1;

		if (y0 < lo[p[k].x])
			lo[p[k].x] = y0;
		if (y1 > hi[p[k].x])
			hi[p[k].x] = y1;
	}
	for (size_t x = 1; x < na; x++)
		if (hi[x] < hi[x - 1])
			hi[x] = hi[x - 1];
	for (size_t x = na - 1; x-- > 0;)
		if (lo[x] > lo[x + 1])
			lo[x] = lo[x + 1];
	assert_int_equal(rt_dtw_new(a, na, b, nb, lo, hi, &band), 0);
	assert_true(rt_dtw_cells(band) < rt_dtw_cells(full));
	nq = rt_dtw_path(band, &q);
	assert_int_equal(np, nq);
	for (size_t k = 0; k < np; k++) {
		assert_int_equal(p[k].x, q[k].x);
		assert_int_equal(p[k].y, q[k].y);
	}
	assert_true(rt_dtw_cost(band) == rt_dtw_cost(full));
	assert_true(isinf(rt_dtw_F(band, 0, nb - 1)) || lo[0] == 0);

	/* a band that leaves out the last cell is refused */
	hi[na - 1] = (uint32_t)nb - 2;
	assert_int_equal(rt_dtw_new(a, na, b, nb, lo, hi, &(rt_dtw *){ NULL }),
			 -EINVAL);
	free(lo);
	free(hi);
	free(a);
	free(b);
	rt_dtw_free(full);
	rt_dtw_free(band);
}

static void too_short_is_an_error(void **state)
{
	(void)state;
	double a[1] = { 0 }, b[4] = { 0 };
	rt_dtw *d = NULL;

	assert_int_equal(rt_dtw_new(a, 1, b, 4, NULL, NULL, &d), RT_ESHORT);
	assert_null(d);
	rt_dtw_free(NULL);
}

/* Costs whose path sum overflows (values near DBL_MAX) or that are not
 * finite are refused: with F infinite the backtrack's tie-break stepped
 * off the grid and wrote past the path buffer (found by fuzz_daemon). */
static void overflowing_costs_are_refused(void **state)
{
	(void)state;
	double a[3] = { 1e308, -1e308, 1e308 }, b[3] = { 1e308, -1e303, 1e308 };
	double c[3] = { 0, NAN, 1 }, e[3] = { 1, 2, 3 };
	rt_dtw *d = NULL;

	assert_int_equal(rt_dtw_new(a, 3, b, 3, NULL, NULL, &d), RT_ENONFINITE);
	assert_null(d);
	assert_int_equal(rt_dtw_new(c, 3, e, 3, NULL, NULL, &d), RT_ENONFINITE);
	e[1] = INFINITY;
	assert_int_equal(rt_dtw_new(a + 1, 2, e, 3, NULL, NULL, &d), RT_ENONFINITE);
	/* Large but summable: built, a path from corner to corner. */
	a[0] = a[2] = b[0] = b[2] = 1e300;
	a[1] = b[1] = -1e300;
	assert_int_equal(rt_dtw_new(a, 3, b, 3, NULL, NULL, &d), 0);
	rt_dtw_free(d);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(delta_e_matches_naive_random),
		cmocka_unit_test(delta_e_matches_naive_impulses),
		cmocka_unit_test(square_delta_e_matches_naive),
		cmocka_unit_test(tie_break_order),
		cmocka_unit_test(detour_avoids_cell_and_costs_delta),
		cmocka_unit_test(area_between_paths),
		cmocka_unit_test(band_containing_path_is_exact),
		cmocka_unit_test(too_short_is_an_error),
		cmocka_unit_test(overflowing_costs_are_refused),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
