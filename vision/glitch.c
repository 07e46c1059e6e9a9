/* glitch.c: see glitch.h. Each 8x8 block is sampled on a 2-pixel grid (16
 * of its pixels: a fourth of the work, the same verdicts on the clips
 * measured); integer sums throughout. */
#include <stdint.h>
#include <stdlib.h>

#include "vision/glitch.h"

#define BLOCK		8
#define STEP		2	/* every other pixel of every other row */
#define N_BLOCK		((BLOCK / STEP) * (BLOCK / STEP))
#define A_MIN		10	/* grey levels, mean over a block */
#define A_OVER_B	2
#define A_MARGIN	3
#define ALONE_PCT	35
#define ALONE_OVER_MOVING 2

/* Mean over the sampled pixels, in grey levels x 16. */
static int32_t mean16(const struct rt_gray *g)
{
	uint64_t s = 0, n = 0;

	for (uint32_t y = 0; y < g->height; y += STEP) {
		const uint8_t *row = g->data + (size_t)y * g->width;

		for (uint32_t x = 0; x < g->width; x += STEP)
			s += row[x];
		n += (g->width + STEP - 1) / STEP;
	}
	return (int32_t)(s * 16 / n);
}

struct counts {
	unsigned alone;
	unsigned moving;
	unsigned blocks;
};

/* One block at (x0, y0), sampled; values in grey levels x 16, means taken
 * off. Sums stay under 2^22. */
static void block(const struct rt_gray *p, const struct rt_gray *c,
		  const struct rt_gray *n, const int32_t mean[3],
		  uint32_t x0, uint32_t y0, struct counts *k)
{
	int32_t a = 0, b = 0;

	for (uint32_t y = y0; y < y0 + BLOCK; y += STEP) {
		const uint8_t *rp = p->data + (size_t)y * p->width;
		const uint8_t *rc = c->data + (size_t)y * c->width;
		const uint8_t *rn = n->data + (size_t)y * n->width;

		for (uint32_t x = x0; x < x0 + BLOCK; x += STEP) {
			int32_t vp = 16 * rp[x] - mean[0];
			int32_t vc = 16 * rc[x] - mean[1];
			int32_t vn = 16 * rn[x] - mean[2];

			a += abs(2 * vc - vp - vn);	/* 2 x |c - (p + n) / 2| */
			b += abs(vn - vp);
		}
	}
	/* Means over the block's samples, in grey levels: a / (2 * 16 * N). */
	a /= 2;
	k->blocks++;
	if (a <= A_MIN * 16 * N_BLOCK)
		return;
	if (a > A_OVER_B * b + A_MARGIN * 16 * N_BLOCK)
		k->alone++;
	else
		k->moving++;
}

int rt_glitch_frame(const struct rt_gray *prev, const struct rt_gray *cur,
		    const struct rt_gray *next)
{
	struct counts k = { 0 };
	int32_t mean[3];

	if (cur->width != prev->width || cur->height != prev->height ||
	    cur->width != next->width || cur->height != next->height ||
	    cur->width < BLOCK || cur->height < BLOCK)
		return 0;
	mean[0] = mean16(prev);
	mean[1] = mean16(cur);
	mean[2] = mean16(next);
	for (uint32_t y = 0; y + BLOCK <= cur->height; y += BLOCK)
		for (uint32_t x = 0; x + BLOCK <= cur->width; x += BLOCK)
			block(prev, cur, next, mean, x, y, &k);
	return k.alone * 100 >= ALONE_PCT * k.blocks &&
	       k.alone >= ALONE_OVER_MOVING * k.moving;
}
