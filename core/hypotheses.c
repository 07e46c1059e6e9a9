/* hypotheses.c: impulse candidates per take and the choice of which of
 * them one take lacks (see hypotheses.h for the cost and data layout).
 *
 * The DTW's own cost cannot make that choice: with impulses of similar
 * heights, shifting the whole alignment by one impulse costs almost
 * nothing more, and with amplitudes varying ±30 % between takes the L1
 * cost prefers skipping a weak middle impulse over the true extra at an
 * end. Tempo continuity between consecutive pairs does tell them apart.
 * Costs: O(n log n) per take for candidates; the alignment is a dynamic
 * programme over (pair, previous pair) states, O(na * nb * STEP^4). */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "core/hypotheses.h"
#include "core/signal.h"

void rt_hyp_clear(struct rt_hyp *h)
{
	for (int k = 0; k < 2; k++)
		free(h->cand[k]);
	free(h->pair);
	free(h->extra);
	memset(h, 0, sizeof(*h));
}

/* ---- candidates ---- */

static int cmp_desc_h(const void *pa, const void *pb)
{
	const struct rt_imp *a = pa, *b = pb;

	return (a->h < b->h) - (a->h > b->h);
}

static int cmp_at(const void *pa, const void *pb)
{
	const struct rt_imp *a = pa, *b = pb;

	return (a->at > b->at) - (a->at < b->at);
}

/* Local maxima of |z|, strongest first, one per window w. */
static size_t local_maxima(const double *z, size_t n, size_t w,
			   struct rt_imp *m)
{
	size_t k = 0, kept = 0;

	for (size_t i = 0; i < n; i++) {
		double h = fabs(z[i]);

		if ((i > 0 && fabs(z[i - 1]) > h) ||
		    (i + 1 < n && fabs(z[i + 1]) >= h) || !(h > 0))
			continue;
		m[k++] = (struct rt_imp){ .at = i, .h = h,
					  .sign = z[i] < 0 ? -1 : 1 };
	}
	qsort(m, k, sizeof(*m), cmp_desc_h);
	for (size_t i = 0; i < k; i++) {
		int near = 0;

		for (size_t j = 0; j < kept && !near; j++)
			near = (m[j].at > m[i].at ? m[j].at - m[i].at
						  : m[i].at - m[j].at) <= w;
		if (!near)
			m[kept++] = m[i];
	}
	return kept;
}

/* H: the median of the maxima above half the largest (sorted strongest
 * first), the height an impulse of this take typically has. */
static double take_height(const struct rt_imp *m, size_t n)
{
	size_t k = 0;

	while (k < n && m[k].h >= 0.5 * m[0].h)
		k++;
	return k ? m[k / 2].h : 0;
}

int rt_hyp_candidates(const double *z, size_t n, size_t w,
		      const struct rt_params *p, struct rt_imp **ret,
		      size_t *ret_n, double *ret_h, double *ret_noise)
{
	RT_CLEANUP(rt_freep) double *tmp = malloc((n + 1) * sizeof(*tmp));
	struct rt_imp *m = malloc((n + 1) * sizeof(*m));
	size_t k, kept = 0;
	double h, floor;

	if (!tmp || !m) {
		free(m);
		return -ENOMEM;
	}
	k = local_maxima(z, n, w, m);
	h = take_height(m, k);
	/* SNR-adaptive: never below hyp_noise_sigmas noise levels, so at
	 * low SNR the noise's own maxima stay out. */
	*ret_noise = rt_signal_noise_level(z, n, tmp);
	floor = fmax(p->hyp_cand_rel * h, p->hyp_noise_sigmas * *ret_noise);
	for (size_t i = 0; i < k; i++)
		if (m[i].h >= floor)
			m[kept++] = m[i];
	qsort(m, kept, sizeof(*m), cmp_at);
	*ret = m;
	*ret_n = kept;
	*ret_h = h;
	return 0;
}

/* ---- alignment ---- */

#define S	RT_HYP_STEP
#define NS	(1 + S * S)	/* state 0: first pair; 1 + (di-1)*S + (dj-1) */

