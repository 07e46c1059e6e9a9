/* gen_resize.c: separable tent resampling (gen_resize.h).
 * Layout: per axis, for each output index, a run of consecutive source
 * indices and their normalized weights (pixel centres at i + 0.5); an x
 * pass into a float buffer, then a y pass with rounding. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen/gen_resize.h"

static void taps_free(struct gen_taps *t)
{
	free(t->first);
	free(t->count);
	free(t->w);
	memset(t, 0, sizeof(*t));
}

/* Tent of half-width `support` (source pixels) around each output centre
 * mapped into the source; clipped at the borders and renormalized. */
static int taps_init(struct gen_taps *t, int src, int dst)
{
	double scale = (double)src / dst, support = fmax(1.0, scale);

	t->max = (int)ceil(2 * support) + 2;
	t->first = calloc((size_t)dst, sizeof(int));
	t->count = calloc((size_t)dst, sizeof(int));
	t->w = calloc((size_t)dst * t->max, sizeof(float));
	if (!t->first || !t->count || !t->w) {
		taps_free(t);
		return -ENOMEM;
	}
	for (int o = 0; o < dst; o++) {
		double c = (o + 0.5) * scale, sum = 0;
		int a = (int)floor(c - support), b = (int)ceil(c + support);
		float *w = t->w + (size_t)o * t->max;

		a = a < 0 ? 0 : a;
		b = b > src - 1 ? src - 1 : b;
		if (b - a + 1 > t->max)
			b = a + t->max - 1;
		for (int i = a; i <= b; i++) {
			double d = fabs(i + 0.5 - c) / support;
			w[i - a] = (float)(d < 1 ? 1 - d : 0);
			sum += w[i - a];
		}
		for (int i = a; i <= b; i++)
			w[i - a] = sum > 0 ? (float)(w[i - a] / sum) : 0;
		if (sum <= 0)		/* a lone pixel at the border */
			w[(int)fmin(fmax(floor(c), a), b) - a] = 1;
		t->first[o] = a;
		t->count[o] = b - a + 1;
	}
	return 0;
}

int gen_resizer_init(struct gen_resizer *r, int sw, int sh, int dw, int dh,
		     int channels)
{
	memset(r, 0, sizeof(*r));
	if (sw <= 0 || sh <= 0 || dw <= 0 || dh <= 0 || channels < 1 ||
	    channels > 4)
		return -EINVAL;
	r->sw = sw;
	r->sh = sh;
	r->dw = dw;
	r->dh = dh;
	r->ch = channels;
	r->tmp = malloc((size_t)sh * dw * channels * sizeof(float));
	if (!r->tmp || taps_init(&r->x, sw, dw) < 0 ||
	    taps_init(&r->y, sh, dh) < 0) {
		gen_resizer_free(r);
		return -ENOMEM;
	}
	return 0;
}

void gen_resizer_free(struct gen_resizer *r)
{
	taps_free(&r->x);
	taps_free(&r->y);
	free(r->tmp);
	memset(r, 0, sizeof(*r));
}

static void pass_x(const struct gen_resizer *r, const uint8_t *src)
{
	const int ch = r->ch;

	for (int y = 0; y < r->sh; y++) {
		const uint8_t *row = src + (size_t)y * r->sw * ch;
		float *out = r->tmp + (size_t)y * r->dw * ch;
		for (int o = 0; o < r->dw; o++) {
			const float *w = r->x.w + (size_t)o * r->x.max;
			const uint8_t *p = row + (size_t)r->x.first[o] * ch;
			for (int c = 0; c < ch; c++) {
				float acc = 0;
				for (int i = 0; i < r->x.count[o]; i++)
					acc += w[i] * p[i * ch + c];
				out[o * ch + c] = acc;
			}
		}
	}
}

void gen_resize(const struct gen_resizer *r, const uint8_t *src, uint8_t *dst)
{
	const size_t stride = (size_t)r->dw * r->ch;

	pass_x(r, src);
	for (int o = 0; o < r->dh; o++) {
		const float *w = r->y.w + (size_t)o * r->y.max;
		const float *col = r->tmp + (size_t)r->y.first[o] * stride;
		uint8_t *out = dst + (size_t)o * stride;
		for (size_t j = 0; j < stride; j++) {
			float acc = 0;
			for (int i = 0; i < r->y.count[o]; i++)
				acc += w[i] * col[(size_t)i * stride + j];
			out[j] = acc <= 0 ? 0 : acc >= 255 ? 255 :
				 (uint8_t)(acc + 0.5f);
		}
	}
}
