/* signal.c: validation, rate estimate, uniform resampling, derivative and
 * z-score of impulse signals. All O(n); the rate estimate sorts a copy of
 * the n-1 intervals (O(n log n)), then snaps to a nominal rate (an integer
 * one, or N * 1000/1001) when every stamp sits on its grid (O(n)). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/signal.h"

int rt_signal_validate(const double *t_s, const double *v, size_t n,
		       size_t *ret_index)
{
	if (n < 2)
		return RT_ESHORT;
	for (size_t i = 0; i < n; i++) {
		if (!isfinite(t_s[i]) || (v && !isfinite(v[i]))) {
			if (ret_index)
				*ret_index = i;
			return RT_ENONFINITE;
		}
		if (i > 0 && !(t_s[i] > t_s[i - 1])) {
			if (ret_index)
				*ret_index = i;
			return RT_EORDER;
		}
	}
	return 0;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* Whether every stamp sits within 1 % of a period of the grid t_s[0] +
 * k / rate_hz (drops skip whole periods, so k need not be i). */
static int on_grid(const double *t_s, size_t n, double rate_hz)
{
	for (size_t i = 1; i < n; i++) {
		double k = (t_s[i] - t_s[0]) * rate_hz;

		if (fabs(k - round(k)) > 0.01)
			return 0;
	}
	return 1;
}

/* The mean interval of stamps on an exact 60 Hz grid comes out as
 * 60.0000004 Hz (the stamps' printed precision), which shifts every
 * resampled time by ~1e-7 s. When the estimate is within 2e-4 of an
 * integer rate or of its NTSC variant (N * 1000 / 1001: 59.94, 29.97,
 * 23.976) and the stamps sit on that rate's grid, the nominal rate is
 * the rate. */
static double snap_rate(const double *t_s, size_t n, double est)
{
	const double nominal[2] = { round(est),
				    round(est * 1.001) * 1000.0 / 1001.0 };

	for (int k = 0; k < 2; k++)
		if (nominal[k] > 0 && fabs(est / nominal[k] - 1) < 2e-4 &&
		    on_grid(t_s, n, nominal[k]))
			return nominal[k];
	return est;
}

int rt_signal_rate(const double *t_s, size_t n, double *ret_rate_hz)
{
	double *dt;
	double med, sum = 0;
	size_t cnt = 0;

	if (n < 2)
		return RT_ESHORT;
	dt = malloc((n - 1) * sizeof(*dt));
	if (!dt)
		return -ENOMEM;
	for (size_t i = 0; i + 1 < n; i++)
		dt[i] = t_s[i + 1] - t_s[i];
	qsort(dt, n - 1, sizeof(*dt), cmp_double);
	med = dt[(n - 1) / 2];
	free(dt);
	if (!(med > 0))
		return RT_EORDER;
	/* The median is quantized by the timestamps' printed precision; the
	 * mean of the intervals near it is not, and drops (intervals of two
	 * periods or more) stay out of it. */
	for (size_t i = 0; i + 1 < n; i++) {
		double d = t_s[i + 1] - t_s[i];

		if (d > 0.75 * med && d < 1.25 * med) {
			sum += d;
			cnt++;
		}
	}
	*ret_rate_hz = snap_rate(t_s, n, (double)cnt / sum);
	return 0;
}

int rt_signal_resample(const double *t_s, const double *v, size_t n,
		       double start_s, double stop_s, double rate_hz,
		       struct rt_series *out)
{
	double period = 1.0 / rate_hz;
	size_t m, j = 0;
	double *ov;
	uint8_t *gap;

	if (n < 2)
		return RT_ESHORT;
	if (!(rate_hz > 0) || !isfinite(rate_hz))
		return -EINVAL;
	if (start_s < t_s[0])
		start_s = t_s[0];
	if (stop_s > t_s[n - 1])
		stop_s = t_s[n - 1];
	if (!(stop_s > start_s))
		return RT_ESHORT;
	/* The slack keeps a grid point that rounding, or a rate snapped to
	 * its nominal value (stamps within 1 % of a period of its grid, see
	 * snap_rate), puts a hair past the last sample; it takes the last
	 * sample's value. */
	m = (size_t)floor((stop_s - start_s) * rate_hz + 0.01) + 1;
	if (m < 2)
		return RT_ESHORT;
	ov = malloc(m * sizeof(*ov));
	gap = calloc(m, 1);
	if (!ov || !gap) {
		free(ov);
		free(gap);
		return -ENOMEM;
	}
	for (size_t i = 0; i < m; i++) {
		double t = start_s + (double)i * period;
		double w;

		while (j + 2 < n && t_s[j + 1] <= t)
			j++;
		w = (t - t_s[j]) / (t_s[j + 1] - t_s[j]);
		if (w < 0)
			w = 0;
		if (w > 1)
			w = 1;
		ov[i] = v[j] + w * (v[j + 1] - v[j]);
		gap[i] = (t_s[j + 1] - t_s[j]) > 1.5 * period && w > 0 && w < 1;
	}
	*out = (struct rt_series){
		.t0_s = start_s, .rate_hz = rate_hz, .v = ov, .gap = gap, .n = m,
	};
	return 0;
}

int rt_signal_derivative(const double *t_s, const double *v, size_t n,
			 double *dv)
{
	if (n < 2)
		return RT_ESHORT;
	dv[0] = (v[1] - v[0]) / (t_s[1] - t_s[0]);
	for (size_t i = 1; i + 1 < n; i++)
		dv[i] = (v[i + 1] - v[i - 1]) / (t_s[i + 1] - t_s[i - 1]);
	dv[n - 1] = (v[n - 1] - v[n - 2]) / (t_s[n - 1] - t_s[n - 2]);
	return 0;
}

