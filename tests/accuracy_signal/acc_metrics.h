/* acc_metrics.h: what the signal accuracy report measures between two
 * impulse series sampled on the same frames: Pearson correlation, and
 * whether the largest impulses of one fall on the same frames (±1) in the
 * other; plus the reader of the authors' stored per-frame measures
 * (<clip>.signals.csv). O(n) each, except the reader (O(file)). */
#ifndef RT_TESTS_ACC_METRICS_H
#define RT_TESTS_ACC_METRICS_H

#include <stddef.h>

/* Pearson r of a and b (n >= 2); 0 when either is constant. */
double acc_pearson(const double *a, const double *b, size_t n);

/* The largest impulses of v: local maxima of |v| (>= both neighbours) of
 * at least rel * max|v|, largest first, none within sep samples of a
 * larger one; at most max. Returns how many, indices in idx. */
size_t acc_impulses(const double *v, size_t n, double rel, size_t sep,
		    size_t max, size_t *idx);

/* 1 when cand has, within ±tol samples of k, a local maximum of |cand| of
 * the sign of ref[k] that is at least share times as prominent: its share
 * of max|cand| >= share * (|ref[k]| / max|ref|). */
int acc_impulse_hit(const double *ref, const double *cand, size_t n,
		    size_t k, size_t tol, double share);

/* The authors' measures of one clip: their crop (first one), frame range,
 * frame rate, and per row (flow of frame k to k+1) the mean magnitude,
 * px/frame. */
struct acc_authors {
	int	x1, x2, y1, y2;		/* crop, pixels */
	int	start, stop;		/* frames */
	double	fps;
	size_t	n;
	int	*frame;
	double	*mag;		/* Oflow_magnitude_-_mean_1 */
	double	*vel_y;		/* Velocity_Y_1 (px/frame, up) */
};

/* 0, or -1 with a message in err. */
int acc_authors_read(const char *path, struct acc_authors *ret, char *err,
		     size_t err_size);
void acc_authors_clear(struct acc_authors *a);

#endif
