/* preview.c: live match preview (preview.h): open-end DTW fed one new-take
 * sample at a time, impulses matched as they settle.
 *
 * Layout: a ring of L = 3w + 8 rows (new-take samples), each holding F
 * over its band [lo, hi] (W doubles, W = the widest band), the row's band
 * and its new-take z; G's last two rows (2 W); a scratch of w + 8 rows
 * for B, computed back from the judged end when a candidate settles;
 * per-row extents of the path and of a detour (L each); the path itself
 * (L + W cells); the reference's impulses (their indices). Rows are
 * indexed by new-take sample y, slot y % L; x is the reference index, as
 * in dtw.h.
 *
 * Costs: a row is O(W) (cost, F, G, argmin); a settled candidate adds
 * one backtrack O(L + W), B over at most w + 8 rows O((w + 8) W), ΔE O(W)
 * at each of <= 5 path cells, <= 3 detours O(L + W) and the end's
 * projection O(reference impulses). Memory as preview.h says, all from
 * rt_preview_new. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/dtw.h"
#include "core/hypotheses.h"
#include "core/preview.h"

#define RR		2	/* path cells within ±RR rows of a candidate */
#define ABS_MAX		1e100	/* no flow derivative comes near: garbage */
#define NB		2048	/* histogram bins, |z| in [0, HZ_MAX) */
#define HZ_MAX		64.0

/* What a candidate is judged from: the last two matches (n_m made). */
struct state {
	size_t	mx[2], my[2], n_m;
	size_t	last_ref;	/* of the last match, SIZE_MAX none */
};

/* READ_EXTRA: an ambiguous gesture read as an extra (the state the
 * preview holds); READ_PACE: as a pace change. */
enum { READ_EXTRA, READ_PACE };

/* A tie (preview.c judge_amb): the candidate after an ambiguous one
 * matched under both readings; its match, and when the candidate after
 * it matched under neither, that one's events, wait. */
struct tie {
	int	on;
	int	second;		/* the second candidate waits too */
	struct rt_preview_event ev[2];	/* the first's match, per reading */
	struct rt_preview_event next[2]; /* the second's event, per reading */
	int	n_next[2];	/* ... 0 or 1 */
	struct state pace;	/* the pace reading's state */
};

struct rt_preview {
	struct rt_params	p;
	struct rt_preview_params pp;
	double		*a;		/* z-scored reference, n */
	size_t		n;
	double		rate;
	double		ref_t0;
	size_t		w;		/* suppression window, samples */
	size_t		ri;		/* instant radius, samples */
	size_t		R;		/* band half-width, samples */
	size_t		W;		/* row width */
	size_t		L;		/* ring rows */
	size_t		nbr;		/* B scratch rows */
	double		*F;		/* L * W */
	uint32_t	*lo, *hi;	/* L */
	double		*z;		/* L */
	uint8_t		*cand;		/* L: the row is a candidate */
	double		*zr;		/* L: z of rows ys .. last, in order */
	double		*B;		/* nbr * W, row j = last row - j */
	size_t		yb;		/* first row of B */
	uint32_t	*pmin, *pmax;	/* L: path extent per row - ys */
	uint32_t	*dmin, *dmax;	/* L: detour extent */
	struct rt_cell	*path;		/* in order, rows ys .. last */
	size_t		n_path;
	size_t		ys;		/* first row of the path segment */
	size_t		rows;
	size_t		end;		/* the path's end in the last row */
	double		*G;		/* 2 * W: rows y - 1, y of G, add_row */
	size_t		jend;		/* the end a judgement's path goes to */
	struct state	st;		/* the last matches */
	double		rnoise;		/* the reference's noise level */
	uint32_t	*rimp;		/* the reference's impulses, n_rimp */
	double		*rh;		/* ... their |z| */
	size_t		n_rimp;
	double		rH;		/* the reference's H */
	double		n_st, mean, m2;	/* running statistics */
	uint32_t	*hz;		/* NB: histogram of the rows' |z| */
	size_t		n_hz;
	double		nnoise;		/* the new take's, for one judgement */
	double		t_first, t_last, v_last;
	size_t		next_judge;	/* first candidate row not judged */
	struct state	before;		/* ... before the held match */
	int		held;		/* a weak match waits in held_ev */
	struct rt_preview_event held_ev;
	int		amb;		/* an ambiguous gesture waits in amb_ev */
	struct state	amb_st;		/* ... the state had it matched */
	struct rt_preview_event amb_ev;
	struct tie	tie;
	int		finished;
	size_t		max_ev;
	size_t		mem;
};

void rt_preview_params_default(struct rt_preview_params *pp)
{
	*pp = (struct rt_preview_params){
		.column = 0,
		.band_s = 20,
		.cand_z = 1.5,
		.unmatched_z = 4,
		.unmatched_rel = 0.35,
		.norm_prior_s = 1,
		.max_gap_s = 1,
		.max_sigmas = 1e4,
		.anchor_rel = 0.2,
		.anchor_skip = 0.2,
		.anchor_max_prior = 0.35,
		.first_tempo_weight = 0.25,
		.hold_rel = 1.3,
		.resolve_conf = 0.5,
	};
}

void rt_preview_free(rt_preview *pv)
{
	if (!pv)
		return;
	free(pv->a);
	free(pv->F);
	free(pv->G);
	free(pv->rimp);
	free(pv->rh);
	free(pv->hz);
	free(pv->lo);
	free(pv->hi);
	free(pv->z);
	free(pv->cand);
	free(pv->zr);
	free(pv->B);
	free(pv->pmin);
	free(pv->pmax);
	free(pv->dmin);
	free(pv->dmax);
	free(pv->path);
	free(pv);
}

static void *track(rt_preview *pv, size_t n, size_t size)
{
	pv->mem += n * size;
	return malloc(n * size);
}

static int check_params(const struct rt_series *ref, const struct rt_params *p,
			const struct rt_preview_params *pp)
{
	if (ref->n < 2)
		return RT_ESHORT;
	if (!(ref->rate_hz > 0) || !isfinite(ref->rate_hz) ||
	    !(p->suppress_s > 0) || !(pp->max_gap_s > 0) ||
	    !(pp->band_s >= 0) || !(pp->norm_prior_s >= 0) ||
	    !(pp->max_sigmas > 0) || !(pp->anchor_rel >= 0) ||
	    !(pp->anchor_skip >= 0) || !(pp->anchor_max_prior >= 0) ||
	    !(pp->first_tempo_weight >= 0) || !(pp->hold_rel >= 0) ||
	    !isfinite(pp->hold_rel) || !(pp->resolve_conf >= 0) ||
	    !(pp->resolve_conf <= 1) || p->suppress_s * ref->rate_hz > 1e5 ||
	    pp->max_gap_s * ref->rate_hz > 1e6 || ref->n > UINT32_MAX)
		return -EINVAL;
	for (size_t i = 0; i < ref->n; i++)
		if (!isfinite(ref->v[i]) || fabs(ref->v[i]) > ABS_MAX)
			return RT_ENONFINITE;
	return 0;
}

static size_t rows_per_push(const rt_preview *pv)
{
	return (size_t)ceil(pv->pp.max_gap_s * pv->rate) + 1;
}

/* The reference's impulses, as hypotheses.h finds them offline
 * (rt_hyp_candidates: relative to the take's height H and noise). */
static int find_ref_impulses(rt_preview *pv)
{
	struct rt_imp *m = NULL;
	size_t n = 0;
	double h, noise;
	int r = rt_hyp_candidates(pv->a, pv->n, pv->w, &pv->p, &m, &n, &h,
				  &noise);

	if (r < 0)
		return r;
	pv->n_rimp = 0;
	pv->rH = h;
	pv->rnoise = noise;
	for (size_t i = 0; i < n; i++) {
		pv->rh[pv->n_rimp] = m[i].h;
		pv->rimp[pv->n_rimp++] = (uint32_t)m[i].at;
	}
	free(m);
	return 0;
}

