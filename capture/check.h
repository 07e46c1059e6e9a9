/* check.h: the frame checks every backend applies (check.c): whole-JPEG
 * and raw-size tests, sequence gaps, and the timestamp guard that keeps
 * stamps on CLOCK_MONOTONIC and strictly increasing. Pure functions over
 * small state structs; O(1) a frame but the JPEG end scan (at most
 * RT_JPEG_EOI_WINDOW bytes). */
#ifndef RT_CAPTURE_CHECK_H
#define RT_CAPTURE_CHECK_H

#include <stddef.h>
#include <stdint.h>

#include "capture/frame.h"

/* Smallest MJPEG frame taken as possibly whole: SOI, quantization, frame
 * and scan headers and EOI already take more. */
#define RT_JPEG_MIN_BYTES	100
/* Cameras may pad after the EOI marker; it is looked for this far back. */
#define RT_JPEG_EOI_WINDOW	1024

/* 0 when data looks like a whole JPEG (SOI first, EOI near the end, not
 * too small), -EBADMSG otherwise. Entropy-coded data stuffs every 0xFF
 * with 0x00, so FF D9 near the end is the real EOI, not scan bytes. */
int rt_jpeg_check(const uint8_t *data, size_t size);

/* 0 when a frame of fmt, w x h, size bytes is usable; -EBADMSG when it is
 * truncated or flagged; stride 0 means packed. */
int rt_frame_check(const struct rt_frame *f);

/* Sequence numbers: gaps are frames the driver dropped. */
struct rt_seq_track {
	int		have;
	uint32_t	last;
};

/* Frames missing between the previous sequence and seq (0 for the first,
 * and after a restart whose numbers went backwards). */
uint32_t rt_seq_gap(struct rt_seq_track *t, uint32_t seq);

/* Timestamps: a stamp that is not later than the previous one, or later
 * than now (check_future: a camera stamps a frame before it is dequeued),
 * is replaced by an estimate (previous + nominal period x frames elapsed,
 * never past now). After RT_TS_REBASE bad stamps in a row that advance
 * steadily among themselves, the clock is taken to have stepped and the
 * stamps are rebased by a fixed offset onto the estimate, so a driver
 * whose clock jumped once does not leave every later frame estimated.
 *
 * A source whose stamps run ahead of the clock from its first frames, one
 * period apart (a replay as fast as it is read, like the virtual device's
 * fast mode), keeps a timeline of its own: then only the order is checked
 * (ahead_mode). A real camera never gets there: its frames are never
 * ahead of now. */
#define RT_TS_REBASE		8
#define RT_TS_FUTURE_SLACK_US	1000
#define RT_TS_PROBE_FRAMES	8

struct rt_ts_guard {
	int		have;
	int		check_future;	/* 0 for files: stamps from another boot */
	int		ahead_mode;	/* 1: the source runs ahead, order only */
	uint64_t	n_seen;		/* frames since init or reset */
	int64_t		period_us;	/* nominal frame period */
	int64_t		last_us;	/* last stamp handed out */
	uint32_t	last_seq;
	int64_t		offset_us;	/* added to raw stamps after a rebase */
	int64_t		prev_raw_us;
	unsigned	n_bad_run;	/* consecutive replaced stamps */
	int64_t		rebased_by_us;	/* last rebase step, for the log */
	unsigned	n_rebases;
};

void rt_ts_guard_init(struct rt_ts_guard *g, double fps, int check_future);
/* A new stream (after a reopen): a new timeline, same rules. */
void rt_ts_guard_reset(struct rt_ts_guard *g);
/* Returns the stamp to use; *ret_bad = 1 when raw_us was replaced. */
int64_t rt_ts_guard_apply(struct rt_ts_guard *g, int64_t raw_us,
			  uint32_t seq, int64_t now_us, int *ret_bad);

#endif
