/* retime.c: semantic-preserving retiming of keyframed curves (method.md §6):
 * snap the matched pairs to keys, warp the key times piecewise-linearly,
 * solve the tangent scales λ by exact least squares, scale the handles.
 *
 * Data: P pairs (reference frame, new frame), strictly increasing in both;
 * per pair λk- = lambda_left[k] and λk+ = lambda_right[k]. The least
 * squares runs on the interleaved vector x = [λ0-, λ0+, λ1-, λ1+, ...]; its
 * normal matrix I + Σ c_i (e_i - e_i+1)(e_i - e_i+1)^T is tridiagonal,
 * symmetric and strictly diagonally dominant, so the Thomas algorithm
 * solves it exactly (to rounding) without pivoting.
 * Costs, K key times of the retimed channels and N keys in all: snapping
 * O(K log K + P log P + P log K), λ O(P), warp O(log P) per evaluation,
 * handles O(N + P) (a cursor walks the pairs along each channel).
 * Memory: the outputs, the key-time union and O(P) scratch; nothing is
 * allocated per key. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "core/overshoot.h"
#include "core/retime.h"

static int pairs_valid(const struct rt_frame_pair *w, size_t n)
{
	if (n && !w)
		return 0;
	for (size_t i = 0; i < n; i++) {
		if (!isfinite(w[i].ref_f) || !isfinite(w[i].new_f))
			return 0;
		if (i > 0 && !(w[i].ref_f > w[i - 1].ref_f &&
			       w[i].new_f > w[i - 1].new_f))
			return 0;
	}
	return 1;
}

/* First pair with ref_f >= f (n if none). */
static size_t pair_lower_bound(const struct rt_frame_pair *w, size_t n,
			       double f)
{
	size_t lo = 0, hi = n;

	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;

		if (w[mid].ref_f < f)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

static double slope(const struct rt_frame_pair *w, size_t k)
{
	return (w[k + 1].new_f - w[k].new_f) / (w[k + 1].ref_f - w[k].ref_f);
}

/* A piece of slope s from pair a. Slope 1 is a shift, computed as one so
 * that equal or merely delayed takes move keys by exactly their delay. */
static double piece_at(const struct rt_frame_pair *a, double s, double f)
{
	if (s == 1.0)
		return f + (a->new_f - a->ref_f);
	return a->new_f + (f - a->ref_f) * s;
}

/* The warp at f, j = pair_lower_bound(f). Each piece starts from its left
 * pair (beyond the last pair: from the last one), so a pair's own frame
 * maps to its new frame exactly, not to within rounding. */
static double warp_at(const struct rt_frame_pair *w, size_t n, size_t j,
		      double f)
{
	if (n == 0)
		return f;
	if (n == 1)
		return f + (w[0].new_f - w[0].ref_f);
	if (j < n && w[j].ref_f == f)
		return w[j].new_f;
	if (j == 0)
		return piece_at(&w[0], slope(w, 0), f);
	if (j == n)
		return piece_at(&w[n - 1], slope(w, n - 2), f);
	return piece_at(&w[j - 1], slope(w, j - 1), f);
}

double rt_warp_eval(const struct rt_frame_pair *w, size_t n, double f)
{
	return warp_at(w, n, pair_lower_bound(w, n, f), f);
}

/* ---- tangent scales ---- */

static int params_valid(const struct rt_params *p)
{
	const double v[] = { p->regularization, p->w_aligned, p->w_broken,
			     p->w_neighbour };

	for (size_t i = 0; i < RT_ARRAY_SIZE(v); i++)
		if (!isfinite(v[i]) || v[i] < 0)
			return 0;
	return 1;
}

/* Energy weight c_i of (x_i - x_i+1)^2. The w_* are row weights of the
 * least-squares system, as in the authors' code, so energy weights are
 * their squares: (regularization * w)^2. Even i pairs λk- with λk+ at one
 * key, odd i pairs λk+ with λk+1-. */
static double coupling(size_t i, const int *smooth, const struct rt_params *p)
{
	double w;

	if (i % 2)
		w = p->w_neighbour;
	else
		w = smooth && smooth[i / 2] ? p->w_aligned : p->w_broken;
	w *= p->regularization;
	return w * w;
}

/* Target of x_i: the slope of the interval on that side of the key; at the
 * two ends the extrapolation slope, or 1 with ends_unit_scale. */
static double target(const struct rt_frame_pair *w, size_t n, size_t i,
		     const struct rt_params *p)
{
	size_t k = i / 2;

	if (n < 2)
		return 1.0;
	if (i == 0)
		return rt_params_ends_unit_scale(p) ? 1.0 : slope(w, 0);
	if (i == 2 * n - 1)
		return rt_params_ends_unit_scale(p) ? 1.0 : slope(w, n - 2);
	return slope(w, i % 2 ? k : k - 1);
}

static double *x_at(double *left, double *right, size_t i)
{
	return i % 2 ? &right[i / 2] : &left[i / 2];
}

int rt_tangent_scales(const struct rt_frame_pair *w, size_t n,
		      const int *smooth, const struct rt_params *p,
		      double *ret_left, double *ret_right)
{
	size_t m = 2 * n;
	double *piv;
	double c_prev = 0, e_prev = 0;

	if (!p || !params_valid(p) || !pairs_valid(w, n))
		return -EINVAL;
	if (n == 0)
		return 0;
	piv = malloc(m * sizeof(*piv));
	if (!piv)
		return -ENOMEM;
	/* Forward elimination: piv holds the pivots, the outputs the
	 * eliminated right-hand side. Pivot i is c_i + e_i with
	 * e_i = 1 + c_i-1 e_i-1 / (c_i-1 + e_i-1), the same value as
	 * 1 + c_i-1 + c_i - c_i-1^2 / piv_i-1 but a sum of positive terms:
	 * no cancellation however large the regularization. */
	for (size_t i = 0; i < m; i++) {
		double c = i + 1 < m ? coupling(i, smooth, p) : 0;
		double e = i ? 1 + c_prev * e_prev / (c_prev + e_prev) : 1;
		double b = target(w, n, i, p);

		if (i > 0)
			b += c_prev / piv[i - 1] * *x_at(ret_left, ret_right, i - 1);
		piv[i] = c + e;
		*x_at(ret_left, ret_right, i) = b;
		c_prev = c;
		e_prev = e;
	}
	/* Back substitution, in place. */
	for (size_t i = m; i-- > 0;) {
		double *x = x_at(ret_left, ret_right, i);

		if (i + 1 < m)
			*x += coupling(i, smooth, p) *
			      *x_at(ret_left, ret_right, i + 1);
		*x /= piv[i];
	}
	free(piv);
	return 0;
}

/* ---- snapping ---- */

struct key_times {
	double	*t;		/* sorted unique key times, frames */
	size_t	*count;		/* channels holding each */
	size_t	n;
	double	max_f;		/* snap distance limit, frames */
};

/* Nearest key to f strictly inside (lo, hi) and within max_f: ties go to
 * the key shared by more channels, then to the earlier. -1 if none. Needs
 * lo < f < hi, so only the keys either side of f can be nearest. */
static ptrdiff_t nearest_key(const struct key_times *kt, double f, double lo,
			     double hi)
{
	size_t a = 0, b = kt->n;
	ptrdiff_t best = -1;

	while (a < b) {
		size_t mid = a + (b - a) / 2;

		if (kt->t[mid] < f)
			a = mid + 1;
		else
			b = mid;
	}
	/* a: first key >= f; a - 1: last key < f. */
	if (a > 0 && kt->t[a - 1] > lo && f - kt->t[a - 1] <= kt->max_f)
		best = (ptrdiff_t)a - 1;
	if (a < kt->n && kt->t[a] < hi && kt->t[a] - f <= kt->max_f) {
		double da = kt->t[a] - f;

		if (best < 0 || da < f - kt->t[best] ||
		    (da == f - kt->t[best] && kt->count[a] > kt->count[best]))
			best = (ptrdiff_t)a;
	}
	return best;
}

struct snap_order {
	double	dist;		/* to the nearest key, frames; inf: none */
	size_t	i;		/* pair index */
};

/* Closest first; at equal distance the earlier match. (Two matches can
 * only compete for one key, whose channel count they share, so counts
 * need not enter here.) */
static int cmp_snap_order(const void *pa, const void *pb)
{
	const struct snap_order *a = pa, *b = pb;

	if (a->dist != b->dist)
		return a->dist < b->dist ? -1 : 1;
	return (a->i > b->i) - (a->i < b->i);
}

/* Snaps w[].ref_f in place. The closest match takes its key first; each
 * later one takes its nearest key strictly between its neighbours' current
 * frames (snapped, or still raw), so frames stay strictly increasing and no
 * two matches share a key. A match with no such key stays where it was. */
static void snap_pairs(struct rt_frame_pair *w, int *snapped, size_t n,
		       const struct key_times *kt, struct snap_order *ord)
{
	for (size_t i = 0; i < n; i++) {
		ptrdiff_t k = nearest_key(kt, w[i].ref_f, -INFINITY, INFINITY);

		ord[i] = (struct snap_order){
			.dist = k < 0 ? INFINITY : fabs(kt->t[k] - w[i].ref_f),
			.i = i,
		};
		snapped[i] = 0;
	}
	qsort(ord, n, sizeof(*ord), cmp_snap_order);
	for (size_t o = 0; o < n && isfinite(ord[o].dist); o++) {
		size_t i = ord[o].i;
		double lo = i > 0 ? w[i - 1].ref_f : -INFINITY;
		double hi = i + 1 < n ? w[i + 1].ref_f : INFINITY;
		ptrdiff_t k = nearest_key(kt, w[i].ref_f, lo, hi);

		if (k < 0)
			continue;
		w[i].ref_f = kt->t[k];
		snapped[i] = 1;
	}
}

/* Snap by offset: a snapped key's new frame is where the input pairs' own
 * map takes it, its offset from the impulse converted by the local rate.
 * That map rises strictly and the snapped frames do, so the new frames
 * still do. */
static void keep_offsets(struct rt_frame_pair *w, const int *snapped,
			 const struct rt_frame_pair *raw, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (snapped[i])
			w[i].new_f = rt_warp_eval(raw, n, w[i].ref_f);
}

/* A snapped pair's key is smooth when it is smooth in any retimed channel
 * (the authors' union). A pair left between keys sits inside segments,
 * where every curve is smooth: it counts as smooth. */
static void pair_smoothness(const struct rt_curveset *s,
			    const struct rt_frame_pair *w, const int *snapped,
			    size_t n, int strict, int *smooth)
{
	for (size_t k = 0; k < n; k++) {
		smooth[k] = !snapped[k];
		for (size_t c = 0; c < s->n && !smooth[k]; c++) {
			const struct rt_curve *cv = &s->curves[c];
			size_t a = 0, b = cv->n_keys;

			if (!cv->retime)
				continue;
			while (a < b) {
				size_t mid = a + (b - a) / 2;

				if (cv->keys[mid].t < w[k].ref_f)
					a = mid + 1;
				else
					b = mid;
			}
			if (a < cv->n_keys && cv->keys[a].t == w[k].ref_f)
				smooth[k] = rt_key_is_smooth(&cv->keys[a],
							     strict);
		}
	}
}

/* ---- handles ---- */

struct scales {
	const struct rt_frame_pair *w;
	const double	*left;
	const double	*right;
	size_t		n;
};

/* λ for the left and right handles of a key at reference frame f, j =
 * pair_lower_bound(f): on a matched key its own λk-/λk+; between matched
 * keys k and k+1 both handles by λ linear in reference time from λk+ (at
 * k) to λk+1- (at k+1); before the first match λ0-, after the last λn-1+. */
static void scales_at(const struct scales *sc, size_t j, double f,
		      double *ret_l, double *ret_r)
{
	const struct rt_frame_pair *w = sc->w;
	double u;

	if (sc->n == 0) {
		*ret_l = *ret_r = 1.0;
	} else if (j < sc->n && w[j].ref_f == f) {
		*ret_l = sc->left[j];
		*ret_r = sc->right[j];
	} else if (j == 0) {
		*ret_l = *ret_r = sc->left[0];
	} else if (j == sc->n) {
		*ret_l = *ret_r = sc->right[sc->n - 1];
	} else {
		u = (f - w[j - 1].ref_f) / (w[j].ref_f - w[j - 1].ref_f);
		*ret_l = *ret_r = sc->right[j - 1] +
				  u * (sc->left[j] - sc->right[j - 1]);
	}
}

/* Moves handle h of a key from (t, v) to new time t2, its vector scaled by
 * lambda (both components, or time only). */
static void handle_move(double h[2], double t, double v, double t2,
			double lambda, enum rt_handle_mode mode)
{
	/* A pure move translates, so an identity warp gives back the input
	 * bit for bit (t + (h - t) need not round to h). */
	if (lambda == 1.0) {
		h[0] += t2 - t;
		return;
	}
	h[0] = t2 + lambda * (h[0] - t);
	if (mode == RT_HANDLES_KEEP_ANGLE)
		h[1] = v + lambda * (h[1] - v);
}

/* Retimes one channel in place. A handle belongs to a segment: the left
 * one to the segment arriving (the previous key's interpolation; the first
 * key's own), the right one to the segment leaving. Handles of constant
 * (stepped) segments play no part in the curve, so they move with their
 * key unscaled. */
static int curve_retime(struct rt_curve *c, const struct scales *sc,
			enum rt_handle_mode mode)
{
	size_t j = 0;
	enum rt_interp in = c->n_keys ? c->keys[0].interp : RT_INTERP_BEZIER;

	for (size_t i = 0; i < c->n_keys; i++) {
		struct rt_key *k = &c->keys[i];
		double t = k->t, t2, ll, lr;

		while (j < sc->n && sc->w[j].ref_f < t)
			j++;
		t2 = warp_at(sc->w, sc->n, j, t);
		scales_at(sc, j, t, &ll, &lr);
		handle_move(k->hl, t, k->v, t2,
			    in == RT_INTERP_CONSTANT ? 1.0 : ll, mode);
		handle_move(k->hr, t, k->v, t2,
			    k->interp == RT_INTERP_CONSTANT ? 1.0 : lr, mode);
		k->t = t2;
		in = k->interp;
		/* The warp rises strictly; only rounding between keys a few
		 * ulps apart could break the order, never silently. */
		if (i > 0 && !(k->t > c->keys[i - 1].t))
			return RT_EORDER;
	}
	return 0;
}

/* ---- the whole retiming ---- */

void rt_retime_out_clear(struct rt_retime_out *out)
{
	if (!out)
		return;
	free(out->warp);
	free(out->snapped);
	free(out->lambda_left);
	free(out->lambda_right);
	free(out->clamped);
	rt_curveset_clear(&out->curves);
	*out = (struct rt_retime_out){ 0 };
}

static int out_alloc(struct rt_retime_out *o, size_t n)
{
	*o = (struct rt_retime_out){ .n = n };
	if (n == 0)
		return 0;
	o->warp = malloc(n * sizeof(*o->warp));
	o->snapped = malloc(n * sizeof(*o->snapped));
	o->lambda_left = malloc(n * sizeof(*o->lambda_left));
	o->lambda_right = malloc(n * sizeof(*o->lambda_right));
	if (!o->warp || !o->snapped || !o->lambda_left || !o->lambda_right) {
		rt_retime_out_clear(o);
		return -ENOMEM;
	}
	return 0;
}

/* Lists channel c's n_new clamped keys: those with σ below 1. */
static int note_clamped(struct rt_retime_out *o, size_t c,
			const double *sigma, size_t n_keys, size_t n_new)
{
	struct rt_clamped *t = realloc(o->clamped, (o->n_clamped + n_new) *
						   sizeof(*t));

	if (!t)
		return -ENOMEM;
	o->clamped = t;
	for (size_t k = 0; k < n_keys; k++)
		if (sigma[k] != 1.0)
			o->clamped[o->n_clamped++] = (struct rt_clamped){
				.curve = c, .key = k,
				.t = o->curves.curves[c].keys[k].t,
				.factor = sigma[k],
			};
	return 0;
}

/* Step 5 over every retimed channel; sigma is one scratch array sized for
 * the longest channel. */
static int clamp_all(const struct rt_curveset *in, struct rt_retime_out *o)
{
	size_t most = 0;
	double *sigma;
	int r = 0;

	for (size_t c = 0; c < in->n; c++)
		if (in->curves[c].n_keys > most)
			most = in->curves[c].n_keys;
	sigma = malloc((most + 1) * sizeof(*sigma));
	if (!sigma)
		return -ENOMEM;
	for (size_t c = 0; c < in->n && r == 0; c++) {
		size_t k;

		if (!in->curves[c].retime)
			continue;
		k = rt_curve_clamp_overshoot(&in->curves[c],
					     &o->curves.curves[c], sigma);
		if (k)
			r = note_clamped(o, c, sigma, in->curves[c].n_keys, k);
	}
	free(sigma);
	return r;
}

/* Snap and λ into o (allocated for n pairs). */
static int solve_pairs(const struct rt_curveset *in,
		       const struct rt_frame_pair *pairs, size_t n,
		       const struct rt_params *p, struct rt_retime_out *o)
{
	struct key_times kt = { .max_f = p->snap_max_frames };
	struct snap_order *ord;
	int *smooth;
	int r;

	if (n == 0)
		return 0;
	r = rt_curveset_key_times(in, &kt.t, &kt.count, &kt.n);
	if (r < 0)
		return r;
	ord = malloc(n * sizeof(*ord));
	smooth = malloc(n * sizeof(*smooth));
	if (!ord || !smooth) {
		r = -ENOMEM;
		goto out;
	}
	memcpy(o->warp, pairs, n * sizeof(*pairs));
	snap_pairs(o->warp, o->snapped, n, &kt, ord);
	if (rt_params_snap_by_offset(p))
		keep_offsets(o->warp, o->snapped, pairs, n);
	pair_smoothness(in, o->warp, o->snapped, n, rt_params_smooth_strict(p),
			smooth);
	r = rt_tangent_scales(o->warp, n, smooth, p, o->lambda_left,
			      o->lambda_right);
out:
	free(ord);
	free(smooth);
	free(kt.t);
	free(kt.count);
	return r;
}

int rt_retime(const struct rt_curveset *in, const struct rt_frame_pair *pairs,
	      size_t n_pairs, const struct rt_params *p,
	      struct rt_retime_out *out)
{
	struct rt_retime_out o;
	struct scales sc;
	int r;

	if (!in || !p || !out || !pairs_valid(pairs, n_pairs) ||
	    !params_valid(p) || isnan(p->snap_max_frames) ||
	    p->snap_max_frames < 0 ||
	    (p->handle_mode != RT_HANDLES_KEEP_ANGLE &&
	     p->handle_mode != RT_HANDLES_TIME_ONLY))
		return -EINVAL;
	r = rt_curveset_validate(in, NULL, NULL);
	if (r < 0)
		return r;
	r = out_alloc(&o, n_pairs);
	if (r < 0)
		return r;
	r = solve_pairs(in, pairs, n_pairs, p, &o);
	if (r < 0)
		goto fail;
	r = rt_curveset_copy(in, &o.curves);
	if (r < 0)
		goto fail;
	sc = (struct scales){ .w = o.warp, .left = o.lambda_left,
			      .right = o.lambda_right, .n = o.n };
	for (size_t c = 0; c < o.curves.n; c++) {
		if (!o.curves.curves[c].retime)
			continue;
		r = curve_retime(&o.curves.curves[c], &sc, p->handle_mode);
		if (r < 0)
			goto fail;
	}
	if (rt_params_no_overshoot(p)) {
		r = clamp_all(in, &o);
		if (r < 0)
			goto fail;
	}
	*out = o;
	return 0;
fail:
	rt_retime_out_clear(&o);
	return r;
}