int rt_preview_new(const struct rt_series *ref, const struct rt_params *p,
		   const struct rt_preview_params *pp, rt_preview **ret)
{
	struct rt_preview_params dflt;
	rt_preview *pv;
	double var;
	int r;

	if (!pp) {
		rt_preview_params_default(&dflt);
		pp = &dflt;
	}
	r = check_params(ref, p, pp);
	if (r < 0)
		return r;
	pv = calloc(1, sizeof(*pv));
	if (!pv)
		return -ENOMEM;
	pv->mem = sizeof(*pv);
	pv->p = *p;
	pv->pp = *pp;
	pv->n = ref->n;
	pv->rate = ref->rate_hz;
	pv->ref_t0 = ref->t0_s;
	pv->w = (size_t)lround(p->suppress_s * ref->rate_hz);
	pv->w = pv->w ? pv->w : 1;
	pv->ri = (size_t)lround(fmax(0, p->instant_radius_s) * ref->rate_hz);
	pv->R = pp->band_s > 0 ? (size_t)ceil(pp->band_s * ref->rate_hz) : ref->n;
	pv->R = pv->R < ref->n ? pv->R : ref->n;
	pv->W = 2 * pv->R + 1 < ref->n ? 2 * pv->R + 1 : ref->n;
	pv->L = 3 * pv->w + 8;
	pv->nbr = pv->w + 2 * RR + 4;
	pv->st.last_ref = SIZE_MAX;
	/* Candidates lie over w rows apart and write two events each at
	 * most, counting the decisions that waited for them (a held match,
	 * a resolved ambiguous one, a tie's), which the candidates they
	 * waited for did not write: R rows give at most 2 ceil(R / (w + 1))
	 * <= R + 1, and up to 2 more that waited from earlier pushes (a
	 * tie's two candidates). The end writes a tie's 3. */
	pv->max_ev = rows_per_push(pv);
	pv->max_ev = (pv->max_ev > pv->w + 1 ? pv->max_ev : pv->w + 1) + 3;

	pv->a = track(pv, pv->n, sizeof(double));
	pv->F = track(pv, pv->L * pv->W, sizeof(double));
	pv->G = track(pv, 2 * pv->W, sizeof(double));
	pv->rimp = track(pv, pv->n, sizeof(uint32_t));
	pv->rh = track(pv, pv->n, sizeof(double));
	pv->hz = track(pv, NB, sizeof(uint32_t));
	pv->lo = track(pv, pv->L, sizeof(uint32_t));
	pv->hi = track(pv, pv->L, sizeof(uint32_t));
	pv->z = track(pv, pv->L, sizeof(double));
	pv->cand = track(pv, pv->L, sizeof(uint8_t));
	pv->zr = track(pv, pv->L, sizeof(double));
	pv->B = track(pv, pv->nbr * pv->W, sizeof(double));
	pv->pmin = track(pv, pv->L, sizeof(uint32_t));
	pv->pmax = track(pv, pv->L, sizeof(uint32_t));
	pv->dmin = track(pv, pv->L, sizeof(uint32_t));
	pv->dmax = track(pv, pv->L, sizeof(uint32_t));
	pv->path = track(pv, pv->L + pv->W + 1, sizeof(struct rt_cell));
	if (!pv->a || !pv->F || !pv->G || !pv->rimp || !pv->rh || !pv->hz ||
	    !pv->lo || !pv->hi || !pv->z || !pv->cand || !pv->zr || !pv->B ||
	    !pv->pmin || !pv->pmax || !pv->dmin || !pv->dmax || !pv->path) {
		rt_preview_free(pv);
		return -ENOMEM;
	}
	memcpy(pv->a, ref->v, pv->n * sizeof(double));
	memset(pv->hz, 0, NB * sizeof(*pv->hz));
	/* The new take's running statistics start from the reference's: the
	 * same gestures by the same supervisor, so the first second is
	 * costed on a sensible scale rather than on a handful of samples. */
	pv->mean = 0;
	for (size_t i = 0; i < pv->n; i++)
		pv->mean += pv->a[i];
	pv->mean /= (double)pv->n;
	var = rt_signal_std(pv->a, pv->n);
	var *= var;
	pv->n_st = pp->norm_prior_s * pv->rate;
	pv->m2 = var * pv->n_st;
	rt_signal_zscore(pv->a, pv->n);
	r = find_ref_impulses(pv);
	if (r < 0) {
		rt_preview_free(pv);
		return r;
	}
	*ret = pv;
	return 0;
}

size_t rt_preview_max_events(const rt_preview *pv)
{
	return pv->max_ev;
}

size_t rt_preview_rows(const rt_preview *pv)
{
	return pv->rows;
}

size_t rt_preview_memory(const rt_preview *pv)
{
	return pv->mem;
}

/* ---- the ring ---- */

static size_t slot(const rt_preview *pv, size_t y)
{
	return y % pv->L;
}

static double F_at(const rt_preview *pv, size_t x, size_t y)
{
	size_t s = slot(pv, y);

	if (x < pv->lo[s] || x > pv->hi[s])
		return INFINITY;
	return pv->F[s * pv->W + (x - pv->lo[s])];
}

static double z_at(const rt_preview *pv, size_t y)
{
	return pv->z[slot(pv, y)];
}

static double B_at(const rt_preview *pv, size_t x, size_t y)
{
	size_t last = pv->rows - 1, s = slot(pv, y);

	if (y < pv->yb || y > last || x < pv->lo[s] || x > pv->hi[s])
		return INFINITY;
	return pv->B[(last - y) * pv->W + (x - pv->lo[s])];
}

static double running_std(const rt_preview *pv)
{
	return pv->n_st > 0 ? sqrt(pv->m2 / pv->n_st) : 0;
}

/* The band of row y: ± R around the previous row's end, never moving
 * back (a monotone path cannot), at most W wide. */
static void band(const rt_preview *pv, size_t y, size_t *ret_lo,
		 size_t *ret_hi)
{
	size_t lo, hi, lp;

	if (y == 0) {
		*ret_lo = 0;
		*ret_hi = pv->W - 1;
		return;
	}
	lp = pv->lo[slot(pv, y - 1)];
	lo = pv->end > pv->R ? pv->end - pv->R : 0;
	lo = lo > lp ? lo : lp;
	hi = pv->end + pv->R < pv->n - 1 ? pv->end + pv->R : pv->n - 1;
	*ret_lo = lo;
	*ret_hi = hi - lo + 1 > pv->W ? lo + pv->W - 1 : hi;
}

/* The new take's noise level as hypotheses.h defines it (1.4826 median
 * |z|), online: a histogram of the rows' |z| on a square-root scale (a
 * level near 0.3 is resolved to 1.5 %), O(NB) per query. */
static size_t hbin(double v)
{
	double u = sqrt(fmin(fabs(v), HZ_MAX) / HZ_MAX) * NB;

	return u >= NB ? NB - 1 : (size_t)u;
}

static double hval(size_t i)
{
	double u = ((double)i + 0.5) / NB;

	return HZ_MAX * u * u;
}

static double hmedian(const uint32_t *h, size_t n)
{
	size_t c = 0;

	for (size_t i = 0; i < NB; i++) {
		c += h[i];
		if (2 * c >= n)
			return hval(i);
	}
	return 0;
}

static double new_noise(const rt_preview *pv)
{
	return pv->n_hz ? 1.4826 * hmedian(pv->hz, pv->n_hz) : 0;
}

