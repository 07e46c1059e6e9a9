/* overshoot.c: the clamp that keeps retimed bezier segments inside their
 * original value range (overshoot.h). */
#include <math.h>

#include "core/overshoot.h"

#define BISECT_STEPS 40
#define SWEEPS 8

/* Blender shortens a handle whose time offset exceeds the segment's length
 * along its own direction, so the curve never runs backwards in time. */
static void correct_handle(const double key[2], const double h[2],
			   double len, double out[2])
{
	double dt = fabs(h[0] - key[0]);
	double f = dt > len && dt > 0 ? len / dt : 1.0;

	out[0] = key[0] + f * (h[0] - key[0]);
	out[1] = key[1] + f * (h[1] - key[1]);
}

static double cubic_at(const double y[4], double u)
{
	double s = 1 - u;

	return s * s * s * y[0] + 3 * s * s * u * y[1] + 3 * s * u * u * y[2] +
	       u * u * u * y[3];
}

static void extend(const double y[4], double u, double *lo, double *hi)
{
	if (u > 0 && u < 1) {
		double v = cubic_at(y, u);

		*lo = fmin(*lo, v);
		*hi = fmax(*hi, v);
	}
}

/* Range of the bezier segment from key a to key b (a's right handle, b's
 * left), corrected as Blender evaluates it. */
static void segment_range(const struct rt_key *a, const struct rt_key *b,
			  double *ret_lo, double *ret_hi)
{
	const double pa[2] = { a->t, a->v }, pb[2] = { b->t, b->v };
	double h1[2], h2[2], y[4], d0, d1, d2, qa, qb, qc;
	double len = b->t - a->t;

	correct_handle(pa, a->hr, len, h1);
	correct_handle(pb, b->hl, len, h2);
	y[0] = a->v;
	y[1] = h1[1];
	y[2] = h2[1];
	y[3] = b->v;
	*ret_lo = fmin(y[0], y[3]);
	*ret_hi = fmax(y[0], y[3]);
	/* dy/du / 3 = qa u^2 + qb u + qc */
	d0 = y[1] - y[0];
	d1 = y[2] - y[1];
	d2 = y[3] - y[2];
	qa = d0 - 2 * d1 + d2;
	qb = 2 * (d1 - d0);
	qc = d0;
	if (fabs(qa) < 1e-300) {
		if (fabs(qb) > 0)
			extend(y, -qc / qb, ret_lo, ret_hi);
		return;
	}
	double disc = qb * qb - 4 * qa * qc;

	if (disc < 0)
		return;
	/* The stable pair of roots: no cancellation in -qb ± sqrt. */
	double q = -0.5 * (qb + copysign(sqrt(disc), qb));

	extend(y, q / qa, ret_lo, ret_hi);
	if (q != 0)
		extend(y, qc / q, ret_lo, ret_hi);
}

/* What segment k may cover: the original's range, widened by 1e-6 of it
 * plus 1e-12 of the keys' magnitude (a flat hold has range 0). */
struct bound {
	double	lo;
	double	hi;
};

static struct bound bound_of(const struct rt_curve *orig, size_t k)
{
	const struct rt_key *a = &orig->keys[k], *b = &orig->keys[k + 1];
	struct bound r;
	double tol;

	segment_range(a, b, &r.lo, &r.hi);
	tol = 1e-6 * (r.hi - r.lo) +
	      1e-12 * fmax(1.0, fmax(fabs(a->v), fabs(b->v)));
	r.lo -= tol;
	r.hi += tol;
	return r;
}

/* Key k of c with its handles' value offsets scaled by s. */
static struct rt_key scaled_key(const struct rt_key *k, double s)
{
	struct rt_key o = *k;

	o.hl[1] = k->v + s * (k->hl[1] - k->v);
	o.hr[1] = k->v + s * (k->hr[1] - k->v);
	return o;
}

static int over_with(const struct bound *bd, const struct rt_curve *c,
		     size_t k, double sa, double sb)
{
	struct rt_key a = scaled_key(&c->keys[k], sa);
	struct rt_key b = scaled_key(&c->keys[k + 1], sb);
	double lo, hi;

	segment_range(&a, &b, &lo, &hi);
	return lo < bd->lo || hi > bd->hi;
}

/* Largest m in [0, 1] (to 2^-40) that keeps segment k inside its range
 * with both its keys' factors multiplied by m. m = 0 (flat handles) always
 * fits, so the answer is a fitting m, even where fitting is not monotone
 * in m. */
static double fit_multiplier(const struct rt_curve *orig,
			     const struct rt_curve *c, size_t k,
			     const double *sigma)
{
	struct bound bd = bound_of(orig, k);
	double ok = 0, bad = 1;

	for (int i = 0; i < BISECT_STEPS; i++) {
		double m = 0.5 * (ok + bad);

		if (over_with(&bd, c, k, sigma[k] * m, sigma[k + 1] * m))
			bad = m;
		else
			ok = m;
	}
	return ok;
}

/* Only handles of bezier segments take σ: a stepped or linear segment's
 * handles play no part in its curve and keep what the retime gave them.
 * (σ < 1 only ever reaches the keys of a bezier segment, so each clamped
 * key has one handle changed at least.) */
static void apply_sigma(struct rt_curve *c, size_t k, double s)
{
	struct rt_key *key = &c->keys[k];
	struct rt_key scaled = scaled_key(key, s);

	/* The first key's left handle counts as its own segment's, as in
	 * the retime (retime.c), so an aligned first key stays aligned. */
	if (c->keys[k > 0 ? k - 1 : 0].interp == RT_INTERP_BEZIER)
		key->hl[1] = scaled.hl[1];
	if (key->interp == RT_INTERP_BEZIER)
		key->hr[1] = scaled.hr[1];
}

static int segment_over(const struct rt_curve *orig, const struct rt_curve *c,
			size_t k, const double *sigma)
{
	struct bound bd;

	if (c->keys[k].interp != RT_INTERP_BEZIER)
		return 0;
	bd = bound_of(orig, k);
	return over_with(&bd, c, k, sigma[k], sigma[k + 1]);
}

size_t rt_curve_clamp_overshoot(const struct rt_curve *orig,
				struct rt_curve *c, double *sigma)
{
	size_t n = c->n_keys, clamped = 0;
	int changed = 1;

	for (size_t k = 0; k < n; k++)
		sigma[k] = 1.0;
	for (int sweep = 0; sweep < SWEEPS && changed; sweep++) {
		changed = 0;
		for (size_t k = 0; k + 1 < n; k++) {
			double m;

			if (!segment_over(orig, c, k, sigma))
				continue;
			m = fit_multiplier(orig, c, k, sigma);
			sigma[k] *= m;
			sigma[k + 1] *= m;
			changed = 1;
		}
	}
	/* Flat handles on both keys reproduce a segment inside its keys'
	 * values: each step zeroes a key still above 0, so this ends. */
	for (changed = 1; changed;) {
		changed = 0;
		for (size_t k = 0; k + 1 < n; k++) {
			if (!segment_over(orig, c, k, sigma))
				continue;
			sigma[k] = sigma[k + 1] = 0;
			changed = 1;
		}
	}
	for (size_t k = 0; k < n; k++) {
		if (sigma[k] == 1.0)
			continue;
		apply_sigma(c, k, sigma[k]);
		clamped++;
	}
	return clamped;
}
