/* gen_out.h: what the generator and the converter write: camera-format
 * frames (MJPEG through TurboJPEG at 4:2:2 like a webcam, or packed YUYV),
 * their nominal timestamps, the frame rate as a V4L2-style fraction, and
 * PNG previews (cairo) for looking at frames.
 *
 * Colour: both formats use the JFIF (full-range BT.601) matrix, so the
 * luma a decoder extracts is the same from MJPEG and YUYV of one image, up
 * to JPEG loss: the signal should not depend on the format. */
#ifndef GEN_OUT_H
#define GEN_OUT_H

#include <stddef.h>
#include <stdint.h>

#include "capture/frame.h"

struct gen_enc {
	enum rt_pixfmt	fmt;	/* RT_PIX_MJPEG or RT_PIX_YUYV */
	int		w, h, quality;
	void		*tj;	/* tjhandle */
	uint8_t		*buf;	/* the encoded frame */
	size_t		cap;
	uint8_t		*chroma;	/* neutral planes for gray input */
};

/* w even (4:2:2). 0, -EINVAL, -ENOMEM, RT_EINPUT (TurboJPEG refused). */
int gen_enc_init(struct gen_enc *e, enum rt_pixfmt fmt, int w, int h,
		 int quality);
void gen_enc_free(struct gen_enc *e);

/* Encode an RGB (3 bytes a pixel, packed rows) or gray (stride bytes a
 * row) image of the encoder's size. *ret_data stays valid until the next
 * call; YUYV stride is 2 w. Costs: one TurboJPEG compression (~2-5 ms at
 * 720p) or one pass over the pixels. */
int gen_enc_rgb(struct gen_enc *e, const uint8_t *rgb,
		const uint8_t **ret_data, size_t *ret_size);
int gen_enc_gray(struct gen_enc *e, const uint8_t *gray, size_t stride,
		 const uint8_t **ret_data, size_t *ret_size);

/* Frame rate as num/den: 59.94 -> 60000/1001 (and 29.97, 23.976 alike),
 * an integer rate -> n/1, anything else to 1/1000. -EINVAL if not in
 * (0, 1000]. */
int gen_fps_fraction(double fps, uint32_t *num, uint32_t *den);
/* Timestamp of frame k: k periods, rounded to the microsecond. */
int64_t gen_frame_ts_us(uint64_t k, uint32_t num, uint32_t den);

/* Writes an RGB image as PNG. 0 or RT_EINPUT. */
int gen_write_png(const char *path, const uint8_t *rgb, int w, int h);

#endif