/* One grid sample of the new take: its rows of F and G over the band,
 * and the open end.
 *
 * The open end is chosen on G, the same cells with the symmetric step
 * weights (a diagonal step counts its cell twice), where every path into
 * (x, y) weighs x + y + 1 cells, so G / (x + y + 1) compares ends of any
 * slope (Dixon's online time warping). On F, which counts each cell once
 * as the offline method does, a path that lags never pays for catching
 * up: F's argmin lags behind a faster new take, and per (x + y) it
 * favours the diagonal. The path and ΔE stay on F. */
static void add_row(rt_preview *pv, double v)
{
	size_t y = pv->rows, s = slot(pv, y), lo, hi, best, lp = 0, hp = 0;
	double *row = pv->F + s * pv->W, *prev = NULL;
	double *g = pv->G + (y & 1) * pv->W, *gp = pv->G + ((y + 1) & 1) * pv->W;
	double sd, zv, d;

	pv->n_st += 1;
	d = v - pv->mean;
	pv->mean += d / pv->n_st;
	pv->m2 += d * (v - pv->mean);
	sd = running_std(pv);
	zv = sd > 0 ? (v - pv->mean) / sd : 0;
	band(pv, y, &lo, &hi);
	if (y > 0) {
		size_t sp = slot(pv, y - 1);

		lp = pv->lo[sp];
		hp = pv->hi[sp];
		prev = pv->F + sp * pv->W;
	}
	pv->lo[s] = (uint32_t)lo;
	pv->hi[s] = (uint32_t)hi;
	pv->z[s] = zv;
	pv->cand[s] = 0;
	pv->hz[hbin(zv)]++;
	pv->n_hz++;
	for (size_t x = lo; x <= hi; x++) {
		double c = fabs(pv->a[x] - zv), m = INFINITY, mg = INFINITY;

		if (prev && x > lp && x - 1 <= hp) {
			m = prev[x - 1 - lp];
			mg = gp[x - 1 - lp] + c;
		}
		if (prev && x >= lp && x <= hp) {
			m = fmin(m, prev[x - lp]);
			mg = fmin(mg, gp[x - lp]);
		}
		if (x > lo) {
			m = fmin(m, row[x - 1 - lo]);
			mg = fmin(mg, g[x - 1 - lo]);
		}
		if (y == 0 && x == 0)
			m = mg = 0;
		row[x - lo] = c + m;
		g[x - lo] = c + mg;
	}
	best = lo;
	for (size_t x = lo + 1; x <= hi; x++)
		if (g[x - lo] * (double)(best + y + 1) <
		    g[best - lo] * (double)(x + y + 1))
			best = x;
	pv->end = best;
	pv->rows++;
}

/* ---- path, B, ΔE, detours (on the rows held, last = rows - 1) ---- */

static size_t ring_start(const rt_preview *pv)
{
	size_t last = pv->rows - 1;

	return last + 1 > pv->L ? last + 1 - pv->L : 0;
}

/* The predecessor of (x, y) on the best path into it, ties diagonal first,
 * then y - 1, then x - 1 (method.md §3); 0 when the path cannot be
 * followed further back within the ring. */
static int step_back(const rt_preview *pv, size_t *x, size_t *y, size_t ys)
{
	double best = INFINITY;
	int move = 0;

	if (*y == 0) {
		if (*x == 0)
			return 0;
		(*x)--;
		return 1;
	}
	if (*y == ys)
		return 0;
	if (*x > 0 && F_at(pv, *x - 1, *y - 1) < best) {
		best = F_at(pv, *x - 1, *y - 1);
		move = 1;
	}
	if (F_at(pv, *x, *y - 1) < best) {
		best = F_at(pv, *x, *y - 1);
		move = 2;
	}
	if (*x > 0 && F_at(pv, *x - 1, *y) < best)
		move = 3;
	if (move == 1 || move == 3)
		(*x)--;
	if (move == 1 || move == 2)
		(*y)--;
	return move != 0;
}

/* The current path from the last row's argmin back to the ring's start,
 * and its extent per row. */
static void backtrack(rt_preview *pv)
{
	size_t x = pv->jend, y = pv->rows - 1, n = 0;

	pv->ys = ring_start(pv);
	for (size_t r = 0; r < pv->L; r++) {
		pv->pmin[r] = UINT32_MAX;
		pv->pmax[r] = 0;
	}
	do {
		pv->path[n++] = (struct rt_cell){ (uint32_t)x, (uint32_t)y };
	} while (n < pv->L + pv->W + 1 && step_back(pv, &x, &y, pv->ys));
	pv->ys = y;
	for (size_t i = 0; i < n / 2; i++) {
		struct rt_cell t = pv->path[i];

		pv->path[i] = pv->path[n - 1 - i];
		pv->path[n - 1 - i] = t;
	}
	pv->n_path = n;
	for (size_t r = pv->ys; r < pv->rows; r++)
		pv->zr[r - pv->ys] = z_at(pv, r);
	for (size_t i = 0; i < n; i++) {
		size_t r = pv->path[i].y - pv->ys;

		if (pv->path[i].x < pv->pmin[r])
			pv->pmin[r] = pv->path[i].x;
		if (pv->path[i].x > pv->pmax[r])
			pv->pmax[r] = pv->path[i].x;
	}
}

/* B on rows [yb, last]: the cheapest path from a cell to the path's end
 * (end, last), both included. The end is chosen (add_row); the
 * alternatives must reach it too, else a shorter prefix, cheaper for
 * having fewer cells, would pass for an alternative. */
static void fill_B(rt_preview *pv, size_t yb)
{
	size_t last = pv->rows - 1;

	pv->yb = yb;
	for (size_t y = last + 1; y-- > yb;) {
		size_t s = slot(pv, y), lo = pv->lo[s], hi = pv->hi[s];
		double *row = pv->B + (last - y) * pv->W, zv = pv->z[s];

		for (size_t x = hi + 1; x-- > lo;) {
			double m = x < hi ? row[x + 1 - lo] : INFINITY;

			if (y < last)
				m = fmin(m, fmin(B_at(pv, x + 1, y + 1),
						 B_at(pv, x, y + 1)));
			else if (x >= pv->jend)
				m = x == pv->jend ? 0 : INFINITY;
			row[x - lo] = fabs(pv->a[x] - zv) + m;
		}
	}
}

/* Where the best path avoiding (x0, y0) crosses row y0: entirely left of
 * x0 (side 0, leaving the row at xc) or right (side 1, entering at xc). */
struct alt {
	double	cost;
	int	side;
	size_t	xc;
};

/* The same around the (2h+1)^2 square centred on (x0, y0): a path
 * avoiding it leaves row y0 + h entirely left of x0 - h, or enters row
 * y0 - h entirely right of x0 + h (dtw.h's column statement, rows for
 * columns); the caller keeps rows y0 - h - 1 .. y0 + h + 1 held. */
static struct alt alternative_h(const rt_preview *pv, size_t x0, size_t y0,
				size_t h)
{
	size_t yt = y0 + h, yl = y0 - h;
	size_t st = slot(pv, yt), sl = slot(pv, yl);
	struct alt best = { INFINITY, 0, 0 };

	for (size_t x = pv->lo[st]; x + h < x0 && x <= pv->hi[st]; x++) {
		double c = F_at(pv, x, yt) +
			   fmin(B_at(pv, x, yt + 1), B_at(pv, x + 1, yt + 1));

		if (c < best.cost)
			best = (struct alt){ c, 0, x };
	}
	for (size_t x = x0 + h + 1 > pv->lo[sl] ? x0 + h + 1 : pv->lo[sl];
	     x <= pv->hi[sl]; x++) {
		double c = fmin(F_at(pv, x, yl - 1),
				x > 0 ? F_at(pv, x - 1, yl - 1) : INFINITY) +
			   B_at(pv, x, yl);

		if (c < best.cost)
			best = (struct alt){ c, 1, x };
	}
	return best;
}

