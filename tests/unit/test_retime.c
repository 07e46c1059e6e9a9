/* test_retime.c: §6 retiming: the warp, the tangent-scale least squares
 * (against a dense normal-equation solve), snapping, handle scaling on
 * hand-built bezier, linear and stepped channels, and the comparison with
 * the authors' own results on their scenes ($RT_SHARED/data/pairs). */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>
#include <jansson.h>

#include "base/rt_err.h"
#include "core/curves.h"
#include "core/params.h"
#include "core/retime.h"
#include "rt_test_curves.h"
#include "rt_test_data.h"

/* cmocka 1.1 has no assert_double_equal; these print both operands. */
#define assert_near(a, b, tol)						\
	do {								\
		double a_ = (a), b_ = (b);				\
		if (!(fabs(a_ - b_) <= (tol)))				\
			fail_msg("%s = %.17g, expected %.17g (tol %g)",	\
				 #a, a_, b_, (double)(tol));		\
	} while (0)
#define assert_rel(a, b, rel)						\
	assert_near(a, b, (rel) * fmax(1.0, fabs((double)(b))))

#define N_ARRAY(a) (sizeof(a) / sizeof((a)[0]))

static void set_init(struct rt_curveset *s, size_t n)
{
	*s = (struct rt_curveset){ .fps = 60, .n = n };
	s->curves = calloc(n, sizeof(*s->curves));
	assert_non_null(s->curves);
}

/* Slope of warp interval k. */
static double slope_of(const struct rt_frame_pair *w, size_t k)
{
	return (w[k + 1].new_f - w[k].new_f) / (w[k + 1].ref_f - w[k].ref_f);
}

/* ---- warp ---- */

static void warp_identity_shift_and_exact_pairs(void **state)
{
	const struct rt_frame_pair one = { 10, 13.5 };
	const struct rt_frame_pair w[] = {
		{ 0.1, 1.3 }, { 3.7, 2.9 }, { 10.3, 20.05 }, { 11.9, 20.1 },
	};

	(void)state;
	assert_true(rt_warp_eval(NULL, 0, 7.25) == 7.25);
	assert_near(rt_warp_eval(&one, 1, -4), -0.5, 1e-12);
	assert_near(rt_warp_eval(&one, 1, 100), 103.5, 1e-12);
	/* Matched keys land on their new frames to the bit, not to within
	 * rounding of the interval's line. */
	for (size_t i = 0; i < N_ARRAY(w); i++)
		assert_true(rt_warp_eval(w, N_ARRAY(w), w[i].ref_f) == w[i].new_f);
	rt_test_seed(3);
	for (int trial = 0; trial < 200; trial++) {
		struct rt_frame_pair r[12] = { { 0, 0 } };

		for (size_t i = 1; i < 12; i++)
			r[i] = (struct rt_frame_pair){
				r[i - 1].ref_f + 0.1 + 50 * rt_test_urand(),
				r[i - 1].new_f + 0.1 + 50 * rt_test_urand(),
			};
		for (size_t i = 0; i < 12; i++)
			assert_true(rt_warp_eval(r, 12, r[i].ref_f) == r[i].new_f);
	}
	/* Linear inside an interval. */
	assert_near(rt_warp_eval(w, N_ARRAY(w), 7.0),
		    2.9 + (7.0 - 3.7) * slope_of(w, 1), 1e-12);
}

static void warp_monotone_and_extrapolates(void **state)
{
	const struct rt_frame_pair w[] = {
		{ 10, 20 }, { 20, 21 }, { 40, 81 }, { 41, 100 },
	};
	size_t n = N_ARRAY(w);
	double prev = -INFINITY;

	(void)state;
	for (double f = -50; f <= 120; f += 0.01) {
		double g = rt_warp_eval(w, n, f);

		assert_true(g > prev);
		prev = g;
	}
	/* Outside: the neighbouring interval's slope, never a clamp. */
	assert_near(rt_warp_eval(w, n, 0), 20 - 10 * slope_of(w, 0), 1e-12);
	assert_near(rt_warp_eval(w, n, -5), 20 - 15 * slope_of(w, 0), 1e-12);
	assert_near(rt_warp_eval(w, n, 45), 100 + 4 * slope_of(w, 2), 1e-12);
	assert_near(rt_warp_eval(w, n, 50), 100 + 9 * 19.0, 1e-12);
	assert_true(rt_warp_eval(w, n, 45) < rt_warp_eval(w, n, 50));
}

/* ---- tangent scales ---- */

/* Target of unknown i = [λ0-, λ0+, λ1-, ...], written from the spec. */
static double want_target(const struct rt_frame_pair *w, size_t n, size_t i,
			  int ends_unit)
{
	size_t k = i / 2;

	if (n == 1)
		return 1;
	if (i == 0)
		return ends_unit ? 1 : slope_of(w, 0);
	if (i == 2 * n - 1)
		return ends_unit ? 1 : slope_of(w, n - 2);
	return i % 2 ? slope_of(w, k) : slope_of(w, k - 1);
}

/* The authors' formulation, solved densely: rows x_i = b_i, then rows
 * rho_i (x_i - x_i+1) = 0 with rho = regularization * w; normal equations
 * A^T A x = A^T b by Gaussian elimination with partial pivoting. */
static void dense_solve(const struct rt_frame_pair *w, size_t n,
			const int *smooth, const struct rt_params *p,
			double *x)
{
	size_t m = 2 * n, rows = 2 * m - 1;
	double *a = calloc(rows * m, sizeof(*a));
	double *b = calloc(rows, sizeof(*b));
	double *g = calloc(m * (m + 1), sizeof(*g));

	assert_non_null(a);
	assert_non_null(b);
	assert_non_null(g);
	for (size_t i = 0; i < m; i++) {
		a[i * m + i] = 1;
		b[i] = want_target(w, n, i, p->ends_unit_scale);
	}
	for (size_t i = 0; i + 1 < m; i++) {
		double rho = p->regularization *
			     (i % 2 ? p->w_neighbour :
			      smooth[i / 2] ? p->w_aligned : p->w_broken);

		a[(m + i) * m + i] = rho;
		a[(m + i) * m + i + 1] = -rho;
	}
	for (size_t r = 0; r < m; r++) {
		for (size_t c = 0; c < m; c++)
			for (size_t k = 0; k < rows; k++)
				g[r * (m + 1) + c] += a[k * m + r] * a[k * m + c];
		for (size_t k = 0; k < rows; k++)
			g[r * (m + 1) + m] += a[k * m + r] * b[k];
	}
	for (size_t c = 0; c < m; c++) {
		size_t piv = c;

		for (size_t r = c + 1; r < m; r++)
			if (fabs(g[r * (m + 1) + c]) > fabs(g[piv * (m + 1) + c]))
				piv = r;
		for (size_t k = 0; k <= m; k++) {
			double t = g[c * (m + 1) + k];

			g[c * (m + 1) + k] = g[piv * (m + 1) + k];
			g[piv * (m + 1) + k] = t;
		}
		for (size_t r = c + 1; r < m; r++) {
			double f = g[r * (m + 1) + c] / g[c * (m + 1) + c];

			for (size_t k = c; k <= m; k++)
				g[r * (m + 1) + k] -= f * g[c * (m + 1) + k];
		}
	}
	for (size_t c = m; c-- > 0;) {
		double s = g[c * (m + 1) + m];

		for (size_t k = c + 1; k < m; k++)
			s -= g[c * (m + 1) + k] * x[k];
		x[c] = s / g[c * (m + 1) + c];
	}
	free(a);
	free(b);
	free(g);
}

static void scales_reg0_are_piecewise_ratios(void **state)
{
	const struct rt_frame_pair w[] = {
		{ 18, 18 }, { 129, 89 }, { 154, 163 }, { 173, 187 },
	};
	const int smooth[] = { 0, 1, 0, 1 };
	double l[4], r[4];
	struct rt_params p;

	(void)state;
	rt_params_default(&p);
	p.regularization = 0;
	for (int ends = 0; ends <= 1; ends++) {
		p.ends_unit_scale = ends;
		assert_int_equal(rt_tangent_scales(w, 4, smooth, &p, l, r), 0);
		for (size_t k = 0; k < 3; k++) {
			assert_near(r[k], slope_of(w, k), 1e-15);
			assert_near(l[k + 1], slope_of(w, k), 1e-15);
		}
		assert_near(l[0], ends ? 1 : 71.0 / 111, 1e-15);
		assert_near(r[3], ends ? 1 : 24.0 / 19, 1e-15);
	}
}

static void scales_match_dense_normal_equations(void **state)
{
	const double regs[] = { 0, 0.1, 1, 5, 30 };
	struct rt_frame_pair w[40];
	int smooth[40];
	double l[40], r[40], x[80];
	struct rt_params p;

	(void)state;
	rt_test_seed(6);
	for (int trial = 0; trial < 300; trial++) {
		size_t n = 1 + (size_t)(rt_test_urand() * 40);

		rt_params_default(&p);
		p.regularization = regs[trial % N_ARRAY(regs)];
		p.w_aligned = 2 * rt_test_urand();
		p.w_broken = 2 * rt_test_urand();
		p.w_neighbour = 2 * rt_test_urand();
		p.ends_unit_scale = trial % 2;
		w[0] = (struct rt_frame_pair){ 100 * rt_test_urand(),
					       100 * rt_test_urand() };
		for (size_t k = 0; k < n; k++) {
			if (k > 0)
				w[k] = (struct rt_frame_pair){
					w[k - 1].ref_f + 0.5 + 30 * rt_test_urand(),
					w[k - 1].new_f + 0.5 + 40 * rt_test_urand(),
				};
			smooth[k] = rt_test_urand() < 0.5;
		}
		assert_int_equal(rt_tangent_scales(w, n, smooth, &p, l, r), 0);
		dense_solve(w, n, smooth, &p, x);
		for (size_t k = 0; k < n; k++) {
			assert_rel(l[k], x[2 * k], 1e-9);
			assert_rel(r[k], x[2 * k + 1], 1e-9);
		}
	}
}

static void scales_edge_cases(void **state)
{
	const struct rt_frame_pair one = { 5, 50 };
	const struct rt_frame_pair w[] = { { 0, 0 }, { 10, 30 }, { 20, 35 } };
	const struct rt_frame_pair bad[] = { { 0, 0 }, { 10, 0 } };
	const int broken[] = { 0, 0, 0 };
	double l[3], r[3], l2[3], r2[3];
	struct rt_params p;

	(void)state;
	rt_params_default(&p);
	/* One pair: a pure shift, both scales 1 whatever the weights. */
	assert_int_equal(rt_tangent_scales(&one, 1, NULL, &p, l, r), 0);
	assert_near(l[0], 1, 1e-15);
	assert_near(r[0], 1, 1e-15);
	assert_int_equal(rt_tangent_scales(NULL, 0, NULL, &p, NULL, NULL), 0);
	/* smooth NULL: every key broken. */
	assert_int_equal(rt_tangent_scales(w, 3, NULL, &p, l, r), 0);
	assert_int_equal(rt_tangent_scales(w, 3, broken, &p, l2, r2), 0);
	for (size_t k = 0; k < 3; k++)
		assert_true(l[k] == l2[k] && r[k] == r2[k]);
	/* Regularization pulls the two sides of the middle key together. */
	assert_true(l[1] < 3 && r[1] > 0.5 && l[1] - r[1] < 2.5);
	/* Overwhelming regularization ties all scales together: the mean of
	 * the targets (slopes 3, 3, 0.5, 0.5 with unit ends: 1.5). */
	p.regularization = 1e6;
	p.ends_unit_scale = 1;
	assert_int_equal(rt_tangent_scales(w, 3, broken, &p, l, r), 0);
	for (size_t k = 0; k < 3; k++) {
		assert_near(l[k], 1.5, 1e-9);
		assert_near(r[k], 1.5, 1e-9);
	}
	rt_params_default(&p);
	assert_int_equal(rt_tangent_scales(bad, 2, NULL, &p, l, r), -EINVAL);
	p.w_broken = -1;
	assert_int_equal(rt_tangent_scales(w, 3, NULL, &p, l, r), -EINVAL);
	p.w_broken = 0.2;
	p.regularization = NAN;
	assert_int_equal(rt_tangent_scales(w, 3, NULL, &p, l, r), -EINVAL);
}

/* ---- snapping ---- */

/* Two retimed channels: A keyed at 0 10 20 30 40, B at 0 15 20 40; key
 * times 0 (2 channels), 10, 15, 20 (2), 30, 40 (2). */
static void snap_set(struct rt_curveset *s)
{
	struct rt_key a[5], b[4];
	const double ta[] = { 0, 10, 20, 30, 40 }, tb[] = { 0, 15, 20, 40 };

	for (size_t i = 0; i < 5; i++)
		a[i] = rt_test_key(ta[i], (double)i, -2, 0.5, 2, 0.5,
			   RT_INTERP_BEZIER, RT_HANDLE_FREE);
	for (size_t i = 0; i < 4; i++)
		b[i] = rt_test_key(tb[i], (double)i, -2, 0, 2, 0,
			   RT_INTERP_BEZIER, RT_HANDLE_ALIGNED);
	set_init(s, 2);
	rt_test_curve_init(&s->curves[0], "A", a, 5, 1);
	rt_test_curve_init(&s->curves[1], "B", b, 4, 1);
}

static void run_snap(const struct rt_curveset *s,
		     const struct rt_frame_pair *pairs, size_t n,
		     double max_f, struct rt_retime_out *out)
{
	struct rt_params p;

	struct rt_retime_out authors;

	rt_params_default(&p);
	p.snap_max_frames = max_f;
	assert_int_equal(rt_retime(s, pairs, n, &p, out), 0);
	p.authors_compat = 1;
	assert_int_equal(rt_retime(s, pairs, n, &p, &authors), 0);
	assert_int_equal(out->n, n);
	for (size_t i = 0; i < n; i++) {
		/* Both modes snap alike. The authors' new frames never move;
		 * ours are the pairs' own map at the key (snap by offset);
		 * both stay strictly increasing. */
		assert_true(authors.warp[i].ref_f == out->warp[i].ref_f);
		assert_true(authors.warp[i].new_f == pairs[i].new_f);
		assert_true(out->warp[i].new_f ==
			    rt_warp_eval(pairs, n, out->warp[i].ref_f));
		if (i > 0) {
			assert_true(out->warp[i].ref_f > out->warp[i - 1].ref_f);
			assert_true(out->warp[i].new_f > out->warp[i - 1].new_f);
		}
	}
	rt_retime_out_clear(&authors);
}

static void snap_nearest_ties_and_limit(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	/* 9 -> 10; 12.5 ties 10/15 (one channel each): the earlier, but 10
	 * is taken by the closer match at 9, so 15; 17.5 ties 15/20: 20 is
	 * held by both channels; 26 is 4 from 30, beyond a 3-frame limit. */
	const struct rt_frame_pair pairs[] = {
		{ 9, 1 }, { 12.5, 2 }, { 17.5, 3 }, { 26, 4 }, { 39.5, 5 },
	};
	const double want[] = { 10, 15, 20, 26, 40 };
	const int want_snapped[] = { 1, 1, 1, 0, 1 };

	(void)state;
	snap_set(&s);
	run_snap(&s, pairs, N_ARRAY(pairs), 3, &out);
	for (size_t i = 0; i < N_ARRAY(pairs); i++) {
		assert_true(out.warp[i].ref_f == want[i]);
		assert_int_equal(out.snapped[i], want_snapped[i]);
	}
	rt_retime_out_clear(&out);

	/* Alone, 12.5 takes the earlier of two equal keys. */
	run_snap(&s, &pairs[1], 1, INFINITY, &out);
	assert_true(out.warp[0].ref_f == 10);
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

static void snap_conflicts_keep_order(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	/* 28 and 31 both want 30: 31 is closer and keeps it, 28 takes its
	 * nearest free key below, 20. */
	const struct rt_frame_pair a[] = { { 9, 100 }, { 28, 200 }, { 31, 300 } };
	/* 20.4 (0.4 from 20) wins over 19.5 (0.5); 19.5 would need 15 and 21
	 * would need 30, both beyond 3 frames: they stay, in order. */
	const struct rt_frame_pair b[] = { { 19.5, 1 }, { 20.4, 2 }, { 21, 3 } };
	/* 10.1 takes 10; 9.8 has no key left strictly between 9.6 and 10. */
	const struct rt_frame_pair c[] = { { 9.6, 1 }, { 9.8, 2 }, { 10.1, 3 } };

	(void)state;
	snap_set(&s);
	run_snap(&s, a, 3, INFINITY, &out);
	assert_true(out.warp[0].ref_f == 10);
	assert_true(out.warp[1].ref_f == 20);
	assert_true(out.warp[2].ref_f == 30);
	rt_retime_out_clear(&out);

	run_snap(&s, b, 3, 3, &out);
	assert_true(out.warp[0].ref_f == 19.5 && out.snapped[0] == 0);
	assert_true(out.warp[1].ref_f == 20 && out.snapped[1] == 1);
	assert_true(out.warp[2].ref_f == 21 && out.snapped[2] == 0);
	rt_retime_out_clear(&out);
	/* Without a limit the losers go to the nearest free keys in order. */
	run_snap(&s, b, 3, INFINITY, &out);
	assert_true(out.warp[0].ref_f == 15 && out.warp[2].ref_f == 30);
	rt_retime_out_clear(&out);

	run_snap(&s, c, 3, 5, &out);
	assert_true(out.warp[2].ref_f == 10 && out.snapped[2] == 1);
	assert_true(out.warp[1].ref_f == 9.8 && out.snapped[1] == 0);
	assert_true(out.warp[0].ref_f == 9.6 && out.snapped[0] == 0);
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

static void pair_smooth_if_smooth_in_any_channel(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	struct rt_params p;
	/* 20: broken in A, flat (smooth) in B; 10: broken in A, absent from
	 * B; 25: between keys, unsnapped under a 2-frame limit. */
	const struct rt_frame_pair pairs[] = { { 10, 5 }, { 20, 30 }, { 25, 33 } };
	const int want_smooth[] = { 0, 1, 1 };
	double l[3], r[3];

	(void)state;
	snap_set(&s);
	rt_params_default(&p);
	p.snap_max_frames = 2;
	assert_int_equal(rt_retime(&s, pairs, 3, &p, &out), 0);
	assert_int_equal(out.snapped[2], 0);
	assert_int_equal(rt_tangent_scales(out.warp, 3, want_smooth, &p, l, r), 0);
	for (size_t k = 0; k < 3; k++) {
		assert_true(out.lambda_left[k] == l[k]);
		assert_true(out.lambda_right[k] == r[k]);
	}
	/* ... and the flags matter: all-broken gives other scales. */
	assert_int_equal(rt_tangent_scales(out.warp, 3, NULL, &p, l, r), 0);
	assert_true(fabs(out.lambda_left[1] - l[1]) > 1e-3);
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

/* ---- handles ---- */

/* Bezier channel keyed at 0 10 12 20 30 40, matched at 10 20 30. */
static const struct rt_frame_pair hpairs[] = {
	{ 10, 10 }, { 20, 40 }, { 30, 45 },
};

static void handle_set(struct rt_curveset *s)
{
	const struct rt_key k[] = {
		rt_test_key(0, 1, -3, 0.5, 4, -0.7, RT_INTERP_BEZIER, RT_HANDLE_FREE),
		rt_test_key(10, 0, -2, 1, 1.5, 1.2, RT_INTERP_BEZIER, RT_HANDLE_VECTOR),
		rt_test_key(12, 0.4, -0.5, -0.1, 1, 0.2, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED),
		rt_test_key(20, 2, -2.5, 0, 3, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED),
		rt_test_key(30, 0, -3, 1.1, 2, 0.9, RT_INTERP_BEZIER, RT_HANDLE_FREE),
		rt_test_key(40, 1, -3, 0.3, 3, -0.3, RT_INTERP_BEZIER, RT_HANDLE_AUTO),
	};
	const struct rt_key other[] = {
		rt_test_key(0, 0, -3, 0, 3, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO),
		rt_test_key(23, 9, -3, 0.2, 3, -0.2, RT_INTERP_BEZIER, RT_HANDLE_AUTO),
	};

	set_init(s, 2);
	rt_test_curve_init(&s->curves[0], "location Z", k, N_ARRAY(k), 1);
	rt_test_curve_init(&s->curves[1], "hide", other, N_ARRAY(other), 0);
}

/* Whether handle hb of retimed key b is ha of input key a scaled by lam:
 * time component always, value component too unless time_only. */
static int handle_ok(const double hb[2], const struct rt_key *b,
		     const double ha[2], const struct rt_key *a, double lam,
		     int time_only, char *msg, size_t size)
{
	double dx = ha[0] - a->t, dy = ha[1] - a->v;
	double want_y = time_only ? dy : lam * dy;
	int ok = fabs((hb[0] - b->t) - lam * dx) <= 1e-12 &&
		 (time_only ? hb[1] - b->v == dy :
			      fabs((hb[1] - b->v) - want_y) <= 1e-12);

	snprintf(msg, size, "key at %g: handle vector (%.17g, %.17g), "
		 "expected (%.17g, %.17g) = %.17g x input", a->t,
		 hb[0] - b->t, hb[1] - b->v, lam * dx, want_y, lam);
	return ok;
}

/* A macro, so a failure names the calling line. */
#define assert_handle(hb, b, ha, a, lam, time_only)			\
	do {								\
		char m_[256];						\
		if (!handle_ok(hb, b, ha, a, lam, time_only, m_,	\
			       sizeof(m_)))				\
			fail_msg("%s", m_);				\
	} while (0)

static void handles_keep_angle_forward_interpolation(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	struct rt_params p;
	const struct rt_key *a, *b;
	double lam, back;

	(void)state;
	handle_set(&s);
	rt_params_default(&p);
	p.no_overshoot = 0;	/* the scaling law alone; the clamp: below */
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), 0);
	a = s.curves[0].keys;
	b = out.curves.curves[0].keys;
	for (size_t i = 0; i < 6; i++) {
		assert_true(b[i].v == a[i].v);	/* values never change */
		assert_true(b[i].t == rt_warp_eval(out.warp, 3, a[i].t));
	}
	assert_true(b[1].t == 10 && b[3].t == 40 && b[4].t == 45);
	/* Before the first match: λ0-; after the last: λ2+. */
	assert_handle(b[0].hl, &b[0], a[0].hl, &a[0], out.lambda_left[0], 0);
	assert_handle(b[0].hr, &b[0], a[0].hr, &a[0], out.lambda_left[0], 0);
	assert_handle(b[5].hl, &b[5], a[5].hl, &a[5], out.lambda_right[2], 0);
	assert_handle(b[5].hr, &b[5], a[5].hr, &a[5], out.lambda_right[2], 0);
	/* On matched keys: left by λk-, right by λk+. */
	for (size_t k = 0; k < 3; k++) {
		size_t i = k == 0 ? 1 : k + 2;

		assert_handle(b[i].hl, &b[i], a[i].hl, &a[i],
			      out.lambda_left[k], 0);
		assert_handle(b[i].hr, &b[i], a[i].hr, &a[i],
			      out.lambda_right[k], 0);
	}
	/* Key 12 is a fifth of the way from match 0 to match 1: both handles
	 * by λ0+ + 0.2 (λ1- - λ0+). The authors' left handles took
	 * λ1- + 0.2 (λ0+ - λ1-): far enough off here to be caught. */
	lam = out.lambda_right[0] + 0.2 * (out.lambda_left[1] - out.lambda_right[0]);
	back = out.lambda_left[1] + 0.2 * (out.lambda_right[0] - out.lambda_left[1]);
	assert_true(fabs(lam - back) > 0.1);
	assert_handle(b[2].hl, &b[2], a[2].hl, &a[2], lam, 0);
	assert_handle(b[2].hr, &b[2], a[2].hr, &a[2], lam, 0);
	/* Keeping the angle: each new vector is a positive multiple. */
	for (size_t i = 0; i < 6; i++) {
		double ax = a[i].hl[0] - a[i].t, ay = a[i].hl[1] - a[i].v;
		double bx = b[i].hl[0] - b[i].t, by = b[i].hl[1] - b[i].v;

		assert_near(ax * by - ay * bx, 0, 1e-12);
		assert_true(ax * bx + ay * by > 0);
	}
	/* The pass-through channel is copied bit for bit. */
	assert_memory_equal(out.curves.curves[1].keys, s.curves[1].keys,
			    2 * sizeof(struct rt_key));
	assert_string_equal(out.curves.curves[1].name, "hide");
	rt_retime_out_clear(&out);
	assert_null(out.warp);
	rt_curveset_clear(&s);
}

static void handles_time_only_keeps_values(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out, ref;
	struct rt_params p;
	const struct rt_key *a, *b, *c;

	(void)state;
	handle_set(&s);
	rt_params_default(&p);
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &ref), 0);
	p.handle_mode = RT_HANDLES_TIME_ONLY;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), 0);
	a = s.curves[0].keys;
	b = out.curves.curves[0].keys;
	c = ref.curves.curves[0].keys;
	for (size_t i = 0; i < 6; i++) {
		double lam = (c[i].hl[0] - c[i].t) / (a[i].hl[0] - a[i].t);
		double lam_r = (c[i].hr[0] - c[i].t) / (a[i].hr[0] - a[i].t);

		/* Same times and same time components as KEEP_ANGLE ... */
		assert_true(b[i].t == c[i].t);
		assert_near(b[i].hl[0], c[i].hl[0], 1e-12);
		assert_near(b[i].hr[0], c[i].hr[0], 1e-12);
		/* ... value components untouched. */
		assert_handle(b[i].hl, &b[i], a[i].hl, &a[i], lam, 1);
		assert_handle(b[i].hr, &b[i], a[i].hr, &a[i], lam_r, 1);
	}
	rt_retime_out_clear(&ref);
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

