/* signal.h: impulse signals, from timestamped samples to the normalized
 * uniform series the matcher takes. Pure computation, no I/O.
 *
 * A take's raw samples carry their own timestamps (seconds, CLOCK_MONOTONIC
 * origin or take-relative). Matching works on a uniform grid: samples are
 * cropped to [start, stop], resampled linearly at the nominal rate, and any
 * grid point whose nearest raw samples are more than 1.5 periods apart is
 * flagged as interpolated (a dropped frame), never silently shifted. */
#ifndef RT_CORE_SIGNAL_H
#define RT_CORE_SIGNAL_H

#include <stddef.h>
#include <stdint.h>

/* A uniform series: v[i] at t0_s + i / rate_hz. */
struct rt_series {
	double	t0_s;		/* time of v[0], seconds */
	double	rate_hz;	/* samples per second, > 0 */
	double	*v;		/* n values, owned */
	uint8_t	*gap;		/* n flags, 1 = interpolated over a drop; may be NULL */
	size_t	n;
};

/* Checks t strictly increasing and t, v finite. 0, RT_ESHORT (n < 2),
 * RT_EORDER (*ret_index = first offending sample) or RT_ENONFINITE. */
int rt_signal_validate(const double *t_s, const double *v, size_t n,
		       size_t *ret_index);

/* Estimates the nominal rate from timestamps: the mean of the intervals
 * near the median one, robust to drops; exactly an integer rate or its
 * N * 1000/1001 variant (59.94 Hz = 60000/1001) when the estimate is
 * within 2e-4 of it and every stamp lies within 1 % of a period of its
 * grid. 0, RT_ESHORT or RT_EORDER. */
int rt_signal_rate(const double *t_s, size_t n, double *ret_rate_hz);

/* Resamples (t_s, v) onto a grid at rate_hz over [start_s, stop_s]
 * (clamped to the data's span). On success *out owns fresh arrays. */
int rt_signal_resample(const double *t_s, const double *v, size_t n,
		       double start_s, double stop_s, double rate_hz,
		       struct rt_series *out);

/* Raw samples of one take: n timestamps and values. */
struct rt_samples {
	const double	*t_s;
	const double	*v;
	size_t		n;
};

/* How rt_signal_resample_pair chose its grid, and where it stopped. */
struct rt_pair_grid {
	double	rate_hz;	/* the rate used (or tried) */
	double	est_hz[2];	/* estimated rates (ref, new); 0 when forced */
	int	which;		/* on failure: the take at fault, 0 = ref */
	enum { RT_GRID_RATE, RT_GRID_LIMIT, RT_GRID_RESAMPLE } stage;
	uint64_t want;		/* RT_GRID_LIMIT: the samples it would take */
};

/* Puts the two takes of a pair (take[0] the reference, take[1] the new
 * take) on uniform grids at one rate, each over its own span: rate_hz > 0
 * forces the rate; 0 takes the faster of the two estimated rates, so
 * neither take loses detail. A grid of more than max_samples samples is
 * refused before anything is allocated. On success out[0], out[1] own
 * fresh series; on failure neither is set and g says at which stage and
 * take it stopped. 0, RT_ESHORT (stage RATE: fewer than 2 samples or no
 * usable interval), RT_ETOOBIG (stage LIMIT), or rt_signal_resample's
 * error (stage RESAMPLE). */
int rt_signal_resample_pair(const struct rt_samples take[2], double rate_hz,
			    size_t max_samples, struct rt_series out[2],
			    struct rt_pair_grid *g);

/* Central-difference derivative on timestamps (one-sided at the ends):
 * dv[i] = (v[i+1] - v[i-1]) / (t[i+1] - t[i-1]). dv may not alias v. */
int rt_signal_derivative(const double *t_s, const double *v, size_t n,
			 double *dv);

/* In place: zero mean, unit population std. A constant signal becomes all
 * zeros (std 0 is not an error: it simply carries no impulse). */
void rt_signal_zscore(double *v, size_t n);

/* Width at half height (samples) of the strongest lobe of v within rad
 * of i (i < n): how far an impulse instant can be uncertain there. A real
 * take's bounce is 1-2 samples wide, and moving a match further only
 * trades one lobe of a biphasic impulse for another. O(rad + width). */
size_t rt_signal_lobe_width(const double *v, size_t n, size_t i, size_t rad);

/* Robust noise level of a z-scored take: impulses are sparse, so the
 * median absolute value is the noise's (1.4826 MAD for a Gaussian).
 * tmp holds n doubles of scratch. O(n) expected (a selection). */
double rt_signal_noise_level(const double *z, size_t n, double *tmp);

/* Population standard deviation (0 for n < 1). */
double rt_signal_std(const double *v, size_t n);

/* Copies src into a fresh series (v and gap duplicated). */
int rt_series_copy(const struct rt_series *src, struct rt_series *dst);
void rt_series_clear(struct rt_series *s);

#endif
