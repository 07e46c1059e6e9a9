/* counts.c: takes with different numbers of impulses (method.md §5).
 *
 * A bar is a path cell whose cost exceeds params.bar_cost and that lies
 * more than params.bar_window_cells path cells from any accepted peak or
 * anchor; of bars within one window only the costliest counts. The Sobel
 * gradient of C at a bar says which take holds the extra impulse: C changes
 * fastest along the new take's axis when a new-take impulse faces a quiet
 * reference. The edit then repeats or removes the reference segment between
 * the matched impulses around it, or crops the reference's end or start.
 * The same edits follow a hypothesis of hypotheses.h (rt_plan_hyp_edit).
 * Costs: O(path) for bars, O(n) per series edit. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/correspond_int.h"

static double cmap(const double *a, size_t na, const double *b, size_t nb,
		   long x, long y)
{
	if (x < 0)
		x = 0;
	if (y < 0)
		y = 0;
	if ((size_t)x >= na)
		x = (long)na - 1;
	if ((size_t)y >= nb)
		y = (long)nb - 1;
	return fabs(a[x] - b[y]);
}

/* 3x3 Sobel of C at (x, y), borders replicated. */
static void sobel(const double *a, size_t na, const double *b, size_t nb,
		  long x, long y, double *gx, double *gy)
{
	static const double w[3] = { 1, 2, 1 };

	*gx = 0;
	*gy = 0;
	for (int i = -1; i <= 1; i++) {
		*gx += w[i + 1] * (cmap(a, na, b, nb, x + 1, y + i) -
				   cmap(a, na, b, nb, x - 1, y + i));
		*gy += w[i + 1] * (cmap(a, na, b, nb, x + i, y + 1) -
				   cmap(a, na, b, nb, x + i, y - 1));
	}
}

static int near_peak(const struct rt_corr *c, size_t k, size_t w)
{
	if (k <= w || k + w >= c->n_path - 1)
		return 1;	/* the anchors count as accepted */
	for (size_t i = 0; i < c->n_pairs; i++) {
		size_t q = c->pairs[i].path_index;

		if ((q > k ? q - k : k - q) <= w)
			return 1;
	}
	return 0;
}

static double path_cost(const struct rt_corr *c, const double *a,
			const double *b, size_t k)
{
	return fabs(a[c->path[k].x] - b[c->path[k].y]);
}

static double peak_height(const double *v, size_t n, size_t at)
{
	double h = 0;

	for (size_t i = at > 2 ? at - 2 : 0; i <= at + 2 && i < n; i++)
		h = fmax(h, fabs(v[i]));
	return h;
}

static int cmp_dbl(const void *pa, const void *pb)
{
	double x = *(const double *)pa, y = *(const double *)pb;

	return (x > y) - (x < y);
}

/* The fixed threshold (std units) cannot fire when impulses are dense: k
 * equal spikes among n samples z-score to about sqrt(n / k), 6.6 at one
 * a second. A bar pairs an impulse with quiet, so it costs about the
 * impulse's height: also accept bar_rel times the median matched height,
 * never below bar_cost_min (real takes' quiet stretches reach 3-4). */
static double bar_threshold(const struct rt_corr *c, const double *a,
			    size_t na, const double *b, size_t nb,
			    const struct rt_params *p)
{
	double thr = p->bar_cost, *h;
	size_t n = c->n_pairs;

	if (!(p->bar_rel > 0) || n == 0)
		return thr;
	h = malloc(n * sizeof(*h));
	if (!h)
		return thr;
	for (size_t i = 0; i < n; i++)
		h[i] = fmax(peak_height(a, na, c->pairs[i].ref_index),
			    peak_height(b, nb, c->pairs[i].new_index));
	qsort(h, n, sizeof(*h), cmp_dbl);
	thr = fmin(thr, fmax(p->bar_cost_min,
			     p->bar_rel * (n % 2 ? h[n / 2] :
					   (h[n / 2 - 1] + h[n / 2]) / 2)));
	free(h);
	return thr;
}

