/* correspond.c: robust impulse correspondence (method.md §2-§5).
 *
 * One pass: z-scored inputs, DTW on the full grid or, past
 * params.full_max_cells, on a band around the path found coarse to fine
 * (decimated by 2 per level); exact ΔE along the path; candidates are cells with ΔE above the
 * threshold that are local maxima; their detour areas (the minimum over the
 * cell and its two path neighbours) must stay under the area threshold;
 * then one candidate per suppression window on both axes, largest ΔE first.
 * End points are anchors: always kept, never suppressing nor suppressed.
 * Each accepted peak then moves along the path to where both takes peak
 * (refine_instants), at sub-sample precision where the fit supports it.
 * Optionally (local_weight) ΔE gains a local term: detours within a band
 * around the path. Noise-relative evidence: a match needs both takes
 * peak_gate_sigmas noise levels high; below the ΔE threshold a rescue
 * tier keeps cells both takes show rescue_sigmas high (low SNR only,
 * where no match is near, flagged rescued).
 *
 * Around the passes (rt_correspond): after a first pass, which impulses
 * one take lacks is decided as a hypothesis on the takes' impulse
 * candidates (hypotheses.h); the reference is edited to match (segment
 * repeated, removed, or cropped) and matched once more. When the first
 * pass's clear pairs outvote the hypothesis (or the candidates are too
 * many; never a hypothesis that leaves no clear candidate out), the
 * method's §5 bars decide instead: high-cost cells far from
 * any accepted peak, the Sobel gradient of the cost map there saying
 * which take holds the extra, edit and rematch at most params.max_rounds
 * times. When the hypothesis stands and edits nothing but the path
 * misses one of its clear pairs, the takes are matched again in a band
 * of guide_radius_s around its pairs (guided_round). No pair at all is
 * RT_ENOMATCH, never an empty result.
 *
 * Costs: a pass is O(band cells) time and memory (see dtw.h) plus
 * O(candidates * (na + nb)) for detours; the hypothesis O(candidates *
 * band) (hypotheses.h); one more pass when it edits or guides (the
 * guided one on a band of 2 guide_radius_s + 1 cells a column). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "core/correspond.h"
#include "core/hypotheses.h"
#include "core/correspond_int.h"

const char *rt_edit_kind_name(enum rt_edit_kind k)
{
	switch (k) {
	case RT_EDIT_CROP_AFTER:
		return "crop-after";
	case RT_EDIT_CROP_BEFORE:
		return "crop-before";
	case RT_EDIT_REPEAT:
		return "repeat";
	case RT_EDIT_REMOVE:
		return "remove";
	}
	return "unknown";
}

size_t rt_corr_n_rescued(const struct rt_corr *c)
{
	size_t n = 0;

	for (size_t i = 0; i < c->n_pairs; i++)
		n += c->pairs[i].rescued != 0;
	return n;
}

void rt_corr_free(struct rt_corr *c)
{
	if (!c)
		return;
	free(c->pairs);
	free(c->unmatched);
	free(c->edits);
	rt_series_clear(&c->ref_norm);
	rt_series_clear(&c->new_norm);
	free(c->path);
	free(c->path_delta_e);
	free(c);
}

/* ---- band from a coarse pass ---- */

/* One level down: blocks of f samples, each represented by its sample of
 * largest magnitude, sign kept. A mean would cancel an impulse's two
 * lobes (a biphasic spike averages to almost nothing) and the coarse path
 * would wander; the extreme keeps every impulse at its place. Then
 * z-scored again, so costs stay in std units. */
static double *decimate(const double *v, size_t n, size_t f, size_t *ret_n)
{
	size_t m = (n + f - 1) / f;
	double *out = malloc(m * sizeof(*out));

	if (!out)
		return NULL;
	for (size_t i = 0; i < m; i++) {
		size_t e = (i + 1) * f < n ? (i + 1) * f : n;
		double best = v[i * f];

		for (size_t j = i * f + 1; j < e; j++)
			if (fabs(v[j]) > fabs(best))
				best = v[j];
		out[i] = best;
	}
	rt_signal_zscore(out, m);
	*ret_n = m;
	return out;
}

static void band_from_path(const struct rt_cell *cp, size_t ncp, size_t f,
			   size_t r, size_t na, size_t nb, uint32_t *lo,
			   uint32_t *hi)
{
	for (size_t x = 0; x < na; x++) {
		lo[x] = UINT32_MAX;
		hi[x] = 0;
	}
	for (size_t k = 0; k < ncp; k++) {
		size_t x0 = cp[k].x * f, x1 = x0 + f - 1;
		size_t y0 = cp[k].y * f, y1 = y0 + f - 1;
		size_t xa = x0 > r ? x0 - r : 0, xb = x1 + r < na ? x1 + r : na - 1;
		uint32_t ya = (uint32_t)(y0 > r ? y0 - r : 0);
		uint32_t yb = (uint32_t)(y1 + r < nb ? y1 + r : nb - 1);

		for (size_t x = xa; x <= xb; x++) {
			if (ya < lo[x])
				lo[x] = ya;
			if (yb > hi[x])
				hi[x] = yb;
		}
	}
	lo[0] = 0;
	hi[na - 1] = (uint32_t)(nb - 1);
	for (size_t x = na - 1; x-- > 0;)
		if (lo[x + 1] < lo[x])
			lo[x] = lo[x + 1];
	for (size_t x = 1; x < na; x++) {
		if (hi[x] < hi[x - 1])
			hi[x] = hi[x - 1];
		if (lo[x] > hi[x - 1] + 1)
			lo[x] = hi[x - 1] + 1;
	}
}

static size_t level_factor(const struct rt_params *p)
{
	return p->coarse_factor >= 2 ? p->coarse_factor : 2;
}

/* A budget under 64 cells is taken as 64: the coarsest level must stay a
 * real grid, else the levels would halve down to nothing. */
static int fits(size_t na, size_t nb, const struct rt_params *p)
{
	double budget = p->full_max_cells > 64 ? (double)p->full_max_cells : 64;

	return (double)na * (double)nb <= budget;
}

/* Coarse to fine, as FastDTW: the path of the signals decimated by f
 * (itself found on a band one level further down while the grid is too
 * big), projected back and widened by band_radius samples. Every level
 * keeps the radius in its own samples, so the band stays a few hundred
 * cells wide at any length: O((na + nb) * radius) cells per level. */
