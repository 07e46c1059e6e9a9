/* decode.c: camera frames (MJPEG, YUYV, GRAY) to the gray analysis image
 * (decode.h).
 *
 * MJPEG: TurboJPEG decodes straight to gray (only the luma component goes
 * through the IDCT) at the smallest of its scaling factors m/8 that keeps
 * both sides at least the analysis size: 1280x720 -> 320x180 decodes at
 * 1/4 with no further pass. When the scaled size is not the analysis size,
 * an area (box) reduction follows. YUYV takes every other byte (Y) and
 * box-reduces; GRAY box-reduces only.
 *
 * The box reduction is separable and area-exact: output pixel (ox, oy)
 * averages the source rectangle it covers, partial pixels at its borders
 * weighted by their covered fraction. Weights are 8-bit fixed point per
 * axis, each output's weights summing to exactly 256, so a uniform image
 * stays uniform and integer ratios (the usual case) are exact averages
 * with rounding. Rows are accumulated first (a contiguous, vectorizable
 * pass over the source), then columns, from one row of uint32 sums.
 *
 * Layout: everything (scaled-decode buffer, sums, weight tables, output)
 * is allocated in rt_decoder_new for one input size and format; a frame
 * allocates nothing of ours (libjpeg's own per-image pools are malloc'd and
 * freed inside TurboJPEG, reused by glibc from the second frame on).
 * Costs per frame: MJPEG, the scaled decode (entropy decoding of the whole
 * stream dominates); YUYV/GRAY, one multiply-add per source pixel plus
 * out_w * out_h * taps.
 * Limits: out_w <= in_w, out_h <= in_h, sides up to 16384.
 *
 * JPEG damage: a frame without its end-of-image marker near its end
 * (truncated in transfer) is refused before decoding. TurboJPEG's fatal
 * errors are refused; its warnings (e.g. "extraneous bytes before marker",
 * common with webcams whose images are otherwise complete) are tolerated
 * and counted (rt_decoder_warnings). */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include <turbojpeg.h>

#include "base/rt_err.h"
#include "vision/decode.h"

#define MAX_SIDE	16384u
#define WEIGHT_ONE	256u	/* fixed-point 1.0 of one axis' weights */

/* Area weights of one axis, from n_in source samples to n_out. */
struct axis {
	uint32_t	*first;		/* n_out: first source sample */
	uint16_t	*w;		/* n_out * taps weights, summing to 256 */
	uint32_t	taps;		/* weights per output (max over outputs) */
};

struct rt_decoder {
	enum rt_decode_fmt	fmt;
	uint32_t	in_w;
	uint32_t	in_h;
	uint32_t	mid_w;		/* after the scaled decode (MJPEG), else in */
	uint32_t	mid_h;
	uint32_t	out_w;
	uint32_t	out_h;
	tjhandle	tj;		/* MJPEG only */
	uint8_t		*mid;		/* scaled decode, NULL if mid == out */
	uint32_t	*sums;		/* mid_w row sums */
	struct axis	ax;
	struct axis	ay;
	int		identity;	/* mid == out: no reduction pass */
	uint64_t	warnings;	/* JPEG warnings tolerated */
	struct rt_gray	img;
};

/* ---- area weights ---- */

static void axis_free(struct axis *a)
{
	free(a->first);
	free(a->w);
}

/* Output i covers source [i * n_in / n_out, (i + 1) * n_in / n_out).
 * Working in units of 1/n_out source pixels keeps every boundary an
 * integer. Weights are differences of rounded cumulative coverage, so
 * they sum to exactly WEIGHT_ONE per output. */
static int axis_init(struct axis *a, uint32_t n_in, uint32_t n_out)
{
	a->taps = (n_in + n_out - 1) / n_out + 1;
	a->first = calloc(n_out, sizeof(*a->first));
	a->w = calloc((size_t)n_out * a->taps, sizeof(*a->w));
	if (!a->first || !a->w)
		return -ENOMEM;
	for (uint32_t i = 0; i < n_out; i++) {
		uint64_t lo = (uint64_t)i * n_in, hi = lo + n_in;
		uint32_t j0 = (uint32_t)(lo / n_out);
		uint32_t prev = 0;

		a->first[i] = j0;
		for (uint32_t k = 0; k < a->taps; k++) {
			uint64_t end = (uint64_t)(j0 + k + 1) * n_out;
			uint64_t covered = (end < hi ? end : hi) - lo;
			uint32_t cum = (uint32_t)((covered * WEIGHT_ONE +
						   n_in / 2) / n_in);

			a->w[(size_t)i * a->taps + k] = (uint16_t)(cum - prev);
			prev = cum;
			if (end >= hi)
				break;
		}
	}
	return 0;
}

/* ---- box reduction ---- */

/* sums[x] += w * row[x * step]: step is a constant at each call site, so
 * each loop is vectorized for it. */
