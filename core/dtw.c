/* dtw.c: DTW on a banded grid with forward (F) and backward (B) accumulated
 * costs, the optimal path, exact alternative-path costs ΔE for every path
 * cell, detour rebuilding and the area between two paths.
 *
 * Layout: column x holds rows lo[x]..hi[x]; its cells sit contiguously at
 * off[x] .. off[x+1]-1 of F and B (doubles). A full grid is the band
 * lo = 0, hi = nb-1. C(x, y) = |a[x] - b[y]| is recomputed, never stored.
 *
 * Passes: F forward over the band, stored (8 bytes a cell); the path
 * backtracked on F; then B backward in two rolling columns, and as each
 * column of B is done, the ΔE of the path cells in that column (a prefix
 * and a suffix minimum over the column, method.md §4), so B is never
 * stored: only its successor choice, 2 bits a cell, from which a detour's
 * second half is traced. Time: two passes over the band cells plus one
 * cheap scan; a detour costs O(na + nb). Memory: 8.25 bytes per band cell
 * plus O(na + nb). (Storing B as well doubled the run time here: fresh
 * pages cost more to fault in than the arithmetic.) */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "base/rt_err.h"
#include "core/dtw.h"

struct rt_dtw {
	const double	*a;
	const double	*b;
	size_t		na;
	size_t		nb;
	uint32_t	*lo;	/* na entries */
	uint32_t	*hi;
	size_t		*off;	/* na + 1 entries; off[na] = band cells */
	double		*F;
	uint8_t		*succ;	/* 2 bits per band cell: next cell on B */
	struct rt_cell	*path;
	size_t		n_path;
	double		*de[RT_DTW_SCALES];	/* ΔE per path cell, per scale */
	struct detour	*det[RT_DTW_SCALES];	/* where each detour crosses */
};

/* The best path avoiding the square of half-size h around path cell
 * (x, y0) crosses a column at row y: below, it leaves (x+h, y) for
 * (x+h+1, y + diag); above, it enters (x-h, y) from (x-h-1, y - diag). */
struct detour {
	uint32_t	y;
	uint8_t		below;
	uint8_t		diag;
};

enum { SUCC_DIAG = 0, SUCC_UP = 1, SUCC_RIGHT = 2, SUCC_END = 3 };

static inline double cost(const rt_dtw *d, size_t x, size_t y)
{
	return fabs(d->a[x] - d->b[y]);
}

static inline double get(const rt_dtw *d, const double *t, size_t x,
			 size_t y)
{
	if (x >= d->na || y < d->lo[x] || y > d->hi[x])
		return INFINITY;
	return t[d->off[x] + (y - d->lo[x])];
}

static inline double getF(const rt_dtw *d, size_t x, size_t y)
{
	return get(d, d->F, x, y);
}

static inline double min3(double p, double q, double r)
{
	double m = p < q ? p : q;

	return m < r ? m : r;
}

/* A band must let a monotone path through: ends included, both bounds
 * non-decreasing, and each column reachable from the previous one. */
static int band_check(const uint32_t *lo, const uint32_t *hi, size_t na,
		      size_t nb)
{
	if (lo[0] != 0 || hi[na - 1] != nb - 1)
		return -EINVAL;
	for (size_t x = 0; x < na; x++) {
		if (lo[x] > hi[x] || hi[x] >= nb)
			return -EINVAL;
		if (x > 0 && (lo[x] < lo[x - 1] || hi[x] < hi[x - 1] ||
			      lo[x] > hi[x - 1] + 1))
			return -EINVAL;
	}
	return 0;
}

/* Tables are written once, front to back: first-touch page faults cost
 * more than the arithmetic here, so ask for transparent huge pages (one
 * fault per 2 MiB instead of per 4 KiB). Advice only; ignored if refused. */
#define TABLE_ALIGN ((size_t)2 << 20)

static double *table_alloc(size_t n)
{
	size_t bytes = n * sizeof(double);
	void *p;

	if (bytes < TABLE_ALIGN)
		return malloc(bytes ? bytes : sizeof(double));
	bytes = (bytes + TABLE_ALIGN - 1) / TABLE_ALIGN * TABLE_ALIGN;
	p = aligned_alloc(TABLE_ALIGN, bytes);
	if (p)
		(void)madvise(p, bytes, MADV_HUGEPAGE);
	return p;
}