static int make_band(const double *a, size_t na, const double *b, size_t nb,
		     const struct rt_params *p, uint32_t **ret_lo,
		     uint32_t **ret_hi)
{
	size_t f = level_factor(p), nca, ncb, ncp;
	RT_CLEANUP(rt_freep) double *ca = decimate(a, na, f, &nca);
	RT_CLEANUP(rt_freep) double *cb = decimate(b, nb, f, &ncb);
	RT_CLEANUP(rt_freep) uint32_t *clo = NULL;
	RT_CLEANUP(rt_freep) uint32_t *chi = NULL;
	RT_CLEANUP(rt_freep) uint32_t *lo = malloc(na * sizeof(*lo));
	RT_CLEANUP(rt_freep) uint32_t *hi = malloc(na * sizeof(*hi));
	const struct rt_cell *cp;
	rt_dtw *cd = NULL;
	int r;

	if (!ca || !cb || !lo || !hi)
		return -ENOMEM;
	if (nca < 2 || ncb < 2)
		return RT_ESHORT;
	if (!fits(nca, ncb, p)) {
		r = make_band(ca, nca, cb, ncb, p, &clo, &chi);
		if (r < 0)
			return r;
	}
	r = rt_dtw_new(ca, nca, cb, ncb, clo, chi, &cd);
	if (r < 0)
		return r;
	ncp = rt_dtw_path(cd, &cp);
	band_from_path(cp, ncp, f, p->band_radius, na, nb, lo, hi);
	rt_dtw_free(cd);
	*ret_lo = RT_TAKE_PTR(lo);
	*ret_hi = RT_TAKE_PTR(hi);
	return 0;
}

/* ---- peaks ---- */

struct pass {
	rt_dtw			*dtw;
	const struct rt_cell	*path;
	size_t			n_path;
	double			*de;	/* score per path cell at this scale */
	size_t			scale;	/* dtw.h scale: 0 cell, 1 3x3 square */
	double			*area;	/* detour area %, NAN = not computed */
	double			rect;	/* (na-1)(nb-1) */
	const double		*z[2];	/* the takes the DTW saw */
	size_t			nz[2];
	double			noise[2];	/* their noise levels */
	double			height[2];	/* their impulses' H */
	int			rescue;	/* the rescue tier's test (passes) */
	const struct rt_match	*have;	/* ... and the matches it adds to */
	size_t			n_have;
};

static int is_local_max(const struct pass *ps, size_t k,
			const struct rt_params *p)
{
	/* The end points' ΔE is infinite; for their neighbours' test they
	 * count as 0, as nothing competes with an anchor. */
	double prev = k > 1 ? ps->de[k - 1] : 0;
	double next = k + 2 < ps->n_path ? ps->de[k + 1] : 0;
	double tol = p->local_max_rel_eps * fmax(1.0, ps->de[k]);

	return ps->de[k] >= prev - tol && ps->de[k] >= next - tol;
}

/* A cell on the grid's first or last row or column is where the path is
 * pinned to its end points: a take's first or last sample, never an
 * impulse that could be placed. (A take delayed by padding its start
 * made (0, 1) a "match" one frame off the true delay.) */
static int on_border(const struct pass *ps, size_t k)
{
	const struct rt_cell *end = &ps->path[ps->n_path - 1];

	return ps->path[k].x == 0 || ps->path[k].y == 0 ||
	       ps->path[k].x == end->x || ps->path[k].y == end->y;
}

static double area_at(struct pass *ps, size_t k)
{
	struct rt_cell *det = NULL;
	size_t nd;

	if (k == 0 || k + 1 >= ps->n_path)
		return INFINITY;
	if (!isnan(ps->area[k]))
		return ps->area[k];
	if (rt_dtw_detour_scale(ps->dtw, k, ps->scale, &det, &nd) < 0) {
		ps->area[k] = INFINITY;
		return INFINITY;
	}
	ps->area[k] = 100.0 * rt_path_area(ps->path, ps->n_path, det, nd) /
		      ps->rect;
	free(det);
	return ps->area[k];
}

/* The per-cell area test is too strict on two-cell passages (blocking one
 * twin can push the detour far while blocking the other does not): take
 * the smallest area over the cell and its path neighbours (method.md §4). */
static double candidate_area(struct pass *ps, size_t k,
			     const struct rt_params *p)
{
	double a = area_at(ps, k);

	if (p->area_use_neighbours) {
		a = fmin(a, area_at(ps, k - 1));
		a = fmin(a, area_at(ps, k + 1));
	}
	return a;
}

static int cmp_path(const void *pa, const void *pb)
{
	const struct rt_match *a = pa, *b = pb;

	return (a->path_index > b->path_index) - (a->path_index < b->path_index);
}

static size_t dist(size_t u, size_t v)
{
	return u > v ? u - v : v - u;
}

static int clashes(const struct rt_match *a, const struct rt_match *b,
		   size_t w)
{
	/* Impulses pair one to one: two candidates on one row or one column
	 * of the path (a long straight run, where blocking any cell costs the
	 * same) are one passage, however far apart. */
	return (dist(a->ref_index, b->ref_index) <= w &&
		dist(a->new_index, b->new_index) <= w) ||
	       a->ref_index == b->ref_index || a->new_index == b->new_index;
}

/* method.md §4: among candidates within w samples of each other on both
 * axes, the larger ΔE is kept. Read literally, a candidate goes when any
 * candidate near it is larger, even one that itself goes: a gesture's
 * second lobe sits within the window of the first lobe's twin although
 * just outside the window of the lobe that is kept (the rebound 15 and 16
 * samples after the impulse at 1.08 s of bouncing_ball_samenumber). Equal
 * ΔE: the earlier on the path stays. Returns the new count, in path
 * order. O(candidates²), candidates being few. */
static size_t suppress(struct rt_match *m, size_t n, size_t w)
{
	size_t kept = 0;

	qsort(m, n, sizeof(*m), cmp_path);
	for (size_t i = 0; i < n; i++) {
		int beaten = 0;

		for (size_t j = 0; j < n && !beaten; j++)
			beaten = j != i && clashes(&m[i], &m[j], w) &&
				 (m[j].delta_e > m[i].delta_e ||
				  (m[j].delta_e == m[i].delta_e && j < i));
		if (!beaten)
			m[kept++] = m[i];
	}
	return kept;
}

static struct rt_match match_at(const struct pass *ps, size_t k,
				double rate_hz)
{
	return (struct rt_match){
		.ref_index = ps->path[k].x,
		.new_index = ps->path[k].y,
		.ref_t_s = ps->path[k].x / rate_hz,
		.new_t_s = ps->path[k].y / rate_hz,
		.delta_e = ps->de[k],
		.path_index = k,
	};
}

static double peak_abs(const double *v, size_t n, size_t at, size_t w)
{
	double m = 0;

	for (size_t i = at > w ? at - w : 0; i <= at + w && i < n; i++)
		m = fmax(m, fabs(v[i]));
	return m;
}

static double ratio(double x, double unit)
{
	return unit > 0 ? x / unit : INFINITY;
}

/* The lower take's height at path cell k (within ±2 samples), in its
 * noise levels. */
static double peak_sigmas(const struct pass *ps, size_t k)
{
	double ha = peak_abs(ps->z[0], ps->nz[0], ps->path[k].x, 2);
	double hb = peak_abs(ps->z[1], ps->nz[1], ps->path[k].y, 2);

	return fmin(ratio(ha, ps->noise[0]), ratio(hb, ps->noise[1]));
}

/* The heights the rescue judges by (±2 samples) reach a take's first or
 * last sample: where the derivative is one-sided and the flow has just
 * started (a start-up slope in both takes is not a gesture). */
