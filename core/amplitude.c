/* amplitude.c: impulse gains and value scaling (amplitude.h).
 * Gains: O(pairs * window). Scaling: O(keys * log knots) per channel plus
 * one curve evaluation per knot and channel for the pivots. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>

#include "core/amplitude.h"

/* Peak-to-peak of v over [at - w, at + w]. */
static double peak_to_peak(const double *v, size_t n, size_t at, size_t w)
{
	size_t a = at > w ? at - w : 0, b = at + w < n ? at + w : n - 1;
	double lo = v[a], hi = v[a];

	for (size_t i = a + 1; i <= b; i++) {
		lo = fmin(lo, v[i]);
		hi = fmax(hi, v[i]);
	}
	return hi - lo;
}

int rt_amplitude_gains(const struct rt_corr *c, const struct rt_params *p,
		       double *ret_gain)
{
	const struct rt_series *a = &c->ref_norm, *b = &c->new_norm;

	if (!(p->gain_min > 0) || !(p->gain_max >= p->gain_min))
		return -EINVAL;
	for (size_t i = 0; i < c->n_pairs; i++) {
		const struct rt_match *m = &c->pairs[i];
		/* z-scores hide each take's own scale: undo it, the mean
		 * cancels in a peak-to-peak. */
		double pr = peak_to_peak(a->v, a->n, m->ref_index,
					 p->amplitude_window) * c->ref_scale;
		double pn = peak_to_peak(b->v, b->n, m->new_index,
					 p->amplitude_window) * c->new_scale;
		double g = pr > 0 ? pn / pr : 1.0;

		ret_gain[i] = fmin(fmax(g, p->gain_min), p->gain_max);
	}
	return 0;
}

static int stepped(const struct rt_curve *c)
{
	for (size_t k = 0; k < c->n_keys; k++)
		if (c->keys[k].interp != RT_INTERP_CONSTANT)
			return 0;
	return 1;
}

/* Piecewise linear through (knot_f[i], y[i]), constant outside. */
static double pl_at(const double *knot_f, const double *y, size_t n, double f)
{
	size_t lo = 0, hi = n;

	if (f <= knot_f[0])
		return y[0];
	if (f >= knot_f[n - 1])
		return y[n - 1];
	while (hi - lo > 1) {
		size_t mid = lo + (hi - lo) / 2;

		if (knot_f[mid] <= f)
			lo = mid;
		else
			hi = mid;
	}
	return y[lo] + (y[lo + 1] - y[lo]) * (f - knot_f[lo]) /
			       (knot_f[lo + 1] - knot_f[lo]);
}

/* Written as v + (g - 1)(v - pivot), so a gain of exactly 1 changes no
 * bit; the handles follow their key, their value offsets scaled by g. */
static void scale_key(struct rt_key *k, double g, double pivot)
{
	double v0 = k->v;

	k->v = v0 + (g - 1) * (v0 - pivot);
	k->hl[1] += (k->v - v0) + (g - 1) * (k->hl[1] - v0);
	k->hr[1] += (k->v - v0) + (g - 1) * (k->hr[1] - v0);
}

static int scale_curve(const struct rt_curve *in, struct rt_curve *out,
		       const double *knot_f, const double *gain, size_t n,
		       double *pivot)
{
	if (in->n_keys != out->n_keys)
		return -EINVAL;
	for (size_t i = 0; i < n; i++)
		pivot[i] = rt_curve_eval(in, knot_f[i]);
	for (size_t k = 0; k < in->n_keys; k++) {
		double f = in->keys[k].t;

		scale_key(&out->keys[k], pl_at(knot_f, gain, n, f),
			  pl_at(knot_f, pivot, n, f));
	}
	return 0;
}

int rt_amplitude_apply(const struct rt_curveset *in, struct rt_curveset *out,
		       const double *knot_f, const double *gain, size_t n)
{
	double *pivot;
	int r = 0;

	if (in->n != out->n)
		return -EINVAL;
	for (size_t i = 1; i < n; i++)
		if (!(knot_f[i] > knot_f[i - 1]))
			return -EINVAL;
	if (n == 0)
		return 0;
	pivot = malloc(n * sizeof(*pivot));
	if (!pivot)
		return -ENOMEM;
	for (size_t c = 0; c < in->n && r == 0; c++) {
		const struct rt_curve *ic = &in->curves[c];

		if (!ic->retime || ic->no_amplitude || stepped(ic))
			continue;
		r = scale_curve(ic, &out->curves[c], knot_f, gain, n, pivot);
	}
	free(pivot);
	return r;
}