static void add_row_1(uint32_t *sums, const uint8_t *row, uint32_t n,
		      uint32_t w)
{
	for (uint32_t x = 0; x < n; x++)
		sums[x] += w * row[x];
}

static void add_row_2(uint32_t *sums, const uint8_t *row, uint32_t n,
		      uint32_t w)
{
	for (uint32_t x = 0; x < n; x++)
		sums[x] += w * row[2 * (size_t)x];
}

/* One output row from the row sums: weights total 256 * 256. */
static void reduce_columns(const struct rt_decoder *d, uint8_t *out)
{
	const struct axis *a = &d->ax;

	for (uint32_t ox = 0; ox < d->out_w; ox++) {
		const uint32_t *s = d->sums + a->first[ox];
		const uint16_t *w = a->w + (size_t)ox * a->taps;
		uint32_t n = a->taps, acc = 0;

		/* The last taps may fall past the row: their weight is 0,
		 * but they must not be read. */
		if (a->first[ox] + n > d->mid_w)
			n = d->mid_w - a->first[ox];
		for (uint32_t k = 0; k < n; k++)
			acc += w[k] * s[k];
		out[ox] = (uint8_t)((acc + 32768u) >> 16);
	}
}

/* src: mid_w x mid_h samples, step bytes apart, stride bytes a row. */
static void reduce(struct rt_decoder *d, const uint8_t *src, uint32_t step,
		   size_t stride)
{
	const struct axis *a = &d->ay;

	for (uint32_t oy = 0; oy < d->out_h; oy++) {
		const uint16_t *w = a->w + (size_t)oy * a->taps;

		memset(d->sums, 0, d->mid_w * sizeof(*d->sums));
		for (uint32_t k = 0; k < a->taps; k++) {
			uint32_t y = a->first[oy] + k;
			const uint8_t *row = src + (size_t)y * stride;

			if (y >= d->mid_h || w[k] == 0)
				continue;
			if (step == 1)
				add_row_1(d->sums, row, d->mid_w, w[k]);
			else
				add_row_2(d->sums, row, d->mid_w, w[k]);
		}
		reduce_columns(d, d->img.data + (size_t)oy * d->out_w);
	}
}

/* Plain copy when no reduction is needed (rows may be padded). */
static void copy_plane(struct rt_decoder *d, const uint8_t *src,
		       size_t stride)
{
	for (uint32_t y = 0; y < d->out_h; y++)
		memcpy(d->img.data + (size_t)y * d->out_w,
		       src + (size_t)y * stride, d->out_w);
}

/* ---- JPEG ---- */

/* The smallest TurboJPEG scale (at most 1) whose output is still at least
 * out_w x out_h. Scale 1 always qualifies. */
static void pick_scale(struct rt_decoder *d)
{
	int n = 0;
	const tjscalingfactor *sf = tjGetScalingFactors(&n);

	d->mid_w = d->in_w;
	d->mid_h = d->in_h;
	for (int i = 0; sf && i < n; i++) {
		uint32_t w, h;

		if (sf[i].num > sf[i].denom)
			continue;
		w = (uint32_t)TJSCALED((int)d->in_w, sf[i]);
		h = (uint32_t)TJSCALED((int)d->in_h, sf[i]);
		if (w >= d->out_w && h >= d->out_h &&
		    (uint64_t)w * h < (uint64_t)d->mid_w * d->mid_h) {
			d->mid_w = w;
			d->mid_h = h;
		}
	}
}

/* A JPEG stream starts with SOI and ends with EOI (FF D9). A missing EOI
 * means the transfer was cut short: libjpeg would only warn and fill the
 * rest with gray, which the flow would read as a sudden motion. Cameras
 * pad the buffer after the EOI, with zeros (any amount) or a few stale
 * bytes; capture/check.c takes an EOI within its last RT_JPEG_EOI_WINDOW
 * bytes as whole, and a frame it hands on as whole must not be refused
 * here (vision/ cannot include capture/: the window is repeated). Scan
 * data stuffs every FF with 00, so an FF D9 there is the real EOI. */
#define EOI_WINDOW	1024u

static int jpeg_complete(const uint8_t *p, size_t n)
{
	size_t lo;

	if (n < 4 || p[0] != 0xff || p[1] != 0xd8)
		return 0;
	while (n > 2 && p[n - 1] == 0)
		n--;
	lo = n > EOI_WINDOW ? n - EOI_WINDOW : 2;
	for (size_t i = n - 1; i > lo; i--)
		if (p[i] == 0xd9 && p[i - 1] == 0xff)
			return 1;
	return 0;
}