static int near_ends(const struct pass *ps, size_t k)
{
	return ps->path[k].x < 3 || ps->path[k].y < 3 ||
	       ps->path[k].x + 3 >= ps->nz[0] || ps->path[k].y + 3 >= ps->nz[1];
}

/* ΔE says the path is locked at a cell; at low SNR noise locks it too,
 * and a faint impulse may not. Both takes' heights over their noise
 * decide with it: below peak_gate_sigmas no match; at rescue_sigmas and
 * above, in the rescue tier, a ΔE under the threshold but above
 * rescue_delta_e will do. */
static int passes(const struct pass *ps, size_t k, const struct rt_params *p)
{
	double s = p->peak_gate_sigmas > 0 || p->rescue_sigmas > 0 ?
		   peak_sigmas(ps, k) : INFINITY;

	if (p->peak_gate_sigmas > 0 && !(s >= p->peak_gate_sigmas))
		return 0;
	if (!ps->rescue)
		return ps->de[k] > p->delta_e_min;
	return s >= p->rescue_sigmas && ps->de[k] > p->rescue_delta_e &&
	       !(ps->de[k] > p->delta_e_min) && !near_ends(ps, k);
}

/* A tier that only adds where no match is near (merge_scales) need not
 * pay for the detours of cells that would be dropped. */
static int near_have(const struct pass *ps, size_t k, size_t w)
{
	for (size_t j = 0; j < ps->n_have; j++)
		if (dist(ps->path[k].x, ps->have[j].ref_index) <= w ||
		    dist(ps->path[k].y, ps->have[j].new_index) <= w)
			return 1;
	return 0;
}

static int find_peaks(struct pass *ps, double rate_hz,
		      const struct rt_params *p, struct rt_match **ret,
		      size_t *ret_n)
{
	size_t n = 0, cap = 16, w = (size_t)lround(p->suppress_s * rate_hz);
	struct rt_match *m = malloc(cap * sizeof(*m));

	if (!m)
		return -ENOMEM;
	for (size_t k = 1; k + 1 < ps->n_path; k++) {
		double a;

		if (!passes(ps, k, p) || !is_local_max(ps, k, p) ||
		    on_border(ps, k) || near_have(ps, k, w))
			continue;
		a = candidate_area(ps, k, p);
		if (!(a < p->area_max_pct))
			continue;
		if (n == cap) {
			struct rt_match *t = realloc(m, 2 * cap * sizeof(*m));

			if (!t) {
				free(m);
				return -ENOMEM;
			}
			m = t;
			cap *= 2;
		}
		m[n] = match_at(ps, k, rate_hz);
		m[n].rescued = ps->rescue;
		m[n++].area_pct = a;
	}
	*ret_n = suppress(m, n, w);
	*ret = m;
	return 0;
}

/* A broad impulse (a few samples wide) leaves a wide passage where
 * blocking one cell costs little; blocking the 3x3 square around it does
 * not. Score at that scale: the square's ΔE weighted, where both takes
 * show an impulse (|z| above square_gate within ±2 samples), so noise's
 * wide low-cost valleys do not count. */
static int square_scores(struct pass *ps, const double *a, size_t na,
			 const double *b, size_t nb, const struct rt_params *p)
{
	int r = rt_dtw_delta_e_scale(ps->dtw, 1, ps->de);

	for (size_t k = 1; r == 0 && k + 1 < ps->n_path; k++) {
		if (fmin(peak_abs(a, na, ps->path[k].x, 2),
			 peak_abs(b, nb, ps->path[k].y, 2)) <= p->square_gate)
			ps->de[k] = 0;
		else
			ps->de[k] *= p->square_weight;
	}
	return r;
}

/* The spec's peaks (one cell blocked) stand as they are; the square scale
 * only adds impulses that none of them is near, so a broad impulse the
 * cell test misses is found while every cell-scale match keeps its place.
 * m holds n cell-scale peaks with room for n + n_sq. */
static size_t merge_scales(struct rt_match *m, size_t n,
			   const struct rt_match *sq, size_t n_sq, size_t w)
{
	size_t total = n;

	for (size_t i = 0; i < n_sq; i++) {
		int near = 0;

		for (size_t j = 0; j < n && !near; j++)
			near = clashes(&sq[i], &m[j], w) ||
			       dist(sq[i].ref_index, m[j].ref_index) <= w ||
			       dist(sq[i].new_index, m[j].new_index) <= w;
		if (!near)
			m[total++] = sq[i];
	}
	qsort(m, total, sizeof(*m), cmp_path);
	return total;
}

/* The n_more peaks of another scale or tier join the n in *m where none
 * of those is near (merge_scales). */
static int add_peaks(struct rt_match **m, size_t *n,
		     const struct rt_match *more, size_t n_more, double rate_hz,
		     const struct rt_params *p)
{
	struct rt_match *t = realloc(*m, (*n + n_more + 1) * sizeof(**m));

	if (!t)
		return -ENOMEM;
	*m = t;
	*n = merge_scales(*m, *n, more, n_more,
			  (size_t)lround(p->suppress_s * rate_hz));
	return 0;
}

static int square_peaks(struct pass *cell, const double *a, size_t na,
			const double *b, size_t nb, double rate_hz,
			const struct rt_params *p, struct rt_match **m,
			size_t *n)
{
	struct pass sq = *cell;
	struct rt_match *msq = NULL;
	size_t nsq = 0;
	int r = -ENOMEM;

	sq.scale = 1;
	sq.de = malloc(cell->n_path * sizeof(double));
	sq.area = malloc(cell->n_path * sizeof(double));
	if (!sq.de || !sq.area)
		goto out;
	for (size_t k = 0; k < sq.n_path; k++)
		sq.area[k] = NAN;
	r = square_scores(&sq, a, na, b, nb, p);
	if (r == 0)
		r = find_peaks(&sq, rate_hz, p, &msq, &nsq);
	if (r == 0)
		r = add_peaks(m, n, msq, nsq, rate_hz, p);
out:
	free(msq);
	free(sq.de);
	free(sq.area);
	return r;
}

/* The rescue tier: impulses both takes show clearly, at a ΔE below the
 * threshold, added where no peak of either scale is near, so every
 * regular match keeps its place. */
static int rescue_peaks(struct pass *cell, double rate_hz,
			const struct rt_params *p, struct rt_match **m,
			size_t *n)
{
	struct pass rs = *cell;
	struct rt_match *mr = NULL;
	size_t nr = 0;
	int r;

	if (!(p->rescue_sigmas > 0) ||
	    !(fmin(ratio(rs.height[0], rs.noise[0]),
		   ratio(rs.height[1], rs.noise[1])) < p->rescue_snr_max))
		return 0;
	rs.rescue = 1;
	rs.have = *m;
	rs.n_have = *n;
	r = find_peaks(&rs, rate_hz, p, &mr, &nr);
	if (r == 0)
		r = add_peaks(m, n, mr, nr, rate_hz, p);
	free(mr);
	return r;
}

