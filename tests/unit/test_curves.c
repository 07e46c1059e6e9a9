/* test_curves.c: curve validation, deep copy, the key-time union, the
 * smooth-tangent test and the §5 edits (repeat, remove, crop) on hand-built
 * curves: a bouncing ball (flat apexes, broken vector contacts), a squash
 * channel keyed at other frames, a stepped channel and a channel that is
 * passed through. */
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
#include "core/curves.h"

/* A key from its point and relative handle vectors. */
static struct rt_key key(double t, double v, double lx, double ly, double rx,
			 double ry, enum rt_interp in, enum rt_handle type,
			 int32_t src)
{
	return (struct rt_key){
		.t = t, .v = v,
		.hl = { t + lx, v + ly }, .hr = { t + rx, v + ry },
		.interp = in, .hl_type = type, .hr_type = type, .src = src,
	};
}

static void curve_init(struct rt_curve *c, const char *name,
		       const struct rt_key *k, size_t n, int retime,
		       int32_t src)
{
	c->name = strdup(name);
	c->keys = malloc(n * sizeof(*k));
	assert_non_null(c->name);
	assert_non_null(c->keys);
	memcpy(c->keys, k, n * sizeof(*k));
	c->n_keys = n;
	c->retime = retime;
	c->src = src;
}