static void stepped_channels_only_move(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	struct rt_params p;
	const struct rt_key sprite[] = {
		rt_test_key(0, 1, -1, 0.3, 1, 0.3, RT_INTERP_CONSTANT, RT_HANDLE_FREE),
		rt_test_key(10, 2, -1, 0.3, 1, 0.3, RT_INTERP_CONSTANT, RT_HANDLE_FREE),
		rt_test_key(20, 3, -1, 0.3, 1, 0.3, RT_INTERP_CONSTANT, RT_HANDLE_FREE),
		rt_test_key(30, 4, -1, 0.3, 1, 0.3, RT_INTERP_CONSTANT, RT_HANDLE_FREE),
	};
	/* A bezier segment into a constant key, a linear stretch after. */
	const struct rt_key mixed[] = {
		rt_test_key(0, 0, -2, 0, 2, 1, RT_INTERP_BEZIER, RT_HANDLE_FREE),
		rt_test_key(15, 1, -2, -1, 2, 1, RT_INTERP_CONSTANT, RT_HANDLE_FREE),
		rt_test_key(25, 3, -2, -1, 2, 1, RT_INTERP_LINEAR, RT_HANDLE_VECTOR),
		rt_test_key(35, 4, -2, -1, 2, 1, RT_INTERP_LINEAR, RT_HANDLE_VECTOR),
	};
	const struct rt_key *a, *b;

	(void)state;
	set_init(&s, 2);
	rt_test_curve_init(&s.curves[0], "sprite", sprite, 4, 1);
	rt_test_curve_init(&s.curves[1], "mixed", mixed, 4, 1);
	rt_params_default(&p);
	p.no_overshoot = 0;	/* the scaling law alone */
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), 0);

	a = s.curves[0].keys;
	b = out.curves.curves[0].keys;
	for (size_t i = 0; i < 4; i++) {
		assert_true(b[i].v == a[i].v);
		assert_true(b[i].t == rt_warp_eval(out.warp, 3, a[i].t));
		assert_handle(b[i].hl, &b[i], a[i].hl, &a[i], 1, 0);
		assert_handle(b[i].hr, &b[i], a[i].hr, &a[i], 1, 0);
	}
	assert_true(b[1].t == 10 && b[2].t == 40 && b[3].t == 45);

	a = s.curves[1].keys;
	b = out.curves.curves[1].keys;
	/* Key 15 (halfway from match 0 to 1): its left handle shapes the
	 * bezier arriving, so it scales; its right one leads a step. */
	{
		double lam = out.lambda_right[0] +
			     0.5 * (out.lambda_left[1] - out.lambda_right[0]);

		assert_true(fabs(lam - 1) > 0.1);
		assert_handle(b[1].hl, &b[1], a[1].hl, &a[1], lam, 0);
		assert_handle(b[1].hr, &b[1], a[1].hr, &a[1], 1, 0);
		/* Key 25 follows the step: unscaled left, scaled right. */
		lam = out.lambda_right[1] +
		      0.5 * (out.lambda_left[2] - out.lambda_right[1]);
		assert_handle(b[2].hl, &b[2], a[2].hl, &a[2], 1, 0);
		assert_handle(b[2].hr, &b[2], a[2].hr, &a[2], lam, 0);
		/* Linear segments: moved, their handles scaled like bezier. */
		assert_handle(b[3].hl, &b[3], a[3].hl, &a[3],
			      out.lambda_right[2], 0);
	}
	for (size_t i = 0; i < 4; i++)
		assert_true(b[i].v == a[i].v);
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

