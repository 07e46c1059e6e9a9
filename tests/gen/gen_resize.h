/* gen_resize.h: image resampling for the converter: separable tent
 * (linear) filter whose support widens with the reduction factor, so it
 * interpolates when enlarging and averages every source pixel when
 * reducing (no aliasing from skipped pixels). 8-bit, 1-4 interleaved
 * channels. Weights are computed once per size pair; resizing a frame
 * allocates nothing. Cost: ~(taps_x + taps_y) multiply-adds per output
 * channel value, e.g. ~10 for 1280 -> 320. */
#ifndef GEN_RESIZE_H
#define GEN_RESIZE_H

#include <stddef.h>
#include <stdint.h>

struct gen_taps {
	int	*first;		/* per output index: first source index */
	int	*count;		/* ... and how many */
	float	*w;		/* per output index: `max` weights */
	int	max;
};

struct gen_resizer {
	int		sw, sh, dw, dh, ch;
	struct gen_taps	x, y;
	float		*tmp;	/* sh rows of dw * ch, after the x pass */
};

/* 0, -EINVAL, -ENOMEM. */
int gen_resizer_init(struct gen_resizer *r, int sw, int sh, int dw, int dh,
		     int channels);
void gen_resizer_free(struct gen_resizer *r);
/* src: sw x sh, packed rows; dst: dw x dh, packed rows. */
void gen_resize(const struct gen_resizer *r, const uint8_t *src, uint8_t *dst);

#endif
