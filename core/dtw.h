/* dtw.h: DTW between two normalized series on a banded grid, with forward
 * and backward accumulated costs and exact alternative-path costs.
 *
 * Grid: x indexes the reference (na samples), y the new take (nb). Column x
 * holds rows [lo[x], hi[x]], lo and hi non-decreasing, lo[0] = 0 and
 * hi[na-1] = nb-1; the full grid is the band lo = 0, hi = nb-1. Cells
 * outside the band cost +inf. Cost C(x, y) = |a[x] - b[y]|, computed on the
 * fly, never stored. Memory: F (a double per band cell) and B's successor
 * choices (2 bits per cell); B itself lives in two rolling columns, and
 * ΔE is computed alongside it in rt_dtw_new(). O(na + band cells).
 *
 * F(x, y): cheapest path (0,0) -> (x,y), C counted once per cell, both ends
 * included. B(x, y): cheapest (x,y) -> (na-1, nb-1), inclusive.
 * Path: backtracked from the end on F, ties broken diagonal first, then a
 * step in the new take only (y-1), then in the reference only (x-1). */
#ifndef RT_CORE_DTW_H
#define RT_CORE_DTW_H

#include <stddef.h>
#include <stdint.h>

/* Scales of the alternative-path cost: 0 blocks one path cell (method.md
 * §4), 1 the 3x3 square around it (broad impulses: blocking one cell of a
 * wide passage costs little, blocking its neighbourhood does not). */
#define RT_DTW_SCALES 2

struct rt_cell {
	uint32_t x;	/* reference index */
	uint32_t y;	/* new-take index */
};

typedef struct rt_dtw rt_dtw;

/* Builds the grid over band [lo, hi] (NULL, NULL = full grid), fills F and
 * B and the optimal path. a and b are borrowed for the object's lifetime.
 * 0, -EINVAL (bad band), -ENOMEM, RT_ESHORT (na or nb < 2), RT_ENONFINITE
 * (a value not finite, or so large that a path's cost would overflow). */
int rt_dtw_new(const double *a, size_t na, const double *b, size_t nb,
	       const uint32_t *lo, const uint32_t *hi, rt_dtw **ret);
void rt_dtw_free(rt_dtw *d);

size_t rt_dtw_path(const rt_dtw *d, const struct rt_cell **ret_path);
double rt_dtw_cost(const rt_dtw *d);		/* E(P) = F(na-1, nb-1) */
size_t rt_dtw_cells(const rt_dtw *d);		/* cells in the band */
double rt_dtw_F(const rt_dtw *d, size_t x, size_t y);	/* +inf outside */

/* ΔE(k) = E(P_k) - E(P) for every path cell, P_k the best path avoiding
 * cell k (method.md §4), computed in rt_dtw_new(); copies n_path values.
 * +inf where no path avoids the cell (the end points). Tiny negative
 * rounding clamps to 0. */
int rt_dtw_delta_e(const rt_dtw *d, double *ret_delta_e);

/* The same for blocking the (2h+1)^2 square around each path cell,
 * h < RT_DTW_SCALES: a path avoiding it crosses column x0+h entirely below
 * or column x0-h entirely above, so it is exact in the same O(cells). */
int rt_dtw_delta_e_scale(const rt_dtw *d, size_t h, double *ret_delta_e);

/* Rebuilds P_k for path cell k (the path avoiding it) into *ret (malloc'd,
 * *ret_n cells). -ENOENT when no path avoids it. */
int rt_dtw_detour(const rt_dtw *d, size_t k, struct rt_cell **ret,
		  size_t *ret_n);
/* The path avoiding the square of half-size h around path cell k. */
int rt_dtw_detour_scale(const rt_dtw *d, size_t k, size_t h,
			struct rt_cell **ret, size_t *ret_n);

/* Area between two monotone paths from (0,0) to (na-1, nb-1), as polylines
 * through cell centres, in cells²; divide by (na-1)(nb-1) for a ratio. */
double rt_path_area(const struct rt_cell *p, size_t np,
		    const struct rt_cell *q, size_t nq);

/* Reference for tests and benchmarks: one plain full-grid forward pass
 * (two rolling columns, no path), returning F(na-1, nb-1). */
double rt_dtw_plain_cost(const double *a, size_t na, const double *b,
			 size_t nb);

/* Naive ΔE for path cell k: recompute the whole DTW with that cell blocked.
 * O(na*nb) per call; for tests and the naive benchmark only. */
double rt_dtw_naive_blocked_cost(const double *a, size_t na, const double *b,
				 size_t nb, struct rt_cell blocked);
/* Naive, with the (2h+1)^2 square around centre blocked. */
double rt_dtw_naive_blocked_square(const double *a, size_t na,
				   const double *b, size_t nb,
				   struct rt_cell centre, size_t h);

#endif
