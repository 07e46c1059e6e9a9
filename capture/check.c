/* check.c: the per-frame checks every backend applies before handing a
 * frame out (check.h): whole-JPEG test, size test for raw formats,
 * sequence-gap counting and the timestamp guard. Pure functions over a
 * few integers of state; the JPEG test reads at most the first two and
 * the last RT_JPEG_EOI_WINDOW bytes of a frame. */
#include <errno.h>
#include <string.h>

#include "capture/check.h"

int rt_jpeg_check(const uint8_t *d, size_t n)
{
	size_t lo;

	if (!d || n < RT_JPEG_MIN_BYTES)
		return -EBADMSG;
	if (d[0] != 0xff || d[1] != 0xd8)
		return -EBADMSG;
	/* Look backwards from the end for FF D9: cameras may append padding
	 * (zeros, or a few stale bytes) after it, and a frame cut short in
	 * its scan data cannot contain it (0xFF is stuffed there). */
	lo = n > RT_JPEG_EOI_WINDOW ? n - RT_JPEG_EOI_WINDOW : 2;
	for (size_t i = n - 1; i > lo; i--)
		if (d[i] == 0xd9 && d[i - 1] == 0xff)
			return 0;
	return -EBADMSG;
}

int rt_frame_check(const struct rt_frame *f)
{
	size_t row, need;

	if (f->flags & RT_FRAME_ERROR)
		return -EBADMSG;
	switch (f->fmt) {
	case RT_PIX_MJPEG:
		return rt_jpeg_check(f->data, f->size);
	case RT_PIX_YUYV:
		row = f->stride ? f->stride : (size_t)f->width * 2;
		break;
	case RT_PIX_GRAY:
		row = f->stride ? f->stride : f->width;
		break;
	default:
		return -EBADMSG;
	}
	need = row * f->height;
	return f->data && f->size >= need ? 0 : -EBADMSG;
}

uint32_t rt_seq_gap(struct rt_seq_track *t, uint32_t seq)
{
	uint32_t gap = seq - t->last - 1;	/* modulo 2^32: wraps are fine */

	if (!t->have) {
		t->have = 1;
		gap = 0;
	} else if (gap >= UINT32_C(1) << 31) {
		/* Went backwards (a restarted stream, a duplicate): resync. */
		gap = 0;
	}
	t->last = seq;
	return gap;
}

void rt_ts_guard_init(struct rt_ts_guard *g, double fps, int check_future)
{
	memset(g, 0, sizeof(*g));
	g->check_future = check_future;
	g->period_us = fps > 0 ? (int64_t)(1e6 / fps + 0.5) : 16667;
}

void rt_ts_guard_reset(struct rt_ts_guard *g)
{
	int check = g->check_future || g->ahead_mode;

	rt_ts_guard_init(g, 1e6 / (double)g->period_us, check);
}

/* Ahead of now, but one period after the previous stamp, in the first
 * frames: a source replaying its own timeline, not a glitch. */
static int runs_ahead(const struct rt_ts_guard *g, int64_t ts, uint32_t seq)
{
	uint32_t dseq = seq - g->last_seq;
	int64_t want, d;

	if (!g->have || g->n_seen >= RT_TS_PROBE_FRAMES || !dseq || dseq > 4)
		return 0;
	want = g->period_us * (int64_t)dseq;
	d = ts - g->last_us - want;
	return d >= -want / 4 && d <= want / 4;
}

static int ts_plausible(const struct rt_ts_guard *g, int64_t ts, int64_t now)
{
	if (g->have && ts <= g->last_us)
		return 0;
	return !g->check_future || ts <= now + RT_TS_FUTURE_SLACK_US;
}

/* Where a frame seq should be: the previous stamp plus the frames in
 * between at the nominal period, never past now, always increasing. */
static int64_t ts_estimate(const struct rt_ts_guard *g, uint32_t seq,
			   int64_t now)
{
	uint32_t dseq = seq - g->last_seq;
	int64_t est;

	if (!g->have)
		return now;
	if (dseq == 0 || dseq > 1000)
		dseq = 1;
	est = g->last_us + g->period_us * (int64_t)dseq;
	if (g->check_future && est > now)
		est = now;
	if (est <= g->last_us)
		est = g->last_us + 1;
	return est;
}

/* Bad stamps that advance like frames among themselves: a stepped clock. */
static void ts_track_run(struct rt_ts_guard *g, int64_t raw, int64_t ts,
			 int64_t est)
{
	int64_t d = raw - g->prev_raw_us;
	int steady = g->n_bad_run > 0 && d > 0 && d < 4 * g->period_us;

	g->n_bad_run = steady ? g->n_bad_run + 1 : 1;
	if (g->n_bad_run >= RT_TS_REBASE) {
		g->rebased_by_us = est - ts;
		g->offset_us += est - ts;
		g->n_rebases++;
		g->n_bad_run = 0;
	}
}

int64_t rt_ts_guard_apply(struct rt_ts_guard *g, int64_t raw_us,
			  uint32_t seq, int64_t now_us, int *ret_bad)
{
	int64_t ts = raw_us + g->offset_us;
	int bad = !ts_plausible(g, ts, now_us);

	if (bad && g->check_future && ts > g->last_us &&
	    runs_ahead(g, ts, seq)) {
		g->check_future = 0;
		g->ahead_mode = 1;
		bad = 0;
	}
	g->n_seen++;
	if (bad) {
		int64_t est = ts_estimate(g, seq, now_us);

		ts_track_run(g, raw_us, ts, est);
		ts = est;
	} else {
		g->n_bad_run = 0;
	}
	g->have = 1;
	g->prev_raw_us = raw_us;
	g->last_us = ts;
	g->last_seq = seq;
	*ret_bad = bad;
	return ts;
}