static void keys_outside_matches_extrapolate(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out;
	struct rt_params p;
	struct rt_key k[8];
	const double t[] = { 0, 2, 4, 10, 20, 30, 50, 60 };
	const struct rt_frame_pair one = { 20, 5 };

	(void)state;
	for (size_t i = 0; i < 8; i++)
		k[i] = rt_test_key(t[i], (double)(i % 2), -1, 0.2, 1, 0.2,
			   RT_INTERP_BEZIER, RT_HANDLE_FREE);
	set_init(&s, 1);
	rt_test_curve_init(&s.curves[0], "z", k, 8, 1);
	rt_params_default(&p);
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), 0);
	/* The authors clamped these keys onto the first and last new frames;
	 * ours keep their spacing at the end intervals' slopes. */
	assert_near(out.curves.curves[0].keys[0].t, 10 - 10 * 3.0, 1e-12);
	assert_near(out.curves.curves[0].keys[1].t, 10 - 8 * 3.0, 1e-12);
	assert_near(out.curves.curves[0].keys[6].t, 45 + 20 * 0.5, 1e-12);
	assert_near(out.curves.curves[0].keys[7].t, 45 + 30 * 0.5, 1e-12);
	assert_int_equal(rt_curveset_validate(&out.curves, NULL, NULL), 0);
	rt_retime_out_clear(&out);

	/* One pair: every key shifts by the same amount, λ = 1. */
	assert_int_equal(rt_retime(&s, &one, 1, &p, &out), 0);
	for (size_t i = 0; i < 8; i++) {
		const struct rt_key *b = &out.curves.curves[0].keys[i];

		assert_near(b->t, t[i] - 15, 1e-12);
		assert_handle(b->hl, b, k[i].hl, &k[i], 1, 0);
		assert_handle(b->hr, b, k[i].hr, &k[i], 1, 0);
	}
	rt_retime_out_clear(&out);

	/* No pair: identity. */
	assert_int_equal(rt_retime(&s, NULL, 0, &p, &out), 0);
	assert_int_equal(out.n, 0);
	assert_memory_equal(out.curves.curves[0].keys, k, sizeof(k));
	rt_retime_out_clear(&out);
	rt_curveset_clear(&s);
}