/* The local term's weight, adapted to the takes' SNR (H over the noise
 * level, hypotheses.h; the lower take's): full at local_snr_full and
 * above, none at local_snr_off and below, linear between. Local detours
 * raise every ΔE, noise's too: at low SNR they would pass noise. */
static double snr_gate(const struct pass *ps, const struct rt_params *p)
{
	double snr = INFINITY;

	for (int t = 0; t < 2; t++)
		snr = fmin(snr, ratio(ps->height[t], ps->noise[t]));
	return p->local_weight *
	       fmax(0, fmin(1, (snr - p->local_snr_off) /
				  fmax(1e-9, p->local_snr_full - p->local_snr_off)));
}

/* Local alternatives: ΔE of detours confined to a band of the
 * suppression window around the path (exact on the banded tables). With
 * an impulse more in one take, shifting the whole alignment by one
 * impulse costs almost nothing more, so the global ΔE is low at every
 * impulse; a detour within the window cannot shift, and tells the
 * impulses apart again. The score is global + local_weight * (local -
 * global): local >= global always (fewer alternatives). Skipped (left
 * global) when the banded path differs from the full one. O(n * w). */
static int local_scores(struct pass *ps, const double *a, size_t na,
			const double *b, size_t nb, double rate_hz,
			const struct rt_params *p)
{
	size_t w = (size_t)lround(p->local_window_s * rate_hz), n;
	RT_CLEANUP(rt_freep) uint32_t *lo = malloc(na * sizeof(*lo));
	RT_CLEANUP(rt_freep) uint32_t *hi = malloc(na * sizeof(*hi));
	RT_CLEANUP(rt_freep) double *de = malloc(ps->n_path * sizeof(*de));
	const struct rt_cell *lp;
	rt_dtw *d = NULL;
	int r;

	double wt;

	if (!(p->local_weight > 0))
		return 0;
	if (!lo || !hi || !de)
		return -ENOMEM;
	wt = snr_gate(ps, p);
	if (!(wt > 0))
		return 0;
	band_from_path(ps->path, ps->n_path, 1, w ? w : 1, na, nb, lo, hi);
	r = rt_dtw_new(a, na, b, nb, lo, hi, &d);
	if (r < 0)
		return r;
	n = rt_dtw_path(d, &lp);
	if (n == ps->n_path &&
	    memcmp(lp, ps->path, n * sizeof(*lp)) == 0 &&
	    (r = rt_dtw_delta_e(d, de)) == 0)
		for (size_t k = 1; k + 1 < n; k++)
			ps->de[k] += wt * fmax(0, de[k] - ps->de[k]);
	rt_dtw_free(d);
	return r;
}

/* ---- impulse instants ---- */

/* Offset in (-0.5, 0.5) of the parabola through |v| at i-1, i, i+1 when
 * i is a strict local maximum of |v| within one lobe; 0 when the fit does
 * not support
 * sub-sample precision (an edge, a plateau, not a maximum). */
static double subsample(const double *v, size_t n, size_t i)
{
	double l, c, r, den;

	if (i == 0 || i + 1 >= n)
		return 0;
	/* Across a zero crossing |v| is no parabola: one lobe only. */
	if (v[i - 1] * v[i] <= 0 || v[i + 1] * v[i] <= 0)
		return 0;
	l = fabs(v[i - 1]);
	c = fabs(v[i]);
	r = fabs(v[i + 1]);
	den = l - 2 * c + r;
	if (!(c > l && c > r) || !(den < 0))
		return 0;
	return fmax(-0.5, fmin(0.5, 0.5 * (l - r) / den));
}

/* The L1 path pairs samples of similar value, not necessarily the two
 * peaks, and ΔE along one passage is nearly flat, so the cell a peak
 * lands on is off by a few samples at a broad or tempo-changed impulse.
 * The instant is the path cell where both takes peak on the same lobe
 * (largest |a| + |b| of one sign), within the impulse's half-height
 * width (at most instant_radius_s) of the accepted cell on both axes and
 * among cells whose ΔE is within instant_de_rel of its; with
 * instant_subsample each axis is then refined to a sub-sample offset
 * where |v| has a strict maximum within one lobe. That offset carries
 * sample-level differences between two analyses of one take (a live take
 * and its file, resampled on grids a hair apart: 1.7e-4 s in test_faults)
 * into the times, a hundredth of a frame. O(pairs * radius). */

/* Both takes peak together: |a| + |b| where the two samples share a
 * sign (the same lobe of one gesture), else nothing. */
static double both(const struct pass *ps, const double *a, const double *b,
		   size_t k)
{
	double u = a[ps->path[k].x], v = b[ps->path[k].y];

	return u * v > 0 ? fabs(u) + fabs(v) : 0;
}


static void refine_instants(const struct pass *ps, const double *a,
			    size_t na, const double *b, size_t nb,
			    double rate_hz, const struct rt_params *p,
			    struct rt_match *m, size_t n)
{
	size_t rad = (size_t)lround(p->instant_radius_s * rate_hz);

	for (size_t i = 0; i < n && rad > 0; i++) {
		size_t k0 = m[i].path_index, best = k0;
		size_t wa = rt_signal_lobe_width(a, na, ps->path[k0].x, rad);
		size_t wb = rt_signal_lobe_width(b, nb, ps->path[k0].y, rad);
		size_t r = wa > wb ? wa : wb;
		double score = both(ps, a, b, k0);
		double floor_de = (1 - p->instant_de_rel) * ps->de[k0];

		for (size_t k = k0 > 2 * rad ? k0 - 2 * rad : 1;
		     k <= k0 + 2 * rad && k + 1 < ps->n_path; k++) {
			const struct rt_cell *q = &ps->path[k];
			double sc = both(ps, a, b, k);

			if (dist(q->x, ps->path[k0].x) <= (r < rad ? r : rad) &&
			    dist(q->y, ps->path[k0].y) <= (r < rad ? r : rad) &&
			    ps->de[k] >= floor_de && sc > score) {
				score = sc;
				best = k;
			}
		}
		m[i].path_index = best;
		m[i].ref_index = ps->path[best].x;
		m[i].new_index = ps->path[best].y;
		m[i].ref_t_s = ((double)m[i].ref_index +
				(p->instant_subsample ?
				 subsample(a, na, m[i].ref_index) : 0)) / rate_hz;
		m[i].new_t_s = ((double)m[i].new_index +
				(p->instant_subsample ?
				 subsample(b, nb, m[i].new_index) : 0)) / rate_hz;
	}
}

/* Each take's noise level and typical impulse height (hypotheses.h). */
static int pass_noise(struct pass *ps, const double *a, size_t na,
		      const double *b, size_t nb, double rate_hz,
		      const struct rt_params *p)
{
	size_t w = (size_t)lround(p->suppress_s * rate_hz), n;
	struct rt_imp *m;

	ps->z[0] = a;
	ps->z[1] = b;
	ps->nz[0] = na;
	ps->nz[1] = nb;
	for (int t = 0; t < 2; t++) {
		int r = rt_hyp_candidates(ps->z[t], ps->nz[t], w, p, &m, &n,
					  &ps->height[t], &ps->noise[t]);

		if (r < 0)
			return r;
		free(m);
	}
	return 0;
}