int rt_counts_find_bars(const struct rt_corr *c, const double *a, size_t na,
		 const double *b, size_t nb, const struct rt_params *p,
		 struct rt_bar **ret, size_t *ret_n)
{
	size_t w = p->bar_window_cells, n = 0;
	struct rt_bar *bars = malloc((c->n_path + 1) * sizeof(*bars));
	double thr = bar_threshold(c, a, na, b, nb, p);

	if (!bars)
		return -ENOMEM;
	for (size_t k = 0; k < c->n_path; k++) {
		double ck = path_cost(c, a, b, k);
		int top = 1;

		if (!(ck > thr) || near_peak(c, k, w))
			continue;
		/* Only the costliest flagged cell of a window stands for it;
		 * the earliest wins a tie so a plateau yields one bar. */
		for (size_t j = k > w ? k - w : 0; j <= k + w && j < c->n_path && top; j++) {
			double cj = path_cost(c, a, b, j);

			if (j == k || !(cj > thr) || near_peak(c, j, w))
				continue;
			top = cj < ck || (cj == ck && j > k);
		}
		if (!top)
			continue;
		double gx, gy;

		sobel(a, na, b, nb, (long)c->path[k].x, (long)c->path[k].y,
		      &gx, &gy);
		bars[n++] = (struct rt_bar){
			.path_index = k, .x = c->path[k].x, .y = c->path[k].y,
			.cost = ck,
			.take = fabs(gy) > fabs(gx) ? RT_TAKE_NEW : RT_TAKE_REF,
		};
	}
	*ret = bars;
	*ret_n = n;
	return 0;
}

static double ref_time(const struct rt_series *ref, size_t i)
{
	return ref->t0_s + (double)i / ref->rate_hz;
}

/* An impulse of the new take the reference lacks: play a reference
 * segment twice (the one spanning the gap; the first or last one when the
 * extra lies before or after all matches). */
static int plan_repeat(const struct rt_corr *c, size_t y,
		       const struct rt_series *ref, struct rt_edit *e)
{
	size_t n = c->n_pairs, i = 0, s;

	if (n < 2)
		return -ENOENT;
	while (i < n && c->pairs[i].new_index < y)
		i++;
	s = i == 0 ? 0 : (i == n ? n - 2 : i - 1);
	*e = (struct rt_edit){
		.kind = RT_EDIT_REPEAT,
		.t0_s = ref_time(ref, c->pairs[s].ref_index),
		.t1_s = ref_time(ref, c->pairs[s + 1].ref_index),
	};
	return 0;
}

/* An impulse of the reference the new take lacks: crop at the midpoint
 * towards the nearest match at either end, else take out the segment that
 * leads from the previous match to it. */
static int plan_remove(const struct rt_corr *c, size_t x,
		       const struct rt_series *ref, struct rt_edit *e)
{
	size_t n = c->n_pairs, i = 0;

	if (n < 1)
		return -ENOENT;
	while (i < n && c->pairs[i].ref_index < x)
		i++;
	if (i == n) {
		size_t m = (c->pairs[n - 1].ref_index + x) / 2;

		*e = (struct rt_edit){ .kind = RT_EDIT_CROP_AFTER,
				       .t0_s = ref_time(ref, m),
				       .t1_s = ref_time(ref, ref->n - 1) };
	} else if (i == 0) {
		size_t m = (c->pairs[0].ref_index + x + 1) / 2;

		*e = (struct rt_edit){ .kind = RT_EDIT_CROP_BEFORE,
				       .t0_s = ref->t0_s,
				       .t1_s = ref_time(ref, m) };
	} else {
		*e = (struct rt_edit){
			.kind = RT_EDIT_REMOVE,
			.t0_s = ref_time(ref, c->pairs[i - 1].ref_index),
			.t1_s = ref_time(ref, x),
		};
	}
	return 0;
}

int rt_counts_plan_edit(const struct rt_corr *c, const struct rt_bar *bar,
		 const struct rt_series *ref, struct rt_edit *ret)
{
	if (bar->take == RT_TAKE_NEW)
		return plan_repeat(c, bar->y, ref, ret);
	return plan_remove(c, bar->x, ref, ret);
}

/* ---- edits that follow a hypothesis ---- */

static size_t cand_at(const struct rt_hyp *h, int t, size_t i)
{
	return h->cand[t][i].at;
}

