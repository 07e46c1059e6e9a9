/* curves.c: keyframed curves: validation, deep copy, the union of key times
 * of the retimed channels, the smooth-tangent test, and the §5 edits
 * (repeat or remove a segment, crop) on every retimed channel.
 *
 * Data: each rt_curve owns an array of keys, t strictly increasing,
 * handles absolute [frame, value]. An edit first builds every retimed
 * channel's new key array and swaps them in only once all allocations
 * succeeded, so a failed edit leaves the set as it was.
 * Costs: validate, copy and each edit O(total keys) plus the boundary snap;
 * key_times sorts the K retimed keys, O(K log K). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/curves.h"

/* Largest |sin| of the angle between a key's handle vectors (one reversed)
 * that still counts as one smooth tangent. Effectively "collinear up to
 * double rounding": the authors' numbers are reproduced only this way (see
 * rt_key_is_smooth in curves.h). Their Blender data stores handles as
 * float32, so handles that are aligned by type but point off the axes sit
 * 3e-11..2e-8 away from collinear and count as broken, while flat or
 * mirrored handles are collinear to the last bit. */
#define SMOOTH_SIN_MAX 1e-12
#define SMOOTH_SIN_LOOSE 1e-3

static int key_finite(const struct rt_key *k)
{
	return isfinite(k->t) && isfinite(k->v) && isfinite(k->hl[0]) &&
	       isfinite(k->hl[1]) && isfinite(k->hr[0]) && isfinite(k->hr[1]);
}

int rt_curveset_validate(const struct rt_curveset *s, size_t *ret_curve,
			 size_t *ret_key)
{
	int r = 0;
	size_t ci, ki = 0;

	if (!s || (s->n && !s->curves))
		return -EINVAL;
	for (ci = 0; ci < s->n; ci++) {
		const struct rt_curve *c = &s->curves[ci];

		if (c->n_keys == 0 || !c->keys) {
			ki = 0;
			r = RT_ENOKEYS;
			goto fail;
		}
		for (ki = 0; ki < c->n_keys; ki++) {
			if (!key_finite(&c->keys[ki])) {
				r = RT_ENONFINITE;
				goto fail;
			}
			if (ki > 0 && !(c->keys[ki].t > c->keys[ki - 1].t)) {
				r = RT_EORDER;
				goto fail;
			}
		}
	}
	return 0;
fail:
	if (ret_curve)
		*ret_curve = ci;
	if (ret_key)
		*ret_key = ki;
	return r;
}

static void curve_free(struct rt_curve *c)
{
	free(c->name);
	free(c->keys);
}

void rt_curveset_clear(struct rt_curveset *s)
{
	if (!s)
		return;
	for (size_t i = 0; i < s->n; i++)
		curve_free(&s->curves[i]);
	free(s->curves);
	*s = (struct rt_curveset){ 0 };
}

static int curve_copy(const struct rt_curve *src, struct rt_curve *dst)
{
	*dst = *src;
	dst->name = NULL;
	dst->keys = NULL;
	if (src->name) {
		dst->name = strdup(src->name);
		if (!dst->name)
			return -ENOMEM;
	}
	if (src->n_keys) {
		dst->keys = malloc(src->n_keys * sizeof(*dst->keys));
		if (!dst->keys) {
			free(dst->name);
			dst->name = NULL;
			return -ENOMEM;
		}
		memcpy(dst->keys, src->keys, src->n_keys * sizeof(*dst->keys));
	}
	return 0;
}

int rt_curveset_copy(const struct rt_curveset *src, struct rt_curveset *dst)
{
	struct rt_curveset t = { .fps = src->fps };
	int r;

	if (src->n) {
		t.curves = calloc(src->n, sizeof(*t.curves));
		if (!t.curves)
			return -ENOMEM;
	}
	for (; t.n < src->n; t.n++) {
		r = curve_copy(&src->curves[t.n], &t.curves[t.n]);
		if (r < 0) {
			rt_curveset_clear(&t);
			return r;
		}
	}
	*dst = t;
	return 0;
}

static int smooth_type(enum rt_handle h)
{
	return h == RT_HANDLE_ALIGNED || h == RT_HANDLE_AUTO ||
	       h == RT_HANDLE_AUTO_CLAMPED;
}