static struct alt alternative(const rt_preview *pv, size_t x0, size_t y0)
{
	return alternative_h(pv, x0, y0, 0);
}

static double path_cost(const rt_preview *pv)
{
	return F_at(pv, pv->jend, pv->rows - 1);
}

static double delta_e(const rt_preview *pv, size_t x0, size_t y0)
{
	double d = alternative(pv, x0, y0).cost - path_cost(pv);

	return d > 0 ? d : 0;
}

static int on_path(const rt_preview *pv, size_t x, size_t y)
{
	size_t r = y - pv->ys;

	return y >= pv->ys && x >= pv->pmin[r] && x <= pv->pmax[r];
}

static void detour_mark(rt_preview *pv, size_t x, size_t y)
{
	size_t r = y - pv->ys;

	if (x < pv->dmin[r])
		pv->dmin[r] = (uint32_t)x;
	if (x > pv->dmax[r])
		pv->dmax[r] = (uint32_t)x;
}

/* Follows B forward from (x, y) until the path is met or the last row. */
static void detour_forward(rt_preview *pv, size_t x, size_t y)
{
	size_t last = pv->rows - 1;

	detour_mark(pv, x, y);
	while (y < last && !on_path(pv, x, y)) {
		double d = B_at(pv, x + 1, y + 1), u = B_at(pv, x, y + 1);
		double r = B_at(pv, x + 1, y);

		if (d <= u && d <= r) {
			x++;
			y++;
		} else if (u <= r) {
			y++;
		} else {
			x++;
		}
		detour_mark(pv, x, y);
	}
}

/* Follows F back from (x, y) until the path is met; 0 when the ring's
 * start comes first (the detour is not local). */
static int detour_back(rt_preview *pv, size_t x, size_t y)
{
	detour_mark(pv, x, y);
	while (!on_path(pv, x, y)) {
		if (!step_back(pv, &x, &y, pv->ys))
			return 0;
		detour_mark(pv, x, y);
	}
	return 1;
}

/* The rectangle the area is a share of: (N_ref - 1) times the new take's
 * length projected at the tempo so far (clamped to 1/4..4). */
static double rect(const rt_preview *pv)
{
	double y = (double)(pv->rows - 1), x = (double)(pv->jend ? pv->jend : 1);
	double ratio = fmin(4, fmax(0.25, y / x));

	return (double)(pv->n - 1) * fmax(y, ratio * (double)(pv->n - 1));
}

/* Detour area of path cell (x0, y0), % of rect(): between the rows' mid
 * points of the path and of the detour (within half a cell per row of
 * the polylines' area, dtw.h's rt_path_area). */
static double area_pct(rt_preview *pv, size_t x0, size_t y0)
{
	struct alt al = alternative(pv, x0, y0);
	double area = 0;
	int ok;

	if (!isfinite(al.cost))
		return INFINITY;
	for (size_t r = 0; r < pv->L; r++) {
		pv->dmin[r] = UINT32_MAX;
		pv->dmax[r] = 0;
	}
	if (al.side == 0) {
		size_t xn = B_at(pv, al.xc + 1, y0 + 1) < B_at(pv, al.xc, y0 + 1)
			    ? al.xc + 1 : al.xc;

		ok = detour_back(pv, al.xc, y0);
		detour_forward(pv, xn, y0 + 1);
	} else {
		size_t xp = al.xc > 0 && F_at(pv, al.xc - 1, y0 - 1) <
					 F_at(pv, al.xc, y0 - 1)
			    ? al.xc - 1 : al.xc;

		ok = detour_back(pv, xp, y0 - 1);
		detour_forward(pv, al.xc, y0);
	}
	if (!ok)
		return INFINITY;
	for (size_t r = 0; r + pv->ys < pv->rows; r++) {
		if (pv->dmin[r] == UINT32_MAX || pv->pmin[r] == UINT32_MAX)
			continue;
		area += fabs(((double)pv->dmin[r] + pv->dmax[r]) -
			     ((double)pv->pmin[r] + pv->pmax[r])) / 2;
	}
	return 100.0 * area / rect(pv);
}

/* ---- candidates ---- */

/* Whether row yc is a candidate: |z| >= cand_z and no larger |z| within
 * w on either side, where on the left only candidates count (rows are
 * judged in order: theirs is known). A sample within a larger
 * candidate's window belongs to that gesture: it is not a candidate and
 * does not hide the samples after it, as offline only candidates
 * suppress (correspond.c suppress). semantic_ball's gesture at 354 lies
 * 4 samples after 350, which lies in the window of 336's: make accuracy,
 * real pairs 18 -> 19 of 21 found; seeds 1-50 unchanged, 51-100 one more
 * found, no more contradictions. */
static int is_candidate(const rt_preview *pv, size_t yc)
{
	size_t last = pv->rows - 1, w = pv->w;
	double h = fabs(z_at(pv, yc));

	if (!(h >= pv->pp.cand_z))
		return 0;
	for (size_t y = yc > w ? yc - w : 0; y < yc; y++)
		if (pv->cand[slot(pv, y)] && fabs(z_at(pv, y)) >= h)
			return 0;
	for (size_t y = yc + 1; y <= last && y <= yc + w; y++)
		if (fabs(z_at(pv, y)) > h)
			return 0;
	return 1;
}

/* The first row candidate yc's instant may lie on: after the larger
 * samples of the window on its left (is_candidate: an earlier
 * candidate's gesture; at 354 the instant went to 350's lobe, 4 samples
 * off the final pair's). */
static size_t own_from(const rt_preview *pv, size_t yc)
{
	size_t from = 0;
	double h = fabs(z_at(pv, yc));

	for (size_t y = yc > pv->w ? yc - pv->w : 0; y < yc; y++)
		if (fabs(z_at(pv, y)) >= h)
			from = y + 1;
	return from;
}

/* Largest |a| within instant_radius_s of x. */
static double ref_height(const rt_preview *pv, size_t x)
{
	size_t lo = x > pv->ri ? x - pv->ri : 0;
	size_t hi = x + pv->ri < pv->n - 1 ? x + pv->ri : pv->n - 1;
	double h = 0;

	for (size_t i = lo; i <= hi; i++)
		h = fmax(h, fabs(pv->a[i]));
	return h;
}


static size_t dist(size_t u, size_t v)
{
	return u > v ? u - v : v - u;
}

/* The instant, as offline (correspond.c): the path cell near path cell
 * k where both takes peak on one lobe (largest |a| + |b| of one sign),
 * within instant_radius_s on both axes, on candidate yc's own rows
 * (own_from). Offline the search is also kept within the lobes'
 * half-height width of the passage's ΔE maximum; here k is the best
 * cell near the new take's peak instead, and that width around it
 * stopped short of the offline instant on broad and tempo-shifted
 * impulses (make accuracy: 64 final pairs 2-8 frames off became 46, 26
 * more found). */
static size_t instant(const rt_preview *pv, size_t k, size_t yc)
{
	const struct rt_cell *c0 = &pv->path[k];
	size_t best = k, r = pv->ri, from = own_from(pv, yc);
	double score = -1;

	for (size_t j = k > 2 * r ? k - 2 * r : 0;
	     j <= k + 2 * r && j < pv->n_path; j++) {
		const struct rt_cell *q = &pv->path[j];
		double u = pv->a[q->x], v = pv->zr[q->y - pv->ys];
		double sc = u * v > 0 ? fabs(u) + fabs(v) : 0;

		if (dist(q->x, c0->x) <= r && dist(q->y, c0->y) <= r &&
		    q->y >= from && sc > score) {
			score = sc;
			best = j;
		}
	}
	return best;
}

