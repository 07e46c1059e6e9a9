/* fuzz_jpeg.c: libFuzzer target for the frame path from camera bytes to
 * the analysis image: capture's whole-frame checks (capture/check.c:
 * rt_jpeg_check, rt_frame_check) and vision/decode.c (TurboJPEG scaled
 * decode, the YUYV/GRAY paths and the area reduction), as the live
 * pipeline and the file importer run them.
 *
 * An input starting with FF D8 is an MJPEG frame: the decoder is made for
 * the size its header names (at most 1920x1088 pixels and 4096 a side, as
 * a camera's would be; else 320x180, which such a frame is not),
 * with an analysis size of up to 320 wide picked from the input's hash.
 * Checks: the decode answers 0 or RT_EINPUT; and a frame capture takes as
 * whole that TurboJPEG decodes with neither error nor warning is not
 * refused by the decoder (the two would disagree about one frame).
 * Any other input is a raw frame: six bytes of geometry (format, size,
 * analysis size, stride), then the pixels. Checks: a frame is decoded
 * exactly when it holds its rows (and always when capture's size check
 * passed it), and a uniform frame of the same geometry decodes to the same
 * uniform image (decode.h: the box weights sum to exactly 256).
 * Cost: one decode per input, two for JPEGs that pass every check. */
#include <errno.h>
#include <string.h>

#include <turbojpeg.h>

#include "base/rt_err.h"
#include "capture/check.h"
#include "fuzz/fuzz.h"
#include "vision/decode.h"

#define MAX_PIXELS	(1920u * 1088u)
#define MAX_SIDE	4096	/* a camera's, well inside the decoder's 16384 */
#define ANALYSIS_W	320u


/* The analysis size the daemon would pick, narrower at times. */
static void out_size(uint32_t w, uint32_t h, uint64_t hash, uint32_t *ow,
		     uint32_t *oh)
{
	uint32_t want = hash % 4 ? ANALYSIS_W : 1 + (uint32_t)(hash >> 8) % ANALYSIS_W;

	*ow = want < w ? want : w;
	*oh = (uint32_t)(((uint64_t)h * *ow + w / 2) / w);
	if (*oh < 1)
		*oh = 1;
	if (*oh > h)
		*oh = h;
}

/* TurboJPEG on its own, full size: 1 when clean (no error, no warning). */
static int tj_clean(tjhandle tj, const uint8_t *data, size_t size, int w,
		    int h)
{
	uint8_t *px = malloc((size_t)w * (size_t)h);
	int ok;

	if (!px)
		abort();
	ok = tjDecompress2(tj, data, (unsigned long)size, px, w, w, h,
			   TJPF_GRAY, TJFLAG_FASTDCT) == 0;
	free(px);
	return ok;
}

/* A TurboJPEG handle of its own per input, as each decoder has: a handle
 * keeps the tables of the JPEGs it read before (an abbreviated stream
 * decodes on them), and one that failed mid-header may refuse the next
 * header, so a shared one made the verdicts depend on earlier inputs. */
static void fuzz_mjpeg(const uint8_t *data, size_t size, uint64_t hash)
{
	struct rt_frame f = { .fmt = RT_PIX_MJPEG, .data = data, .size = size };
	const struct rt_gray *g = NULL;
	int w = 0, h = 0, sub, cs, r, whole = rt_frame_check(&f) == 0;
	uint32_t ow, oh;
	rt_decoder *d;
	tjhandle tj = tjInitDecompress();

	if (!tj)
		abort();
	FUZZ_CHECK(whole == (rt_jpeg_check(data, size) == 0));
	if (tjDecompressHeader3(tj, data, (unsigned long)size, &w, &h, &sub, &cs) < 0 ||
	    w <= 0 || h <= 0 || w > MAX_SIDE || h > MAX_SIDE ||
	    (uint64_t)w * (uint64_t)h > MAX_PIXELS) {
		w = 320;	/* a camera's size; this frame is not it */
		h = 180;
	}
	out_size((uint32_t)w, (uint32_t)h, hash, &ow, &oh);
	FUZZ_CHECK(rt_decoder_new(RT_DECODE_MJPEG, (uint32_t)w, (uint32_t)h, ow, oh,
				  &d) == 0);
	r = rt_decoder_run(d, data, size, 0, &g);
	FUZZ_CHECK(r == 0 || r == RT_EINPUT);
	if (r == 0)
		FUZZ_CHECK(g && g->width == ow && g->height == oh);
	else if (whole && tj_clean(tj, data, size, w, h))
		FUZZ_CHECK(!"capture takes the frame as whole, TurboJPEG decodes it cleanly, the decoder refuses it");
	rt_decoder_free(d);
	tjDestroy(tj);
}

/* ---- raw frames ---- */

struct geom {
	enum rt_decode_fmt fmt;
	uint32_t	w, h, ow, oh, stride;
	size_t		need;		/* bytes of a frame */
};

static void read_geom(const uint8_t *b, struct geom *g)
{
	uint32_t bpp;

	g->fmt = b[0] & 1 ? RT_DECODE_GRAY : RT_DECODE_YUYV;
	bpp = g->fmt == RT_DECODE_YUYV ? 2 : 1;
	g->w = 1 + b[1];
	g->h = 1 + b[2] % 128;
	g->ow = 1 + b[3] % g->w;
	g->oh = 1 + b[4] % g->h;
	/* 0 = packed; else a padded row, as some drivers give. */
	g->stride = b[5] % 4 ? 0 : g->w * bpp + b[5] / 4;
	g->need = (size_t)(g->stride ? g->stride : g->w * bpp) * (g->h - 1) +
		  (size_t)g->w * bpp;
}

static void check_uniform(rt_decoder *d, const struct geom *g, uint8_t v)
{
	uint8_t *px = malloc(g->need);
	const struct rt_gray *img = NULL;

	if (!px)
		abort();
	memset(px, v, g->need);
	FUZZ_CHECK(rt_decoder_run(d, px, g->need, g->stride, &img) == 0);
	for (size_t i = 0; i < (size_t)img->width * img->height; i++)
		FUZZ_CHECK(img->data[i] == v);
	free(px);
}

static void fuzz_raw(const uint8_t *data, size_t size)
{
	const struct rt_gray *img = NULL;
	struct rt_frame f;
	struct geom g;
	rt_decoder *d;
	int r;

	if (size < 6)
		return;
	read_geom(data, &g);
	data += 6;
	size -= 6;
	FUZZ_CHECK(rt_decoder_new(g.fmt, g.w, g.h, g.ow, g.oh, &d) == 0);
	f = (struct rt_frame){ .data = data, .size = size, .width = g.w,
			       .height = g.h, .stride = g.stride,
			       .fmt = (enum rt_pixfmt)g.fmt };
	r = rt_decoder_run(d, data, size, g.stride, &img);
	FUZZ_CHECK(r == 0 || r == RT_EINPUT);
	FUZZ_CHECK((r == 0) == (size >= g.need));
	/* What capture passes as whole, the decoder takes. */
	FUZZ_CHECK(rt_frame_check(&f) < 0 || r == 0);
	if (r == 0)
		FUZZ_CHECK(img->width == g.ow && img->height == g.oh);
	check_uniform(d, &g, size ? data[0] : 0x80);
	rt_decoder_free(d);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size >= 2 && data[0] == 0xff && data[1] == 0xd8)
		fuzz_mjpeg(data, size, fuzz_hash(data, size));
	else
		fuzz_raw(data, size);
	return 0;
}