static void errors_leave_out_untouched(void **state)
{
	struct rt_curveset s;
	struct rt_retime_out out, sentinel;
	struct rt_params p;
	const struct rt_frame_pair down[] = { { 10, 10 }, { 20, 5 } };
	const struct rt_frame_pair same[] = { { 10, 10 }, { 10, 15 } };

	(void)state;
	handle_set(&s);
	rt_params_default(&p);
	memset(&sentinel, 0xa5, sizeof(sentinel));
	out = sentinel;
	assert_int_equal(rt_retime(&s, down, 2, &p, &out), -EINVAL);
	assert_int_equal(rt_retime(&s, same, 2, &p, &out), -EINVAL);
	assert_int_equal(rt_retime(&s, NULL, 2, &p, &out), -EINVAL);
	p.snap_max_frames = NAN;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), -EINVAL);
	rt_params_default(&p);
	p.w_neighbour = -0.2;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), -EINVAL);
	rt_params_default(&p);
	p.handle_mode = (enum rt_handle_mode)7;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), -EINVAL);
	rt_params_default(&p);
	s.curves[1].n_keys = 0;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), RT_ENOKEYS);
	s.curves[1].n_keys = 2;
	s.curves[0].keys[2].t = 10;
	assert_int_equal(rt_retime(&s, hpairs, 3, &p, &out), RT_EORDER);
	assert_memory_equal(&out, &sentinel, sizeof(out));
	rt_curveset_clear(&s);
}

