/* gen_out.c: frame encoding, timestamps and previews (gen_out.h).
 * Buffers are allocated once per encoder (tjBufSize for the worst case),
 * so encoding a frame allocates nothing. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cairo.h>
#include <turbojpeg.h>

#include "base/rt_err.h"
#include "gen/gen_out.h"

int gen_enc_init(struct gen_enc *e, enum rt_pixfmt fmt, int w, int h,
		 int quality)
{
	memset(e, 0, sizeof(*e));
	if (w <= 0 || h <= 0 || w % 2 || quality < 1 || quality > 100 ||
	    (fmt != RT_PIX_MJPEG && fmt != RT_PIX_YUYV))
		return -EINVAL;
	e->fmt = fmt;
	e->w = w;
	e->h = h;
	e->quality = quality;
	e->cap = fmt == RT_PIX_MJPEG ? tjBufSize(w, h, TJSAMP_422) :
				       (size_t)w * h * 2;
	e->buf = malloc(e->cap);
	e->chroma = malloc((size_t)(w / 2) * h);
	if (!e->buf || !e->chroma) {
		gen_enc_free(e);
		return -ENOMEM;
	}
	memset(e->chroma, 128, (size_t)(w / 2) * h);
	if (fmt == RT_PIX_MJPEG && !(e->tj = tjInitCompress())) {
		gen_enc_free(e);
		return RT_EINPUT;
	}
	return 0;
}

void gen_enc_free(struct gen_enc *e)
{
	if (e->tj)
		tjDestroy(e->tj);
	free(e->buf);
	free(e->chroma);
	memset(e, 0, sizeof(*e));
}

/* JFIF full-range BT.601. */
static void rgb_to_ycc(const uint8_t *p, double *y, double *cb, double *cr)
{
	*y = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
	*cb = 128 - 0.168736 * p[0] - 0.331264 * p[1] + 0.5 * p[2];
	*cr = 128 + 0.5 * p[0] - 0.418688 * p[1] - 0.081312 * p[2];
}

static uint8_t u8(double v)
{
	return v <= 0 ? 0 : v >= 255 ? 255 : (uint8_t)lrint(v);
}

static void rgb_to_yuyv(const struct gen_enc *e, const uint8_t *rgb)
{
	for (int y = 0; y < e->h; y++) {
		const uint8_t *s = rgb + (size_t)y * e->w * 3;
		uint8_t *d = e->buf + (size_t)y * e->w * 2;
		for (int x = 0; x < e->w; x += 2, s += 6, d += 4) {
			double y0, y1, b0, b1, r0, r1;
			rgb_to_ycc(s, &y0, &b0, &r0);
			rgb_to_ycc(s + 3, &y1, &b1, &r1);
			d[0] = u8(y0);
			d[1] = u8((b0 + b1) / 2);
			d[2] = u8(y1);
			d[3] = u8((r0 + r1) / 2);
		}
	}
}

int gen_enc_rgb(struct gen_enc *e, const uint8_t *rgb,
		const uint8_t **ret_data, size_t *ret_size)
{
	unsigned long size = e->cap;

	if (e->fmt == RT_PIX_YUYV) {
		rgb_to_yuyv(e, rgb);
		size = (unsigned long)e->w * e->h * 2;
	} else if (tjCompress2(e->tj, rgb, e->w, 0, e->h, TJPF_RGB, &e->buf,
			       &size, TJSAMP_422, e->quality,
			       TJFLAG_NOREALLOC) < 0) {
		return RT_EINPUT;
	}
	*ret_data = e->buf;
	*ret_size = size;
	return 0;
}

int gen_enc_gray(struct gen_enc *e, const uint8_t *gray, size_t stride,
		 const uint8_t **ret_data, size_t *ret_size)
{
	const unsigned char *planes[3] = { gray, e->chroma, e->chroma };
	int strides[3] = { (int)stride, e->w / 2, e->w / 2 };
	unsigned long size = e->cap;

	if (e->fmt == RT_PIX_YUYV) {
		for (int y = 0; y < e->h; y++) {
			const uint8_t *s = gray + (size_t)y * stride;
			uint8_t *d = e->buf + (size_t)y * e->w * 2;
			for (int x = 0; x < e->w; x++) {
				d[2 * x] = s[x];
				d[2 * x + 1] = 128;
			}
		}
		size = (unsigned long)e->w * e->h * 2;
	} else if (tjCompressFromYUVPlanes(e->tj, planes, e->w, strides, e->h,
					   TJSAMP_422, &e->buf, &size,
					   e->quality,
					   TJFLAG_NOREALLOC) < 0) {
		return RT_EINPUT;
	}
	*ret_data = e->buf;
	*ret_size = size;
	return 0;
}

int gen_fps_fraction(double fps, uint32_t *num, uint32_t *den)
{
	double ntsc = fps * 1.001;

	if (!(fps > 0 && fps <= 1000))
		return -EINVAL;
	if (fabs(fps - round(fps)) < 1e-6) {
		*num = (uint32_t)lround(fps);
		*den = 1;
	} else if (fabs(ntsc - round(ntsc)) < 1e-3) {
		*num = (uint32_t)lround(ntsc) * 1000;	/* NTSC-style rates */
		*den = 1001;
	} else {
		*num = (uint32_t)lround(fps * 1000);
		*den = 1000;
	}
	return 0;
}

int64_t gen_frame_ts_us(uint64_t k, uint32_t num, uint32_t den)
{
	/* exact integer rounding: k * 1e6 * den / num */
	unsigned __int128 p = (unsigned __int128)k * 1000000u * den;

	return (int64_t)((p + num / 2) / num);
}

int gen_write_png(const char *path, const uint8_t *rgb, int w, int h)
{
	cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
	int stride, r = 0;
	uint8_t *d;

	if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
		cairo_surface_destroy(s);
		return RT_EINPUT;
	}
	cairo_surface_flush(s);
	d = cairo_image_surface_get_data(s);
	stride = cairo_image_surface_get_stride(s);
	for (int y = 0; y < h; y++) {
		uint32_t *row = (uint32_t *)(void *)(d + (size_t)y * stride);
		const uint8_t *p = rgb + (size_t)y * w * 3;
		for (int x = 0; x < w; x++, p += 3)
			row[x] = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
	}
	cairo_surface_mark_dirty(s);
	if (cairo_surface_write_to_png(s, path) != CAIRO_STATUS_SUCCESS)
		r = RT_EINPUT;
	cairo_surface_destroy(s);
	return r;
}