static struct rt_preview_event event(const rt_preview *pv,
				     enum rt_preview_kind kind, size_t x,
				     size_t y)
{
	double rt = (double)x / pv->rate, nt = (double)y / pv->rate;

	return (struct rt_preview_event){
		.kind = kind,
		.ref_index = x,
		.new_index = y,
		.ref_t_s = pv->ref_t0 + rt,
		.new_t_s = pv->t_first + nt,
		.delta_e = NAN,
		.area_pct = NAN,
		.tempo_change = NAN,
		.ahead_s = rt - nt,
		.emitted_at = pv->rows - 1,
		.emitted_t_s = pv->t_first + (double)(pv->rows - 1) / pv->rate,
	};
}

/* The largest |a| and new-take |z| within ±2 samples of path cell k. */
static void peak_heights(const rt_preview *pv, size_t k, double *ha,
			 double *hb)
{
	const struct rt_cell *c = &pv->path[k];
	size_t y = c->y - pv->ys, nz = pv->rows - pv->ys;

	*ha = *hb = 0;
	for (size_t i = c->x > 2 ? c->x - 2 : 0; i <= c->x + 2 && i < pv->n; i++)
		*ha = fmax(*ha, fabs(pv->a[i]));
	for (size_t i = y > 2 ? y - 2 : 0; i <= y + 2 && i < nz; i++)
		*hb = fmax(*hb, fabs(pv->zr[i]));
}

/* Both takes exceed square_gate within ±2 samples of path cell k. */
static int both_high(const rt_preview *pv, size_t k)
{
	double ha, hb;

	peak_heights(pv, k, &ha, &hb);
	return fmin(ha, hb) > pv->p.square_gate;
}

/* The best-ΔE path cell within ±RR rows of yc; SIZE_MAX when none can be
 * judged (B and the ring must hold the rows around it). As offline, a
 * broad impulse's passage is also tested at the 3x3 square's scale,
 * weighted by square_weight where both takes are high: blocking one cell
 * of a wide passage costs little, blocking its neighbourhood does not. */
static size_t best_cell(const rt_preview *pv, size_t yc, double *ret_de)
{
	size_t best = SIZE_MAX, last = pv->rows - 1;
	double bde = -1;

	for (size_t k = 0; k < pv->n_path; k++) {
		size_t y = pv->path[k].y, x = pv->path[k].x;
		double de;

		if (y + RR < yc || y > yc + RR || y == 0 || y >= last ||
		    y < pv->yb || y <= pv->ys)
			continue;
		de = delta_e(pv, x, y);
		if (pv->p.square_weight > 0 && y >= pv->yb + 1 &&
		    y >= pv->ys + 2 && y + 2 <= last && both_high(pv, k))
			de = fmax(de, pv->p.square_weight *
					      (alternative_h(pv, x, y, 1).cost -
					       path_cost(pv)));
		if (de > bde) {
			bde = de;
			best = k;
		}
	}
	*ret_de = bde;
	return best;
}

static double min_area(rt_preview *pv, size_t k)
{
	size_t last = pv->rows - 1;
	double a = INFINITY;

	for (size_t j = k > 0 ? k - 1 : 0; j <= k + 1 && j < pv->n_path; j++) {
		size_t y = pv->path[j].y;

		if ((j != k && !pv->p.area_use_neighbours) || y == 0 ||
		    y >= last || y < pv->yb || y <= pv->ys)
			continue;
		a = fmin(a, area_pct(pv, pv->path[j].x, y));
	}
	return a;
}

#define TEMPO_MAX	4.0	/* and 1 / TEMPO_MAX: the tempo's clip */

/* The first match's tempo from the origin; 0 when there is no match or
 * it lies past the clip: the takes' lead-ins then differ so much that it
 * says nothing of the tempo (the authors' bouncing_ball_plus1_pretty:
 * its first gesture 65 samples into the reference, 16 into the new take;
 * at 4x the next gesture was paired two reference impulses past its own,
 * and the one after it too). */
static double first_tempo(const rt_preview *pv)
{
	double tau;

	if (!pv->st.n_m)
		return 0;
	tau = (double)pv->st.mx[1] / (double)(pv->st.my[1] ? pv->st.my[1] : 1);
	return tau >= 1 / TEMPO_MAX && tau <= TEMPO_MAX ? tau : 0;
}

/* The tempo is known from two matches, or from one within the clip. */
static int tempo_known(const rt_preview *pv)
{
	return pv->st.n_m > 1 || first_tempo(pv) > 0;
}

/* The tempo so far (reference samples per new-take sample): of the last
 * two matches, else first_tempo, else 1; 1/4 to 4. */
static double tempo(const rt_preview *pv)
{
	double tau = 1;

	if (pv->st.n_m > 1 && pv->st.my[1] > pv->st.my[0])
		tau = (double)(pv->st.mx[1] - pv->st.mx[0]) /
		      (double)(pv->st.my[1] - pv->st.my[0]);
	else if (first_tempo(pv) > 0)
		tau = first_tempo(pv);
	return fmin(TEMPO_MAX, fmax(1 / TEMPO_MAX, tau));
}

/* End x of the last row, moved short of reference impulse j + 1 (j
 * SIZE_MAX: none) and into the row's band. */
static size_t end_short_of(const rt_preview *pv, size_t j, size_t x)
{
	size_t s = slot(pv, pv->rows - 1);

	if (j != SIZE_MAX && j + 1 < pv->n_rimp && x >= pv->rimp[j + 1])
		x = pv->rimp[j + 1] - 1;
	x = x < pv->lo[s] ? pv->lo[s] : x;
	return x > pv->hi[s] ? pv->hi[s] : x;
}

/* The end a candidate at yc is judged to when no anchor is likely
 * (choose). Between impulses the alignment is not identifiable and open
 * ends compare paths of different lengths: F's argmin lags, G's
 * normalized one jumps ahead when a new impulse comes (its fixed cost is
 * diluted by a long path). Paths between fixed ends, as offline, are not
 * biased: once a match is known, the candidate is projected at the tempo
 * so far (tempo()), re-anchored on the nearest reference impulse after
 * the last match (within 2 w or half the projected run), and the end is
 * where the same tempo takes that impulse on the last row, short of the
 * next reference impulse. Before the first match, the reference's first
 * impulse at tempo 1 (G's end when it has none). O(reference impulses). */
static size_t judge_end(const rt_preview *pv, size_t yc)
{
	size_t last = pv->rows - 1, br = SIZE_MAX;
	double tau, run, xc, tol, e, bd = INFINITY;

	if (!pv->st.n_m) {
		/* The first gesture is most likely the reference's first. */
		if (!pv->n_rimp)
			return pv->end;
		return end_short_of(pv, 0, pv->rimp[0] + (last - yc));
	}
	tau = tempo(pv);
	run = tau * ((double)yc - (double)pv->st.my[1]);
	xc = (double)pv->st.mx[1] + run;
	tol = fmax(2.0 * (double)pv->w, 0.5 * run);
	for (size_t i = 0; i < pv->n_rimp; i++) {
		double dd = fabs((double)pv->rimp[i] - xc);

		if (pv->rimp[i] > pv->st.mx[1] && dd <= tol && dd < bd) {
			bd = dd;
			br = i;
		}
	}
	if (br != SIZE_MAX)
		xc = pv->rimp[br];
	e = xc + tau * ((double)last - (double)yc);
	return end_short_of(pv, br, e < 0 ? 0 : (size_t)lround(e));
}

static void note_match(rt_preview *pv, size_t x, size_t y)
{
	pv->st.mx[0] = pv->st.mx[1];
	pv->st.my[0] = pv->st.my[1];
	pv->st.mx[1] = x;
	pv->st.my[1] = y;
	pv->st.n_m++;
}