/* cmocka 1.1 has no assert_near; this prints both operands. */
#define assert_near(a, b, tol)						\
	do {								\
		double a_ = (a), b_ = (b);				\
		if (!(fabs(a_ - b_) <= (tol)))				\
			fail_msg("%s = %.17g, expected %.17g (tol %g)",	\
				 #a, a_, b_, (double)(tol));		\
	} while (0)

#define N_ARRAY(a) (sizeof(a) / sizeof((a)[0]))
#define N_BOUNCE 5

/* Bounce: apexes at 0 and 24 (flat), contacts at 12 and 36 (broken, with
 * different right handles so a hand-over is visible), rest at 50. */
static void bounce_keys(struct rt_key *k)
{
	k[0] = key(0, 2, -4, 0, 4, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED, 0);
	k[1] = key(12, 0, -4, 1.5, 4, 1.8, RT_INTERP_BEZIER, RT_HANDLE_VECTOR, 1);
	k[2] = key(24, 2, -4, 0, 4, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED, 2);
	k[3] = key(36, 0, -4, 1.2, 3, 0.9, RT_INTERP_LINEAR, RT_HANDLE_FREE, 3);
	k[4] = key(50, 1, -5, 0, 5, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO_CLAMPED, 4);
}

/* Channels: 0 bounce (retimed), 1 squash keyed at 0 12 18 36 (retimed),
 * 2 spin keyed at 0 30 50, no key at 12 (retimed), 3 stepped sprite frames
 * at 0 12 24 (retimed), 4 passed through, keyed at 0 40. */
static void ball_set(struct rt_curveset *s)
{
	struct rt_key b[N_BOUNCE];
	const struct rt_key sq[] = {
		key(0, 1, -2, 0, 2, 0, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED, 0),
		key(12, 0.7, -2, 0.1, 2, 0.2, RT_INTERP_BEZIER, RT_HANDLE_FREE, 1),
		key(18, 1.2, -2, 0, 2, 0, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED, 2),
		key(36, 0.8, -3, 0.1, 1, 0.05, RT_INTERP_BEZIER, RT_HANDLE_FREE, 3),
	};
	const struct rt_key spin[] = {
		key(0, 0, -10, -1, 10, 1, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 0),
		key(30, 3, -10, -1, 10, 1, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 1),
		key(50, 5, -7, -0.7, 7, 0.7, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 2),
	};
	const struct rt_key sprite[] = {
		key(0, 1, -1, 0, 1, 0, RT_INTERP_CONSTANT, RT_HANDLE_FREE, 0),
		key(12, 2, -1, 0, 1, 0, RT_INTERP_CONSTANT, RT_HANDLE_FREE, 1),
		key(24, 3, -1, 0, 1, 0, RT_INTERP_CONSTANT, RT_HANDLE_FREE, 2),
	};
	const struct rt_key other[] = {
		key(0, 0, -3, 0, 3, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 0),
		key(40, 9, -3, 0, 3, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 1),
	};

	bounce_keys(b);
	*s = (struct rt_curveset){ .fps = 60, .n = 5 };
	s->curves = calloc(s->n, sizeof(*s->curves));
	assert_non_null(s->curves);
	curve_init(&s->curves[0], "location Z", b, N_ARRAY(b), 1, 0);
	curve_init(&s->curves[1], "scale Z", sq, N_ARRAY(sq), 1, 1);
	curve_init(&s->curves[2], "rotation Y", spin, N_ARRAY(spin), 1, 2);
	curve_init(&s->curves[3], "sprite", sprite, N_ARRAY(sprite), 1, 3);
	curve_init(&s->curves[4], "location X", other, N_ARRAY(other), 0, 4);
}

static void assert_key_equal(const struct rt_key *a, const struct rt_key *b)
{
	assert_true(a->t == b->t && a->v == b->v);
	assert_true(a->hl[0] == b->hl[0] && a->hl[1] == b->hl[1]);
	assert_true(a->hr[0] == b->hr[0] && a->hr[1] == b->hr[1]);
	assert_int_equal(a->interp, b->interp);
	assert_int_equal(a->hl_type, b->hl_type);
	assert_int_equal(a->hr_type, b->hr_type);
	assert_int_equal(a->src, b->src);
}

static void assert_set_equal(const struct rt_curveset *a,
			     const struct rt_curveset *b)
{
	assert_int_equal(a->n, b->n);
	for (size_t c = 0; c < a->n; c++) {
		assert_string_equal(a->curves[c].name, b->curves[c].name);
		assert_int_equal(a->curves[c].n_keys, b->curves[c].n_keys);
		for (size_t k = 0; k < a->curves[c].n_keys; k++)
			assert_key_equal(&a->curves[c].keys[k],
					 &b->curves[c].keys[k]);
	}
}

/* Key k of a channel: time, value, relative handles, src. */
static void assert_key(const struct rt_key *k, double t, double v, double lx,
		       double ly, double rx, double ry, int32_t src)
{
	assert_near(k->t, t, 1e-12);
	assert_near(k->v, v, 1e-12);
	assert_near(k->hl[0] - k->t, lx, 1e-12);
	assert_near(k->hl[1] - k->v, ly, 1e-12);
	assert_near(k->hr[0] - k->t, rx, 1e-12);
	assert_near(k->hr[1] - k->v, ry, 1e-12);
	assert_int_equal(k->src, src);
}

static void validate_names_first_offender(void **state)
{
	struct rt_curveset s;
	size_t c = 99, k = 99;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_validate(&s, &c, &k), 0);
	assert_int_equal(c, 99);	/* untouched on success */

	s.curves[1].keys[2].t = 12;	/* equal to the previous key */
	assert_int_equal(rt_curveset_validate(&s, &c, &k), RT_EORDER);
	assert_int_equal(c, 1);
	assert_int_equal(k, 2);
	s.curves[1].keys[2].t = 18;

	s.curves[2].keys[1].hr[1] = NAN;
	assert_int_equal(rt_curveset_validate(&s, &c, &k), RT_ENONFINITE);
	assert_int_equal(c, 2);
	assert_int_equal(k, 1);
	s.curves[2].keys[1].hr[1] = 4;

	s.curves[4].n_keys = 0;		/* even a pass-through channel */
	assert_int_equal(rt_curveset_validate(&s, NULL, NULL), RT_ENOKEYS);
	s.curves[4].n_keys = 2;
	assert_int_equal(rt_curveset_validate(&s, NULL, NULL), 0);
	assert_int_equal(rt_curveset_validate(NULL, NULL, NULL), -EINVAL);
	rt_curveset_clear(&s);
}

static void copy_is_deep_and_clear_zeroes(void **state)
{
	struct rt_curveset s, d, empty = { 0 }, d2;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_copy(&s, &d), 0);
	assert_set_equal(&s, &d);
	assert_true(d.fps == 60);
	assert_ptr_not_equal(d.curves[0].keys, s.curves[0].keys);
	assert_ptr_not_equal(d.curves[0].name, s.curves[0].name);
	assert_int_equal(d.curves[4].retime, 0);
	assert_int_equal(d.curves[2].src, 2);
	d.curves[0].keys[0].v = 42;
	d.curves[0].name[0] = 'X';
	assert_true(s.curves[0].keys[0].v == 2);
	assert_string_equal(s.curves[0].name, "location Z");

	rt_curveset_clear(&d);
	assert_null(d.curves);
	assert_int_equal(d.n, 0);
	rt_curveset_clear(&d);		/* a cleared set clears again */
	rt_curveset_clear(NULL);

	assert_int_equal(rt_curveset_copy(&empty, &d2), 0);
	assert_int_equal(d2.n, 0);
	rt_curveset_clear(&d2);
	rt_curveset_clear(&s);
}

