/* keep.h: keeping the raw frames of a live take in an .rtv file (rtv.h)
 * without ever making the thread that hands them over wait for the disk.
 *
 *   producer (the live pipeline's analysis thread, live.h's on_frame):
 *     rt_keep_push copies the frame into a preallocated byte queue and
 *     returns; no file I/O, no allocation. A full queue (the disk stalled
 *     for longer than the queue holds) drops the frame, counted.
 *   writer thread ("rt-keep"): streams queued frames to the file through
 *     rtv.h's writer, in order.
 *   owner (the daemon's main loop): rt_keep_commit says up to which
 *     timestamp the take holds samples; only committed frames are written,
 *     so at rt_keep_finish the uncommitted rest is dropped and the file
 *     ends exactly where the take's signal ends (a replay of it gives the
 *     same samples, no more).
 * A write error (a full disk, EFBIG, EIO) stops the writing for good: the
 * error stays in rt_keep_error(), later frames are ignored, and the owner
 * decides (rt_keep_abort removes the file).
 *
 * Memory: the queue (queue_bytes, at least four of the largest frames),
 * populated at creation (mmap MAP_POPULATE: ~6 ms for 32 MiB here), plus
 * rtv.h's 1 MiB write buffer. Costs: push is one memcpy of the frame and
 * two short lock round trips; the writer does the CRC (~2 GB/s) and the
 * write(2) calls. */
#ifndef RT_CAPTURE_KEEP_H
#define RT_CAPTURE_KEEP_H

#include <stddef.h>
#include <stdint.h>

#include "capture/frame.h"
#include "capture/rtv.h"

typedef struct rt_keep rt_keep;

struct rt_keep_stats {
	uint64_t	pushed;		/* frames offered at or after from_us */
	uint64_t	queued;		/* of which copied into the queue */
	uint64_t	dropped;	/* of which lost: queue full, or a frame
					 * the file cannot hold (wrong size) */
	uint64_t	written;	/* frames in the file */
	uint64_t	bytes;		/* the file's size so far */
	int64_t		first_us;	/* first frame queued; INT64_MAX: none */
	int64_t		push_ns_total;	/* time spent in rt_keep_push */
	int64_t		push_ns_max;
	int64_t		writer_cpu_ns;	/* the writer thread's CPU time */
	size_t		queue_bytes;	/* the queue's capacity */
	size_t		queue_peak;	/* most bytes it ever held */
	int		error;		/* 0, or the write error (-ENOSPC, ...) */
};

/* Creates path (truncating it) as an .rtv with header h, allocates a
 * queue of queue_bytes (raised to four times max_frame if smaller) and
 * starts the writer thread (every signal blocked). Frames stamped before
 * from_us are ignored. 0, -EINVAL (bad header, max_frame 0), -ENOMEM,
 * -errno from creating the file or the thread. */
int rt_keep_new(const char *path, const struct rt_rtv_header *h,
		size_t queue_bytes, size_t max_frame, int64_t from_us,
		rt_keep **ret);

/* Producer: copies f (data included) into the queue, or counts it
 * dropped. Never blocks on I/O. One producer thread at a time. */
void rt_keep_push(rt_keep *k, const struct rt_frame *f);

/* Owner: frames stamped up to ts_us may be written. Never lowers. */
void rt_keep_commit(rt_keep *k, int64_t ts_us);

/* First frame queued (INT64_MAX until one is): samples whose earlier
 * frame precedes it have no frames in the file. Any thread. */
int64_t rt_keep_first_us(rt_keep *k);

/* 0, or the write error that stopped the writing. Any thread. */
int rt_keep_error(rt_keep *k);

void rt_keep_get_stats(rt_keep *k, struct rt_keep_stats *ret);

/* Once no push can come any more: writes the committed frames, drops the
 * rest, finishes the file (frame count, fsync of the file and its
 * directory), joins the writer and frees k; *ret (may be NULL) gets the
 * final counts. 0; -ENODATA when no frame was committed (nothing to
 * keep); or the write error. On any failure the file is removed. */
int rt_keep_finish(rt_keep *k, struct rt_keep_stats *ret);

/* Discards everything: stops the writer, removes the file, frees k.
 * NULL does nothing. */
void rt_keep_abort(rt_keep *k);

#endif