static int decode_jpeg(struct rt_decoder *d, const uint8_t *data,
		       size_t size)
{
	uint8_t *dst = d->identity ? d->img.data : d->mid;
	int w = 0, h = 0, sub = 0, cs = 0;

	if (!jpeg_complete(data, size))
		return RT_EINPUT;
	if (tjDecompressHeader3(d->tj, data, (unsigned long)size, &w, &h,
				&sub, &cs) < 0 ||
	    (uint32_t)w != d->in_w || (uint32_t)h != d->in_h)
		return RT_EINPUT;
	if (tjDecompress2(d->tj, data, (unsigned long)size, dst,
			  (int)d->mid_w, (int)d->mid_w, (int)d->mid_h,
			  TJPF_GRAY, TJFLAG_FASTDCT) < 0) {
		if (tjGetErrorCode(d->tj) != TJERR_WARNING)
			return RT_EINPUT;
		d->warnings++;
	}
	if (!d->identity)
		reduce(d, d->mid, 1, d->mid_w);
	return 0;
}

/* ---- raw formats ---- */

static int decode_raw(struct rt_decoder *d, const uint8_t *data, size_t size,
		      uint32_t stride)
{
	uint32_t bpp = d->fmt == RT_DECODE_YUYV ? 2 : 1;
	size_t row = (size_t)d->in_w * bpp;

	if (stride == 0)
		stride = (uint32_t)row;
	if (stride < row ||
	    size < (size_t)stride * (d->in_h - 1) + row)
		return RT_EINPUT;
	if (d->identity && bpp == 1)
		copy_plane(d, data, stride);
	else
		reduce(d, data, bpp, stride);
	return 0;
}

/* ---- public ---- */

static int check_sizes(enum rt_decode_fmt fmt, uint32_t in_w, uint32_t in_h,
		       uint32_t out_w, uint32_t out_h)
{
	if (fmt != RT_DECODE_MJPEG && fmt != RT_DECODE_YUYV &&
	    fmt != RT_DECODE_GRAY)
		return -EINVAL;
	if (in_w == 0 || in_h == 0 || out_w == 0 || out_h == 0 ||
	    in_w > MAX_SIDE || in_h > MAX_SIDE || out_w > in_w ||
	    out_h > in_h)
		return -EINVAL;
	return 0;
}

static int alloc_buffers(struct rt_decoder *d)
{
	int r;

	d->identity = d->mid_w == d->out_w && d->mid_h == d->out_h;
	d->img.data = malloc((size_t)d->out_w * d->out_h);
	if (!d->img.data)
		return -ENOMEM;
	if (d->identity && d->fmt != RT_DECODE_YUYV)
		return 0;
	if (d->fmt == RT_DECODE_MJPEG) {
		d->mid = malloc((size_t)d->mid_w * d->mid_h);
		if (!d->mid)
			return -ENOMEM;
	}
	d->sums = malloc(d->mid_w * sizeof(*d->sums));
	if (!d->sums)
		return -ENOMEM;
	r = axis_init(&d->ax, d->mid_w, d->out_w);
	if (r == 0)
		r = axis_init(&d->ay, d->mid_h, d->out_h);
	return r;
}

int rt_decoder_new(enum rt_decode_fmt fmt, uint32_t in_w, uint32_t in_h,
		   uint32_t out_w, uint32_t out_h, rt_decoder **ret)
{
	struct rt_decoder *d;
	int r = check_sizes(fmt, in_w, in_h, out_w, out_h);

	if (r < 0)
		return r;
	d = calloc(1, sizeof(*d));
	if (!d)
		return -ENOMEM;
	*d = (struct rt_decoder){ .fmt = fmt, .in_w = in_w, .in_h = in_h,
				  .mid_w = in_w, .mid_h = in_h,
				  .out_w = out_w, .out_h = out_h };
	d->img.width = out_w;
	d->img.height = out_h;
	if (fmt == RT_DECODE_MJPEG) {
		d->tj = tjInitDecompress();
		if (!d->tj) {
			free(d);
			return -ENOMEM;
		}
		pick_scale(d);
	}
	r = alloc_buffers(d);
	if (r < 0) {
		rt_decoder_free(d);
		return r;
	}
	*ret = d;
	return 0;
}

void rt_decoder_free(rt_decoder *d)
{
	if (!d)
		return;
	if (d->tj)
		tjDestroy(d->tj);
	axis_free(&d->ax);
	axis_free(&d->ay);
	free(d->sums);
	free(d->mid);
	free(d->img.data);
	free(d);
}

int rt_decoder_run(rt_decoder *d, const uint8_t *data, size_t size,
		   uint32_t stride, const struct rt_gray **ret)
{
	int r;

	if (!d || !data || !ret)
		return -EINVAL;
	if (d->fmt == RT_DECODE_MJPEG)
		r = decode_jpeg(d, data, size);
	else
		r = decode_raw(d, data, size, stride);
	if (r < 0)
		return r;
	*ret = &d->img;
	return 0;
}

void rt_decoder_scaled_size(const rt_decoder *d, uint32_t *ret_w,
			    uint32_t *ret_h)
{
	*ret_w = d->mid_w;
	*ret_h = d->mid_h;
}

uint64_t rt_decoder_warnings(const rt_decoder *d)
{
	return d->warnings;
}
