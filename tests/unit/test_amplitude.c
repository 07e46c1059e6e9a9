/* test_amplitude.c: gains from the impulses' strength and value scaling
 * about the contact keys (core/amplitude.h), through the whole
 * correspondence-to-curves step (core/apply.h). */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "core/amplitude.h"
#include "core/apply.h"
#include "core/correspond.h"
#include "rt_test_data.h"

#define RATE 60.0
#define N_IMP 4

static const double imp_t[N_IMP] = { 1.0, 2.0, 3.0, 4.0 };

/* Two takes with the same impulses, the new one gain times stronger and
 * 10 % slower. */
static void make_takes(double gain, struct rt_series *a, struct rt_series *b)
{
	size_t na = 330, nb = 360;

	rt_test_seed(3);
	*a = (struct rt_series){ .rate_hz = RATE, .n = na };
	*b = (struct rt_series){ .rate_hz = RATE, .n = nb };
	a->v = malloc(na * sizeof(double));
	b->v = malloc(nb * sizeof(double));
	rt_test_noise(a->v, na, 0.2);
	rt_test_noise(b->v, nb, 0.2);
	for (size_t i = 0; i < N_IMP; i++) {
		rt_test_spike(a->v, na, (size_t)lround(imp_t[i] * RATE), 6);
		rt_test_spike(b->v, nb, (size_t)lround(imp_t[i] * 1.1 * RATE),
			      6 * gain);
	}
}

static struct rt_key key_at(double t, double v, double hdt, double hdv,
			    enum rt_handle type)
{
	return (struct rt_key){
		.t = t, .v = v, .hl = { t - hdt, v - hdv },
		.hr = { t + hdt, v + hdv }, .interp = RT_INTERP_BEZIER,
		.hl_type = type, .hr_type = type, .src = -1,
	};
}

/* A bouncing ball on the impulse frames (t * 60): contacts at 0 with
 * vector-like V handles, apexes of height 1 + i/2 with flat handles; plus
 * a stepped channel (sprite frames) and an opted-out one. */
static void make_ball(struct rt_curveset *s)
{
	struct rt_curve *c = calloc(3, sizeof(*c));
	size_t nk = 2 * N_IMP - 1;

	*s = (struct rt_curveset){ .fps = RATE, .curves = c, .n = 3 };
	for (size_t ch = 0; ch < 3; ch++) {
		c[ch].keys = calloc(nk, sizeof(struct rt_key));
		c[ch].n_keys = nk;
		c[ch].retime = 1;
		for (size_t k = 0; k < nk; k++) {
			double t = (imp_t[0] + 0.5 * (double)k) * RATE;
			int apex = k % 2;
			double h = 1.0 + 0.5 * (double)(k / 2);

			c[ch].keys[k] = apex ? key_at(t, h, 8, 0, RT_HANDLE_AUTO_CLAMPED)
					     : key_at(t, 0, 5, 2, RT_HANDLE_FREE);
			if (!apex)
				c[ch].keys[k].hl[1] = 2;	/* a V */
			if (ch == 1)
				c[ch].keys[k].interp = RT_INTERP_CONSTANT;
		}
	}
	c[0].name = strdup("location Z");
	c[1].name = strdup("sprite frame");
	c[2].name = strdup("scale Z");
	c[2].no_amplitude = 1;
}

struct run {
	struct rt_series a;
	struct rt_series b;
	struct rt_corr	*c;
	struct rt_curveset ball;
	struct rt_applied timing;	/* amplitude off */
	struct rt_applied amp;		/* amplitude on */
};

static void run_all(double gain, struct run *r)
{
	struct rt_params p;

	memset(r, 0, sizeof(*r));
	make_takes(gain, &r->a, &r->b);
	rt_params_default(&p);
	assert_int_equal(rt_correspond(&r->a, &r->b, &p, &r->c), 0);
	assert_int_equal(r->c->n_pairs, N_IMP);
	make_ball(&r->ball);
	assert_int_equal(rt_apply_corr(r->c, &r->ball, 0, 0, &p, &r->timing), 0);
	p.amplitude = 1;
	assert_int_equal(rt_apply_corr(r->c, &r->ball, 0, 0, &p, &r->amp), 0);
}

static void run_clear(struct run *r)
{
	rt_applied_clear(&r->timing);
	rt_applied_clear(&r->amp);
	rt_curveset_clear(&r->ball);
	rt_corr_free(r->c);
	rt_series_clear(&r->a);
	rt_series_clear(&r->b);
}

/* Apex heights scale by the gain (within 10 %), contacts stay on the
 * floor, times are the timing-only retime's, stepped and opted-out
 * channels are untouched. */