struct align {
	const struct rt_imp	*c[2];
	size_t			n[2];
	double			hh[2];
	const struct rt_params	*p;
	double			*skip[2];	/* per candidate */
	double			*pre[2];	/* prefix sums of skip */
	double			*pmax[2];	/* max height ratio r over [0, i) */
	double			*smax[2];	/* ... over [i, n) */
	size_t			w;		/* band width in new candidates */
	size_t			*jlo;		/* per ref candidate: first one */
	double			*cost;		/* n0 * w * NS */
	int32_t			*back;		/* previous state, -1: first */
	long			forbid[2];	/* candidate never left out */
};

static double ratio(const struct align *al, int t, size_t i)
{
	return fmin(1.0, al->c[t][i].h / al->hh[t]);
}

static double skip_cost(const struct align *al, int t, size_t i)
{
	double r = ratio(al, t, i);

	if ((long)i == al->forbid[t])
		return INFINITY;
	return al->p->hyp_skip * r;
}

/* Sum of skips of candidates [i0, i1) of take t; +inf when it holds the
 * forbidden one (kept out of the prefix sums: inf - inf is no cost). */
static double skips(const struct align *al, int t, size_t i0, size_t i1)
{
	long f = al->forbid[t];

	if (f >= 0 && (size_t)f >= i0 && (size_t)f < i1)
		return INFINITY;
	return i1 > i0 ? al->pre[t][i1] - al->pre[t][i0] : 0;
}

/* Impulses left out of both takes at one end, or between the same two
 * pairs, face each other: they are more likely one gesture placed at a
 * different tempo than a gesture added in one take and another dropped
 * in the other. The smaller of the two largest left out costs once more. */
static double facing(const struct align *al, double ra, double rb)
{
	return al->p->hyp_skip * fmin(ra, rb);
}

/* Largest height ratio of candidates [i0, i1) of take t that may be
 * left out. */
static double range_max(const struct align *al, int t, size_t i0, size_t i1)
{
	double m = 0;

	for (size_t i = i0; i < i1; i++)
		if ((long)i != al->forbid[t])
			m = fmax(m, ratio(al, t, i));
	return m;
}

static double match_cost(const struct align *al, size_t i, size_t j)
{
	const struct rt_imp *a = &al->c[0][i], *b = &al->c[1][j];
	double d = fabs(log(a->h / al->hh[0]) - log(b->h / al->hh[1]));

	return al->p->hyp_amp_w * fmin(d, log(al->p->hyp_amp_clip)) +
	       (a->sign != b->sign ? al->p->hyp_sign : 0);
}

static double log_tempo(const struct align *al, size_t i0, size_t j0,
			size_t i1, size_t j1)
{
	return log(((double)al->c[1][j1].at - (double)al->c[1][j0].at) /
		   ((double)al->c[0][i1].at - (double)al->c[0][i0].at));
}

static int in_band(const struct align *al, size_t i, size_t j)
{
	return j >= al->jlo[i] && j < al->jlo[i] + al->w && j < al->n[1];
}

static size_t sidx(const struct align *al, size_t i, size_t j, size_t s)
{
	return (i * al->w + (j - al->jlo[i])) * NS + s;
}

/* Best cost into pair (i, j) from the pair (i - di, j - dj). */
static void relax(struct align *al, size_t i, size_t j, size_t di,
		  size_t dj, double here)
{
	size_t pi = i - di, pj = j - dj, s = 1 + (di - 1) * S + (dj - 1);
	double q = log_tempo(al, pi, pj, i, j), best = INFINITY;
	int32_t arg = -1;
	double mid = skips(al, 0, pi + 1, i) + skips(al, 1, pj + 1, j) +
		     facing(al, range_max(al, 0, pi + 1, i),
			    range_max(al, 1, pj + 1, j));

	al->cost[sidx(al, i, j, s)] = INFINITY;
	al->back[sidx(al, i, j, s)] = -1;
	if (!in_band(al, pi, pj))
		return;
	for (size_t ps = 0; ps < NS; ps++) {
		double c = al->cost[sidx(al, pi, pj, ps)], r = 0;

		if (!isfinite(c))
			continue;
		if (ps > 0) {
			size_t ddi = 1 + (ps - 1) / S, ddj = 1 + (ps - 1) % S;
			double q0 = log_tempo(al, pi - ddi, pj - ddj, pi, pj);

			/* Clipped: a supervisor may well change the tempo
			 * 2x between two gestures; past that, a jump is a
			 * jump, and must not outweigh leaving a pair out. */
			r = fmin(fabs(q - q0), log(al->p->hyp_tempo_clip));
			r = al->p->hyp_tempo_w * r * r;
		}
		if (c + r < best) {
			best = c + r;
			arg = (int32_t)sidx(al, pi, pj, ps);
		}
	}
	al->cost[sidx(al, i, j, s)] = best + mid + here;
	al->back[sidx(al, i, j, s)] = arg;
}

