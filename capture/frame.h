/* frame.h: one captured frame as it leaves a capture backend: the bytes in
 * the camera's format (borrowed), its size and format, and the driver's
 * timestamp and sequence number. */
#ifndef RT_CAPTURE_FRAME_H
#define RT_CAPTURE_FRAME_H

#include <stddef.h>
#include <stdint.h>

enum rt_pixfmt {
	RT_PIX_MJPEG = 0,	/* one JPEG image per frame */
	RT_PIX_YUYV,		/* packed 4:2:2, 2 bytes a pixel */
	RT_PIX_GRAY,		/* 8-bit luma (video files, tests) */
};

enum {
	RT_FRAME_ERROR = 1u << 0,	/* the driver flagged it (V4L2_BUF_FLAG_ERROR) */
};

struct rt_frame {
	const uint8_t	*data;		/* borrowed until released */
	size_t		size;		/* bytes used */
	uint32_t	width;
	uint32_t	height;
	uint32_t	stride;		/* bytes per row; 0 for MJPEG */
	enum rt_pixfmt	fmt;
	int64_t		ts_us;		/* CLOCK_MONOTONIC, microseconds */
	uint32_t	sequence;	/* driver sequence number */
	uint32_t	flags;		/* RT_FRAME_* */
};

const char *rt_pixfmt_name(enum rt_pixfmt f);	/* "mjpeg", "yuyv", "gray" */

#endif