/* ---- the authors' scenes ---- */

struct scene {
	const char *name;
	/* §5 number issue: the segment the authors repeated, in reference
	 * animation frames (0, 0: none). */
	double	repeat_f0, repeat_f1;
	/* Relative tolerance on their tangent scales, and why if > 1e-6. */
	double	tol;
	const char *why;
};

static const struct scene scenes[] = {
	{ "bouncing_ball_retiming", 0, 0, 1e-6, NULL },
	{ "bouncing_ball_samenumber", 0, 0, 1e-6, NULL },
	{ "semantic_ball", 0, 0, 1e-6, NULL },
	/* The new take bounces once more: the authors repeated the last
	 * reference segment between two matched impulses (frames 340 and
	 * 491, snapped to the keys 341 and 491), so their reference
	 * timeline gains 150 frames and their snapped match 641 = 491 + 150
	 * is the copy of 491 (checked below). */
	{ "bouncing_ball_plus1_pretty", 341, 491, 5e-6,
	  "scipy lsqr at its default atol = btol = 1e-8 stops short of the "
	  "exact minimum; here by up to 3.1e-6 (our solve is exact, see "
	  "scales_match_dense_normal_equations)" },
};

static const char *const weights[] = { "0", "1", "5" };

static json_t *load_json(const char *scene, const char *file)
{
	json_error_t err;
	json_t *j = json_load_file(rt_test_pair_file(scene, file), 0, &err);

	if (!j)
		fail_msg("%s/%s:%d: %s", scene, file, err.line, err.text);
	return j;
}