static int band_init(rt_dtw *d, const uint32_t *lo, const uint32_t *hi)
{
	size_t na = d->na;

	d->lo = malloc(na * sizeof(*d->lo));
	d->hi = malloc(na * sizeof(*d->hi));
	d->off = malloc((na + 1) * sizeof(*d->off));
	if (!d->lo || !d->hi || !d->off)
		return -ENOMEM;
	for (size_t x = 0; x < na; x++) {
		d->lo[x] = lo ? lo[x] : 0;
		d->hi[x] = hi ? hi[x] : (uint32_t)(d->nb - 1);
	}
	if (lo && band_check(d->lo, d->hi, na, d->nb) < 0)
		return -EINVAL;
	d->off[0] = 0;
	for (size_t x = 0; x < na; x++)
		d->off[x + 1] = d->off[x] + (d->hi[x] - d->lo[x] + 1);
	if (d->off[na] > SIZE_MAX / (2 * sizeof(double)))
		return -ENOMEM;
	d->F = table_alloc(d->off[na]);
	d->succ = malloc(d->off[na] / 4 + 1);
	return d->F && d->succ ? 0 : -ENOMEM;
}

/* Column 0: only steps in y. */
static void forward_first(rt_dtw *d)
{
	double acc = 0;

	for (size_t y = 0; y <= d->hi[0]; y++) {
		acc += cost(d, 0, y);
		d->F[y] = acc;
	}
}

/* The band's bounds only grow with x, so for column x and its previous
 * column [plo, phi]: y >= lo >= plo always, the left neighbour exists iff
 * y <= phi and the diagonal one iff plo < y <= phi + 1. */
static void forward(rt_dtw *d)
{
	forward_first(d);
	for (size_t x = 1; x < d->na; x++) {
		size_t lo = d->lo[x], hi = d->hi[x];
		size_t plo = d->lo[x - 1], phi = d->hi[x - 1];
		const double *pc = d->F + d->off[x - 1] - plo;
		double *col = d->F + d->off[x] - lo;
		double up = INFINITY, ax = d->a[x];

		for (size_t y = lo; y <= hi; y++) {
			double l = y <= phi ? pc[y] : INFINITY;
			double dg = y > plo && y <= phi + 1 ? pc[y - 1] : INFINITY;

			up = fabs(ax - d->b[y]) + min3(dg, l, up);
			col[y] = up;
		}
	}
}

static void set_succ(rt_dtw *d, size_t cell, unsigned v)
{
	uint8_t *b = &d->succ[cell / 4];
	unsigned sh = (unsigned)(cell % 4) * 2;

	*b = (uint8_t)((*b & ~(3u << sh)) | (v << sh));
}

static unsigned get_succ(const rt_dtw *d, size_t cell)
{
	return (d->succ[cell / 4] >> ((cell % 4) * 2)) & 3u;
}

static size_t cell_index(const rt_dtw *d, size_t x, size_t y)
{
	return d->off[x] + (y - d->lo[x]);
}

/* The last four columns of B, by row, in a ring (column x in slot x % 4):
 * the single-cell scale reads columns x and x+1, the 3x3 scale x0-1 and
 * x0+2 around x0 = x+1. A slot holds nb + 1 rows: the band's, and
 * infinity in the rows just outside it that the detour scans read. */
#define B_RING 4

struct bring {
	double	*col[B_RING];
	size_t	x;	/* the column just computed: the ring holds x .. x+3 */
};

/* Column x of B, from the end of the column down, with each cell's
 * successor under the tie-break mirrored from step_back(): diagonal, then
 * a step in the new take only, then in the reference only. As in
 * forward(), bounds only grow with x: with the next column's rows
 * [nlo, nhi] and nhi >= hi, (x+1, y) exists iff y >= nlo and (x+1, y+1)
 * iff nlo <= y + 1 <= nhi. */