static void fill(struct align *al)
{
	double ef = al->p->hyp_end_factor;

	for (size_t i = 0; i < al->n[0]; i++) {
		for (size_t j = al->jlo[i]; in_band(al, i, j); j++) {
			double here = match_cost(al, i, j);

			for (size_t s = 0; s < NS; s++) {
				al->cost[sidx(al, i, j, s)] = INFINITY;
				al->back[sidx(al, i, j, s)] = -1;
			}
			al->cost[sidx(al, i, j, 0)] =
				here + ef * (skips(al, 0, 0, i) +
					     skips(al, 1, 0, j)) +
				facing(al, al->pmax[0][i], al->pmax[1][j]);
			for (size_t di = 1; di <= S && di <= i; di++)
				for (size_t dj = 1; dj <= S && dj <= j; dj++)
					relax(al, i, j, di, dj, here);
		}
	}
}

/* The best final state and its cost, tails included; -1 when leaving
 * every candidate out is best (or the only way). */
static long finish(const struct align *al, double *ret_cost)
{
	double ef = al->p->hyp_end_factor;
	double best = ef * (skips(al, 0, 0, al->n[0]) +
			    skips(al, 1, 0, al->n[1]));
	long arg = -1;

	for (size_t i = 0; i < al->n[0]; i++)
		for (size_t j = al->jlo[i]; in_band(al, i, j); j++)
			for (size_t s = 0; s < NS; s++) {
				double c = al->cost[sidx(al, i, j, s)] +
					   ef * (skips(al, 0, i + 1, al->n[0]) +
						 skips(al, 1, j + 1, al->n[1])) +
					   facing(al, al->smax[0][i + 1],
						  al->smax[1][j + 1]);

				if (c < best) {
					best = c;
					arg = (long)sidx(al, i, j, s);
				}
			}
	*ret_cost = best;
	return arg;
}

/* First new candidate at or after sample y. */
static size_t lower_bound(const struct rt_imp *c, size_t n, size_t y)
{
	size_t lo = 0, hi = n;

	while (lo < hi) {
		size_t mid = (lo + hi) / 2;

		if (c[mid].at < y)
			lo = mid + 1;
		else
			hi = mid;
	}
	return lo;
}

/* The band: with more than 2 RT_HYP_BAND + 1 new candidates, each
 * reference candidate may pair only the RT_HYP_BAND new ones either side
 * of where the first pass's path takes it (a long take's alignment stays
 * O(n)); else every pair. */
static void make_band(struct align *al, const struct rt_cell *path,
		      size_t n_path)
{
	size_t k = 0;

	al->w = al->n[1];
	if (!path || al->n[1] <= 2 * RT_HYP_BAND + 1) {
		for (size_t i = 0; i < al->n[0]; i++)
			al->jlo[i] = 0;
		return;
	}
	al->w = 2 * RT_HYP_BAND + 1;
	for (size_t i = 0; i < al->n[0]; i++) {
		size_t c;

		while (k + 1 < n_path && path[k].x < al->c[0][i].at)
			k++;
		c = lower_bound(al->c[1], al->n[1], path[k].y);
		al->jlo[i] = c > RT_HYP_BAND ? c - RT_HYP_BAND : 0;
		if (al->jlo[i] + al->w > al->n[1])
			al->jlo[i] = al->n[1] - al->w;
	}
}

