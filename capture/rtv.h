/* rtv.h: the recorded-take container (.rtv): the raw frames a camera gave,
 * in its own format, with their timestamps and sequence numbers, so a take
 * can be replayed later through the virtual V4L2 device or read as a file.
 *
 * Layout (little-endian): a 32-byte header
 *   "RTV1" magic, u32 pixfmt (enum rt_pixfmt), u32 width, u32 height,
 *   u32 fps_num, u32 fps_den, u64 frame count (0 while writing);
 * then per frame a 24-byte record header
 *   i64 ts_us, u32 sequence, u32 flags, u32 size, u32 crc32 of the bytes,
 * followed by size bytes. CRC32 is zlib's (IEEE 802.3). Raw formats hold
 * exactly width*height*bpp bytes a frame (YUYV 2, GRAY 1).
 * A truncated last frame (crash while writing: the count is still 0) is
 * detected by its size/crc and dropped on read, never returned. Elsewhere
 * a record failing its CRC, or whose size does not fit the format, is
 * skipped once and counted (rt_rtv_stats), the records after it read on;
 * a finished take shorter than its count (a half-copied file) gives the
 * frames it holds, then one RT_EINPUT with stats.missing set. Every call
 * of rt_rtv_next moves the reader on or ends it: a loop over it ends after
 * at most (file size - 32) / 24 + 2 calls whatever it does with errors.
 * Readers see the file as it was at open. */
#ifndef RT_CAPTURE_RTV_H
#define RT_CAPTURE_RTV_H

#include <stdint.h>
#include <stdio.h>

#include "capture/frame.h"

#define RT_RTV_MAX_FRAME	((uint32_t)64 << 20)	/* bytes, per frame */

struct rt_rtv_header {
	enum rt_pixfmt	fmt;
	uint32_t	width;
	uint32_t	height;
	uint32_t	fps_num;
	uint32_t	fps_den;
	uint64_t	n_frames;
};

/* What a reader met since open (or the last rewind). */
struct rt_rtv_stats {
	uint64_t	skipped;	/* damaged records skipped (CRC, size) */
	uint64_t	missing;	/* frames the header counts past the file's end */
	int		short_count;	/* at open: the file is too small for the count */
	int		torn;		/* an unfinished take's torn last record dropped */
};

typedef struct rt_rtv_reader rt_rtv_reader;
typedef struct rt_rtv_writer rt_rtv_writer;

/* Opened through base/rt_file.h (no wait on a FIFO). 0, -errno from open,
 * -EISDIR or RT_ENOTREG (a directory, FIFO or device: refused before any
 * read), RT_EINPUT (not an .rtv, or a bad header). A finished
 * take too short for its count opens (stats.short_count): its frames are
 * read, then the shortfall reported. */
int rt_rtv_open(const char *path, rt_rtv_reader **ret);
/* The header alone (32 bytes read, no buffer), checked as rt_rtv_open
 * does and against the file's size (a finished take too short for its
 * count is RT_EINPUT here): a cheap look at many takes. 0, -errno,
 * -EISDIR, RT_ENOTREG, RT_EINPUT. */
int rt_rtv_probe(const char *path, struct rt_rtv_header *ret);
/* n_frames is 0 for a take whose writer never finished. */
const struct rt_rtv_header *rt_rtv_header(const rt_rtv_reader *r);
/* Next frame; *ret_frame (data included) valid until the next call or
 * close. 0; -EPIPE at the end (and on every call after any other error
 * but a skip); RT_EINPUT: a damaged record skipped (stats.skipped: call
 * again for the next one) or the take cut short (stats.missing: the end);
 * -EIO, -ENOMEM (the reader ends). */
int rt_rtv_next(rt_rtv_reader *r, struct rt_frame *ret_frame);
const struct rt_rtv_stats *rt_rtv_stats(const rt_rtv_reader *r);
int rt_rtv_rewind(rt_rtv_reader *r);	/* to the first frame, stats cleared */
void rt_rtv_close(rt_rtv_reader *r);	/* NULL does nothing */

/* Creates or truncates path; h->n_frames is ignored. -EINVAL (bad header:
 * unknown format, zero or odd-width YUYV size, zero rate), -errno. */
int rt_rtv_create(const char *path, const struct rt_rtv_header *h,
		  rt_rtv_writer **ret);
/* Buffered (1 MiB); copies f->data. -EINVAL when the frame's format, size
 * or byte count does not fit the header; after a write error every call
 * returns -EIO (finish still closes). */
int rt_rtv_append(rt_rtv_writer *w, const struct rt_frame *f);
/* Flushes, writes the frame count, fsyncs the file and its directory,
 * closes and frees w in every case. 0 or -errno. */
int rt_rtv_finish(rt_rtv_writer *w);
/* Discards the take: closes, removes the file, frees w. NULL does nothing. */
void rt_rtv_abort(rt_rtv_writer *w);

/* A frame rate as the header's fraction: the first convergent of its
 * continued fraction within 1e-9 of it (denominator at most 100000), so
 * a rate known as a double (59.94005994...) comes back as the driver's
 * 60000/1001 and a replay keeps its exact period. fps <= 0 gives 30/1. */
void rt_rtv_rate(double fps, uint32_t *ret_num, uint32_t *ret_den);

#endif