static void b_column(rt_dtw *d, struct bring *br)
{
	size_t x = br->x, lo = d->lo[x], hi = d->hi[x];
	size_t base = d->off[x] - lo;
	double ax = d->a[x], down = 0, *cur = br->col[x % B_RING];

	/* Readers of this column as the one after xb = x-1 look at rows
	 * lo[x-1] .. hi[x-1] + 1: those outside the band are infinite. */
	for (size_t y = x > 0 ? d->lo[x - 1] : lo; y < lo; y++)
		cur[y] = INFINITY;
	cur[hi + 1] = INFINITY;	/* slots hold nb + 1 rows */
	if (x == d->na - 1) {
		for (size_t y = hi + 1; y-- > lo;) {
			down += fabs(ax - d->b[y]);
			cur[y] = down;
			set_succ(d, base + y, y == hi ? SUCC_END : SUCC_UP);
		}
		return;
	}
	size_t nlo = d->lo[x + 1], nhi = d->hi[x + 1];
	const double *nx = br->col[(x + 1) % B_RING];

	down = INFINITY;
	for (size_t y = hi + 1; y-- > lo;) {
		double rt = y >= nlo ? nx[y] : INFINITY;
		double dg = y + 1 >= nlo && y + 1 <= nhi ? nx[y + 1] : INFINITY;
		/* the same priority as comparing each to the minimum, without
		 * the unordered-compare branches == costs on doubles */
		unsigned sc = dg <= down && dg <= rt ? SUCC_DIAG
			      : (down <= rt ? SUCC_UP : SUCC_RIGHT);
		double m = min3(dg, down, rt);

		down = fabs(ax - d->b[y]) + m;
		cur[y] = down;
		set_succ(d, base + y, sc);
	}
}

/* The best below-detour through column xb up to row top (exclusive):
 * min over y of F(xb, y) + min(B(xb+1, y), B(xb+1, y+1)), scanning rows
 * *y .. top-1 and keeping the running minimum in *m / best. Column xb+1's
 * ring slot holds infinity just outside its band (b_column), so the loop
 * reads without checks. */
static void scan_below(const rt_dtw *d, const struct bring *b, size_t xb,
		       size_t *y, size_t top, double *m, struct detour *best)
{
	const double *f = d->F + d->off[xb] - d->lo[xb];
	const double *b1 = b->col[(xb + 1) % B_RING];
	size_t end = top < d->hi[xb] + 1 ? top : d->hi[xb] + 1;

	for (size_t i = *y; i < end; i++) {
		double v = f[i] + fmin(b1[i], b1[i + 1]);

		if (v < *m) {
			*m = v;
			best->y = (uint32_t)i;
		}
	}
	if (end > *y)
		*y = end;
}

/* The best above-detour into column xa from row *y down to stop
 * (exclusive): min over y of min(F(xa-1, y), F(xa-1, y-1)) + B(xa, y). */
static void scan_above(const rt_dtw *d, const struct bring *b, size_t xa,
		       size_t *y, size_t stop, double *m, struct detour *best)
{
	size_t plo = d->lo[xa - 1], phi = d->hi[xa - 1];
	const double *f = d->F + d->off[xa - 1] - plo;
	const double *bc = b->col[xa % B_RING];
	size_t i = *y;

	for (; i > stop; i--) {
		double lf = i <= phi ? f[i] : INFINITY;
		double dg = i > plo && i <= phi + 1 ? f[i - 1] : INFINITY;
		double v = fmin(lf, dg) + bc[i];

		if (v < *m) {
			*m = v;
			best->y = (uint32_t)i;
		}
	}
	*y = i;
}

/* Which of the two neighbours the best detour steps through. */
static void detour_diag(const rt_dtw *d, const struct bring *b, size_t x0,
			size_t h, struct detour *t)
{
	if (t->below) {
		const double *b1 = b->col[(x0 + h + 1) % B_RING];

		t->diag = b1[t->y + 1] <= b1[t->y];
	} else {
		t->diag = getF(d, x0 - h - 1, t->y - 1) <=
			  getF(d, x0 - h - 1, t->y);
	}
}

/* ΔE at scale h of the path cells k0..k1, all in column x0 with rows
 * increasing. A monotone path avoiding the square [x0-h, x0+h] x
 * [y0-h, y0+h] crosses column x0+h entirely below it or column x0-h
 * entirely above it (method.md §4 for h = 0): one upward scan of column
 * x0+h for the below-detours, one downward scan of column x0-h for the
 * above. */