/* Path, B and best cell (best_cell) for one end of the last row. */
static size_t judge_to(rt_preview *pv, size_t yc, size_t e, double *ret_de)
{
	pv->jend = e;
	backtrack(pv);
	fill_B(pv, yc > RR + 1 + pv->ys ? yc - RR - 1 : pv->ys);
	return best_cell(pv, yc, ret_de);
}

#define N_ANCHORS	3	/* reference impulses an end is tried at */

/* What the path to one end makes of candidate row yc. */
struct verdict {
	int	judged;		/* the rows around yc could be judged */
	int	ok;		/* the tests pass: a match */
	size_t	x, y;		/* the match's instant */
	size_t	px;		/* the path's reference index on row yc */
	double	de, area;
};

/* The lower take's height at path cell k (±2 samples), in its noise
 * levels: the new take's from its rows so far (judge reads it once per
 * candidate). */
static double peak_sigmas(const rt_preview *pv, size_t k)
{
	double ha, hb, na = pv->rnoise, nb = pv->nnoise;

	peak_heights(pv, k, &ha, &hb);
	return fmin(na > 0 ? ha / na : INFINITY, nb > 0 ? hb / nb : INFINITY);
}

/* As offline (correspond.c passes), without the rescue tier: the peak
 * gate, then ΔE over the threshold. A rescue online, with no later match
 * to keep it off a wrong anchor, added contradictions (make accuracy,
 * tried on the nearest anchor only: 5.5 % -> 7.7 % of preview matches)
 * for 0.2 % more pairs found. */
static int passes(const rt_preview *pv, size_t k, double de)
{
	const struct rt_params *p = &pv->p;

	if (p->peak_gate_sigmas > 0 &&
	    !(peak_sigmas(pv, k) >= p->peak_gate_sigmas))
		return 0;
	return de > p->delta_e_min;
}

/* The path to end e of the last row, judged at row yc; the match must
 * land after reference index floor_ (SIZE_MAX: anywhere). */
static void verdict_to(rt_preview *pv, size_t yc, size_t e, size_t floor_,
		       struct verdict *v)
{
	double de;
	size_t k = judge_to(pv, yc, e, &de), x;
	const struct rt_cell *c;

	*v = (struct verdict){ .px = e, .de = de, .area = INFINITY };
	for (size_t j = 0; j < pv->n_path; j++)
		if (pv->path[j].y == yc) {
			v->px = pv->path[j].x;
			break;
		}
	if (k == SIZE_MAX)
		return;
	v->judged = 1;
	c = &pv->path[instant(pv, k, yc)];
	x = pv->path[k].x;
	v->x = c->x;
	v->y = c->y;
	if (passes(pv, k, de) && x > 0 && x < pv->n - 1 &&
	    (floor_ == SIZE_MAX || c->x > floor_))
		v->area = min_area(pv, k);
	v->ok = v->area < pv->p.area_max_pct;
}

struct anchor {
	size_t	end;		/* of the last row */
	size_t	at;		/* the reference impulse */
	double	prior;		/* lower is likelier */
	double	change;		/* the tempo it implies over the tempo so
				 * far */
};

/* A match refused on its prior alone: the likeliest such anchor's. */
struct offer {
	struct verdict v;
	double	prior;		/* INFINITY: none */
	double	change;
};

/* The end of the last row a path matching candidate yc to reference
 * impulse j takes: at the tempo so far, short of the next impulse. */
static size_t anchor_end(const rt_preview *pv, size_t j, size_t yc,
			 double tau)
{
	size_t last = pv->rows - 1;

	return end_short_of(pv, j, (size_t)lround(pv->rimp[j] +
						   tau * (double)(last - yc)));
}

/* A reference impulse a gesture is expected at: anchor_rel of H, and over
 * the peak gate. */
static int anchorable(const rt_preview *pv, size_t j)
{
	return pv->rh[j] >= fmax(pv->pp.anchor_rel * pv->rH,
				 pv->p.peak_gate_sigmas * pv->rnoise);
}

/* The next N_ANCHORS anchorable reference impulses after the last match
 * that the last row's band reaches, each with its prior: the tempo
 * change it implies, |ln(implied / so far)| (weighted first_tempo_weight
 * while the tempo is unknown: the takes' lead-ins differ), plus
 * anchor_skip per anchorable impulse it passes over, in shares of H.
 * O(reference impulses). */
static size_t anchors(const rt_preview *pv, size_t yc, struct anchor *an)
{
	size_t last = pv->rows - 1, s = slot(pv, last), n = 0, j = 0;
	double tau = tempo(pv), skip = 0;
	double bx = pv->st.n_m ? (double)pv->st.mx[1] : 0;
	double by = pv->st.n_m ? (double)pv->st.my[1] : 0;
	double wt = tempo_known(pv) ? 1 : pv->pp.first_tempo_weight;

	while (j < pv->n_rimp && pv->st.last_ref != SIZE_MAX &&
	       pv->rimp[j] <= pv->st.last_ref)
		j++;
	for (; j < pv->n_rimp && n < N_ANCHORS && pv->rimp[j] <= pv->hi[s];
	     j++) {
		double imp = (pv->rimp[j] - bx) / fmax(1, (double)yc - by);

		if (!anchorable(pv, j))
			continue;
		an[n++] = (struct anchor){
			.end = anchor_end(pv, j, yc, tau),
			.at = pv->rimp[j],
			.prior = wt * fabs(log(fmax(imp, 1e-3) / tau)) + skip,
			.change = fmax(imp, 1e-3) / tau,
		};
		skip += pv->pp.anchor_skip *
			fmin(1, pv->rh[j] / fmax(pv->rH, 1e-9));
	}
	return n;
}

/* The match for candidate yc: of the anchors whose path makes a match
 * landing on them (within instant_radius_s) with a prior under
 * anchor_max_prior, the likeliest; else the projection of judge_end
 * (which may land anywhere), whose verdict the unmatched test then
 * reads (*first; else the nearest anchor's). *off: of the anchors whose
 * match lands but whose prior is over the bound, the likeliest, up to a
 * prior of ln 4 (past 4x a pace change is no retiming: an extra). */
static int choose(rt_preview *pv, size_t yc, struct verdict *best,
		  struct verdict *first, struct offer *off)
{
	struct anchor an[N_ANCHORS];
	size_t n = anchors(pv, yc, an);
	double bp = INFINITY;

	off->prior = INFINITY;
	for (size_t i = 0; i < n; i++) {
		struct verdict v;
		int lands, likely = an[i].prior <= pv->pp.anchor_max_prior;

		verdict_to(pv, yc, an[i].end, pv->st.last_ref, &v);
		if (i == 0)
			*first = v;
		lands = v.ok && dist(v.x, an[i].at) <= pv->ri;
		if (lands && likely && an[i].prior < bp) {
			bp = an[i].prior;
			*best = v;
		} else if (lands && !likely && an[i].prior < off->prior &&
			   an[i].prior <= log(TEMPO_MAX)) {
			*off = (struct offer){ .v = v, .prior = an[i].prior,
					       .change = an[i].change };
		}
	}
	if (isfinite(bp))
		return 1;
	verdict_to(pv, yc, judge_end(pv, yc), pv->st.last_ref, best);
	*first = *best;
	return best->ok;
}

/* A match or ambiguous event for verdict v. */
static struct rt_preview_event matched(const rt_preview *pv,
				       enum rt_preview_kind kind,
				       const struct verdict *v)
{
	struct rt_preview_event ev = event(pv, kind, v->x, v->y);

	ev.delta_e = v->de;
	ev.area_pct = v->area;
	ev.confidence = 1 - exp(-(v->de - pv->p.delta_e_min) /
				fmax(pv->p.delta_e_min, 1e-9));
	return ev;
}