static void smooth_means_collinear_handles(void **state)
{
	struct rt_key k;

	(void)state;
	/* Flat apex, unequal lengths: smooth whatever the handle types. */
	k = key(5, 1, -4, 0, 9, 0, RT_INTERP_BEZIER, RT_HANDLE_FREE, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 1);
	/* Exactly mirrored off the axes. */
	k = key(5, 1, -3, 1.5, 2, -1, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 1);
	/* A bounce's contact: broken V. */
	k = key(12, 0, -4, 1.5, 4, 1.8, RT_INTERP_BEZIER, RT_HANDLE_VECTOR, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 0);
	/* Both handles on the same side: a cusp, not a tangent. */
	k = key(5, 1, 3, 1, 6, 2, RT_INTERP_BEZIER, RT_HANDLE_FREE, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 0);
	/* A handle on its key has no direction. */
	k = key(5, 1, 0, 0, 2, 0, RT_INTERP_BEZIER, RT_HANDLE_ALIGNED, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 0);
	/* Aligned by type, 1e-9 rad off collinear (Blender float32 data): the
	 * authors counted such keys broken, and so do we (curves.h). */
	k = key(5, 1, -3 * cos(1e-9), 3 * sin(1e-9), 7, 0, RT_INTERP_BEZIER,
		RT_HANDLE_ALIGNED, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 0);
	/* ... while rounding-level deviations still count as collinear. */
	k = key(5, 1, -3, 1.5 * (1 + 1e-15), 2, -1, RT_INTERP_BEZIER,
		RT_HANDLE_ALIGNED, 0);
	assert_int_equal(rt_key_is_smooth(&k, 1), 1);

	/* Default rule: the animator's intent. The float32 key above is
	 * smooth by type and by angle; a vector contact is not; free handles
	 * 0.01 rad off are broken, 1e-4 rad off are smooth. */
	k = key(5, 1, -3 * cos(1e-9), 3 * sin(1e-9), 7, 0, RT_INTERP_BEZIER,
		RT_HANDLE_ALIGNED, 0);
	assert_int_equal(rt_key_is_smooth(&k, 0), 1);
	k = key(12, 0, -4, 1.5, 4, 1.8, RT_INTERP_BEZIER, RT_HANDLE_VECTOR, 0);
	assert_int_equal(rt_key_is_smooth(&k, 0), 0);
	k = key(5, 1, -3 * cos(1e-2), 3 * sin(1e-2), 7, 0, RT_INTERP_BEZIER,
		RT_HANDLE_FREE, 0);
	assert_int_equal(rt_key_is_smooth(&k, 0), 0);
	k = key(5, 1, -3 * cos(1e-4), 3 * sin(1e-4), 7, 0, RT_INTERP_BEZIER,
		RT_HANDLE_FREE, 0);
	assert_int_equal(rt_key_is_smooth(&k, 0), 1);
	k = key(5, 1, 0, 0, 2, 0, RT_INTERP_BEZIER, RT_HANDLE_AUTO, 0);
	assert_int_equal(rt_key_is_smooth(&k, 0), 0);
}

static void key_times_union_of_retimed_channels(void **state)
{
	struct rt_curveset s;
	double *t;
	size_t *cnt, n;
	const double want_t[] = { 0, 12, 18, 24, 30, 36, 50 };
	const size_t want_c[] = { 4, 3, 1, 2, 1, 2, 2 };

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_key_times(&s, &t, &cnt, &n), 0);
	/* 40 belongs to the pass-through channel only: not a snap target. */
	assert_int_equal(n, N_ARRAY(want_t));
	for (size_t i = 0; i < n; i++) {
		assert_true(t[i] == want_t[i]);
		assert_int_equal(cnt[i], want_c[i]);
	}
	free(t);
	free(cnt);

	for (size_t c = 0; c < s.n; c++)
		s.curves[c].retime = 0;
	assert_int_equal(rt_curveset_key_times(&s, &t, &cnt, &n), 0);
	assert_int_equal(n, 0);
	assert_null(t);
	assert_null(cnt);
	rt_curveset_clear(&s);
}