static void column_delta(rt_dtw *d, const struct bring *b, size_t x0,
			 size_t h, size_t k0, size_t k1, double *below)
{
	size_t xb = x0 + h;
	int has_below = xb + 1 < d->na, has_above = x0 >= h + 1;
	double m = INFINITY, e = rt_dtw_cost(d);
	struct detour best = { 0, 1, 0 };
	size_t y = has_below ? d->lo[xb] : 0;

	for (size_t k = k0; k <= k1; k++) {
		size_t top = d->path[k].y >= h ? d->path[k].y - h : 0;

		if (has_below)
			scan_below(d, b, xb, &y, top, &m, &best);
		below[k - k0] = m;
		d->det[h][k] = best;
	}
	m = INFINITY;
	best = (struct detour){ 0, 0, 0 };
	y = has_above ? d->hi[x0 - h] : 0;
	for (size_t k = k1 + 1; k-- > k0;) {
		double alt;

		if (has_above)
			scan_above(d, b, x0 - h, &y, d->path[k].y + h, &m,
				   &best);
		if (m < below[k - k0])
			d->det[h][k] = best;
		alt = fmin(below[k - k0], m);
		d->de[h][k] = isinf(alt) ? INFINITY : fmax(alt - e, 0.0);
		if (!isinf(alt))
			detour_diag(d, b, x0, h, &d->det[h][k]);
	}
}

/* The run of path cells in column x: [*k0, *k1), searching back from k1. */
static void run_of(const rt_dtw *d, size_t x, size_t *k0, size_t *k1)
{
	while (*k1 > 0 && d->path[*k1 - 1].x > x)
		(*k1)--;
	*k0 = *k1;
	while (*k0 > 0 && d->path[*k0 - 1].x == x)
		(*k0)--;
}

static void scale_column(rt_dtw *d, const struct bring *b, size_t x0,
			 size_t h, size_t *k_end, double *below)
{
	size_t k0;

	run_of(d, x0, &k0, k_end);
	if (k0 < *k_end)
		column_delta(d, b, x0, h, k0, *k_end - 1, below);
}

static int backward(rt_dtw *d)
{
	struct bring b = { 0 };
	double *below = malloc(d->nb * sizeof(double));
	size_t end0 = d->n_path, end1 = d->n_path;
	int r = -ENOMEM;

	for (size_t i = 0; i < B_RING; i++)
		if (!(b.col[i] = malloc((d->nb + 1) * sizeof(double))))
			goto out;
	if (!below)
		goto out;
	for (size_t x = d->na; x-- > 0;) {
		b.x = x;
		b_column(d, &b);
		scale_column(d, &b, x, 0, &end0, below);
		if (x + 1 < d->na)
			scale_column(d, &b, x + 1, 1, &end1, below);
	}
	scale_column(d, &b, 0, 1, &end1, below);
	r = 0;
out:
	for (size_t i = 0; i < B_RING; i++)
		free(b.col[i]);
	free(below);
	return r;
}

/* One step back on F from (x, y) with the spec's tie-break: diagonal, then
 * a step in the new take only (y-1), then in the reference only (x-1). */
static struct rt_cell step_back(const rt_dtw *d, struct rt_cell c)
{
	size_t x = c.x, y = c.y;
	double dg = x > 0 && y > 0 ? getF(d, x - 1, y - 1) : INFINITY;
	double up = y > 0 ? getF(d, x, y - 1) : INFINITY;
	double lf = x > 0 ? getF(d, x - 1, y) : INFINITY;
	double m = min3(dg, up, lf);

	if (dg == m)
		return (struct rt_cell){ (uint32_t)(x - 1), (uint32_t)(y - 1) };
	if (up == m)
		return (struct rt_cell){ (uint32_t)x, (uint32_t)(y - 1) };
	return (struct rt_cell){ (uint32_t)(x - 1), (uint32_t)y };
}

/* Cells from (0,0) to c inclusive, backtracked on F, written forwards into
 * out (room for c.x + c.y + 1 cells). Returns the count. */
static size_t trace_back(const rt_dtw *d, struct rt_cell c,
			 struct rt_cell *out)
{
	size_t n = 0;

	out[n++] = c;
	while (c.x > 0 || c.y > 0) {
		c = step_back(d, c);
		out[n++] = c;
	}
	for (size_t i = 0; i < n / 2; i++) {
		struct rt_cell t = out[i];

		out[i] = out[n - 1 - i];
		out[n - 1 - i] = t;
	}
	return n;
}

/* Cells from c to the end inclusive, following B's successors. */
static size_t trace_fwd(const rt_dtw *d, struct rt_cell c,
			struct rt_cell *out)
{
	size_t n = 0;