/* The hypothesis' pairs as sample indices, the shape rt_counts_plan_edit's
 * planners read. m has room for h->n_pair. */
static void hyp_pairs(const struct rt_hyp *h, struct rt_match *m,
		      struct rt_corr *c)
{
	for (size_t k = 0; k < h->n_pair; k++)
		m[k] = (struct rt_match){
			.ref_index = cand_at(h, 0, h->pair[k][0]),
			.new_index = cand_at(h, 1, h->pair[k][1]) };
	*c = (struct rt_corr){ .pairs = m, .n_pairs = h->n_pair };
}

/* Nearest reference candidate before (dir -1) or after (+1) i, paired or
 * not; SIZE_MAX when none. */
static size_t ref_neighbour(const struct rt_hyp *h, size_t i, int dir)
{
	if (dir < 0)
		return i > 0 ? cand_at(h, 0, i - 1) : SIZE_MAX;
	return i + 1 < h->n_cand[0] ? cand_at(h, 0, i + 1) : SIZE_MAX;
}

static int plan_ref_extra(const struct rt_hyp *h, const struct rt_corr *c,
			  size_t i, const struct rt_series *ref,
			  struct rt_edit *e)
{
	size_t x = cand_at(h, 0, i), n = c->n_pairs;

	if (n < 1)
		return -ENOENT;
	if (x > c->pairs[n - 1].ref_index) {
		size_t f = x;	/* the first extra after the last pair */

		for (size_t k = i; k-- > 0 && cand_at(h, 0, k) >
					      c->pairs[n - 1].ref_index;)
			f = cand_at(h, 0, k);
		*e = (struct rt_edit){ .kind = RT_EDIT_CROP_AFTER,
			.t0_s = ref_time(ref, (c->pairs[n - 1].ref_index + f) / 2),
			.t1_s = ref_time(ref, ref->n - 1) };
	} else if (x < c->pairs[0].ref_index) {
		size_t l = x;	/* the last extra before the first pair */

		for (size_t k = i + 1; k < h->n_cand[0] &&
				       cand_at(h, 0, k) < c->pairs[0].ref_index; k++)
			l = cand_at(h, 0, k);
		*e = (struct rt_edit){ .kind = RT_EDIT_CROP_BEFORE,
			.t0_s = ref->t0_s,
			.t1_s = ref_time(ref, (c->pairs[0].ref_index + l + 1) / 2) };
	} else {
		size_t lo = ref_neighbour(h, i, -1), hi = ref_neighbour(h, i, 1);

		*e = (struct rt_edit){ .kind = RT_EDIT_REMOVE,
			.t0_s = ref_time(ref, (lo + x) / 2),
			.t1_s = ref_time(ref, (x + hi) / 2) };
	}
	return 0;
}

int rt_plan_hyp_edit(const struct rt_hyp *h, size_t k,
		     const struct rt_series *ref, struct rt_edit *ret)
{
	const struct rt_hyp_extra *x = &h->extra[k];
	struct rt_match *m = malloc((h->n_pair + 1) * sizeof(*m));
	struct rt_corr c;
	int r;

	if (!m)
		return -ENOMEM;
	hyp_pairs(h, m, &c);
	if (x->take == RT_TAKE_NEW)
		r = plan_repeat(&c, x->at, ref, ret);
	else
		r = plan_ref_extra(h, &c, x->cand, ref, ret);
	free(m);
	return r;
}

static size_t index_at(const struct rt_series *s, double t)
{
	double i = round((t - s->t0_s) * s->rate_hz);

	if (i < 0)
		return 0;
	if (i > (double)(s->n - 1))
		return s->n - 1;
	return (size_t)i;
}

/* out[at + j] fades from its own value into src[j] over blend samples. */
static void crossfade(double *out, const double *own, const double *src,
		      size_t len, size_t blend)
{
	for (size_t j = 0; j < blend && j < len; j++) {
		double w = (double)(j + 1) / (double)(blend + 1);

		out[j] = (1 - w) * own[j] + w * src[j];
	}
}