static double num(const json_t *j)
{
	assert_true(json_is_number(j));
	return json_number_value(j);
}

static enum rt_interp parse_interp(const char *s)
{
	if (!strcmp(s, "constant"))
		return RT_INTERP_CONSTANT;
	if (!strcmp(s, "linear"))
		return RT_INTERP_LINEAR;
	if (!strcmp(s, "bezier"))
		return RT_INTERP_BEZIER;
	return RT_INTERP_OTHER;
}

static enum rt_handle parse_handle(const char *s)
{
	static const char *const names[] = {
		"free", "aligned", "vector", "auto", "auto_clamped",
	};

	for (size_t i = 0; i < N_ARRAY(names); i++)
		if (!strcmp(s, names[i]))
			return (enum rt_handle)i;
	fail_msg("unknown handle type %s", s);
	return RT_HANDLE_FREE;
}

static int in_drives(const json_t *drives, const char *name)
{
	for (size_t i = 0; i < json_array_size(drives); i++)
		if (!strcmp(json_string_value(json_array_get(drives, i)), name))
			return 1;
	return 0;
}

/* curves.json to a curve set; the channels in drives are retimed. */
static void load_curves(const char *scene, const json_t *drives,
			struct rt_curveset *s)
{
	json_t *root = load_json(scene, "curves.json");
	json_t *cv = json_object_get(root, "curves");

	set_init(s, json_array_size(cv));
	s->fps = num(json_object_get(root, "fps"));
	for (size_t c = 0; c < s->n; c++) {
		json_t *jc = json_array_get(cv, c);
		json_t *jk = json_object_get(jc, "keys");
		struct rt_curve *rc = &s->curves[c];

		rc->name = strdup(json_string_value(json_object_get(jc, "name")));
		rc->n_keys = json_array_size(jk);
		rc->keys = calloc(rc->n_keys, sizeof(*rc->keys));
		assert_non_null(rc->keys);
		rc->retime = in_drives(drives, rc->name);
		rc->src = (int32_t)c;
		for (size_t k = 0; k < rc->n_keys; k++) {
			json_t *o = json_array_get(jk, k);
			json_t *hl = json_object_get(o, "hl");
			json_t *hr = json_object_get(o, "hr");

			rc->keys[k] = (struct rt_key){
				.t = num(json_object_get(o, "t")),
				.v = num(json_object_get(o, "v")),
				.hl = { num(json_array_get(hl, 0)),
					num(json_array_get(hl, 1)) },
				.hr = { num(json_array_get(hr, 0)),
					num(json_array_get(hr, 1)) },
				.interp = parse_interp(json_string_value(
					json_object_get(o, "interp"))),
				.hl_type = parse_handle(json_string_value(
					json_object_get(o, "hl_type"))),
				.hr_type = parse_handle(json_string_value(
					json_object_get(o, "hr_type"))),
				.src = (int32_t)k,
			};
		}
	}
	json_decref(root);
}

