/* rtv.h: the recorded-take container (.rtv): the raw frames a camera gave,
 * in its own format, with their timestamps and sequence numbers, so a take
 * can be replayed later through the virtual V4L2 device or read as a file.
 *
 * Layout (little-endian): a 32-byte header
 *   "RTV1" magic, u32 pixfmt (enum rt_pixfmt), u32 width, u32 height,
 *   u32 fps_num, u32 fps_den, u64 frame count (0 while writing);
 * then per frame a 24-byte record header
 *   i64 ts_us, u32 sequence, u32 flags, u32 size, u32 crc32 of the bytes,
 * followed by size bytes. A truncated last frame (crash while writing) is
 * detected by its size/crc and dropped on read, never returned. */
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

int rt_rtv_open(const char *path, rt_rtv_reader **ret);
const struct rt_rtv_header *rt_rtv_header(const rt_rtv_reader *r);
/* Next frame; *ret_frame valid until the next call. 0, -EPIPE at the end,
 * RT_EINPUT (corrupt). */
int rt_rtv_next(rt_rtv_reader *r, struct rt_frame *ret_frame);
int rt_rtv_rewind(rt_rtv_reader *r);
void rt_rtv_close(rt_rtv_reader *r);

int rt_rtv_create(const char *path, const struct rt_rtv_header *h,
		  rt_rtv_writer **ret);
int rt_rtv_append(rt_rtv_writer *w, const struct rt_frame *f);
/* Writes the frame count, fsyncs and closes. */
int rt_rtv_finish(rt_rtv_writer *w);
void rt_rtv_abort(rt_rtv_writer *w);

#endif
