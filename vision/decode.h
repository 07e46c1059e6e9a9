/* decode.h: camera frames to the analysis image, straight to its size.
 * MJPEG through TurboJPEG with scaled decoding (the strongest of its m/8
 * reductions that still leaves at least the analysis size, then an area
 * box reduction to the exact size); YUYV by taking Y and box-averaging;
 * GRAY by box-averaging. All buffers are allocated at creation for a given
 * input size and format; decoding allocates none of ours.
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
 * call). stride: bytes per row for YUYV/GRAY (0 = packed), ignored for
 * MJPEG. 0, RT_EINPUT (corrupt or truncated JPEG: no end-of-image marker
 * or a fatal TurboJPEG error; a JPEG of another size; a raw frame shorter
 * than its size), -EINVAL. TurboJPEG warnings are tolerated (counted). */
int rt_decoder_run(rt_decoder *d, const uint8_t *data, size_t size,
		   uint32_t stride, const struct rt_gray **ret);

/* Size of the intermediate image: the JPEG's scaled decode (MJPEG), else
 * the input size. For tests and benchmarks. */
void rt_decoder_scaled_size(const rt_decoder *d, uint32_t *ret_w,
			    uint32_t *ret_h);

/* JPEG warnings tolerated since creation (damaged but complete images). */
uint64_t rt_decoder_warnings(const rt_decoder *d);

#endif