static size_t load_pairs(const json_t *a, struct rt_frame_pair *w,
			 size_t cap)
{
	size_t n = json_array_size(a);

	assert_true(n >= 2 && n <= cap);
	for (size_t i = 0; i < n; i++)
		w[i] = (struct rt_frame_pair){
			num(json_array_get(json_array_get(a, i), 0)),
			num(json_array_get(json_array_get(a, i), 1)),
		};
	return n;
}

/* Loads a scene: its run, curves (with the authors' repeat applied) and
 * the pairs they retimed with (their matches snapped to keys). */
static json_t *scene_load(const struct scene *sc, struct rt_curveset *s,
			  struct rt_frame_pair *w, size_t *n, size_t cap)
{
	json_t *e = load_json(sc->name, "expected.json");
	json_t *run = json_array_get(json_object_get(e, "runs"), 0);

	assert_non_null(run);
	load_curves(sc->name, json_object_get(run, "drives"), s);
	*n = load_pairs(json_object_get(run,
		"snapped_matches_animation_frames_[ref_key,new]"), w, cap);
	assert_int_equal(json_is_true(json_object_get(run, "number_issue")),
			 sc->repeat_f1 > 0);
	if (sc->repeat_f1 > 0) {
		double shift = 0;

		assert_int_equal(rt_curveset_repeat(s, sc->repeat_f0,
						    sc->repeat_f1, &shift), 0);
		assert_true(shift == sc->repeat_f1 - sc->repeat_f0);
		/* The repeated bounce's impulse: the copy of the segment end. */
		assert_true(w[*n - 2].ref_f == sc->repeat_f1 + shift);
	}
	return e;
}

struct deviation {
	double	scale;		/* max relative, tangent scales */
	double	time;		/* max absolute over compared keys, frames */
	double	value;
	double	handle;		/* max absolute, both handle components */
	size_t	keys;		/* keys compared */
	size_t	slips;		/* left handles where the authors' backward
				 * interpolation differs from ours */
};

static double vdist(const double a[2], const double b[2])
{
	return fmax(fabs(a[0] - b[0]), fabs(a[1] - b[1]));
}

static int is_matched(const struct rt_retime_out *o, double t)
{
	for (size_t k = 0; k < o->n; k++)
		if (o->warp[k].ref_f == t)
			return 1;
	return 0;
}

/* One retimed channel against the authors' curve, keys inside the first
 * and last matches only: outside them the authors' warp clamps keys onto
 * the first or last new frame (several keys on one frame), a slip we do
 * not copy; there we only check our extrapolation. */
static void compare_curve(const struct rt_curve *in, const struct rt_curve *c,
			  const json_t *x, const struct rt_retime_out *o,
			  double tol, int reg0, struct deviation *dev)
{
	const json_t *jt = json_object_get(x, "time");
	const json_t *jv = json_object_get(x, "value");
	const json_t *jl = json_object_get(x, "handle_left");
	const json_t *jr = json_object_get(x, "handle_right");

	assert_int_equal(json_array_size(jt), c->n_keys);
	for (size_t i = 0; i < c->n_keys; i++) {
		const struct rt_key *a = &in->keys[i], *b = &c->keys[i];
		double et = num(json_array_get(jt, i));
		double el[2] = { num(json_array_get(json_array_get(jl, i), 0)),
				 num(json_array_get(json_array_get(jl, i), 1)) };
		double er[2] = { num(json_array_get(json_array_get(jr, i), 0)),
				 num(json_array_get(json_array_get(jr, i), 1)) };
		/* Handle tolerance: their relative λ error on our vector. */
		double tl = 1e-9 + 2 * tol * hypot(b->hl[0] - b->t, b->hl[1] - b->v);
		double tr = 1e-9 + 2 * tol * hypot(b->hr[0] - b->t, b->hr[1] - b->v);

		assert_true(b->v == a->v);
		if (a->t < o->warp[0].ref_f || a->t > o->warp[o->n - 1].ref_f) {
			assert_true(b->t == rt_warp_eval(o->warp, o->n, a->t));
			continue;
		}
		dev->keys++;
		assert_near(b->t, et, 1e-9);
		assert_true(b->v == num(json_array_get(jv, i)));
		assert_near(b->hr[0], er[0], tr);
		assert_near(b->hr[1], er[1], tr);
		dev->time = fmax(dev->time, fabs(b->t - et));
		dev->value = fmax(dev->value,
				  fabs(b->v - num(json_array_get(jv, i))));
		dev->handle = fmax(dev->handle, vdist(b->hr, er));
		if (reg0 || is_matched(o, a->t)) {
			assert_near(b->hl[0], el[0], tl);
			assert_near(b->hl[1], el[1], tl);
			dev->handle = fmax(dev->handle, vdist(b->hl, el));
		} else {
			/* Between matches both our handles take one λ; the
			 * authors' right handle used it too, their left one
			 * interpolated backwards. So our left handle must be
			 * the input's scaled by the λ of their right one. */
			double lam = (er[0] - et) / (a->hr[0] - a->t);

			assert_near(b->hl[0] - b->t, lam * (a->hl[0] - a->t), tl);
			assert_near(b->hl[1] - b->v, lam * (a->hl[1] - a->v), tl);
			dev->slips += vdist(b->hl, el) > tl;
		}
	}
}

