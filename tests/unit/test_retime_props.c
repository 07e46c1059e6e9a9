/* test_retime_props.c: the retiming's invariants (method.md §6.2, §6.4) as
 * properties over every curve set we have: the fixture's, every
 * curves.json of $RT_SHARED/data/pairs, and generated channels with
 * aligned, broken (free), vector, auto and auto-clamped bezier keys, linear
 * and constant segments.
 * 1. identity: pairs on the identity change no key time, value or handle;
 * 2. shift: pairs delayed by d move every key and handle by d;
 * 3. uniform scale k (0.5, 1.5, 3): key times scale by k about the first
 *    match, handle time offsets by k;
 * 4. random monotone pairs: keys keep their order, values never change,
 *    handles of stepped segments only move with their key;
 * 5. no retimed bezier segment leaves its original value range, checked
 *    by sampling each segment independently of core/overshoot.c;
 * and end to end (rt_correspond + rt_apply_corr) on the real takes: a take
 * against itself, and against itself delayed, moves keys by exactly that.
 * Matches sit off the keys (up to 1.5 frames) so snapping by offset is
 * exercised, not bypassed. */
#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "core/apply.h"
#include "core/correspond.h"
#include "core/curves.h"
#include "core/overshoot.h"
#include "core/params.h"
#include "core/retime.h"
#include "core/signal.h"
#include "formats/curves_json.h"
#include "rt_test_curves.h"
#include "rt_test_data.h"

#define N_ARRAY(a) (sizeof(a) / sizeof((a)[0]))
#define MAX_SETS 16
#define MAX_PAIRS 64