	out[n++] = c;
	for (;;) {
		unsigned s = get_succ(d, cell_index(d, c.x, c.y));

		if (s == SUCC_END)
			break;
		if (s != SUCC_UP)
			c.x++;
		if (s != SUCC_RIGHT)
			c.y++;
		out[n++] = c;
	}
	return n;
}

static double max_abs(const double *v, size_t n)
{
	double m = 0;

	for (size_t i = 0; i < n; i++) {
		if (!isfinite(v[i]))
			return INFINITY;
		if (fabs(v[i]) > m)
			m = fabs(v[i]);
	}
	return m;
}

/* A path sums at most na + nb - 1 costs of at most max|a| + max|b| each,
 * and ΔE adds F and B: when four times that bound is finite, F is finite
 * on every band cell. The backtrack relies on it: an infinite or NaN F
 * ties with the +inf outside the band, and the path walked off the grid,
 * past its buffer (found by fuzz_daemon: correspond of values near
 * 1e308, whose resampling and z-score overflow). */
static int costs_bounded(const double *a, size_t na, const double *b,
			 size_t nb)
{
	return isfinite(4.0 * (max_abs(a, na) + max_abs(b, nb)) *
			(double)(na + nb));
}

int rt_dtw_new(const double *a, size_t na, const double *b, size_t nb,
	       const uint32_t *lo, const uint32_t *hi, rt_dtw **ret)
{
	rt_dtw *d;
	int r;

	if (na < 2 || nb < 2)
		return RT_ESHORT;
	if (na > UINT32_MAX || nb > UINT32_MAX || (!lo) != (!hi))
		return -EINVAL;
	if (!costs_bounded(a, na, b, nb))
		return RT_ENONFINITE;
	d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	*d = (rt_dtw){ .a = a, .b = b, .na = na, .nb = nb };
	r = band_init(d, lo, hi);
	if (r < 0)
		goto fail;
	forward(d);
	r = -ENOMEM;
	d->path = malloc((na + nb - 1) * sizeof(*d->path));
	for (size_t h = 0; h < RT_DTW_SCALES; h++) {
		d->de[h] = malloc((na + nb - 1) * sizeof(*d->de[h]));
		d->det[h] = malloc((na + nb - 1) * sizeof(*d->det[h]));
		if (!d->de[h] || !d->det[h])
			goto fail;
	}
	if (!d->path)
		goto fail;
	d->n_path = trace_back(d, (struct rt_cell){ (uint32_t)(na - 1),
						    (uint32_t)(nb - 1) },
			       d->path);
	r = backward(d);
	if (r < 0)
		goto fail;
	*ret = d;
	return 0;
fail:
	rt_dtw_free(d);
	return r;
}

void rt_dtw_free(rt_dtw *d)
{
	if (!d)
		return;
	free(d->lo);
	free(d->hi);
	free(d->off);
	free(d->F);
	free(d->succ);
	free(d->path);
	for (size_t h = 0; h < RT_DTW_SCALES; h++) {
		free(d->de[h]);
		free(d->det[h]);
	}
	free(d);
}

size_t rt_dtw_path(const rt_dtw *d, const struct rt_cell **ret_path)
{
	*ret_path = d->path;
	return d->n_path;
}

double rt_dtw_cost(const rt_dtw *d)
{
	return getF(d, d->na - 1, d->nb - 1);
}

size_t rt_dtw_cells(const rt_dtw *d)
{
	return d->off[d->na];
}

double rt_dtw_F(const rt_dtw *d, size_t x, size_t y)
{
	return getF(d, x, y);
}

int rt_dtw_delta_e_scale(const rt_dtw *d, size_t h, double *ret_delta_e)
{
	if (h >= RT_DTW_SCALES)
		return -EINVAL;
	memcpy(ret_delta_e, d->de[h], d->n_path * sizeof(*ret_delta_e));
	return 0;
}

int rt_dtw_delta_e(const rt_dtw *d, double *ret_delta_e)
{
	return rt_dtw_delta_e_scale(d, 0, ret_delta_e);
}

int rt_dtw_detour_scale(const rt_dtw *d, size_t k, size_t h,
			struct rt_cell **ret, size_t *ret_n)
{
	const struct detour *t;
	struct rt_cell *out, c;
	size_t n, x;