static int pass_fill(struct rt_corr *c, struct pass *ps, const double *a,
		     size_t na, const double *b, size_t nb, double rate_hz,
		     const struct rt_params *p)
{
	int r;

	c->path = malloc(ps->n_path * sizeof(*c->path));
	c->path_delta_e = malloc(ps->n_path * sizeof(double));
	ps->area = malloc(ps->n_path * sizeof(double));
	if (!c->path || !c->path_delta_e || !ps->area)
		return -ENOMEM;
	ps->de = c->path_delta_e;
	for (size_t k = 0; k < ps->n_path; k++)
		ps->area[k] = NAN;
	memcpy(c->path, ps->path, ps->n_path * sizeof(*c->path));
	c->n_path = ps->n_path;
	r = rt_dtw_delta_e(ps->dtw, ps->de);
	if (r == 0)
		r = local_scores(ps, a, na, b, nb, rate_hz, p);
	if (r == 0)
		r = find_peaks(ps, rate_hz, p, &c->pairs, &c->n_pairs);
	if (r == 0 && p->square_weight > 0)
		r = square_peaks(ps, a, na, b, nb, rate_hz, p, &c->pairs,
				 &c->n_pairs);
	if (r == 0)
		r = rescue_peaks(ps, rate_hz, p, &c->pairs, &c->n_pairs);
	if (r < 0)
		return r;
	refine_instants(ps, a, na, b, nb, rate_hz, p, c->pairs, c->n_pairs);
	for (size_t i = 0; i < c->n_pairs; i++)
		c->pairs[i].de_margin = c->pairs[i].delta_e - p->delta_e_min;
	c->anchors[0] = match_at(ps, 0, rate_hz);
	c->anchors[1] = match_at(ps, ps->n_path - 1, rate_hz);
	c->dtw_cost = rt_dtw_cost(ps->dtw);
	c->n_ref = na;
	c->n_new = nb;
	return 0;
}

/* One pass on the band [lo, hi] (NULL: the full grid); lo and hi are
 * the caller's. */
static int pass_on_band(const double *a, size_t na, const double *b,
			size_t nb, double rate_hz, const struct rt_params *p,
			const uint32_t *lo, const uint32_t *hi,
			struct rt_corr **ret)
{
	struct pass ps = { 0 };
	struct rt_corr *c = calloc(1, sizeof(*c));
	int r;

	if (!c)
		return -ENOMEM;
	c->banded = lo != NULL;
	r = rt_dtw_new(a, na, b, nb, lo, hi, &ps.dtw);
	if (r < 0)
		goto fail;
	ps.n_path = rt_dtw_path(ps.dtw, &ps.path);
	ps.rect = (double)(na - 1) * (double)(nb - 1);
	r = pass_noise(&ps, a, na, b, nb, rate_hz, p);
	if (r < 0)
		goto fail;
	r = pass_fill(c, &ps, a, na, b, nb, rate_hz, p);
	if (r < 0)
		goto fail;
	free(ps.area);
	rt_dtw_free(ps.dtw);
	c->rounds = 1;
	*ret = c;
	return 0;
fail:
	free(ps.area);
	rt_dtw_free(ps.dtw);
	rt_corr_free(c);
	return r;
}

int rt_correspond_pass(const double *a, size_t na, const double *b,
		       size_t nb, double rate_hz, const struct rt_params *p,
		       struct rt_corr **ret)
{
	RT_CLEANUP(rt_freep) uint32_t *lo = NULL;
	RT_CLEANUP(rt_freep) uint32_t *hi = NULL;
	int r;

	if (na < 2 || nb < 2)
		return RT_ESHORT;
	if (!(rate_hz > 0))
		return -EINVAL;
	if (!fits(na, nb, p)) {
		r = make_band(a, na, b, nb, p, &lo, &hi);
		if (r < 0)
			return r;
	}
	return pass_on_band(a, na, b, nb, rate_hz, p, lo, hi, ret);
}

/* ---- the whole correspondence, with impulse-count handling ---- */

struct session {
	struct rt_series	ref;	/* raw reference, edited as we go */
	struct rt_series	newz;	/* z-scored new take */
	double			new_scale;	/* its std before */
	double			*refz;	/* z-scored current reference */
	struct rt_unmatched	*um;
	size_t			n_um;
	struct rt_edit		*edits;
	size_t			n_edits;
	unsigned		warnings;
	double			hyp_cost;
	size_t			n_hyp_close;
	size_t			pass_edits;	/* edits before the current pass */
	double			pass_ref_t0;	/* its reference's t0 */
};

static void session_clear(struct session *s)
{
	rt_series_clear(&s->ref);
	rt_series_clear(&s->newz);
	free(s->refz);
	free(s->um);
	free(s->edits);
}

static int zscored(const struct rt_series *s, double **ret)
{
	double *v = malloc(s->n * sizeof(*v));

	if (!v)
		return -ENOMEM;
	memcpy(v, s->v, s->n * sizeof(*v));
	rt_signal_zscore(v, s->n);
	free(*ret);
	*ret = v;
	return 0;
}

static void shift_times(struct rt_match *m, double ref_t0, double new_t0)
{
	m->ref_t_s += ref_t0;
	m->new_t_s += new_t0;
}

/* A pass on the session's takes; lo, hi a band to keep to (NULL: the
 * full grid, or the coarse-to-fine band past full_max_cells). */
static int run_pass_on(struct session *s, const struct rt_params *p,
		       const uint32_t *lo, const uint32_t *hi,
		       struct rt_corr **ret)
{
	struct rt_corr *c;
	int r = zscored(&s->ref, &s->refz);

	if (r < 0)
		return r;
	/* What this pass finds unmatched is on this reference's timeline,
	 * whatever its round edits afterwards. */
	s->pass_edits = s->n_edits;
	s->pass_ref_t0 = s->ref.t0_s;
	r = lo ? pass_on_band(s->refz, s->ref.n, s->newz.v, s->newz.n,
			      s->ref.rate_hz, p, lo, hi, &c)
	       : rt_correspond_pass(s->refz, s->ref.n, s->newz.v, s->newz.n,
				    s->ref.rate_hz, p, &c);
	if (r < 0)
		return r;
	for (size_t i = 0; i < c->n_pairs; i++)
		shift_times(&c->pairs[i], s->ref.t0_s, s->newz.t0_s);
	shift_times(&c->anchors[0], s->ref.t0_s, s->newz.t0_s);
	shift_times(&c->anchors[1], s->ref.t0_s, s->newz.t0_s);
	*ret = c;
	return 0;
}

static int run_pass(struct session *s, const struct rt_params *p,
		    struct rt_corr **ret)
{
	return run_pass_on(s, p, NULL, NULL, ret);
}