static void check_arcs(const struct run *r, double gain)
{
	const struct rt_curve *t = &r->timing.out.curves.curves[0];
	const struct rt_curve *a = &r->amp.out.curves.curves[0];

	for (size_t i = 0; i < N_IMP; i++) {
		assert_true(fabs(r->amp.gain[i] / gain - 1) < 0.10);
		assert_true(r->timing.gain[i] == 1.0);
	}
	for (size_t k = 0; k < a->n_keys; k++) {
		assert_true(a->keys[k].t == t->keys[k].t);
		if (k % 2 == 0) {
			if (a->keys[k].v != 0)
				fail_msg("contact %zu at %.2f lifted to %g (knots %.2f %.2f %.2f %.2f)",
					 k, a->keys[k].t, a->keys[k].v,
					 r->amp.out.warp[1].ref_f,
					 r->amp.out.warp[2].ref_f,
					 r->amp.out.warp[3].ref_f,
					 r->amp.out.warp[4].ref_f);
			continue;
		}
		if (fabs(a->keys[k].v / t->keys[k].v / gain - 1) > 0.10)
			fail_msg("apex %zu: %.3f, timing-only %.3f, gain %.2f", k,
				 a->keys[k].v, t->keys[k].v, gain);
		/* a flat apex tangent stays flat */
		assert_true(fabs(a->keys[k].hl[1] - a->keys[k].v) < 1e-12);
	}
	for (size_t ch = 1; ch < 3; ch++)
		for (size_t k = 0; k < a->n_keys; k++)
			assert_memory_equal(&r->amp.out.curves.curves[ch].keys[k],
					    &r->timing.out.curves.curves[ch].keys[k],
					    sizeof(struct rt_key));
}

static void twice_as_strong_twice_as_high(void **st)
{
	struct run r;

	(void)st;
	run_all(2.0, &r);
	check_arcs(&r, 2.0);
	run_clear(&r);
}

static void half_as_strong_half_as_high(void **st)
{
	struct run r;

	(void)st;
	run_all(0.5, &r);
	check_arcs(&r, 0.5);
	run_clear(&r);
}

/* Gains of exactly 1 (clamped there) return the timing-only curves bit for
 * bit. */
static void unit_gains_change_nothing(void **st)
{
	struct rt_params p;
	struct run r;
	struct rt_applied one;

	(void)st;
	run_all(2.0, &r);
	rt_params_default(&p);
	p.amplitude = 1;
	p.gain_min = p.gain_max = 1;
	assert_int_equal(rt_apply_corr(r.c, &r.ball, 0, 0, &p, &one), 0);
	for (size_t ch = 0; ch < 3; ch++) {
		const struct rt_curve *x = &one.out.curves.curves[ch];
		const struct rt_curve *y = &r.timing.out.curves.curves[ch];

		assert_int_equal(x->n_keys, y->n_keys);
		assert_memory_equal(x->keys, y->keys,
				    x->n_keys * sizeof(struct rt_key));
	}
	rt_applied_clear(&one);
	run_clear(&r);
}

/* Gains are clamped to the user's range. */
static void gains_clamped(void **st)
{
	struct rt_params p;
	struct run r;
	double g[N_IMP];

	(void)st;
	run_all(2.0, &r);
	rt_params_default(&p);
	p.gain_max = 1.5;
	assert_int_equal(rt_amplitude_gains(r.c, &p, g), 0);
	for (size_t i = 0; i < N_IMP; i++)
		assert_true(g[i] == 1.5);
	p.gain_min = 2;
	p.gain_max = 1;
	assert_int_equal(rt_amplitude_gains(r.c, &p, g), -EINVAL);
	run_clear(&r);
}

static void curve_eval(void **st)
{
	struct rt_key k[3] = {
		/* handles a third of the way: the bezier is the straight line */
		key_at(0, 0, 0, 0, RT_HANDLE_FREE),
		key_at(30, 3, 0, 0, RT_HANDLE_FREE),
		key_at(60, 3, 0, 0, RT_HANDLE_FREE),
	};
	struct rt_curve c = { .keys = k, .n_keys = 3 };

	(void)st;
	k[0].hr[0] = 10;
	k[0].hr[1] = 1;
	k[1].hl[0] = 20;
	k[1].hl[1] = 2;
	assert_true(fabs(rt_curve_eval(&c, 15) - 1.5) < 1e-9);
	assert_true(rt_curve_eval(&c, -5) == 0);
	assert_true(rt_curve_eval(&c, 99) == 3);
	k[1].interp = RT_INTERP_CONSTANT;
	assert_true(rt_curve_eval(&c, 45) == 3);
	k[1].v = 1;
	k[1].interp = RT_INTERP_LINEAR;
	assert_true(fabs(rt_curve_eval(&c, 45) - 2) < 1e-12);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(twice_as_strong_twice_as_high),
		cmocka_unit_test(half_as_strong_half_as_high),
		cmocka_unit_test(unit_gains_change_nothing),
		cmocka_unit_test(gains_clamped),
		cmocka_unit_test(curve_eval),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