static int align_init(struct align *al, const struct rt_hyp *h,
		      const struct rt_params *p, const struct rt_cell *path,
		      size_t n_path)
{
	size_t cells;

	memset(al, 0, sizeof(*al));
	al->p = p;
	al->forbid[0] = al->forbid[1] = -1;
	al->c[0] = h->cand[0];
	al->c[1] = h->cand[1];
	al->n[0] = h->n_cand[0];
	al->n[1] = h->n_cand[1];
	al->jlo = malloc((al->n[0] + 1) * sizeof(*al->jlo));
	if (!al->jlo)
		return -ENOMEM;
	make_band(al, path, n_path);
	cells = al->n[0] * al->w;
	if (cells > RT_HYP_MAX_CELLS)
		return -E2BIG;
	for (int t = 0; t < 2; t++) {
		al->c[t] = h->cand[t];
		al->n[t] = h->n_cand[t];
		al->hh[t] = h->height[t];
		al->skip[t] = malloc((al->n[t] + 1) * sizeof(double));
		al->pre[t] = malloc((al->n[t] + 1) * sizeof(double));
		al->pmax[t] = malloc((al->n[t] + 1) * sizeof(double));
		al->smax[t] = malloc((al->n[t] + 1) * sizeof(double));
		if (!al->skip[t] || !al->pre[t] || !al->pmax[t] || !al->smax[t])
			return -ENOMEM;
	}
	al->cost = malloc((cells * NS + 1) * sizeof(double));
	al->back = malloc((cells * NS + 1) * sizeof(int32_t));
	return al->cost && al->back ? 0 : -ENOMEM;
}

static void align_clear(struct align *al)
{
	for (int t = 0; t < 2; t++) {
		free(al->skip[t]);
		free(al->pre[t]);
		free(al->pmax[t]);
		free(al->smax[t]);
	}
	free(al->cost);
	free(al->back);
	free(al->jlo);
}

static double run(struct align *al, long *ret_end)
{
	double c;

	for (int t = 0; t < 2; t++) {
		al->pre[t][0] = 0;
		for (size_t i = 0; i < al->n[t]; i++) {
			al->skip[t][i] = skip_cost(al, t, i);
			al->pre[t][i + 1] = al->pre[t][i] +
					    (isfinite(al->skip[t][i]) ? al->skip[t][i] : 0);
		}
		/* A forbidden candidate cannot be left out: it faces nothing. */
		al->pmax[t][0] = 0;
		for (size_t i = 0; i < al->n[t]; i++)
			al->pmax[t][i + 1] = fmax(al->pmax[t][i],
						  isfinite(al->skip[t][i]) ? ratio(al, t, i) : 0);
		al->smax[t][al->n[t]] = 0;
		for (size_t i = al->n[t]; i-- > 0;)
			al->smax[t][i] = fmax(al->smax[t][i + 1],
					      isfinite(al->skip[t][i]) ? ratio(al, t, i) : 0);
	}
	fill(al);
	*ret_end = finish(al, &c);
	return c;
}

static int collect_pairs(const struct align *al, long end, struct rt_hyp *h)
{
	size_t n = 0;

	h->pair = malloc((al->n[0] + 1) * sizeof(*h->pair));
	if (!h->pair)
		return -ENOMEM;
	for (long s = end; s >= 0; s = al->back[s]) {
		size_t cell = (size_t)s / NS;

		h->pair[n][0] = cell / al->w;
		h->pair[n][1] = al->jlo[cell / al->w] + cell % al->w;
		n++;
	}
	for (size_t k = 0; k < n / 2; k++) {
		size_t t0 = h->pair[k][0], t1 = h->pair[k][1];

		h->pair[k][0] = h->pair[n - 1 - k][0];
		h->pair[k][1] = h->pair[n - 1 - k][1];
		h->pair[n - 1 - k][0] = t0;
		h->pair[n - 1 - k][1] = t1;
	}
	h->n_pair = n;
	return 0;
}

static int is_paired(const struct rt_hyp *h, int t, size_t i)
{
	for (size_t k = 0; k < h->n_pair; k++)
		if (h->pair[k][t] == i)
			return 1;
	return 0;
}

/* Where candidate i of take t would sit in the other take: interpolated
 * between the pairs around it (the nearest pair's offset at an end).
 * -1 when there is no pair. */
static long predicted(const struct rt_hyp *h, int t, size_t i)
{
	double x = (double)h->cand[t][i].at;
	size_t k = 0;

	if (h->n_pair == 0)
		return -1;
	while (k < h->n_pair && (double)h->cand[t][h->pair[k][t]].at < x)
		k++;
	if (k == 0 || k == h->n_pair) {
		size_t e = k ? k - 1 : 0;

		return lround(x - (double)h->cand[t][h->pair[e][t]].at +
			      (double)h->cand[!t][h->pair[e][!t]].at);
	}
	{
		double x0 = (double)h->cand[t][h->pair[k - 1][t]].at;
		double x1 = (double)h->cand[t][h->pair[k][t]].at;
		double y0 = (double)h->cand[!t][h->pair[k - 1][!t]].at;
		double y1 = (double)h->cand[!t][h->pair[k][!t]].at;

		return lround(y0 + (x - x0) / (x1 - x0) * (y1 - y0));
	}
}