static int note_unmatched(struct session *s, const struct rt_bar *bar,
			  size_t edit)
{
	struct rt_unmatched *t = realloc(s->um, (s->n_um + 1) * sizeof(*t));
	int is_new = bar->take == RT_TAKE_NEW;

	if (!t)
		return -ENOMEM;
	s->um = t;
	s->um[s->n_um++] = (struct rt_unmatched){
		.take = bar->take,
		.index = is_new ? bar->y : bar->x,
		.t_s = is_new ? s->newz.t0_s + (double)bar->y / s->newz.rate_hz
			      : s->pass_ref_t0 + (double)bar->x / s->ref.rate_hz,
		.n_edits_before = s->pass_edits,
		.cost = bar->cost,
		.edit = edit,
		.margin = NAN,
	};
	return 0;
}

static int add_edit(struct session *s, const struct rt_edit *e)
{
	struct rt_edit *t = realloc(s->edits, (s->n_edits + 1) * sizeof(*t));

	if (!t)
		return -ENOMEM;
	s->edits = t;
	s->edits[s->n_edits++] = *e;
	return 0;
}

static int cmp_bar_ref_desc(const void *pa, const void *pb)
{
	const struct rt_bar *a = pa, *b = pb;

	return (a->x < b->x) - (a->x > b->x);
}

/* Plans every bar's edit on this pass, then applies them from the latest
 * reference position back, so each edit's times stay valid for the next.
 * Returns the number of edits applied, or a negative code. */
static int balance(struct session *s, const struct rt_corr *c,
		   const struct rt_params *p, int may_edit)
{
	struct rt_bar *bars = NULL;
	size_t nb = 0;
	int r, applied = 0;

	r = rt_counts_find_bars(c, s->refz, s->ref.n, s->newz.v, s->newz.n, p, &bars,
			 &nb);
	if (r < 0)
		return r;
	qsort(bars, nb, sizeof(*bars), cmp_bar_ref_desc);
	for (size_t i = 0; i < nb && r >= 0; i++) {
		struct rt_edit e;
		size_t idx = SIZE_MAX;

		if (may_edit && rt_counts_plan_edit(c, &bars[i], &s->ref, &e) == 0 &&
		    rt_counts_series_edit(&s->ref, &e, p->blend_samples) == 0) {
			r = add_edit(s, &e);
			idx = s->n_edits - 1;
			applied++;
		}
		if (r >= 0)
			r = note_unmatched(s, &bars[i], idx);
	}
	free(bars);
	return r < 0 ? r : applied;
}

/* ---- count handling by hypotheses (hypotheses.h) ---- */

static int note_hyp_extra(struct session *s, const struct rt_hyp *h,
			  size_t k, size_t edit)
{
	const struct rt_hyp_extra *x = &h->extra[k];
	int t = x->take == RT_TAKE_NEW;
	struct rt_bar bar = {
		.x = t ? 0 : x->at, .y = t ? x->at : 0, .take = x->take,
		.cost = h->cand[t][x->cand].h,
	};
	int r = note_unmatched(s, &bar, edit);

	if (r == 0)
		s->um[s->n_um - 1].margin = x->margin;
	return r;
}

/* Where an edit starts changing the reference: later edits must lie
 * wholly before it, so their times stay valid. */
static double changed_from(const struct rt_edit *e)
{
	return e->kind == RT_EDIT_REPEAT ? e->t1_s : e->t0_s;
}

struct planned {
	struct rt_edit	e;
	size_t		extra;
	int		ok;
};

static int cmp_planned_desc(const void *pa, const void *pb)
{
	const struct planned *a = pa, *b = pb;

	if (a->e.t1_s != b->e.t1_s)
		return (a->e.t1_s < b->e.t1_s) - (a->e.t1_s > b->e.t1_s);
	return (a->e.t0_s < b->e.t0_s) - (a->e.t0_s > b->e.t0_s);
}

/* One edit per unmatched impulse, applied latest first; extras sharing
 * an edit (two at one end: one crop) share its index. Returns the
 * number of edits applied. */
static int apply_hyp(struct session *s, const struct rt_hyp *h,
		     const struct rt_params *p)
{
	struct planned *pl = calloc(h->n_extra + 1, sizeof(*pl));
	size_t *edit_of = malloc((h->n_extra + 1) * sizeof(*edit_of));
	double limit = INFINITY;
	int r = pl && edit_of ? 0 : -ENOMEM, applied = 0;

	for (size_t k = 0; r == 0 && k < h->n_extra; k++) {
		pl[k].extra = k;
		pl[k].ok = rt_plan_hyp_edit(h, k, &s->ref, &pl[k].e) == 0;
		edit_of[k] = SIZE_MAX;
	}
	if (r == 0)
		qsort(pl, h->n_extra, sizeof(*pl), cmp_planned_desc);
	for (size_t k = 0; r == 0 && k < h->n_extra; k++) {
		const struct rt_edit *last = s->n_edits ? &s->edits[s->n_edits - 1] : NULL;

		if (!pl[k].ok)
			continue;
		if (last && applied && pl[k].e.kind == last->kind &&
		    pl[k].e.kind != RT_EDIT_REPEAT &&
		    pl[k].e.t0_s == last->t0_s && pl[k].e.t1_s == last->t1_s) {
			edit_of[pl[k].extra] = s->n_edits - 1;
			continue;
		}
		if (pl[k].e.t1_s > limit + 1e-9 ||
		    rt_counts_series_edit(&s->ref, &pl[k].e, p->blend_samples) < 0)
			continue;
		limit = changed_from(&pl[k].e);
		r = add_edit(s, &pl[k].e);
		edit_of[pl[k].extra] = s->n_edits - 1;
		applied++;
	}
	for (size_t k = 0; r == 0 && k < h->n_extra; k++)
		r = note_hyp_extra(s, h, k, edit_of[k]);
	free(pl);
	free(edit_of);
	return r < 0 ? r : applied;
}

enum { HYP_DECLINED, HYP_DONE, HYP_EDITED };

/* How the hypothesis sees pass pair m: 1 it has the pair too, -1 it
 * pairs or leaves out its impulses otherwise, 0 neither impulse is a
 * candidate (a weak pair the hypothesis cannot judge). */
static int verdict(const struct rt_hyp *h, const struct rt_match *m,
		   size_t tol)
{
	int seen = 0;

	for (size_t k = 0; k < h->n_pair; k++) {
		int xr = dist(h->cand[0][h->pair[k][0]].at, m->ref_index) <= tol;
		int xn = dist(h->cand[1][h->pair[k][1]].at, m->new_index) <= tol;

		if (xr && xn)
			return 1;
	}
	for (int t = 0; t < 2 && !seen; t++)
		for (size_t i = 0; i < h->n_cand[t] && !seen; i++)
			seen = dist(h->cand[t][i].at,
				    t ? m->new_index : m->ref_index) <= tol;
	return seen ? -1 : 0;
}

/* The first pass outvotes the hypothesis when the ΔE of the pairs it
 * contradicts sums to hyp_trust_de or more and to more than that of the
 * pairs it keeps. When counts differ the pass's pairs are weak, which is
 * why the hypothesis is asked; when the pass is sure of several pairs, a
 * supervisor's tempo change is likelier than a shifted alignment (the
 * authors' bouncing_ball_retiming: four pairs of ΔE 2.2-6.1 against a
 * shift that smooths the tempo). */
