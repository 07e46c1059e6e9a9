/* stream.h: the impulse signal computed incrementally, sample by sample as
 * flow means arrive (method.md §1): s = d(means)/dt by central differences
 * on the samples' own timestamps. Sample k's derivative is known once
 * sample k+1 has arrived, so output lags input by one sample. Pure
 * computation; no allocation after creation. */
#ifndef RT_CORE_STREAM_H
#define RT_CORE_STREAM_H

#include <stddef.h>
#include <stdint.h>

#define RT_STREAM_MAX_CHANNELS 32

/* One output sample: per input channel, the derivative at t_s. */
struct rt_stream_sample {
	double	t_s;
	size_t	n;
	double	d[RT_STREAM_MAX_CHANNELS];
	int	gap;	/* 1: the interval around it spans a dropped frame */
};

struct rt_stream {
	size_t	n_ch;
	size_t	have;		/* samples held, 0..2 */
	double	t[3];
	double	v[3][RT_STREAM_MAX_CHANNELS];
	double	period_s;	/* nominal, for gap detection; 0 = none */
};

/* n_ch channels; period_s the nominal sample period (0 if unknown). */
int rt_stream_init(struct rt_stream *s, size_t n_ch, double period_s);

/* Pushes a sample. Returns 1 and fills *out when a derivative sample is
 * complete (the first one, at the first timestamp, is one-sided), 0 when
 * not yet, -EINVAL for a non-increasing time or non-finite value. */
int rt_stream_push(struct rt_stream *s, double t_s, const double *v,
		   struct rt_stream_sample *out);

/* Flushes the last sample (one-sided difference). 1 if one was written. */
int rt_stream_flush(struct rt_stream *s, struct rt_stream_sample *out);

#endif