/* Whether the other take shows an impulse where a left-out candidate
 * would pair: a maximum of |z| within w/2 of the predicted place of at
 * least hyp_partner_sigmas noise levels and hyp_partner_rel of the height
 * the candidate has relative to its take. Then the candidate list missed
 * a weak partner (low SNR, a gesture done softly), and the impulse is
 * not one the take lacks. */
static int has_partner(const struct rt_hyp *h, int t, size_t i,
		       const double *z, size_t n, size_t w,
		       const struct rt_params *p)
{
	long q = predicted(h, t, i);
	double m = 0, need;

	if (q < 0 || (size_t)q >= n)
		return 0;
	for (size_t j = (size_t)q > w / 2 ? (size_t)q - w / 2 : 0;
	     j <= (size_t)q + w / 2 && j < n; j++)
		m = fmax(m, fabs(z[j]));
	need = fmax(p->hyp_partner_sigmas * h->noise[!t],
		    p->hyp_partner_rel * h->height[!t] *
		    fmin(1, h->cand[t][i].h / h->height[t]));
	return m >= need;
}

/* Left-out candidates high enough to be impulses, in time order. */
static int collect_extras(const struct rt_hyp *h, const struct rt_params *p,
			  const double *const z[2], const size_t nz[2],
			  size_t w, struct rt_hyp *out)
{
	size_t n = 0, cap = h->n_cand[0] + h->n_cand[1] + 1;

	out->extra = malloc(cap * sizeof(*out->extra));
	if (!out->extra)
		return -ENOMEM;
	for (int t = 0; t < 2; t++)
		for (size_t i = 0; i < h->n_cand[t]; i++)
			if (!is_paired(h, t, i) &&
			    h->cand[t][i].h >= fmax(p->hyp_report_rel * h->height[t],
						    p->hyp_report_sigmas * h->noise[t]) &&
			    !(p->hyp_partner_rel > 0 &&
			      has_partner(h, t, i, z[!t], nz[!t], w, p)))
				out->extra[n++] = (struct rt_hyp_extra){
					.take = t ? RT_TAKE_NEW : RT_TAKE_REF,
					.cand = i, .at = h->cand[t][i].at,
					.margin = INFINITY };
	out->n_extra = n;
	return 0;
}

/* Margin of each extra: the best alignment that pairs it instead. */
static void margins(struct align *al, struct rt_hyp *h)
{
	for (size_t k = 0; k < h->n_extra; k++) {
		struct rt_hyp_extra *x = &h->extra[k];
		int t = x->take == RT_TAKE_NEW;
		long end;
		double c;

		al->forbid[t] = (long)x->cand;
		c = run(al, &end);
		al->forbid[t] = -1;
		x->margin = isfinite(c) ? fmax(0, c - h->cost) : INFINITY;
		h->n_close += x->margin < 0.1 * h->cost;
	}
}

int rt_hyp_choose(const double *a, size_t na, const double *b, size_t nb,
		  double rate_hz, const struct rt_cell *path, size_t n_path,
		  const struct rt_params *p, struct rt_hyp *ret)
{
	size_t w = (size_t)lround(p->suppress_s * rate_hz);
	struct rt_hyp h = { 0 };
	struct align al = { 0 };
	long end;
	int r;

	r = rt_hyp_candidates(a, na, w, p, &h.cand[0], &h.n_cand[0],
			      &h.height[0], &h.noise[0]);
	if (r == 0)
		r = rt_hyp_candidates(b, nb, w, p, &h.cand[1], &h.n_cand[1],
				      &h.height[1], &h.noise[1]);
	if (r == 0)
		r = align_init(&al, &h, p, path, n_path);
	if (r == 0) {
		h.cost = run(&al, &end);
		r = collect_pairs(&al, end, &h);
	}
	if (r == 0)
		r = collect_extras(&h, p, (const double *const[2]){ a, b },
				   (const size_t[2]){ na, nb }, w, &h);
	if (r == 0)
		margins(&al, &h);
	align_clear(&al);
	if (r < 0) {
		rt_hyp_clear(&h);
		return r;
	}
	*ret = h;
	return 0;
}
