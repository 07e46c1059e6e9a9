/* dtw.c: DTW on a banded grid with forward (F) and backward (B) accumulated
 * costs, the optimal path, exact alternative-path costs ΔE for every path
 * cell, detour rebuilding and the area between two paths.
 *
 * Layout: column x holds rows lo[x]..hi[x]; its cells sit contiguously at
 * off[x] .. off[x+1]-1 of F and B (doubles). A full grid is the band
 * lo = 0, hi = nb-1. C(x, y) = |a[x] - b[y]| is recomputed, never stored.
 *
 * Costs: building is two passes over the band cells (F, B) and one path
 * backtrack; ΔE is one more pass over the columns (a prefix and a suffix
 * minimum per column); a detour costs O(na + nb). Memory: 16 bytes per band
 * cell plus O(na) for the band and the path. */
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
	double		*B;
	struct rt_cell	*path;
	size_t		n_path;
};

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

static inline double getB(const rt_dtw *d, size_t x, size_t y)
{
	return get(d, d->B, x, y);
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
	d->B = table_alloc(d->off[na]);
	return d->F && d->B ? 0 : -ENOMEM;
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

/* Mirror of forward(): the next column [nlo, nhi] has nhi >= hi, so the
 * right neighbour exists iff y >= nlo and the diagonal iff y + 1 >= nlo
 * and y + 1 <= nhi. */
static void backward(rt_dtw *d)
{
	size_t last = d->na - 1;
	double acc = 0;

	for (size_t y = d->nb; y-- > d->lo[last];) {
		acc += cost(d, last, y);
		d->B[d->off[last] + (y - d->lo[last])] = acc;
	}
	for (size_t x = last; x-- > 0;) {
		size_t lo = d->lo[x], hi = d->hi[x];
		size_t nlo = d->lo[x + 1], nhi = d->hi[x + 1];
		const double *nc = d->B + d->off[x + 1] - nlo;
		double *col = d->B + d->off[x] - lo;
		double down = INFINITY, ax = d->a[x];

		for (size_t y = hi + 1; y-- > lo;) {
			double r = y >= nlo ? nc[y] : INFINITY;
			double dg = y + 1 >= nlo && y + 1 <= nhi ? nc[y + 1]
								 : INFINITY;

			down = fabs(ax - d->b[y]) + min3(dg, r, down);
			col[y] = down;
		}
	}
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

/* One step forward on B from (x, y), the same priority mirrored. */
static struct rt_cell step_fwd(const rt_dtw *d, struct rt_cell c)
{
	size_t x = c.x, y = c.y;
	double dg = getB(d, x + 1, y + 1);
	double up = getB(d, x, y + 1);
	double rt = getB(d, x + 1, y);
	double m = min3(dg, up, rt);

	if (dg == m)
		return (struct rt_cell){ (uint32_t)(x + 1), (uint32_t)(y + 1) };
	if (up == m)
		return (struct rt_cell){ (uint32_t)x, (uint32_t)(y + 1) };
	return (struct rt_cell){ (uint32_t)(x + 1), (uint32_t)y };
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

/* Cells from c to the end inclusive, traced forwards on B. */
static size_t trace_fwd(const rt_dtw *d, struct rt_cell c,
			struct rt_cell *out)
{
	size_t n = 0;

	out[n++] = c;
	while (c.x < d->na - 1 || c.y < d->nb - 1) {
		c = step_fwd(d, c);
		out[n++] = c;
	}
	return n;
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
	d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	*d = (rt_dtw){ .a = a, .b = b, .na = na, .nb = nb };
	r = band_init(d, lo, hi);
	if (r < 0)
		goto fail;
	forward(d);
	backward(d);
	d->path = malloc((na + nb - 1) * sizeof(*d->path));
	if (!d->path) {
		r = -ENOMEM;
		goto fail;
	}
	d->n_path = trace_back(d, (struct rt_cell){ (uint32_t)(na - 1),
						    (uint32_t)(nb - 1) },
			       d->path);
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
	free(d->B);
	free(d->path);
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

double rt_dtw_B(const rt_dtw *d, size_t x, size_t y)
{
	return getB(d, x, y);
}

/* Cost of the best path leaving column x below row y0: its last cell in
 * the column is (x, y) with y < y0, then (x+1, y) or (x+1, y+1). */
static inline double below_at(const rt_dtw *d, size_t x, size_t y)
{
	double nx = getB(d, x + 1, y), dg = getB(d, x + 1, y + 1);

	return getF(d, x, y) + (nx < dg ? nx : dg);
}

/* Cost of the best path entering column x above row y0 at (x, y), y > y0,
 * from (x-1, y) or (x-1, y-1). */
static inline double above_at(const rt_dtw *d, size_t x, size_t y)
{
	double lf, dg;

	if (x == 0)
		return INFINITY;
	lf = getF(d, x - 1, y);
	dg = getF(d, x - 1, y - 1);
	return (lf < dg ? lf : dg) + getB(d, x, y);
}

/* For the path cells k0..k1 (all in column x, rows increasing), the best
 * below- and above-detours, and where they cross the column. */
static void column_detours(const rt_dtw *d, size_t k0, size_t k1,
			   double *below, double *above, uint32_t *arg_below,
			   uint32_t *arg_above)
{
	size_t x = d->path[k0].x;
	size_t lo = d->lo[x], hi = d->hi[x];
	double m = INFINITY;
	uint32_t am = 0;
	size_t y = lo;

	for (size_t k = k0; k <= k1; k++) {
		for (; y < d->path[k].y; y++) {
			double v = below_at(d, x, y);

			if (v < m) {
				m = v;
				am = (uint32_t)y;
			}
		}
		below[k - k0] = m;
		arg_below[k - k0] = am;
	}
	m = INFINITY;
	am = 0;
	y = hi;
	for (size_t k = k1 + 1; k-- > k0;) {
		for (; y > d->path[k].y; y--) {
			double v = above_at(d, x, y);

			if (v < m) {
				m = v;
				am = (uint32_t)y;
			}
		}
		above[k - k0] = m;
		arg_above[k - k0] = am;
	}
}

/* Walks the path column by column; fn gets each column's run [k0, k1]. */
static int for_each_column(const rt_dtw *d,
			   void (*fn)(const rt_dtw *, size_t, size_t, void *),
			   void *ctx)
{
	size_t k0 = 0;

	for (size_t k = 1; k <= d->n_path; k++) {
		if (k == d->n_path || d->path[k].x != d->path[k0].x) {
			fn(d, k0, k - 1, ctx);
			k0 = k;
		}
	}
	return 0;
}

struct delta_ctx {
	double		*out;
	double		*below;
	double		*above;
	uint32_t	*ab;
	uint32_t	*aa;
};

static void delta_column(const rt_dtw *d, size_t k0, size_t k1, void *ctx)
{
	struct delta_ctx *c = ctx;
	double e = rt_dtw_cost(d);

	column_detours(d, k0, k1, c->below, c->above, c->ab, c->aa);
	for (size_t k = k0; k <= k1; k++) {
		double alt = fmin(c->below[k - k0], c->above[k - k0]);
		double de = alt - e;

		c->out[k] = isinf(alt) ? INFINITY : (de > 0 ? de : 0.0);
	}
}

int rt_dtw_delta_e(const rt_dtw *d, double *ret_delta_e)
{
	size_t run = d->nb;	/* a column's path run is at most nb cells */
	struct delta_ctx c = {
		.out = ret_delta_e,
		.below = malloc(run * sizeof(double)),
		.above = malloc(run * sizeof(double)),
		.ab = malloc(run * sizeof(uint32_t)),
		.aa = malloc(run * sizeof(uint32_t)),
	};
	int r = -ENOMEM;

	if (c.below && c.above && c.ab && c.aa)
		r = for_each_column(d, delta_column, &c);
	free(c.below);
	free(c.above);
	free(c.ab);
	free(c.aa);
	return r;
}

/* Finds the column run of path cell k. */
static void column_run(const rt_dtw *d, size_t k, size_t *k0, size_t *k1)
{
	size_t x = d->path[k].x;

	*k0 = k;
	*k1 = k;
	while (*k0 > 0 && d->path[*k0 - 1].x == x)
		(*k0)--;
	while (*k1 + 1 < d->n_path && d->path[*k1 + 1].x == x)
		(*k1)++;
}

static int detour_cells(const rt_dtw *d, size_t k, int use_below,
			uint32_t y, struct rt_cell *out, size_t *ret_n)
{
	size_t x = d->path[k].x, n;
	struct rt_cell c;

	if (use_below) {
		n = trace_back(d, (struct rt_cell){ (uint32_t)x, y }, out);
		c = getB(d, x + 1, y + 1) <= getB(d, x + 1, y) ?
			    (struct rt_cell){ (uint32_t)(x + 1), y + 1 } :
			    (struct rt_cell){ (uint32_t)(x + 1), y };
	} else {
		c = getF(d, x - 1, y - 1) <= getF(d, x - 1, y) ?
			    (struct rt_cell){ (uint32_t)(x - 1), y - 1 } :
			    (struct rt_cell){ (uint32_t)(x - 1), y };
		n = trace_back(d, c, out);
		c = (struct rt_cell){ (uint32_t)x, y };
	}
	n += trace_fwd(d, c, out + n);
	*ret_n = n;
	return 0;
}

int rt_dtw_detour(const rt_dtw *d, size_t k, struct rt_cell **ret,
		  size_t *ret_n)
{
	size_t k0, k1, run, n;
	double *below, *above;
	uint32_t *ab, *aa;
	struct rt_cell *out;
	int r = -ENOMEM, use_below;
	uint32_t y;

	if (k >= d->n_path)
		return -EINVAL;
	column_run(d, k, &k0, &k1);
	run = k1 - k0 + 1;
	below = malloc(run * sizeof(double));
	above = malloc(run * sizeof(double));
	ab = malloc(run * sizeof(uint32_t));
	aa = malloc(run * sizeof(uint32_t));
	out = malloc((d->na + d->nb) * sizeof(*out));
	if (!below || !above || !ab || !aa || !out)
		goto out;
	column_detours(d, k0, k1, below, above, ab, aa);
	if (isinf(below[k - k0]) && isinf(above[k - k0])) {
		r = -ENOENT;
		goto out;
	}
	use_below = below[k - k0] <= above[k - k0];
	y = use_below ? ab[k - k0] : aa[k - k0];
	r = detour_cells(d, k, use_below, y, out, &n);
	if (r == 0) {
		*ret = out;
		*ret_n = n;
		out = NULL;
	}
out:
	free(below);
	free(above);
	free(ab);
	free(aa);
	free(out);
	return r;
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
				 size_t nb, int blocked, struct rt_cell blk)
{
	double *prev = malloc(nb * sizeof(double));
	double *cur = malloc(nb * sizeof(double));
	double res = NAN;

	if (!prev || !cur)
		goto out;
	for (size_t x = 0; x < na; x++) {
		for (size_t y = 0; y < nb; y++) {
			double c = fabs(a[x] - b[y]), m;

			if (blocked && x == blk.x && y == blk.y)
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
	return plain_cost_blocked(a, na, b, nb, 0, (struct rt_cell){ 0, 0 });
}

double rt_dtw_naive_blocked_cost(const double *a, size_t na, const double *b,
				 size_t nb, struct rt_cell blocked)
{
	return plain_cost_blocked(a, na, b, nb, 1, blocked);
}