/* Candidates of hyp_sure_sigmas noise levels or more the hypothesis
 * leaves out. */
static size_t clear_left_out(const struct rt_hyp *h, const struct rt_params *p)
{
	size_t n = 0;

	for (int t = 0; t < 2; t++)
		for (size_t i = 0, k = 0; i < h->n_cand[t]; i++) {
			const struct rt_imp *m = &h->cand[t][i];

			while (k < h->n_pair && h->pair[k][t] < i)
				k++;
			if (k < h->n_pair && h->pair[k][t] == i)
				continue;
			n += m->h >= p->hyp_sure_sigmas * h->noise[t];
		}
	return n;
}

static int outvoted(const struct rt_hyp *h, const struct rt_corr *c,
		    const struct rt_params *p, size_t tol)
{
	double against = 0, with = 0;

	/* A hypothesis that pairs every clear impulse of both takes is not
	 * outvoted: when the counts agree, a path one impulse over leaves
	 * an impulse of each take out, which only noise can make cheaper
	 * (at SNR 8, ΔE 3-6 on such shifted pairs). */
	if (p->hyp_sure_sigmas > 0 && clear_left_out(h, p) == 0)
		return 0;

	for (size_t i = 0; i < c->n_pairs; i++) {
		double de = fmin(c->pairs[i].delta_e, 1e6);
		int v;

		/* A rescued pair (ΔE under the threshold) has no vote. */
		if (!(de > p->delta_e_min))
			continue;
		v = verdict(h, &c->pairs[i], tol);

		if (v < 0)
			against += de;
		else if (v > 0)
			with += de;
	}
	return against >= p->hyp_trust_de && against > with;
}

/* How near a pass pair must be to a hypothesis' pair to be it. */
static size_t hyp_tol(const struct session *s, const struct rt_params *p)
{
	size_t tol = (size_t)lround(p->suppress_s * s->ref.rate_hz / 3);

	return tol < 3 ? 3 : tol;
}

/* Decides the unmatched impulses on the takes' candidates (hypotheses.h)
 * and edits the reference to match. Declined when the alignment is too
 * big (-E2BIG) or outvoted by the pairs of the first pass c: the
 * caller falls back to bars. HYP_DONE (nothing edited: the takes and c
 * are those it was chosen on) hands the hypothesis over in *done, for
 * the guided round. */
static int hyp_balance(struct session *s, const struct rt_params *p,
		       const struct rt_corr *c, struct rt_hyp *done)
{
	struct rt_hyp h;
	int r = rt_hyp_choose(s->refz, s->ref.n, s->newz.v, s->newz.n,
			      s->ref.rate_hz, c->path, c->n_path, p, &h);

	if (r == -E2BIG)
		return HYP_DECLINED;
	if (r < 0)
		return r;
	if (outvoted(&h, c, p, hyp_tol(s, p))) {
		s->warnings |= h.n_extra ? RT_CORR_WARN_VETOED : 0;
		rt_hyp_clear(&h);
		return HYP_DECLINED;
	}
	s->hyp_cost = h.cost;
	s->n_hyp_close = h.n_close;
	if (h.n_close)
		s->warnings |= RT_CORR_WARN_CLOSE;
	r = apply_hyp(s, &h, p);
	if (r == 0) {
		*done = h;
		return HYP_DONE;
	}
	rt_hyp_clear(&h);
	return r < 0 ? r : HYP_EDITED;
}

/* Forgets what a declined hypothesis did: the reference as it came, no
 * unmatched impulse, no edit. */
static int session_rewind(struct session *s, struct rt_series *orig)
{
	rt_series_clear(&s->ref);
	s->ref = *orig;
	*orig = (struct rt_series){ 0 };
	free(s->um);
	free(s->edits);
	s->um = NULL;
	s->edits = NULL;
	s->n_um = s->n_edits = 0;
	/* Back on the first pass, whose reference this is again. */
	s->pass_edits = 0;
	s->pass_ref_t0 = s->ref.t0_s;
	s->hyp_cost = NAN;
	s->n_hyp_close = 0;
	s->warnings &= ~RT_CORR_WARN_CLOSE;
	return zscored(&s->ref, &s->refz);
}

/* Pairs above the ΔE threshold: rescued ones do not count for or against
 * a hypothesis (outvoted). */
static size_t regular_pairs(const struct rt_corr *c)
{
	return c->n_pairs - rt_corr_n_rescued(c);
}

/* Reference extras edited away: the first pass may have paired them
 * (wrongly), so the edited pass may pair that many fewer. */
static size_t removed_extras(const struct session *s)
{
	size_t n = 0;

	for (size_t i = 0; i < s->n_um; i++)
		n += s->um[i].take == RT_TAKE_REF && s->um[i].edit != SIZE_MAX;
	return n;
}

/* The hypothesis round after the first pass *c: decide, edit, match
 * again (HYP_DONE: nothing to edit, the hypothesis in *done). An edited
 * pass that pairs fewer impulses than the first one
 * (less the reference extras edited away; rescued pairs not counted)
 * means the hypothesis broke matches it should have kept (a take at 30
 * fps upsampled, whose impulses are broad and low): it is declined and
 * everything rewound, so the caller falls back to bars on *c. */
static int hyp_round(struct session *s, const struct rt_params *p,
		     struct rt_corr **c, struct rt_hyp *done)
{
	struct rt_series orig;
	struct rt_corr *c2 = NULL;
	int r = rt_series_copy(&s->ref, &orig);

	if (r < 0)
		return r;
	r = hyp_balance(s, p, *c, done);
	if (r == HYP_EDITED)
		r = run_pass(s, p, &c2);
	if (r >= 0 && c2 && regular_pairs(c2) + removed_extras(s) <
				regular_pairs(*c)) {
		rt_corr_free(c2);
		c2 = NULL;
		r = session_rewind(s, &orig);
		s->warnings |= RT_CORR_WARN_VETOED;
		if (r == 0)
			r = HYP_DECLINED;
	} else if (r >= 0 && c2) {
		rt_corr_free(*c);
		*c = c2;
		r = HYP_EDITED;
	}
	rt_series_clear(&orig);
	return r;
}

/* ---- a pass guided by the hypothesis' pairs ---- */

static int near_path(const struct rt_corr *c, size_t x, size_t y, size_t tol)
{
	for (size_t k = 0; k < c->n_path; k++)
		if (dist(c->path[k].x, x) <= tol && dist(c->path[k].y, y) <= tol)
			return 1;
	return 0;
}

/* The polyline from (0, 0) through the hypothesis' clear pairs (both
 * candidates at least rescue_sigmas noise levels) to the grid's far
 * corner, as cells; *ret_missed counts clear pairs the path c misses. */
