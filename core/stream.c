/* stream.c: incremental time derivative of sampled channels (stream.h).
 *
 * Layout: the last three samples (time and every channel) in a fixed
 * window inside struct rt_stream; no allocation ever.
 *
 * Interior samples use the three-point central difference on the samples'
 * own times: with h0 = t1 - t0 and h1 = t2 - t1,
 *   d(t1) = (-h1 / (h0 (h0 + h1))) v0 + ((h1 - h0) / (h0 h1)) v1
 *           + (h0 / (h1 (h0 + h1))) v2,
 * the derivative at t1 of the parabola through the three samples. On a
 * uniform grid it is exactly (v2 - v0) / (t2 - t0); on uneven times (a
 * dropped frame, jittery timestamps) it stays exact for quadratics where
 * the plain (v2 - v0) / (t2 - t0) is only first-order. The first and last
 * samples use the one-sided two-point difference, as rt_signal_derivative
 * does. Cost: O(channels) per sample. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "core/stream.h"

int rt_stream_init(struct rt_stream *s, size_t n_ch, double period_s)
{
	if (!s || n_ch == 0 || n_ch > RT_STREAM_MAX_CHANNELS ||
	    !isfinite(period_s) || period_s < 0)
		return -EINVAL;
	memset(s, 0, sizeof(*s));
	s->n_ch = n_ch;
	s->period_s = period_s;
	return 0;
}

/* 1 when an interval is longer than 1.5 nominal periods. */
static int is_gap(const struct rt_stream *s, double dt)
{
	return s->period_s > 0 && dt > 1.5 * s->period_s;
}

/* One-sided difference between held samples a and b, dated at sample at. */
static void one_sided(const struct rt_stream *s, size_t a, size_t b,
		      size_t at, struct rt_stream_sample *out)
{
	double dt = s->t[b] - s->t[a];

	out->t_s = s->t[at];
	out->n = s->n_ch;
	for (size_t c = 0; c < s->n_ch; c++)
		out->d[c] = (s->v[b][c] - s->v[a][c]) / dt;
	out->gap = is_gap(s, dt);
}

/* Three-point difference at the middle of the three held samples. */
static void central(const struct rt_stream *s, struct rt_stream_sample *out)
{
	double h0 = s->t[1] - s->t[0], h1 = s->t[2] - s->t[1];
	double w0 = -h1 / (h0 * (h0 + h1));
	double w1 = (h1 - h0) / (h0 * h1);
	double w2 = h0 / (h1 * (h0 + h1));

	out->t_s = s->t[1];
	out->n = s->n_ch;
	for (size_t c = 0; c < s->n_ch; c++)
		out->d[c] = w0 * s->v[0][c] + w1 * s->v[1][c] +
			    w2 * s->v[2][c];
	out->gap = is_gap(s, h0) || is_gap(s, h1);
}

static int check_sample(const struct rt_stream *s, double t_s,
			const double *v)
{
	if (!isfinite(t_s) || (s->have > 0 && !(t_s > s->t[s->have - 1])))
		return -EINVAL;
	for (size_t c = 0; c < s->n_ch; c++)
		if (!isfinite(v[c]))
			return -EINVAL;
	return 0;
}

int rt_stream_push(struct rt_stream *s, double t_s, const double *v,
		   struct rt_stream_sample *out)
{
	int r;

	if (!s || !v || !out)
		return -EINVAL;
	r = check_sample(s, t_s, v);
	if (r < 0)
		return r;
	if (s->have == 3) {
		/* Slide the window: the oldest sample is done with. */
		memmove(&s->t[0], &s->t[1], 2 * sizeof(s->t[0]));
		memmove(&s->v[0], &s->v[1], 2 * sizeof(s->v[0]));
		s->have = 2;
	}
	s->t[s->have] = t_s;
	memcpy(s->v[s->have], v, s->n_ch * sizeof(*v));
	s->have++;
	if (s->have == 2) {
		one_sided(s, 0, 1, 0, out);
		return 1;
	}
	if (s->have == 3) {
		central(s, out);
		return 1;
	}
	return 0;
}

int rt_stream_flush(struct rt_stream *s, struct rt_stream_sample *out)
{
	size_t last;

	if (!s || !out || s->have < 2)
		return 0;
	last = s->have - 1;
	one_sided(s, last - 1, last, last, out);
	s->have = 0;	/* everything is out: a new series may start */
	return 1;
}