static void compare_weight(const struct scene *sc, const struct rt_curveset *s,
			   const struct rt_frame_pair *w, size_t n,
			   const json_t *run, const char *weight)
{
	const json_t *ts = json_object_get(json_object_get(run,
		"tangent_scales_by_regularization_weight"), weight);
	const json_t *rc = json_object_get(json_object_get(run,
		"retimed_curves_by_regularization_weight"), weight);
	struct deviation dev = { 0 };
	struct rt_retime_out out;
	struct rt_params p;
	size_t compared = 0;

	assert_non_null(ts);
	assert_non_null(rc);
	rt_params_default(&p);
	/* Their snapping, unit end scales, smooth-key test, no clamp. */
	p.authors_compat = 1;
	p.regularization = strtod(weight, NULL);
	assert_int_equal(rt_retime(s, w, n, &p, &out), 0);
	assert_int_equal(out.n, n);
	assert_int_equal(json_array_size(json_object_get(ts, "left")), n);
	for (size_t k = 0; k < n; k++) {
		double el = num(json_array_get(json_object_get(ts, "left"), k));
		double er = num(json_array_get(json_object_get(ts, "right"), k));

		/* Their pairs sit on keys: snapping keeps them. */
		assert_true(out.snapped[k] && out.warp[k].ref_f == w[k].ref_f);
		assert_near(out.lambda_left[k], el, sc->tol * fabs(el));
		assert_near(out.lambda_right[k], er, sc->tol * fabs(er));
		dev.scale = fmax(dev.scale, fabs(out.lambda_left[k] - el) / fabs(el));
		dev.scale = fmax(dev.scale, fabs(out.lambda_right[k] - er) / fabs(er));
	}
	for (size_t c = 0; c < s->n; c++) {
		const struct rt_curve *in = &s->curves[c];
		const json_t *x = json_object_get(rc, in->name);

		if (!in->retime) {
			assert_null(x);
			continue;
		}
		assert_non_null(x);
		compare_curve(in, &out.curves.curves[c], x, &out, sc->tol,
			      p.regularization == 0, &dev);
		compared++;
	}
	assert_true(compared > 0);
	assert_int_equal(rt_curveset_validate(&out.curves, NULL, NULL), 0);
	print_message("%-27s w=%s: scales %.1e rel, %zu keys: time %.1e, "
		      "value %.1e, handles %.1e; authors' backward left "
		      "handles differ on %zu\n", sc->name, weight, dev.scale,
		      dev.keys, dev.time, dev.value, dev.handle, dev.slips);
	rt_retime_out_clear(&out);
}

static void authors_scales_and_curves(void **state)
{
	(void)state;
	for (size_t i = 0; i < N_ARRAY(scenes); i++) {
		const struct scene *sc = &scenes[i];
		struct rt_frame_pair w[32];
		struct rt_curveset s;
		size_t n;
		json_t *e = scene_load(sc, &s, w, &n, N_ARRAY(w));
		json_t *run = json_array_get(json_object_get(e, "runs"), 0);

		if (sc->why)
			print_message("%s: tolerance %g: %s\n", sc->name,
				      sc->tol, sc->why);
		for (size_t k = 0; k < N_ARRAY(weights); k++)
			compare_weight(sc, &s, w, n, run, weights[k]);
		json_decref(e);
		rt_curveset_clear(&s);
	}
}

static void authors_matches_snap_to_their_keys(void **state)
{
	(void)state;
	for (size_t i = 0; i < N_ARRAY(scenes); i++) {
		const struct scene *sc = &scenes[i];
		struct rt_frame_pair w[32], raw[32];
		struct rt_curveset s;
		struct rt_retime_out out;
		struct rt_params p;
		size_t n;
		json_t *e = scene_load(sc, &s, w, &n, N_ARRAY(w));
		json_t *run = json_array_get(json_object_get(e, "runs"), 0);

		assert_int_equal(load_pairs(json_object_get(run,
			"matches_animation_frames_[ref,new]"), raw, 32), n);
		rt_params_default(&p);
		p.authors_compat = 1;	/* keys onto the new impulses */
		assert_int_equal(rt_retime(&s, raw, n, &p, &out), 0);
		for (size_t k = 0; k < n; k++) {
			assert_int_equal(out.snapped[k], 1);
			assert_true(out.warp[k].new_f == w[k].new_f);
			/* plus1's match at 69 snaps to the scale channels'
			 * key at 60 (9 frames) in our union of the retimed
			 * channels' keys; the authors snapped it to location
			 * Y's 56 (13 frames): they used that channel's keys
			 * only. Every other match lands where theirs did. */
			if (sc->repeat_f1 > 0 && raw[k].ref_f == 69) {
				assert_true(w[k].ref_f == 56);
				assert_true(out.warp[k].ref_f == 60);
				continue;
			}
			assert_true(out.warp[k].ref_f == w[k].ref_f);
		}
		rt_retime_out_clear(&out);
		json_decref(e);
		rt_curveset_clear(&s);
	}
}

/* Every scene with curves and tangent scales is in scenes[]: none is left
 * out silently when the data grows. */
static void authors_scenes_all_compared(void **state)
{
	const char *any = rt_test_pair_file(scenes[0].name, "curves.json");
	char dir[4096];
	DIR *d;
	struct dirent *de;
	size_t found = 0;

	(void)state;
	snprintf(dir, sizeof(dir), "%s", any);
	*strrchr(dir, '/') = 0;
	*strrchr(dir, '/') = 0;
	d = opendir(dir);
	assert_non_null(d);
	while ((de = readdir(d))) {
		char path[4600];
		FILE *f;
		int listed = 0;

		if (de->d_name[0] == '.')
			continue;
		snprintf(path, sizeof(path), "%s/%s/curves.json", dir, de->d_name);
		f = fopen(path, "r");
		if (!f)
			continue;
		fclose(f);
		for (size_t i = 0; i < N_ARRAY(scenes); i++)
			listed |= !strcmp(scenes[i].name, de->d_name);
		if (!listed)
			fail_msg("scene %s has curves but is not compared",
				 de->d_name);
		found++;
	}
	closedir(d);
	assert_int_equal(found, N_ARRAY(scenes));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(warp_identity_shift_and_exact_pairs),
		cmocka_unit_test(warp_monotone_and_extrapolates),
		cmocka_unit_test(scales_reg0_are_piecewise_ratios),
		cmocka_unit_test(scales_match_dense_normal_equations),
		cmocka_unit_test(scales_edge_cases),
		cmocka_unit_test(snap_nearest_ties_and_limit),
		cmocka_unit_test(snap_conflicts_keep_order),
		cmocka_unit_test(pair_smooth_if_smooth_in_any_channel),
		cmocka_unit_test(handles_keep_angle_forward_interpolation),
		cmocka_unit_test(handles_time_only_keeps_values),
		cmocka_unit_test(stepped_channels_only_move),
		cmocka_unit_test(keys_outside_matches_extrapolate),
		cmocka_unit_test(errors_leave_out_untouched),
		cmocka_unit_test(authors_scales_and_curves),
		cmocka_unit_test(authors_matches_snap_to_their_keys),
		cmocka_unit_test(authors_scenes_all_compared),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