static void repeat_bounces_once_more(void **state)
{
	struct rt_curveset s, before;
	const struct rt_curve *c;
	double shift = 0;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_copy(&s, &before), 0);
	/* Boundaries off the keys snap to the contacts at 12 and 36. */
	assert_int_equal(rt_curveset_repeat(&s, 13.4, 35.2, &shift), 0);
	assert_true(shift == 24);
	assert_int_equal(rt_curveset_validate(&s, NULL, NULL), 0);

	c = &s.curves[0];
	assert_int_equal(c->n_keys, 7);
	assert_key(&c->keys[0], 0, 2, -4, 0, 4, 0, 0);
	assert_key(&c->keys[1], 12, 0, -4, 1.5, 4, 1.8, 1);
	assert_key(&c->keys[2], 24, 2, -4, 0, 4, 0, 2);
	/* The seam leaves like the segment's start (contact at 12) did. */
	assert_key(&c->keys[3], 36, 0, -4, 1.2, 4, 1.8, 3);
	assert_int_equal(c->keys[3].interp, RT_INTERP_BEZIER);
	assert_int_equal(c->keys[3].hr_type, RT_HANDLE_VECTOR);
	assert_int_equal(c->keys[3].hl_type, RT_HANDLE_FREE);
	/* The copy: real keys carrying the src of what they copy; the copy
	 * of the end contact keeps its own right side. */
	assert_key(&c->keys[4], 48, 2, -4, 0, 4, 0, 2);
	assert_key(&c->keys[5], 60, 0, -4, 1.2, 3, 0.9, 3);
	assert_int_equal(c->keys[5].interp, RT_INTERP_LINEAR);
	assert_key(&c->keys[6], 74, 1, -5, 0, 5, 0, 4);

	c = &s.curves[1];
	assert_int_equal(c->n_keys, 6);
	assert_key(&c->keys[3], 36, 0.8, -3, 0.1, 2, 0.2, 3);
	assert_key(&c->keys[4], 42, 1.2, -2, 0, 2, 0, 2);
	assert_key(&c->keys[5], 60, 0.8, -3, 0.1, 1, 0.05, 3);

	/* No key at 12: the keys of (12, 36] repeat, nothing is handed over. */
	c = &s.curves[2];
	assert_int_equal(c->n_keys, 4);
	assert_key(&c->keys[1], 30, 3, -10, -1, 10, 1, 1);
	assert_key(&c->keys[2], 54, 3, -10, -1, 10, 1, 1);
	assert_key(&c->keys[3], 74, 5, -7, -0.7, 7, 0.7, 2);

	c = &s.curves[3];
	assert_int_equal(c->n_keys, 4);
	assert_key(&c->keys[3], 48, 3, -1, 0, 1, 0, 2);
	assert_int_equal(c->keys[3].interp, RT_INTERP_CONSTANT);

	/* The pass-through channel is not edited. */
	assert_int_equal(s.curves[4].n_keys, 2);
	assert_key_equal(&s.curves[4].keys[1], &before.curves[4].keys[1]);
	rt_curveset_clear(&before);
	rt_curveset_clear(&s);
}

static void remove_takes_the_far_side(void **state)
{
	struct rt_curveset s;
	const struct rt_curve *c;
	double shift = 0;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_remove(&s, 12, 36, &shift), 0);
	assert_true(shift == -24);
	assert_int_equal(rt_curveset_validate(&s, NULL, NULL), 0);

	c = &s.curves[0];
	assert_int_equal(c->n_keys, 3);
	assert_key(&c->keys[0], 0, 2, -4, 0, 4, 0, 0);
	/* Contact at 12 now leaves as the removed contact at 36 did. */
	assert_key(&c->keys[1], 12, 0, -4, 1.5, 3, 0.9, 1);
	assert_int_equal(c->keys[1].interp, RT_INTERP_LINEAR);
	assert_int_equal(c->keys[1].hr_type, RT_HANDLE_FREE);
	assert_key(&c->keys[2], 26, 1, -5, 0, 5, 0, 4);

	c = &s.curves[1];
	assert_int_equal(c->n_keys, 2);
	assert_key(&c->keys[1], 12, 0.7, -2, 0.1, 1, 0.05, 1);

	c = &s.curves[2];
	assert_int_equal(c->n_keys, 2);
	assert_key(&c->keys[1], 26, 5, -7, -0.7, 7, 0.7, 2);
	assert_int_equal(s.curves[4].n_keys, 2);
	rt_curveset_clear(&s);
}