int rt_key_is_smooth(const struct rt_key *k, int strict)
{
	double lx = k->hl[0] - k->t, ly = k->hl[1] - k->v;
	double rx = k->hr[0] - k->t, ry = k->hr[1] - k->v;
	double nl = hypot(lx, ly), nr = hypot(rx, ry);
	double sin_max = strict ? SMOOTH_SIN_MAX : SMOOTH_SIN_LOOSE;

	/* A handle on its key carries no direction, so nothing to keep. */
	if (!(nl > 0) || !(nr > 0))
		return 0;
	if (!strict && smooth_type(k->hl_type) && smooth_type(k->hr_type))
		return 1;
	return fabs(lx * ry - ly * rx) <= sin_max * nl * nr &&
	       lx * rx + ly * ry < 0;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

int rt_curveset_key_times(const struct rt_curveset *s, double **ret_times,
			  size_t **ret_count, size_t *ret_n)
{
	double *t = NULL;
	size_t *cnt = NULL;
	size_t total = 0, n = 0;

	for (size_t i = 0; i < s->n; i++)
		if (s->curves[i].retime)
			total += s->curves[i].n_keys;
	if (total) {
		t = malloc(total * sizeof(*t));
		cnt = malloc(total * sizeof(*cnt));
		if (!t || !cnt) {
			free(t);
			free(cnt);
			return -ENOMEM;
		}
	}
	for (size_t i = 0, j = 0; i < s->n; i++) {
		const struct rt_curve *c = &s->curves[i];

		for (size_t k = 0; c->retime && k < c->n_keys; k++)
			t[j++] = c->keys[k].t;
	}
	if (total)
		qsort(t, total, sizeof(*t), cmp_double);
	/* Keys are strictly increasing within a channel, so equal times come
	 * from distinct channels and their multiplicity is the channel count. */
	for (size_t j = 0; j < total; j++) {
		if (n > 0 && t[j] == t[n - 1]) {
			cnt[n - 1]++;
			continue;
		}
		t[n] = t[j];
		cnt[n++] = 1;
	}
	*ret_times = t;
	*ret_count = cnt;
	*ret_n = n;
	return 0;
}

/* Nearest key time of the retimed channels to f: ties go to the key held by
 * more channels, then to the earlier one. RT_ENOKEYS when there is none. */
static int snap_to_key(const struct rt_curveset *s, double f, double *ret)
{
	double *t;
	size_t *cnt;
	size_t n, best = 0;
	int r;

	if (!isfinite(f))
		return -EINVAL;
	r = rt_curveset_key_times(s, &t, &cnt, &n);
	if (r < 0)
		return r;
	if (n == 0) {
		free(t);
		free(cnt);
		return RT_ENOKEYS;
	}
	for (size_t j = 1; j < n; j++) {
		double dj = fabs(t[j] - f), db = fabs(t[best] - f);

		if (dj < db || (dj == db && cnt[j] > cnt[best]))
			best = j;
	}
	*ret = t[best];
	free(t);
	free(cnt);
	return 0;
}

static void key_shift(struct rt_key *k, double d)
{
	k->t += d;
	k->hl[0] += d;
	k->hr[0] += d;
}

/* dst leaves its point the way src left its own: same right handle vector,
 * handle type and interpolation. */
static void key_take_right(struct rt_key *dst, const struct rt_key *src)
{
	dst->hr[0] = dst->t + (src->hr[0] - src->t);
	dst->hr[1] = dst->v + (src->hr[1] - src->v);
	dst->hr_type = src->hr_type;
	dst->interp = src->interp;
}

/* First key with t >= f (n_keys if none). */
static size_t key_lower_bound(const struct rt_curve *c, double f)
{
	size_t lo = 0, hi = c->n_keys;

	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;

		if (c->keys[mid].t < f)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

/* Index of the key exactly at f, or -1. */
static ptrdiff_t key_at(const struct rt_curve *c, double f)
{
	size_t i = key_lower_bound(c, f);

	return i < c->n_keys && c->keys[i].t == f ? (ptrdiff_t)i : -1;
}

/* Number of keys with a < t <= b. */
static size_t keys_in(const struct rt_curve *c, double a, double b)
{
	size_t i = key_lower_bound(c, a);

	if (i < c->n_keys && c->keys[i].t == a)
		i++;
	return key_lower_bound(c, b) + (key_at(c, b) >= 0) - i;
}

struct edit {
	double	f0;		/* snapped boundaries, frames */
	double	f1;
	/* New key count of one channel, and the keys themselves into out. */
	size_t	(*len)(const struct rt_curve *c, const struct edit *e);
	void	(*fill)(const struct rt_curve *c, const struct edit *e,
			struct rt_key *out);
};

static size_t repeat_len(const struct rt_curve *c, const struct edit *e)
{
	return c->n_keys + keys_in(c, e->f0, e->f1);
}

static void repeat_fill(const struct rt_curve *c, const struct edit *e,
			struct rt_key *out)
{
	double d = e->f1 - e->f0;
	ptrdiff_t i0 = key_at(c, e->f0), i1 = key_at(c, e->f1);
	size_t n = 0;

	for (size_t i = 0; i < c->n_keys && c->keys[i].t <= e->f1; i++)
		out[n++] = c->keys[i];
	/* The seam at f1 starts the copy: leave it as the segment's start. */
	if (i0 >= 0 && i1 >= 0)
		key_take_right(&out[i1], &c->keys[i0]);
	for (size_t i = 0; i < c->n_keys; i++) {
		if (c->keys[i].t <= e->f0 || c->keys[i].t > e->f1)
			continue;
		out[n] = c->keys[i];
		key_shift(&out[n++], d);
	}
	for (size_t i = 0; i < c->n_keys; i++) {
		if (c->keys[i].t <= e->f1)
			continue;
		out[n] = c->keys[i];
		key_shift(&out[n++], d);
	}
}

static size_t remove_len(const struct rt_curve *c, const struct edit *e)
{
	return c->n_keys - keys_in(c, e->f0, e->f1);
}

static void remove_fill(const struct rt_curve *c, const struct edit *e,
			struct rt_key *out)
{
	double d = e->f1 - e->f0;
	ptrdiff_t i0 = key_at(c, e->f0), i1 = key_at(c, e->f1);
	size_t n = 0;

	for (size_t i = 0; i < c->n_keys; i++) {
		if (c->keys[i].t <= e->f0) {
			out[n++] = c->keys[i];
		} else if (c->keys[i].t > e->f1) {
			out[n] = c->keys[i];
			key_shift(&out[n++], -d);
		}
	}
	/* The seam at f0 now leads into what followed f1. */
	if (i0 >= 0 && i1 >= 0)
		key_take_right(&out[i0], &c->keys[i1]);
}

/* Crops keep t <= f0 (after) or t >= f1 (before); the other is +-inf. */
static size_t crop_len(const struct rt_curve *c, const struct edit *e)
{
	size_t n = 0;

	for (size_t i = 0; i < c->n_keys; i++)
		n += c->keys[i].t <= e->f0 && c->keys[i].t >= e->f1;
	return n;
}

static void crop_fill(const struct rt_curve *c, const struct edit *e,
		      struct rt_key *out)
{
	size_t n = 0;

	for (size_t i = 0; i < c->n_keys; i++)
		if (c->keys[i].t <= e->f0 && c->keys[i].t >= e->f1)
			out[n++] = c->keys[i];
}

/* Builds every retimed channel's new keys, then swaps them in: all or
 * nothing. A channel left without keys fails the edit with RT_ENOKEYS. */
static int edit_apply(struct rt_curveset *s, const struct edit *e)
{
	struct rt_key **fresh;
	size_t *len;
	int r = 0;

	fresh = calloc(s->n ? s->n : 1, sizeof(*fresh));
	len = calloc(s->n ? s->n : 1, sizeof(*len));
	if (!fresh || !len) {
		r = -ENOMEM;
		goto out;
	}
	for (size_t i = 0; i < s->n; i++) {
		const struct rt_curve *c = &s->curves[i];

		if (!c->retime)
			continue;
		len[i] = e->len(c, e);
		if (len[i] == 0) {
			r = RT_ENOKEYS;
			goto out;
		}
		fresh[i] = malloc(len[i] * sizeof(**fresh));
		if (!fresh[i]) {
			r = -ENOMEM;
			goto out;
		}
		e->fill(c, e, fresh[i]);
	}
	for (size_t i = 0; i < s->n; i++) {
		if (!s->curves[i].retime)
			continue;
		free(s->curves[i].keys);
		s->curves[i].keys = fresh[i];
		s->curves[i].n_keys = len[i];
		fresh[i] = NULL;
	}
out:
	for (size_t i = 0; fresh && i < s->n; i++)
		free(fresh[i]);
	free(fresh);
	free(len);
	return r;
}

/* Validates the set and snaps both boundaries; f0 < f1 must survive. */
static int edit_span(struct rt_curveset *s, double f0, double f1,
		     struct edit *e)
{
	int r = rt_curveset_validate(s, NULL, NULL);

	if (r < 0)
		return r;
	r = snap_to_key(s, f0, &e->f0);
	if (r < 0)
		return r;
	r = snap_to_key(s, f1, &e->f1);
	if (r < 0)
		return r;
	return e->f0 < e->f1 ? 0 : -EINVAL;
}

int rt_curveset_repeat(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f)
{
	struct edit e = { .len = repeat_len, .fill = repeat_fill };
	int r = edit_span(s, f0, f1, &e);

	if (r < 0)
		return r;
	r = edit_apply(s, &e);
	if (r < 0)
		return r;
	if (ret_shift_f)
		*ret_shift_f = e.f1 - e.f0;
	return 0;
}

int rt_curveset_remove(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f)
{
	struct edit e = { .len = remove_len, .fill = remove_fill };
	int r = edit_span(s, f0, f1, &e);

	if (r < 0)
		return r;
	r = edit_apply(s, &e);
	if (r < 0)
		return r;
	if (ret_shift_f)
		*ret_shift_f = -(e.f1 - e.f0);
	return 0;
}

static int crop(struct rt_curveset *s, double f, int after)
{
	struct edit e = { .len = crop_len, .fill = crop_fill };
	double at;
	int r = rt_curveset_validate(s, NULL, NULL);

	if (r < 0)
		return r;
	r = snap_to_key(s, f, &at);
	if (r < 0)
		return r;
	e.f0 = after ? at : INFINITY;
	e.f1 = after ? -INFINITY : at;
	return edit_apply(s, &e);
}

int rt_curveset_crop_after(struct rt_curveset *s, double f0)
{
	return crop(s, f0, 1);
}

int rt_curveset_crop_before(struct rt_curveset *s, double f1)
{
	return crop(s, f1, 0);
}

/* ---- evaluation ---- */

static double cubic(double p0, double p1, double p2, double p3, double s)
{
	double u = 1 - s;

	return u * u * u * p0 + 3 * u * u * s * p1 + 3 * u * s * s * p2 +
	       s * s * s * p3;
}

/* Bezier segment from key a to key b at frame f (a.t <= f <= b.t). The
 * handles' times are clamped into the segment, as Blender does when it
 * draws, so time is monotone in the parameter and bisection converges. */
static double bezier_at(const struct rt_key *a, const struct rt_key *b,
			double f)
{
	double t1 = fmin(fmax(a->hr[0], a->t), b->t);
	double t2 = fmin(fmax(b->hl[0], a->t), b->t);
	double lo = 0, hi = 1, s = 0.5;

	for (int i = 0; i < 60; i++) {
		s = (lo + hi) / 2;
		if (cubic(a->t, t1, t2, b->t, s) < f)
			lo = s;
		else
			hi = s;
	}
	return cubic(a->v, a->hr[1], b->hl[1], b->v, s);
}

double rt_curve_eval(const struct rt_curve *c, double f)
{
	size_t lo = 0, hi = c->n_keys;
	const struct rt_key *a, *b;

	if (c->n_keys == 0)
		return NAN;
	if (f <= c->keys[0].t)
		return c->keys[0].v;
	if (f >= c->keys[c->n_keys - 1].t)
		return c->keys[c->n_keys - 1].v;
	while (hi - lo > 1) {	/* keys[lo].t <= f < keys[hi].t */
		size_t mid = lo + (hi - lo) / 2;

		if (c->keys[mid].t <= f)
			lo = mid;
		else
			hi = mid;
	}
	a = &c->keys[lo];
	b = &c->keys[lo + 1];
	if (f == a->t)
		return a->v;	/* exactly, not a bisection's neighbour */
	switch (a->interp) {
	case RT_INTERP_CONSTANT:
		return a->v;
	case RT_INTERP_LINEAR:
		return a->v + (b->v - a->v) * (f - a->t) / (b->t - a->t);
	default:
		return bezier_at(a, b, f);
	}
}