static int series_splice(struct rt_series *s, size_t i0, size_t i1,
			 int repeat, size_t blend)
{
	size_t n = s->n, len = i1 - i0;
	size_t m = repeat ? n + len : n - len;
	double *v = malloc(m * sizeof(*v));
	uint8_t *gap = calloc(m, 1);

	if (!v || !gap) {
		free(v);
		free(gap);
		return -ENOMEM;
	}
	if (repeat) {
		/* v[0..i1], then v[i0+1..i1] again, then v[i1+1..] */
		memcpy(v, s->v, (i1 + 1) * sizeof(*v));
		memcpy(v + i1 + 1, s->v + i0 + 1, len * sizeof(*v));
		memcpy(v + i1 + 1 + len, s->v + i1 + 1, (n - i1 - 1) * sizeof(*v));
		crossfade(v + i1 + 1, s->v + i1 + 1, s->v + i0 + 1,
			  n - i1 - 1 < len ? n - i1 - 1 : len, blend);
		if (s->gap) {
			memcpy(gap, s->gap, i1 + 1);
			memcpy(gap + i1 + 1, s->gap + i0 + 1, len);
			memcpy(gap + i1 + 1 + len, s->gap + i1 + 1, n - i1 - 1);
		}
	} else {
		/* v[0..i0], then v[i1+1..] */
		memcpy(v, s->v, (i0 + 1) * sizeof(*v));
		memcpy(v + i0 + 1, s->v + i1 + 1, (n - i1 - 1) * sizeof(*v));
		crossfade(v + i0 + 1, s->v + i0 + 1, s->v + i1 + 1,
			  len < n - i1 - 1 ? len : n - i1 - 1, blend);
		if (s->gap) {
			memcpy(gap, s->gap, i0 + 1);
			memcpy(gap + i0 + 1, s->gap + i1 + 1, n - i1 - 1);
		}
	}
	free(s->v);
	free(s->gap);
	s->v = v;
	s->gap = gap;
	s->n = m;
	return 0;
}

static int series_crop(struct rt_series *s, size_t first, size_t last)
{
	size_t m = last - first + 1;

	if (m < 2)
		return RT_ESHORT;
	memmove(s->v, s->v + first, m * sizeof(*s->v));
	if (s->gap)
		memmove(s->gap, s->gap + first, m);
	s->t0_s += (double)first / s->rate_hz;
	s->n = m;
	return 0;
}

int rt_counts_series_edit(struct rt_series *s, const struct rt_edit *e,
		   size_t blend)
{
	size_t i0 = index_at(s, e->t0_s), i1 = index_at(s, e->t1_s);

	if (i1 < i0)
		return -EINVAL;
	switch (e->kind) {
	case RT_EDIT_CROP_AFTER:
		return series_crop(s, 0, i0);
	case RT_EDIT_CROP_BEFORE:
		return series_crop(s, i1, s->n - 1);
	case RT_EDIT_REPEAT:
	case RT_EDIT_REMOVE:
		if (i1 == i0)
			return -EINVAL;
		if (e->kind == RT_EDIT_REMOVE && s->n - (i1 - i0) < 2)
			return RT_ESHORT;
		return series_splice(s, i0, i1, e->kind == RT_EDIT_REPEAT,
				     blend);
	}
	return -EINVAL;
}

double rt_corr_ref_time_original(const struct rt_corr *c, double t_s,
				 size_t n)
{
	for (size_t k = n < c->n_edits ? n : c->n_edits; k-- > 0;) {
		const struct rt_edit *e = &c->edits[k];
		double len = e->t1_s - e->t0_s;

		/* Repeat: [t0, t1] plays twice, everything after t1 came len
		 * later. Removal: (t0, t1] went, everything after t0 came
		 * len earlier. Crops keep the times of what stays. */
		if (e->kind == RT_EDIT_REPEAT && t_s > e->t1_s)
			t_s -= len;
		else if (e->kind == RT_EDIT_REMOVE && t_s > e->t0_s)
			t_s += len;
	}
	return t_s;
}

double rt_unmatched_time(const struct rt_corr *c, const struct rt_unmatched *u)
{
	return u->take == RT_TAKE_REF ?
		rt_corr_ref_time_original(c, u->t_s, u->n_edits_before) : u->t_s;
}