/* Judges candidate row yc on the rows held: 1 and *ev when it settles
 * into an event, else 0. A strong gesture with no match where the
 * reference is quiet is unmatched; ambiguous instead when an anchor's
 * match failed on its prior alone (an extra gesture, or the pace changed
 * that much). In the real pairs each of the 5 such gestures is a final
 * pair at a 2-2.7x pace change, which the generator's extras mimic
 * (make accuracy): "no counterpart" was wrong there. Neither changes the
 * state. */
static int judge_one(rt_preview *pv, size_t yc, struct rt_preview_event *ev)
{
	struct verdict best = { 0 }, first = { 0 };
	struct offer off;
	size_t last = pv->rows - 1;
	double h = fabs(z_at(pv, yc)), hr;
	int ok;

	if (yc == 0 || yc >= last || !is_candidate(pv, yc))
		return 0;
	pv->nnoise = new_noise(pv);
	ok = choose(pv, yc, &best, &first, &off);
	if (!first.judged)
		return 0;
	if (ok) {
		*ev = matched(pv, RT_PREVIEW_MATCH, &best);
		pv->st.last_ref = best.x;
		note_match(pv, best.x, best.y);
		return 1;
	}
	hr = ref_height(pv, first.px);
	if (!(h >= pv->pp.unmatched_z && hr < pv->pp.unmatched_rel * h))
		return 0;
	if (isfinite(off.prior)) {
		*ev = matched(pv, RT_PREVIEW_AMBIGUOUS, &off.v);
		ev->tempo_change = off.change;
		return 1;
	}
	*ev = event(pv, RT_PREVIEW_UNMATCHED, first.px, yc);
	ev->delta_e = first.de;
	ev->confidence = 1 - hr / h;
	return 1;
}

/* A decision sent after its candidate settled: now. */
static void late(const rt_preview *pv, struct rt_preview_event *ev)
{
	ev->emitted_at = pv->rows - 1;
	ev->emitted_t_s = pv->t_first + (double)(pv->rows - 1) / pv->rate;
}

/* The held match, sent now. */
static void release(rt_preview *pv, struct rt_preview_event *ev)
{
	*ev = pv->held_ev;
	late(pv, ev);
	pv->held = 0;
}

/* Judges candidate row yc (judge_one): 0-2 events into ev. A weak match
 * (ΔE under hold_rel delta_e_min) is held until the next candidate: when
 * that one, judged as if the held match had not been made, is a stronger
 * match to the same reference impulse, it replaces it (the weak one was
 * noise or the gesture's lead-in; at SNR 4 a weak first match derailed
 * the rest of the take); else the held match is sent, then the candidate
 * judged after it. make accuracy: 10 more pairs found, 9 fewer
 * contradictions (seeds 51-100: 6, 3). */
static int judge_held(rt_preview *pv, size_t yc, struct rt_preview_event *ev)
{
	struct state now = pv->st;
	int n;

	if (!pv->held) {
		n = judge_one(pv, yc, ev);
		if (n == 1 && ev->kind == RT_PREVIEW_MATCH &&
		    ev->delta_e < pv->pp.hold_rel * pv->p.delta_e_min) {
			pv->before = now;
			pv->held_ev = *ev;
			pv->held = 1;
			return 0;
		}
		return n;
	}
	pv->st = pv->before;
	n = judge_one(pv, yc, ev);
	if (n == 1 && ev->kind == RT_PREVIEW_MATCH &&
	    dist(ev->ref_index, pv->held_ev.ref_index) <= pv->ri &&
	    ev->delta_e > pv->held_ev.delta_e) {
		pv->held = 0;
		return 1;
	}
	pv->st = now;
	release(pv, ev);
	return 1 + judge_one(pv, yc, ev + 1);
}

/* An ambiguous event's gesture, read as matched (the pace changed). */
static void note_ambiguous(rt_preview *pv, const struct rt_preview_event *ev)
{
	struct state now = pv->st;

	pv->amb_ev = *ev;
	note_match(pv, ev->ref_index, ev->new_index);
	pv->st.last_ref = ev->ref_index;
	pv->amb_st = pv->st;
	pv->st = now;
	pv->amb = 1;
}

/* The ambiguous gesture, matched after all: sent now, into ev. */
static void resolved(const rt_preview *pv, struct rt_preview_event *ev)
{
	*ev = pv->amb_ev;
	ev->kind = RT_PREVIEW_MATCH;
	ev->tempo_change = NAN;
	ev->resolved = 1;
	late(pv, ev);
}

/* Whether the pace-change reading of the ambiguous gesture explains
 * candidate yc better than the extra reading, which made ev[0 .. n) of
 * it: read as a pace change it matches (alt) past the offered reference
 * impulse, while read as an extra it either matches the same impulse
 * too, passing over the offered one (that reading then needs a skipped
 * reference gesture as well as an extra one), or has no match (two
 * gestures unexplained; both matches then clear resolve_conf, as a
 * coincidence of weak ones proves little). A weak alt match (under
 * hold_rel delta_e_min) never does: the extra reading holds such a one
 * (make accuracy has no such case). */
static int pace_explains(const rt_preview *pv, const struct rt_preview_event *ev,
			 int n, const struct rt_preview_event *alt)
{
	size_t x = pv->amb_ev.ref_index;

	if (alt->kind != RT_PREVIEW_MATCH || alt->ref_index <= x + pv->ri)
		return 0;
	if (alt->delta_e < pv->pp.hold_rel * pv->p.delta_e_min)
		return 0;	/* weak: the extra reading would hold it */
	if (n == 1 && ev[0].kind == RT_PREVIEW_MATCH)
		return dist(ev[0].ref_index, alt->ref_index) <= pv->ri;
	return (n == 0 || ev[0].kind == RT_PREVIEW_UNMATCHED) &&
	       fmin(alt->confidence, pv->amb_ev.confidence) >=
		       pv->pp.resolve_conf;
}

/* Candidate yc judged under another reading (state *st): judge_one's
 * count and *ev, the state after it in *st_after. */
static int reading(rt_preview *pv, size_t yc, const struct state *st,
		   struct rt_preview_event *ev, struct state *st_after)
{
	struct state now = pv->st;
	int n;

	pv->st = *st;
	n = judge_one(pv, yc, ev);
	*st_after = pv->st;
	pv->st = now;
	return n;
}

static int is_match(int n, const struct rt_preview_event *ev)
{
	return n == 1 && ev->kind == RT_PREVIEW_MATCH;
}

/* The candidate after an ambiguous gesture: judged under both readings
 * (judge_held for the extra one, the state the preview holds). When the
 * pace change explains it better (pace_explains), the ambiguous gesture
 * is matched after all (resolved, sent before the candidate's event,
 * which is then the pace-change reading's) and the preview goes on from
 * there (make accuracy: real pairs 12 -> 15 of 21 found, contradictions
 * 2 -> 2; seeds 1-50 8 more found, contradictions 216 -> 216; held-out
 * seeds 51-100 1 more found, contradictions 203 -> 207; without
 * resolve_conf on the failing case 4 and 5 more found, 5 and 6 more
 * contradictions). When both readings match it, the extra reading to the
 * offered reference impulse and the pace change to a later one (a tie),
 * its match waits (judge_tie; real pairs 15 -> 18 found, contradictions
 * 2 -> 0; seeds 1-50 3 fewer found, 4 more contradictions, 51-100 1 more
 * found, 1 more contradiction). Either way the ambiguity ends with that
 * candidate; a weak match held ends it too. */