static double mean_of(const double *v, size_t n)
{
	double mean = 0;

	for (size_t i = 0; i < n; i++)
		mean += v[i];
	return mean / (double)n;
}

double rt_signal_std(const double *v, size_t n)
{
	double mean, var = 0;

	if (n == 0)
		return 0;
	mean = mean_of(v, n);
	for (size_t i = 0; i < n; i++)
		var += (v[i] - mean) * (v[i] - mean);
	return sqrt(var / (double)n);
}

size_t rt_signal_lobe_width(const double *v, size_t n, size_t i, size_t rad)
{
	size_t pk = i, lo, hi;

	for (size_t j = i > rad ? i - rad : 0; j <= i + rad && j < n; j++)
		if (fabs(v[j]) > fabs(v[pk]))
			pk = j;
	lo = hi = pk;
	while (lo > 0 && v[lo - 1] * v[pk] > 0 &&
	       fabs(v[lo - 1]) >= 0.5 * fabs(v[pk]))
		lo--;
	while (hi + 1 < n && v[hi + 1] * v[pk] > 0 &&
	       fabs(v[hi + 1]) >= 0.5 * fabs(v[pk]))
		hi++;
	return hi - lo + 1;
}

/* The k-th smallest of v[0..n) (k < n), v reordered: Hoare's selection,
 * expected O(n), the middle element as pivot (no data here is adversarial;
 * a sorted input is the common worst case of a first-element pivot). */
static double select_kth(double *v, size_t n, size_t k)
{
	size_t lo = 0, hi = n - 1;

	while (lo < hi) {
		double pv = v[lo + (hi - lo) / 2];
		size_t i = lo, j = hi;

		while (i <= j) {
			while (v[i] < pv)
				i++;
			while (v[j] > pv)
				j--;
			if (i <= j) {
				double t = v[i];

				v[i] = v[j];
				v[j] = t;
				i++;
				if (j == 0)
					break;
				j--;
			}
		}
		if (k <= j)
			hi = j;
		else if (k >= i)
			lo = i;
		else
			return v[k];
	}
	return v[k];
}

double rt_signal_noise_level(const double *z, size_t n, double *tmp)
{
	if (n == 0)
		return 0;
	for (size_t i = 0; i < n; i++)
		tmp[i] = fabs(z[i]);
	return 1.4826 * select_kth(tmp, n, n / 2);
}

void rt_signal_zscore(double *v, size_t n)
{
	double mean, sd;

	if (n == 0)
		return;
	mean = mean_of(v, n);
	sd = rt_signal_std(v, n);
	for (size_t i = 0; i < n; i++)
		v[i] = sd > 0 ? (v[i] - mean) / sd : 0.0;
}

int rt_series_copy(const struct rt_series *src, struct rt_series *dst)
{
	double *v = malloc((src->n ? src->n : 1) * sizeof(*v));
	uint8_t *gap = NULL;

	if (!v)
		return -ENOMEM;
	if (src->gap) {
		gap = malloc(src->n ? src->n : 1);
		if (!gap) {
			free(v);
			return -ENOMEM;
		}
		memcpy(gap, src->gap, src->n);
	}
	memcpy(v, src->v, src->n * sizeof(*v));
	*dst = *src;
	dst->v = v;
	dst->gap = gap;
	return 0;
}

void rt_series_clear(struct rt_series *s)
{
	free(s->v);
	free(s->gap);
	*s = (struct rt_series){ 0 };
}

static int pair_rate(const struct rt_samples take[2], double rate_hz,
		     struct rt_pair_grid *g)
{
	g->rate_hz = rate_hz;
	if (rate_hz > 0)
		return 0;
	for (int k = 0; k < 2; k++) {
		int r = rt_signal_rate(take[k].t_s, take[k].n, &g->est_hz[k]);

		if (r < 0) {
			g->which = k;
			g->stage = RT_GRID_RATE;
			return r;
		}
	}
	g->rate_hz = g->est_hz[0] > g->est_hz[1] ? g->est_hz[0] : g->est_hz[1];
	return 0;
}

/* A sample count for a report, saturated: a span of 1e300 s, or a rate
 * that overflowed to infinity, is past what uint64_t holds, and the plain
 * cast would be undefined. */
static uint64_t count_of(double x)
{
	if (!(x >= 0))
		return 0;
	return x < 0x1p64 ? (uint64_t)x : UINT64_MAX;
}

int rt_signal_resample_pair(const struct rt_samples take[2], double rate_hz,
			    size_t max_samples, struct rt_series out[2],
			    struct rt_pair_grid *g)
{
	struct rt_series tmp[2];
	int r;

	memset(g, 0, sizeof(*g));
	memset(tmp, 0, sizeof(tmp));
	if ((r = pair_rate(take, rate_hz, g)) < 0)
		return r;
	for (int k = 0; k < 2; k++) {
		const struct rt_samples *s = &take[k];
		double t0 = s->n ? s->t_s[0] : 0;
		double t1 = s->n ? s->t_s[s->n - 1] : 0;

		g->which = k;
		if ((t1 - t0) * g->rate_hz + 1 > (double)max_samples) {
			g->stage = RT_GRID_LIMIT;
			g->want = count_of((t1 - t0) * g->rate_hz + 1);
			r = RT_ETOOBIG;
		} else {
			g->stage = RT_GRID_RESAMPLE;
			r = rt_signal_resample(s->t_s, s->v, s->n, t0, t1,
					       g->rate_hz, &tmp[k]);
		}
		if (r < 0) {
			rt_series_clear(&tmp[0]);
			return r;
		}
	}
	out[0] = tmp[0];
	out[1] = tmp[1];
	return 0;
}
