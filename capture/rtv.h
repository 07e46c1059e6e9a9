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
 * detected by its size/crc and dropped on read, never returned; a bad
 * frame anywhere else, or a finished take shorter than its count, is
 * corruption (RT_EINPUT). Readers see the file as it was at open. */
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

typedef struct rt_rtv_reader rt_rtv_reader;
typedef struct rt_rtv_writer rt_rtv_writer;

/* 0, -errno from open, RT_EINPUT (not an .rtv, or a bad header). */
int rt_rtv_open(const char *path, rt_rtv_reader **ret);
/* The header alone (32 bytes read, no buffer), checked as rt_rtv_open
 * does: a cheap look at many takes. 0, -errno, RT_EINPUT. */
int rt_rtv_probe(const char *path, struct rt_rtv_header *ret);
/* n_frames is 0 for a take whose writer never finished. */
const struct rt_rtv_header *rt_rtv_header(const rt_rtv_reader *r);
/* Next frame; *ret_frame (data included) valid until the next call or
 * close. 0, -EPIPE at the end, RT_EINPUT (corrupt), -EIO, -ENOMEM. */
int rt_rtv_next(rt_rtv_reader *r, struct rt_frame *ret_frame);
int rt_rtv_rewind(rt_rtv_reader *r);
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