static int judge_amb(rt_preview *pv, size_t yc, struct rt_preview_event *ev)
{
	struct state alt_st;
	struct rt_preview_event alt;
	int na = is_match(reading(pv, yc, &pv->amb_st, &alt, &alt_st), &alt);
	int n = judge_held(pv, yc, ev);

	if (n == 0 && !pv->held && !na)
		return 0;	/* nothing settled: still ambiguous */
	pv->amb = 0;
	if (!na || pv->held)
		return n;
	if (pace_explains(pv, ev, n, &alt)) {
		resolved(pv, ev);
		ev[1] = alt;
		pv->st = alt_st;
		return 2;
	}
	if (n == 1 && ev[0].kind == RT_PREVIEW_MATCH &&
	    dist(ev[0].ref_index, pv->amb_ev.ref_index) <= pv->ri &&
	    alt.ref_index > pv->amb_ev.ref_index + pv->ri) {
		pv->tie = (struct tie){ .on = 1, .ev = { ev[0], alt },
					.pace = alt_st };
		return 0;
	}
	return n;
}

/* The tie decided for reading r: into ev, its match of the tied
 * candidate and the second candidate's event as that reading made them,
 * after the ambiguous gesture resolved for the pace change (whose state
 * the preview then holds). */
static int tie_to(rt_preview *pv, int r, struct rt_preview_event *ev)
{
	struct tie *t = &pv->tie;
	int k = 0;

	if (r == READ_PACE) {
		resolved(pv, &ev[k++]);
		pv->st = t->pace;
	}
	ev[k] = t->ev[r];
	late(pv, &ev[k++]);
	if (t->second && t->n_next[r]) {
		ev[k] = t->next[r];
		late(pv, &ev[k++]);
	}
	t->on = 0;
	return k;
}

/* A candidate while a tie waits (judge_amb), under both readings. When
 * the extra reading matches it, that reading stands (the take goes on as
 * it expects). When neither matches it, it waits too, once: the extra
 * reading then leaves the ambiguous gesture and it unexplained, the pace
 * change it alone (bouncing_ball_plus1_pretty's extra tap at its end);
 * and when only the pace change matches the candidate after it, the
 * pace change wins. Else the extra reading stands. (Taking the pace
 * change as soon as only it matched the candidate after the tie added
 * 11 contradictions on either seed set of make accuracy.) At the take's
 * end a tie goes to the pace change (rt_preview_finish): read as an
 * extra, the reference impulse the pace change matched would be left
 * unplayed too. 0-4 events into ev. */
static int judge_tie(rt_preview *pv, size_t yc, struct rt_preview_event *ev)
{
	struct tie *t = &pv->tie;
	struct state pace_st;
	struct rt_preview_event pace, own;
	int np = reading(pv, yc, &t->pace, &pace, &pace_st);
	int n = judge_held(pv, yc, &own), k;
	int em = pv->held || is_match(n, &own), pm = is_match(np, &pace);

	if (n == 0 && !pv->held && !np)
		return 0;	/* nothing settled: the tie waits on */
	if (!em && !pm && !t->second) {
		t->second = 1;
		t->next[READ_EXTRA] = own;
		t->n_next[READ_EXTRA] = n;
		t->next[READ_PACE] = pace;
		t->n_next[READ_PACE] = np;
		t->pace = pace_st;
		return 0;
	}
	if (t->second && pm && !em) {
		k = tie_to(pv, READ_PACE, ev);
		ev[k] = pace;
		pv->st = pace_st;
		return k + 1;
	}
	k = tie_to(pv, READ_EXTRA, ev);
	if (n)
		ev[k++] = own;
	return k;
}

/* Judges candidate row yc: its events and those that waited for it into
 * ev (judge_held, judge_amb after an ambiguous gesture, judge_tie while
 * a tie waits). Only this candidate's own ambiguity is taken up. */
static int judge(rt_preview *pv, size_t yc, struct rt_preview_event *ev)
{
	int n;

	if (yc == 0 || yc >= pv->rows - 1 || !is_candidate(pv, yc))
		return 0;
	pv->cand[slot(pv, yc)] = 1;
	if (pv->tie.on)
		n = judge_tie(pv, yc, ev);
	else if (pv->amb && !pv->held)
		n = judge_amb(pv, yc, ev);
	else
		n = judge_held(pv, yc, ev);
	if (n > 0 && ev[n - 1].kind == RT_PREVIEW_AMBIGUOUS &&
	    dist(ev[n - 1].new_index, yc) <= pv->ri)
		note_ambiguous(pv, &ev[n - 1]);
	return n;
}

/* ---- feeding ---- */

static int check_sample(const rt_preview *pv, double t, double v)
{
	double sd = running_std(pv);

	if (!isfinite(t) || !isfinite(v))
		return RT_ENONFINITE;
	if (pv->rows && !(t > pv->t_last))
		return RT_EORDER;
	if (pv->rows && t - pv->t_last > pv->pp.max_gap_s)
		return -ERANGE;
	if (fabs(v) > ABS_MAX ||
	    (sd > 0 && fabs(v - pv->mean) > pv->pp.max_sigmas * sd))
		return -ERANGE;
	return 0;
}

static size_t row_and_judge(rt_preview *pv, double v,
			    struct rt_preview_event *ev)
{
	add_row(pv, v);
	if (pv->rows - 1 < pv->w)
		return 0;
	pv->next_judge = pv->rows - pv->w;
	return (size_t)judge(pv, pv->rows - 1 - pv->w, ev);
}

int rt_preview_push(rt_preview *pv, double t_s, const double *v,
		    size_t n_v, struct rt_preview_event *ev, size_t cap)
{
	double val, tol = 1e-6 / pv->rate;
	size_t n_ev = 0;
	int r;

	if (pv->finished || cap < pv->max_ev || n_v <= pv->pp.column)
		return -EINVAL;
	val = v[pv->pp.column];
	r = check_sample(pv, t_s, val);
	if (r < 0)
		return r;
	if (pv->rows == 0) {
		pv->t_first = t_s;
		n_ev += row_and_judge(pv, val, ev + n_ev);
	} else {
		double g;

		while ((g = pv->t_first + (double)pv->rows / pv->rate) <=
		       t_s + tol) {
			double f = (g - pv->t_last) / (t_s - pv->t_last);

			n_ev += row_and_judge(pv, pv->v_last + f * (val - pv->v_last),
					      ev + n_ev);
		}
	}
	pv->t_last = t_s;
	pv->v_last = val;
	return (int)n_ev;
}

int rt_preview_finish(rt_preview *pv, struct rt_preview_event *ev,
		      size_t cap)
{
	size_t n_ev = 0;

	if (pv->finished || cap < pv->max_ev)
		return -EINVAL;
	pv->finished = 1;
	for (size_t yc = pv->next_judge; yc + 1 < pv->rows; yc++)
		n_ev += (size_t)judge(pv, yc, ev + n_ev);
	if (pv->tie.on)
		n_ev += (size_t)tie_to(pv, READ_PACE, ev + n_ev);
	if (pv->held)
		release(pv, ev + n_ev++);
	pv->next_judge = pv->rows;
	return (int)n_ev;
}

int rt_preview_position(const rt_preview *pv, size_t *ret_ref_index,
			double *ret_ahead_s)
{
	if (!pv->rows)
		return -EAGAIN;
	*ret_ref_index = pv->end;
	*ret_ahead_s = ((double)pv->end - (double)(pv->rows - 1)) / pv->rate;
	return 0;
}

int rt_preview_delta_e(rt_preview *pv, size_t x, size_t y, size_t h,
		       double *ret)
{
	size_t last;
	double d;

	if (pv->rows < 2 || h > 1)
		return -EINVAL;
	last = pv->rows - 1;
	pv->jend = pv->end;
	backtrack(pv);
	if (y < h + 1 || y + h >= last || y < pv->ys + h + 1 ||
	    y + pv->nbr < last + h + 2 || !on_path(pv, x, y))
		return -EINVAL;
	fill_B(pv, y - h - 1 > pv->ys ? y - h - 1 : pv->ys);
	d = alternative_h(pv, x, y, h).cost - path_cost(pv);
	*ret = d > 0 ? d : 0;
	return 0;
}
