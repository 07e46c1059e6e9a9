/* decode.h: camera frames to the analysis image, straight to its size.
 * MJPEG through TurboJPEG with scaled decoding (the largest 1/2^k scale
 * that is still at least the analysis size, then a box reduction); YUYV by
 * taking Y and box-averaging. All buffers are allocated at creation for a
 * given input size and format; decoding allocates nothing.
 *
 * Depends only on base/ and libjpeg-turbo; knows nothing of capture/, so
 * it takes the raw bytes and their format. */
#ifndef RT_VISION_DECODE_H
#define RT_VISION_DECODE_H

#include <stddef.h>
#include <stdint.h>

#include "vision/image.h"

typedef struct rt_decoder rt_decoder;

enum rt_decode_fmt {
	RT_DECODE_MJPEG = 0,	/* same values as enum rt_pixfmt */
	RT_DECODE_YUYV,
	RT_DECODE_GRAY,
};

/* in_w x in_h frames of fmt to out_w x out_h gray (out no larger than in).
 * 0, -EINVAL, -ENOMEM. */
int rt_decoder_new(enum rt_decode_fmt fmt, uint32_t in_w, uint32_t in_h,
		   uint32_t out_w, uint32_t out_h, rt_decoder **ret);
void rt_decoder_free(rt_decoder *d);

/* Decodes one frame into the decoder's image (*ret valid until the next
 * call). 0, RT_EINPUT (corrupt or truncated JPEG, wrong size), -EINVAL. */
int rt_decoder_run(rt_decoder *d, const uint8_t *data, size_t size,
		   uint32_t stride, const struct rt_gray **ret);

#endif