static void crops_cut_without_moving(void **state)
{
	struct rt_curveset s;

	(void)state;
	ball_set(&s);
	/* 33 is 3 from 30 (one channel) and from 36 (two): the tie goes to
	 * the key held by more channels. */
	assert_int_equal(rt_curveset_crop_after(&s, 33), 0);
	assert_int_equal(rt_curveset_validate(&s, NULL, NULL), 0);
	assert_int_equal(s.curves[0].n_keys, 4);
	assert_true(s.curves[0].keys[3].t == 36);
	assert_int_equal(s.curves[1].n_keys, 4);
	assert_int_equal(s.curves[2].n_keys, 2);
	assert_true(s.curves[2].keys[1].t == 30);
	assert_int_equal(s.curves[4].n_keys, 2);	/* pass-through */
	rt_curveset_clear(&s);

	ball_set(&s);
	/* 15 is 3 from 12 (three channels) and from 18 (one): 12. */
	assert_int_equal(rt_curveset_crop_before(&s, 15), 0);
	assert_int_equal(s.curves[0].n_keys, 4);
	assert_key(&s.curves[0].keys[0], 12, 0, -4, 1.5, 4, 1.8, 1);
	assert_int_equal(s.curves[1].n_keys, 3);
	assert_int_equal(s.curves[2].n_keys, 2);
	assert_true(s.curves[2].keys[0].t == 30);
	assert_int_equal(s.curves[3].n_keys, 2);
	rt_curveset_clear(&s);
}

static void failed_edits_leave_the_set_alone(void **state)
{
	struct rt_curveset s, before;
	double shift = 7;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_copy(&s, &before), 0);
	/* Both ends snap to 12. */
	assert_int_equal(rt_curveset_repeat(&s, 11, 13, &shift), -EINVAL);
	assert_int_equal(rt_curveset_remove(&s, 36, 12, &shift), -EINVAL);
	assert_int_equal(rt_curveset_repeat(&s, NAN, 13, &shift), -EINVAL);
	assert_true(shift == 7);
	/* Sprite frames end at 24: cropping before 36 would empty them, so
	 * no channel is cropped. */
	assert_int_equal(rt_curveset_crop_before(&s, 36), RT_ENOKEYS);
	assert_set_equal(&s, &before);
	s.curves[1].keys[0].t = 20;	/* out of order */
	assert_int_equal(rt_curveset_crop_after(&s, 20), RT_EORDER);
	s.curves[1].keys[0].t = 0;
	assert_set_equal(&s, &before);

	for (size_t c = 0; c < s.n; c++)
		s.curves[c].retime = 0;
	assert_int_equal(rt_curveset_repeat(&s, 0, 24, NULL), RT_ENOKEYS);
	rt_curveset_clear(&before);
	rt_curveset_clear(&s);
}

static void remove_everything_but_the_first_key(void **state)
{
	struct rt_curveset s;

	(void)state;
	ball_set(&s);
	assert_int_equal(rt_curveset_remove(&s, 0, 50, NULL), 0);
	for (size_t c = 0; c < 4; c++) {
		assert_int_equal(s.curves[c].n_keys, 1);
		assert_true(s.curves[c].keys[0].t == 0);
	}
	/* The first bounce key took the last key's right side. */
	assert_key(&s.curves[0].keys[0], 0, 2, -4, 0, 5, 0, 0);
	rt_curveset_clear(&s);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(validate_names_first_offender),
		cmocka_unit_test(copy_is_deep_and_clear_zeroes),
		cmocka_unit_test(smooth_means_collinear_handles),
		cmocka_unit_test(key_times_union_of_retimed_channels),
		cmocka_unit_test(repeat_bounces_once_more),
		cmocka_unit_test(remove_takes_the_far_side),
		cmocka_unit_test(crops_cut_without_moving),
		cmocka_unit_test(failed_edits_leave_the_set_alone),
		cmocka_unit_test(remove_everything_but_the_first_key),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