#define assert_near(a, b, tol)						\
	do {								\
		double a_ = (a), b_ = (b);				\
		if (!(fabs(a_ - b_) <= (tol)))				\
			fail_msg("%s: %s = %.17g, expected %.17g (tol %g)", \
				 where, #a, a_, b_, (double)(tol));	\
	} while (0)

struct set {
	char			label[160];
	struct rt_curveset	s;
};

static struct set sets[MAX_SETS];
static size_t n_sets;

/* ---- curve sets ---- */

static void add_file(const char *label, const char *path)
{
	struct rt_fmt_err e = { 0 };
	struct set *st = &sets[n_sets];

	assert_true(n_sets < MAX_SETS);
	if (rt_curves_json_read(path, &st->s, NULL, &e) != 0)
		fail_msg("%s", e.msg);
	snprintf(st->label, sizeof(st->label), "%s", label);
	n_sets++;
}

static void add_curve(struct rt_curveset *s, const char *name,
		      const struct rt_key *k, size_t n)
{
	rt_test_curve_init(&s->curves[s->n++], name, k, n, 1);
}

/* A bouncing ball (steep vector contacts, auto-clamped tops, one small
 * hop), a smooth aligned channel, a broken one, auto keys, a linear and a
 * stepped channel, keyed at different frames. */
static void add_generated(void)
{
	const enum rt_interp B = RT_INTERP_BEZIER, L = RT_INTERP_LINEAR,
			     C = RT_INTERP_CONSTANT;
	const struct rt_key ball[] = {
		rt_test_key(1, 0, -3, 1.2, 3, 1.2, B, RT_HANDLE_FREE),
		rt_test_key(12, 2.0, -4, 0, 4, 0, B, RT_HANDLE_AUTO_CLAMPED),
		rt_test_key(24, 0, -1.5, 1.8, 1.5, 1.8, B, RT_HANDLE_FREE),
		rt_test_key(32, 0.77, -2.5, 0, 2.5, 0, B, RT_HANDLE_AUTO_CLAMPED),
		rt_test_key(40, 0, -1.5, 1.4, 1.5, 1.4, B, RT_HANDLE_FREE),
		rt_test_key(47, 0.3, -2, 0, 2, 0, B, RT_HANDLE_AUTO_CLAMPED),
		rt_test_key(55, 0, -2, 0, 2, 0, B, RT_HANDLE_VECTOR),
		rt_test_key(70, 0, -5, 0, 5, 0, B, RT_HANDLE_AUTO_CLAMPED),
	};
	const struct rt_key aligned[] = {
		rt_test_key(0, 0, -2, -1, 2, 1, B, RT_HANDLE_ALIGNED),
		rt_test_key(18, 3, -3, -0.5, 3, 0.5, B, RT_HANDLE_ALIGNED),
		rt_test_key(33, -1, -4, 2, 4, -2, B, RT_HANDLE_ALIGNED),
		rt_test_key(61, 2, -5, 0.3, 5, -0.3, B, RT_HANDLE_ALIGNED),
	};
	const struct rt_key broken[] = {
		rt_test_key(5, 1, -2, 0.5, 2, 2, B, RT_HANDLE_FREE),
		rt_test_key(26, -2, -3, 3, 6, 1, B, RT_HANDLE_FREE),
		rt_test_key(44, 0.5, -1, -1, 4, 3, B, RT_HANDLE_FREE),
		rt_test_key(66, 0, -2, 0.1, 2, -0.1, B, RT_HANDLE_FREE),
	};
	const struct rt_key autok[] = {
		rt_test_key(3, 0, -2, 0, 2, 0, B, RT_HANDLE_AUTO),
		rt_test_key(20, 5, -3, -1, 3, 1, B, RT_HANDLE_AUTO),
		rt_test_key(41, 1, -3, 0.8, 3, -0.8, B, RT_HANDLE_AUTO),
		rt_test_key(58, 4, -2, 0, 2, 0, B, RT_HANDLE_AUTO),
	};
	const struct rt_key linear[] = {
		rt_test_key(2, 0, -1, 0, 1, 0, L, RT_HANDLE_VECTOR),
		rt_test_key(30, 10, -1, 0, 1, 0, L, RT_HANDLE_VECTOR),
		rt_test_key(50, 4, -1, 0, 1, 0, L, RT_HANDLE_VECTOR),
		rt_test_key(64, 6, -1, 0, 1, 0, L, RT_HANDLE_VECTOR),
	};
	const struct rt_key stepped[] = {
		rt_test_key(0, 1, -1, 0.3, 1, 0.3, C, RT_HANDLE_FREE),
		rt_test_key(16, 2, -1, 0.3, 1, 0.3, C, RT_HANDLE_FREE),
		rt_test_key(29, 3, -1, 0.3, 1, 0.3, C, RT_HANDLE_FREE),
		rt_test_key(52, 4, -1, 0.3, 1, 0.3, B, RT_HANDLE_FREE),
		rt_test_key(63, 5, -2, 1, 2, 1, C, RT_HANDLE_FREE),
	};
	struct set *st = &sets[n_sets++];

	snprintf(st->label, sizeof(st->label), "generated");
	st->s.fps = 24;
	st->s.curves = calloc(6, sizeof(struct rt_curve));
	assert_non_null(st->s.curves);
	add_curve(&st->s, "ball", ball, N_ARRAY(ball));
	add_curve(&st->s, "aligned", aligned, N_ARRAY(aligned));
	add_curve(&st->s, "broken", broken, N_ARRAY(broken));
	add_curve(&st->s, "auto", autok, N_ARRAY(autok));
	add_curve(&st->s, "linear", linear, N_ARRAY(linear));
	add_curve(&st->s, "stepped", stepped, N_ARRAY(stepped));
	assert_int_equal(rt_curveset_validate(&st->s, NULL, NULL), 0);
}

static void add_shared_scenes(void)
{
	char dir[4096];
	DIR *d;
	struct dirent *de;

	snprintf(dir, sizeof(dir), "%s",
		 rt_test_pair_file("bouncing_ball_retiming", "curves.json"));
	*strrchr(dir, '/') = 0;
	*strrchr(dir, '/') = 0;
	d = opendir(dir);
	assert_non_null(d);
	while ((de = readdir(d))) {
		char path[4400];
		FILE *f;

		if (de->d_name[0] == '.')
			continue;
		snprintf(path, sizeof(path), "%s/%s/curves.json", dir,
			 de->d_name);
		f = fopen(path, "r");
		if (!f)
			continue;
		fclose(f);
		add_file(de->d_name, path);
	}
	closedir(d);
}

static int setup(void **state)
{
	(void)state;
	add_file("fixture bouncing_ball_retiming",
		 "fixtures/bouncing_ball_retiming/curves.json");
	add_shared_scenes();
	add_generated();
	assert_true(n_sets >= 6);	/* fixture, 4 scenes with curves, generated */
	return 0;
}

static int teardown(void **state)
{
	(void)state;
	for (size_t i = 0; i < n_sets; i++)
		rt_curveset_clear(&sets[i].s);
	n_sets = 0;
	return 0;
}

/* ---- matches ---- */

/* Reference frames of matches: about every third key time of the set,
 * moved off it by up to 1.5 frames, strictly increasing. */
static size_t match_frames(const struct rt_curveset *s, double *ref,
			   size_t cap)
{
	double *t;
	size_t *count, n, m = 0;

	assert_int_equal(rt_curveset_key_times(s, &t, &count, &n), 0);
	for (size_t i = 1; i < n && m < cap; i += 3) {
		double f = t[i] + 3.0 * (rt_test_urand() - 0.5);

		if (m == 0 || f > ref[m - 1] + 0.5)
			ref[m++] = f;
	}
	free(t);
	free(count);
	assert_true(m >= 2);
	return m;
}

static void retime(const struct rt_curveset *s,
		   const struct rt_frame_pair *w, size_t n,
		   const struct rt_params *p, struct rt_retime_out *out)
{
	int r = rt_retime(s, w, n, p, out);

	if (r != 0)
		fail_msg("rt_retime: %s", rt_strerror(r));
	assert_int_equal(rt_curveset_validate(&out->curves, NULL, NULL), 0);
}

/* ---- 1-3: identity, shift, scale ---- */

/* Every key of every channel mapped by t -> b + k (t - a): time exactly
 * so, handle time offsets times k, values untouched, handle value offsets
 * times k (keep-angle) unless listed as clamped, then times its factor
 * too, or untouched (time-only). */
static void check_linear(const char *where, const struct rt_curveset *in,
			 const struct rt_retime_out *o, double a, double b,
			 double k, int time_only)
{
	for (size_t c = 0; c < in->n; c++) {
		const struct rt_curve *ci = &in->curves[c];
		const struct rt_curve *co = &o->curves.curves[c];

		for (size_t i = 0; i < ci->n_keys; i++) {
			const struct rt_key *x = &ci->keys[i], *y = &co->keys[i];
			double tol = 1e-9 * fmax(1.0, fabs(x->t));
			enum rt_interp arr = i > 0 ? ci->keys[i - 1].interp
						  : x->interp;
			int lconst = arr == RT_INTERP_CONSTANT;
			int rconst = x->interp == RT_INTERP_CONSTANT;
			double kl = lconst ? 1.0 : k, kr = rconst ? 1.0 : k;
			double vl = time_only ? 1.0 : kl, vr = time_only ? 1.0 : kr;

			/* The clamp acts on handles of bezier segments. */
			for (size_t q = 0; q < o->n_clamped; q++) {
				if (o->clamped[q].curve != c ||
				    o->clamped[q].key != i)
					continue;
				if (arr == RT_INTERP_BEZIER)
					vl *= o->clamped[q].factor;
				if (x->interp == RT_INTERP_BEZIER)
					vr *= o->clamped[q].factor;
			}
			assert_near(y->t, b + k * (x->t - a), tol);
			assert_true(y->v == x->v);
			assert_near(y->hl[0] - y->t, kl * (x->hl[0] - x->t), tol);
			assert_near(y->hr[0] - y->t, kr * (x->hr[0] - x->t), tol);
			assert_near(y->hl[1] - y->v, vl * (x->hl[1] - x->v),
				    1e-9 * fmax(1.0, fabs(x->hl[1])));
			assert_near(y->hr[1] - y->v, vr * (x->hr[1] - x->v),
				    1e-9 * fmax(1.0, fabs(x->hr[1])));
		}
	}
}

static void linear_case(const struct set *st, double a, double d, double k,
			enum rt_handle_mode mode, size_t n_pairs)
{
	double ref[MAX_PAIRS];
	struct rt_frame_pair w[MAX_PAIRS];
	size_t n = match_frames(&st->s, ref, MAX_PAIRS);
	struct rt_retime_out o;
	struct rt_params p;
	char where[256];

	if (n_pairs && n_pairs < n)
		n = n_pairs;
	for (size_t i = 0; i < n; i++)
		w[i] = (struct rt_frame_pair){ ref[i],
					       a + d + k * (ref[i] - a) };
	rt_params_default(&p);
	p.handle_mode = mode;
	snprintf(where, sizeof(where), "%.160s, %zu pairs, shift %g, scale %g%s",
		 st->label, n, d, k,
		 mode == RT_HANDLES_TIME_ONLY ? ", time-only" : "");
	retime(&st->s, w, n, &p, &o);
	/* The mapped origin: a + d; keys go by t -> a + d + k (t - a). */
	check_linear(where, &st->s, &o, a, a + d, k,
		     mode == RT_HANDLES_TIME_ONLY);
	if (k != 1.0) {
		rt_retime_out_clear(&o);
		return;
	}
	for (size_t c = 0; c < st->s.n; c++)
		for (size_t i = 0; i < st->s.curves[c].n_keys; i++) {
			const struct rt_key *x = &st->s.curves[c].keys[i];
			const struct rt_key *y = &o.curves.curves[c].keys[i];

			assert_near(y->t, x->t + d, 1e-9);
			assert_near(y->hl[0], x->hl[0] + d, 1e-9);
			assert_near(y->hr[0], x->hr[0] + d, 1e-9);
			assert_near(y->hl[1], x->hl[1], 1e-9);
			assert_near(y->hr[1], x->hr[1], 1e-9);
		}
	assert_int_equal(o.n_clamped, 0);
	rt_retime_out_clear(&o);
}

static void identity_changes_nothing(void **state)
{
	(void)state;
	rt_test_seed(11);
	for (size_t i = 0; i < n_sets; i++) {
		linear_case(&sets[i], 0, 0, 1, RT_HANDLES_KEEP_ANGLE, 0);
		linear_case(&sets[i], 0, 0, 1, RT_HANDLES_TIME_ONLY, 0);
		linear_case(&sets[i], 0, 0, 1, RT_HANDLES_KEEP_ANGLE, 1);
	}
}

static void shift_moves_every_key_by_it(void **state)
{
	const double d_s[] = { 0.25, -0.4, 1.7 };

	(void)state;
	rt_test_seed(12);
	for (size_t i = 0; i < n_sets; i++)
		for (size_t j = 0; j < N_ARRAY(d_s); j++) {
			double d = d_s[j] * sets[i].s.fps;

			linear_case(&sets[i], 0, d, 1, RT_HANDLES_KEEP_ANGLE, 0);
			/* One match: a plain offset. */
			linear_case(&sets[i], 0, d, 1, RT_HANDLES_KEEP_ANGLE, 1);
		}
}

static void uniform_scale_scales_times(void **state)
{
	const double k[] = { 0.5, 1.5, 3 };

	(void)state;
	rt_test_seed(13);
	for (size_t i = 0; i < n_sets; i++)
		for (size_t j = 0; j < N_ARRAY(k); j++) {
			double ref[MAX_PAIRS];

			/* About the first match, as a slower take plays. */
			rt_test_seed(13 + i * 7 + j);
			match_frames(&sets[i].s, ref, MAX_PAIRS);
			rt_test_seed(13 + i * 7 + j);
			linear_case(&sets[i], ref[0], 0, k[j],
				    RT_HANDLES_KEEP_ANGLE, 0);
			rt_test_seed(13 + i * 7 + j);
			linear_case(&sets[i], ref[0], 0, k[j],
				    RT_HANDLES_TIME_ONLY, 0);
		}
}

/* ---- 4, 5: monotone warps ---- */

/* Independent of core/overshoot.c: the segment sampled at 4001 parameter
 * values, handles shortened as Blender evaluates them. */
static void sampled_range(const struct rt_key *a, const struct rt_key *b,
			  double *lo, double *hi)
{
	double len = b->t - a->t, y1 = a->hr[1], y2 = b->hl[1];
	double d1 = fabs(a->hr[0] - a->t), d2 = fabs(b->hl[0] - b->t);

	if (d1 > len)
		y1 = a->v + (y1 - a->v) * len / d1;
	if (d2 > len)
		y2 = b->v + (y2 - b->v) * len / d2;
	*lo = INFINITY;
	*hi = -INFINITY;
	for (int i = 0; i <= 4000; i++) {
		double u = i / 4000.0, s = 1 - u;
		double y = s * s * s * a->v + 3 * s * s * u * y1 +
			   3 * s * u * u * y2 + u * u * u * b->v;

		*lo = fmin(*lo, y);
		*hi = fmax(*hi, y);
	}
}

/* Returns how many segments the retimed curves take out of range. */
static size_t overshooting(const struct rt_curveset *in,
			   const struct rt_curveset *out)
{
	size_t over = 0;

	for (size_t c = 0; c < in->n; c++) {
		const struct rt_curve *ci = &in->curves[c];

		for (size_t i = 0; i + 1 < ci->n_keys; i++) {
			double olo, ohi, lo, hi, tol;

			if (ci->keys[i].interp != RT_INTERP_BEZIER)
				continue;
			sampled_range(&ci->keys[i], &ci->keys[i + 1], &olo, &ohi);
			sampled_range(&out->curves[c].keys[i],
				      &out->curves[c].keys[i + 1], &lo, &hi);
			/* The clamp's 1e-6 of the range, plus what sampling
			 * can miss of the original's extremes. */
			tol = 2e-6 * (ohi - olo) + 1e-9 * fmax(1, fabs(ohi));
			over += lo < olo - tol || hi > ohi + tol;
		}
	}
	return over;
}

static void check_order_and_steps(const char *where,
				  const struct rt_curveset *in,
				  const struct rt_retime_out *o)
{
	for (size_t c = 0; c < in->n; c++) {
		const struct rt_curve *ci = &in->curves[c];
		const struct rt_curve *co = &o->curves.curves[c];

		for (size_t i = 0; i < ci->n_keys; i++) {
			const struct rt_key *x = &ci->keys[i], *y = &co->keys[i];

			assert_true(y->v == x->v);
			if (i > 0 && !(y->t > co->keys[i - 1].t))
				fail_msg("%s: %s key %zu out of order", where,
					 ci->name, i);
			if (x->interp == RT_INTERP_CONSTANT) {
				assert_near(y->hr[0] - y->t, x->hr[0] - x->t,
					    1e-12 * fmax(1, fabs(x->t)));
				assert_true(y->hr[1] == x->hr[1]);
			}
			if (i > 0 && ci->keys[i - 1].interp == RT_INTERP_CONSTANT) {
				assert_near(y->hl[0] - y->t, x->hl[0] - x->t,
					    1e-12 * fmax(1, fabs(x->t)));
				assert_true(y->hl[1] == x->hl[1]);
			}
		}
	}
}

static void monotone_warps_keep_order_and_range(void **state)
{
	size_t clamped = 0, cases = 0;

	(void)state;
	rt_test_seed(14);
	for (size_t i = 0; i < n_sets; i++)
		for (int trial = 0; trial < 40; trial++) {
			double ref[MAX_PAIRS], nf = 0;
			struct rt_frame_pair w[MAX_PAIRS];
			size_t n = match_frames(&sets[i].s, ref, MAX_PAIRS);
			struct rt_retime_out o;
			struct rt_params p;
			char where[256];

			/* Interval ratios 0.25-4x, the extremes included. */
			for (size_t j = 0; j < n; j++) {
				double gap = j ? ref[j] - ref[j - 1] : 0;

				nf += gap * exp(log(4) * (2 * rt_test_urand() - 1));
				w[j] = (struct rt_frame_pair){ ref[j], nf + ref[0] };
			}
			rt_params_default(&p);
			p.handle_mode = trial % 4 == 3 ? RT_HANDLES_TIME_ONLY
						       : RT_HANDLES_KEEP_ANGLE;
			p.regularization = (double)(trial % 3) * 2.5;
			snprintf(where, sizeof(where), "%.160s trial %d",
				 sets[i].label, trial);
			retime(&sets[i].s, w, n, &p, &o);
			check_order_and_steps(where, &sets[i].s, &o);
			if (overshooting(&sets[i].s, &o.curves))
				fail_msg("%s: a segment leaves its range", where);
			clamped += o.n_clamped;
			cases++;
			rt_retime_out_clear(&o);
		}
	print_message("%zu random warps over %zu curve sets: no segment out of "
		      "range, %zu keys clamped\n", cases, n_sets, clamped);
	assert_true(clamped > 0);	/* the clamp was exercised */
}

/* The case: a small hop (its top key at 0.77) stretched 3x with
 * keep-angle handles. Without the clamp it leaves its range (two humps
 * above the top key, a dip below the floor); with it, it does not, the
 * keys are listed, and aligned tangents stay aligned. */
static void stretched_hop_is_clamped(void **state)
{
	struct rt_curveset s = { .fps = 24 };
	const struct rt_key hop[] = {
		rt_test_key(0, 0, -1.5, -1.4, 1.5, 1.4, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED),
		rt_test_key(8, 0.77, -2.5, 0, 2.5, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED),
		rt_test_key(16, 0, -1.5, 1.4, 1.5, 1.4, RT_INTERP_BEZIER, RT_HANDLE_FREE),
		rt_test_key(30, 0, -3, 0, 3, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED),
	};
	const struct rt_frame_pair w[] = { { 0, 0 }, { 16, 48 }, { 30, 62 } };
	struct rt_retime_out plain, o;
	struct rt_params p;
	const struct rt_key *k;
	const char *where = "3x hop";

	(void)state;
	s.curves = calloc(1, sizeof(struct rt_curve));
	assert_non_null(s.curves);
	add_curve(&s, "hop", hop, N_ARRAY(hop));
	rt_params_default(&p);
	p.regularization = 0;
	p.no_overshoot = 0;
	retime(&s, w, 3, &p, &plain);
	assert_true(overshooting(&s, &plain.curves) > 0);
	assert_int_equal(plain.n_clamped, 0);
	p.no_overshoot = 1;
	retime(&s, w, 3, &p, &o);
	assert_int_equal(overshooting(&s, &o.curves), 0);
	assert_true(o.n_clamped > 0);
	for (size_t q = 0; q < o.n_clamped; q++) {
		assert_true(o.clamped[q].factor >= 0 && o.clamped[q].factor < 1);
		assert_true(o.clamped[q].t ==
			    o.curves.curves[0].keys[o.clamped[q].key].t);
	}
	/* Key 0 is aligned: its handles still point opposite ways. */
	k = &o.curves.curves[0].keys[0];
	assert_near((k->hl[0] - k->t) * (k->hr[1] - k->v) -
		    (k->hl[1] - k->v) * (k->hr[0] - k->t), 0, 1e-12);
	/* Time components are the retime's, untouched by the clamp. */
	for (size_t i = 0; i < N_ARRAY(hop); i++) {
		assert_true(o.curves.curves[0].keys[i].hl[0] ==
			    plain.curves.curves[0].keys[i].hl[0]);
		assert_true(o.curves.curves[0].keys[i].hr[0] ==
			    plain.curves.curves[0].keys[i].hr[0]);
	}
	/* The authors' mode keeps their overshoot. */
	p.authors_compat = 1;
	rt_retime_out_clear(&o);
	retime(&s, w, 3, &p, &o);
	assert_int_equal(o.n_clamped, 0);
	rt_retime_out_clear(&o);
	rt_retime_out_clear(&plain);
	rt_curveset_clear(&s);
}

/* ---- end to end on the real takes ---- */

/* s delayed by d samples: d copies of its first value in front, same t0. */
static void delayed(const struct rt_series *s, size_t d, struct rt_series *out)
{
	*out = (struct rt_series){ .t0_s = s->t0_s, .rate_hz = s->rate_hz,
				   .n = s->n + d };
	out->v = malloc(out->n * sizeof(double));
	assert_non_null(out->v);
	for (size_t i = 0; i < d; i++)
		out->v[i] = s->v[0];
	memcpy(out->v + d, s->v, s->n * sizeof(double));
}

static void take_against_itself(const char *scene, const char *file,
				size_t d)
{
	const struct set *st = NULL;
	struct rt_series ref, new_;
	struct rt_corr *c = NULL;
	struct rt_applied a;
	struct rt_params p;
	char where[512];
	double shift;

	/* A scene without curves (x2) drives the generated channels. */
	for (size_t i = 0; i < n_sets; i++)
		if (!strcmp(sets[i].label, scene) ||
		    (!st && !strcmp(sets[i].label, "generated")))
			st = &sets[i];
	assert_non_null(st);
	rt_test_load_series(scene, file, &ref);
	delayed(&ref, d, &new_);
	shift = (double)d / ref.rate_hz * st->s.fps;
	rt_params_default(&p);
	assert_int_equal(rt_correspond(&ref, &new_, &p, &c), 0);
	snprintf(where, sizeof(where), "%.64s/%.32s delayed %zu samples (%zu pairs)",
		 scene, file, d, c->n_pairs);
	assert_true(c->n_pairs >= 2);
	assert_int_equal(rt_apply_corr(c, &st->s, 0, 0, &p, &a), 0);
	for (size_t k = 0; k < c->n_pairs; k++)
		assert_near(c->pairs[k].new_t_s - c->pairs[k].ref_t_s,
			    (double)d / ref.rate_hz, 1e-9);
	for (size_t q = 0; q < a.out.n_clamped; q++)
		fail_msg("%s: key %zu of %s clamped by %g", where,
			 a.out.clamped[q].key,
			 st->s.curves[a.out.clamped[q].curve].name,
			 a.out.clamped[q].factor);
	for (size_t ch = 0; ch < st->s.n; ch++)
		for (size_t i = 0; i < st->s.curves[ch].n_keys; i++) {
			const struct rt_key *x = &st->s.curves[ch].keys[i];
			const struct rt_key *y = &a.out.curves.curves[ch].keys[i];

			assert_near(y->t, x->t + shift, 1e-9);
			assert_near(y->hl[0], x->hl[0] + shift, 1e-9);
			assert_near(y->hr[0], x->hr[0] + shift, 1e-9);
			assert_true(y->v == x->v);
			assert_near(y->hl[1], x->hl[1], 1e-9);
			assert_near(y->hr[1], x->hr[1], 1e-9);
		}
	print_message("%s: every key moved by %.4f frames\n", where, shift);
	rt_applied_clear(&a);
	rt_corr_free(c);
	rt_series_clear(&ref);
	rt_series_clear(&new_);
}

static void real_takes_against_themselves(void **state)
{
	const char *scenes[] = { "bouncing_ball_retiming",
				 "bouncing_ball_samenumber", "semantic_ball",
				 "bouncing_ball_x2",
				 "bouncing_ball_plus1_pretty" };

	(void)state;
	for (size_t i = 0; i < N_ARRAY(scenes); i++) {
		take_against_itself(scenes[i], "ref.csv", 0);
		take_against_itself(scenes[i], "new.csv", 0);
		take_against_itself(scenes[i], "ref.csv", 30);
	}
}

/* No impulse matched: nothing is retimed, and the caller is told. */
static void no_match_refuses(void **state)
{
	struct rt_corr c = { 0 };
	struct rt_applied a;
	struct rt_params p;

	(void)state;
	c.anchors[1] = (struct rt_match){ .ref_t_s = 2.9, .new_t_s = 0.5 };
	rt_params_default(&p);
	assert_int_equal(rt_apply_corr(&c, &sets[0].s, 3, 3, &p, &a),
			 RT_ENOMATCH);
	assert_int_equal(a.out.curves.n, 0);
	rt_applied_clear(&a);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(identity_changes_nothing),
		cmocka_unit_test(shift_moves_every_key_by_it),
		cmocka_unit_test(uniform_scale_scales_times),
		cmocka_unit_test(monotone_warps_keep_order_and_range),
		cmocka_unit_test(stretched_hop_is_clamped),
		cmocka_unit_test(real_takes_against_themselves),
		cmocka_unit_test(no_match_refuses),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
