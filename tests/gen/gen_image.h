/* gen_image.h: the generator's working image, 8-bit RGB interleaved
 * (3 bytes a pixel, rows packed: stride = 3 * w), and small pixel helpers.
 * Geometry is expressed in frame-height units (y in [0, 1], x in
 * [0, w / h]) so a scene looks the same at every resolution, only sharper. */
#ifndef GEN_IMAGE_H
#define GEN_IMAGE_H

#include <stddef.h>
#include <stdint.h>

struct gen_image {
	uint8_t	*rgb;
	int	w;
	int	h;
};

/* 0 or -ENOMEM; gen_image_free(NULL-initialized) is a no-op. */
int gen_image_alloc(struct gen_image *im, int w, int h);
void gen_image_free(struct gen_image *im);

static inline uint8_t gen_clamp8(double v)
{
	return v <= 0 ? 0 : v >= 255 ? 255 : (uint8_t)(v + 0.5);
}

/* Blends colour c (0..255 floats) over pixel (x, y) with coverage a. */
static inline void gen_blend(struct gen_image *im, int x, int y,
			     const double c[3], double a)
{
	uint8_t *p = im->rgb + ((size_t)y * (size_t)im->w + (size_t)x) * 3;

	for (int i = 0; i < 3; i++)
		p[i] = gen_clamp8(p[i] + (c[i] - p[i]) * a);
}

static inline double gen_smoothstep(double e0, double e1, double x)
{
	double t = (x - e0) / (e1 - e0);

	t = t < 0 ? 0 : t > 1 ? 1 : t;
	return t * t * (3.0 - 2.0 * t);
}

#endif