static int guide_cells(const struct rt_hyp *h, const struct rt_corr *c,
		       const struct rt_params *p, size_t na, size_t nb,
		       size_t far, struct rt_cell **ret, size_t *ret_n,
		       size_t *ret_missed)
{
	struct rt_cell *cl = malloc((na + nb + 1) * sizeof(*cl));
	size_t n = 0, missed = 0, px = 0, py = 0;

	if (!cl)
		return -ENOMEM;
	for (size_t k = 0; k <= h->n_pair; k++) {
		size_t x = na - 1, y = nb - 1, steps;

		if (k < h->n_pair) {
			const struct rt_imp *ia = &h->cand[0][h->pair[k][0]];
			const struct rt_imp *ib = &h->cand[1][h->pair[k][1]];

			if (ia->h < p->rescue_sigmas * h->noise[0] ||
			    ib->h < p->rescue_sigmas * h->noise[1] ||
			    ia->at < px || ib->at < py)
				continue;
			x = ia->at;
			y = ib->at;
			missed += !near_path(c, x, y, far);
		}
		steps = dist(x, px) > dist(y, py) ? dist(x, px) : dist(y, py);
		for (size_t i = 1; i <= steps; i++)
			cl[n++] = (struct rt_cell){
				.x = (uint32_t)(px + (x - px) * i / steps),
				.y = (uint32_t)(py + (y - py) * i / steps),
			};
		px = x;
		py = y;
	}
	cl[n == 0 ? n++ : 0] = (struct rt_cell){ 0, 0 };
	*ret = cl;
	*ret_n = n;
	*ret_missed = missed;
	return 0;
}

/* The first pass's DTW path skips a clear impulse pair the hypothesis
 * makes (at low SNR, noise can make the path cheaper one impulse over):
 * match again in a band of guide_radius_s around the hypothesis' pairs,
 * where the method's tests decide as always. */
/* Pairs of c above the ΔE threshold (not rescued) the hypothesis makes
 * too. */
static size_t agreeing(const struct rt_hyp *h, const struct rt_corr *c,
		       const struct rt_params *p, size_t tol)
{
	size_t n = 0;

	for (size_t i = 0; i < c->n_pairs; i++)
		n += c->pairs[i].delta_e > p->delta_e_min &&
		     verdict(h, &c->pairs[i], tol) > 0;
	return n;
}

static int guided_round(struct session *s, const struct rt_params *p,
			const struct rt_hyp *h, struct rt_corr **c)
{
	size_t na = s->ref.n, nb = s->newz.n, n, missed;
	struct rt_cell *cl = NULL;
	struct rt_corr *c2 = NULL;
	uint32_t *lo = NULL, *hi = NULL;
	int r;

	if (!(p->guide_radius_s > 0))
		return 0;
	r = guide_cells(h, *c, p, na, nb, (size_t)2, &cl, &n, &missed);
	if (r < 0 || missed == 0)
		goto out;
	lo = malloc(na * sizeof(*lo));
	hi = malloc(na * sizeof(*hi));
	r = -ENOMEM;
	if (!lo || !hi)
		goto out;
	band_from_path(cl, n, 1,
		       (size_t)lround(p->guide_radius_s * s->ref.rate_hz), na,
		       nb, lo, hi);
	r = run_pass_on(s, p, lo, hi, &c2);
	/* Kept when it makes more of the hypothesis' pairs than the free
	 * path did: the band is there to find the pairs that path skipped. */
	if (r == 0 && agreeing(h, c2, p, hyp_tol(s, p)) >
			      agreeing(h, *c, p, hyp_tol(s, p))) {
		rt_corr_free(*c);
		*c = c2;
		c2 = NULL;
	}
out:
	rt_corr_free(c2);
	free(cl);
	free(lo);
	free(hi);
	return r;
}

static int session_init(struct session *s, const struct rt_series *ref,
			const struct rt_series *new_)
{
	int r = rt_series_copy(ref, &s->ref);

	if (r < 0)
		return r;
	r = rt_series_copy(new_, &s->newz);
	if (r < 0)
		return r;
	s->new_scale = rt_signal_std(s->newz.v, s->newz.n);
	rt_signal_zscore(s->newz.v, s->newz.n);
	return 0;
}

/* Moves what the session found into the final pass's result. */
static int finish(struct session *s, struct rt_corr *c, size_t rounds,
		  size_t n_ref, size_t n_new)
{
	int r;

	c->unmatched = RT_TAKE_PTR(s->um);
	c->n_unmatched = s->n_um;
	c->edits = RT_TAKE_PTR(s->edits);
	c->n_edits = s->n_edits;
	c->rounds = rounds;
	c->n_ref = n_ref;
	c->n_new = n_new;
	c->hyp_cost = s->hyp_cost;
	c->n_hyp_close = s->n_hyp_close;
	c->warnings = s->warnings | (c->n_pairs < 2 ? RT_CORR_WARN_FEW_PAIRS : 0) |
		      (c->n_unmatched ? RT_CORR_WARN_COUNTS : 0) |
		      (rt_corr_n_rescued(c) ? RT_CORR_WARN_RESCUED : 0);
	c->ref_scale = rt_signal_std(s->ref.v, s->ref.n);
	c->new_scale = s->new_scale;
	c->ref_norm = s->ref;
	c->ref_norm.v = RT_TAKE_PTR(s->refz);
	free(s->ref.v);
	s->ref = (struct rt_series){ 0 };
	r = 0;
	c->new_norm = s->newz;
	s->newz = (struct rt_series){ 0 };
	return r;
}

int rt_correspond(const struct rt_series *ref, const struct rt_series *new_,
		  const struct rt_params *p, struct rt_corr **ret)
{
	struct session s = { .hyp_cost = NAN };
	struct rt_corr *c = NULL;
	size_t round = 0;
	int r;

	if (ref->n < 2 || new_->n < 2)
		return RT_ESHORT;
	if (!(ref->rate_hz > 0) ||
	    fabs(ref->rate_hz - new_->rate_hz) > 1e-4 * ref->rate_hz)
		return -EINVAL;
	r = session_init(&s, ref, new_);
	if (r >= 0) {
		round = 1;
		r = run_pass(&s, p, &c);
	}
	if (r >= 0 && p->fix_counts && p->hypotheses) {
		struct rt_hyp h;

		r = hyp_round(&s, p, &c, &h);
		if (r == HYP_DONE) {
			int g = guided_round(&s, p, &h, &c);

			rt_hyp_clear(&h);
			r = g < 0 ? g : HYP_DONE;
		}
		if (r != HYP_DECLINED) {
			round = r == HYP_EDITED ? 2 : 1;
			goto done;
		}
	}
	while (r >= 0 && p->fix_counts) {
		r = balance(&s, c, p, round < p->max_rounds);
		if (r <= 0)
			break;	/* balanced, or nothing could be done */
		rt_corr_free(c);
		c = NULL;
		round++;
		r = run_pass(&s, p, &c);
	}
done:
	if (r >= 0)
		r = finish(&s, c, round, ref->n, new_->n);
	/* An empty correspondence would retime by the end points alone, and
	 * a caller could take it for a match: it is an error. */
	if (r >= 0 && c->n_pairs == 0)
		r = RT_ENOMATCH;
	session_clear(&s);
	if (r < 0) {
		rt_corr_free(c);
		return r;
	}
	*ret = c;
	return 0;
}
