/* deriv.c: pairs to impulse samples (deriv.h): the means into a
 * core/stream (channel 3i + c is ROI i's m, vy, vx: column 1 + 3i + c,
 * column 0 repeating channel 0) and the gap of each sample from the three
 * pairs around it. O(ROIs) per pair, no allocation. */
#include <errno.h>
#include <string.h>

#include "analysis/deriv.h"
#include "base/rt_err.h"

int rt_deriv_init(struct rt_deriv *d, size_t n_rois)
{
	if (!d || n_rois < 1 || n_rois > RT_FLOW_MAX_ROIS)
		return -EINVAL;
	memset(d, 0, sizeof(*d));
	d->n_rois = n_rois;
	/* Gaps come from the pairs (to_sample), not from the stream: it sees
	 * the midpoints, whose spacing a single drop only stretches to 1.5
	 * periods, its threshold itself. */
	return rt_stream_init(&d->stream, 3 * n_rois, 0);
}

static int pair_gap(const struct rt_deriv *d, uint64_t i)
{
	return i < d->n_pairs && d->pair_gap[i % RT_DERIV_RING];
}

static void to_sample(struct rt_deriv *d, const struct rt_stream_sample *s,
		      struct rt_deriv_sample *ret)
{
	uint64_t j = d->n_out;

	ret->t_s = s->t_s;
	ret->frame = d->pair_frame[j % RT_DERIV_RING];
	ret->gap = pair_gap(d, j) || (j > 0 && pair_gap(d, j - 1)) ||
		   pair_gap(d, j + 1);
	ret->v[0] = s->d[0];
	memcpy(&ret->v[1], s->d, 3 * d->n_rois * sizeof(double));
	d->gaps += (uint64_t)(ret->gap != 0);
	d->n_out++;
}

int rt_deriv_push(struct rt_deriv *d, const struct rt_analysis_pair *p,
		  int64_t t0_us, uint64_t frame, struct rt_deriv_sample *ret)
{
	double v[RT_STREAM_MAX_CHANNELS];
	struct rt_stream_sample s;
	int r;

	for (size_t i = 0; i < d->n_rois; i++) {
		v[3 * i] = p->means[i].m;
		v[3 * i + 1] = p->means[i].vy;
		v[3 * i + 2] = p->means[i].vx;
	}
	d->pair_frame[d->n_pairs % RT_DERIV_RING] = frame;
	d->pair_gap[d->n_pairs % RT_DERIV_RING] = (uint8_t)(p->gap != 0);
	r = rt_stream_push(&d->stream, rt_analysis_pair_s(p, t0_us), v, &s);
	if (r < 0)
		return r == -EINVAL ? RT_ENONFINITE : r;
	d->n_pairs++;
	if (r == 1)
		to_sample(d, &s, ret);
	return r;
}

int rt_deriv_flush(struct rt_deriv *d, struct rt_deriv_sample *ret)
{
	struct rt_stream_sample s;

	if (rt_stream_flush(&d->stream, &s) != 1)
		return 0;
	to_sample(d, &s, ret);
	return 1;
}