	if (k >= d->n_path || h >= RT_DTW_SCALES)
		return -EINVAL;
	if (isinf(d->de[h][k]))
		return -ENOENT;
	out = malloc((d->na + d->nb) * sizeof(*out));
	if (!out)
		return -ENOMEM;
	t = &d->det[h][k];
	x = d->path[k].x;
	if (t->below) {
		n = trace_back(d, (struct rt_cell){ (uint32_t)(x + h), t->y },
			       out);
		c = (struct rt_cell){ (uint32_t)(x + h + 1), t->y + t->diag };
	} else {
		c = (struct rt_cell){ (uint32_t)(x - h - 1), t->y - t->diag };
		n = trace_back(d, c, out);
		c = (struct rt_cell){ (uint32_t)(x - h), t->y };
	}
	n += trace_fwd(d, c, out + n);
	*ret = out;
	*ret_n = n;
	return 0;
}

int rt_dtw_detour(const rt_dtw *d, size_t k, struct rt_cell **ret,
		  size_t *ret_n)
{
	return rt_dtw_detour_scale(d, k, 0, ret, ret_n);
}

/* Per column x of a path: its first and last row, written at x. */
static void column_ends(const struct rt_cell *p, size_t np, uint32_t *first,
			uint32_t *last)
{
	for (size_t k = 0; k < np; k++) {
		if (k == 0 || p[k].x != p[k - 1].x)
			first[p[k].x] = p[k].y;
		last[p[k].x] = p[k].y;
	}
}

/* ∫0..1 |d0 + s (d1 - d0)| ds */
static double abs_integral(double d0, double d1)
{
	if ((d0 >= 0) == (d1 >= 0))
		return (fabs(d0) + fabs(d1)) / 2;
	return (d0 * d0 + d1 * d1) / (2 * (fabs(d0) + fabs(d1)));
}

double rt_path_area(const struct rt_cell *p, size_t np,
		    const struct rt_cell *q, size_t nq)
{
	size_t na = p[np - 1].x + 1;
	uint32_t *buf = malloc(4 * na * sizeof(*buf));
	double area = 0;

	if (!buf)
		return NAN;
	column_ends(p, np, buf, buf + na);
	column_ends(q, nq, buf + 2 * na, buf + 3 * na);
	/* Between columns x and x+1 each path is one straight segment from
	 * its last row in x to its first row in x+1; vertical runs inside a
	 * column enclose nothing. */
	for (size_t x = 0; x + 1 < na; x++) {
		double d0 = (double)buf[na + x] - (double)buf[3 * na + x];
		double d1 = (double)buf[x + 1] - (double)buf[2 * na + x + 1];

		area += abs_integral(d0, d1);
	}
	free(buf);
	return area;
}

static double plain_cost_blocked(const double *a, size_t na, const double *b,
				 size_t nb, int blocked, struct rt_cell blk,
				 size_t h)
{
	double *prev = malloc(nb * sizeof(double));
	double *cur = malloc(nb * sizeof(double));
	double res = NAN;

	if (!prev || !cur)
		goto out;
	for (size_t x = 0; x < na; x++) {
		for (size_t y = 0; y < nb; y++) {
			double c = fabs(a[x] - b[y]), m;

			if (blocked && x + h >= blk.x && x <= blk.x + h &&
			    y + h >= blk.y && y <= blk.y + h)
				c = INFINITY;
			if (x == 0 && y == 0)
				m = 0;
			else
				m = min3(x && y ? prev[y - 1] : INFINITY,
					 x ? prev[y] : INFINITY,
					 y ? cur[y - 1] : INFINITY);
			cur[y] = c + m;
		}
		double *t = prev;

		prev = cur;
		cur = t;
	}
	res = prev[nb - 1];
out:
	free(prev);
	free(cur);
	return res;
}

double rt_dtw_plain_cost(const double *a, size_t na, const double *b,
			 size_t nb)
{
	return plain_cost_blocked(a, na, b, nb, 0, (struct rt_cell){ 0, 0 }, 0);
}

double rt_dtw_naive_blocked_cost(const double *a, size_t na, const double *b,
				 size_t nb, struct rt_cell blocked)
{
	return plain_cost_blocked(a, na, b, nb, 1, blocked, 0);
}

double rt_dtw_naive_blocked_square(const double *a, size_t na,
				   const double *b, size_t nb,
				   struct rt_cell centre, size_t h)
{
	return plain_cost_blocked(a, na, b, nb, 1, centre, h);
}
