/* fuzz_rtv.c: libFuzzer target for capture/rtv.c's reader over whole .rtv
 * files (recorded takes: frames.rtv of a kept take, take.import of a
 * .rtv, retimectl signal, the virtual camera's source).
 *
 * The input is the file, written to a memfd and opened by path
 * (/proc/self/fd/N) as every caller opens a take. Checks what rtv.h
 * promises:
 *   - progress: a loop calling rt_rtv_next until -EPIPE, whatever the
 *     other codes, ends within (size - 32) / 24 + 2 calls, and an ended
 *     reader stays ended;
 *   - every frame returned fits the header (format, size, dimensions,
 *     a raw frame exactly one picture) and a finished take gives at most
 *     its count;
 *   - stats: missing only for a finished take, never more than its count;
 *   - probe agrees with open on the header; rewind reads the same frames.
 * Cost: two passes over the input (one CRC each per record) plus the
 * resync searches, bounded by the input's size. */
#include <errno.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "capture/rtv.h"
#include "fuzz/fuzz.h"

static int fd = -1;
static char path[64];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc;
	(void)argv;
	fd = memfd_create("frames.rtv", MFD_CLOEXEC);
	if (fd < 0)
		abort();
	snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
	return 0;
}

static void put(const void *data, size_t size)
{
	if (ftruncate(fd, 0) < 0 ||
	    (size && pwrite(fd, data, size, 0) != (ssize_t)size))
		abort();
}

static void check_frame(const struct rt_rtv_header *h,
			const struct rt_frame *f)
{
	uint64_t px = (uint64_t)h->width * h->height;

	FUZZ_CHECK(f->data && f->size > 0 && f->size <= RT_RTV_MAX_FRAME);
	FUZZ_CHECK(f->fmt == h->fmt && f->width == h->width &&
		   f->height == h->height);
	if (h->fmt == RT_PIX_YUYV)
		FUZZ_CHECK(f->size == 2 * px && f->stride == 2 * h->width);
	if (h->fmt == RT_PIX_GRAY)
		FUZZ_CHECK(f->size == px && f->stride == h->width);
}

/* One pass to the end: frames returned, first and last sequence. */
struct pass {
	uint64_t	frames;
	uint32_t	first_seq, last_seq;
};

static struct pass read_pass(rt_rtv_reader *r, size_t size)
{
	const struct rt_rtv_header *h = rt_rtv_header(r);
	uint64_t bound = (size - 32) / 24 + 2, calls = 0;
	struct pass p = { 0 };
	struct rt_frame f;
	int e;

	while ((e = rt_rtv_next(r, &f)) != -EPIPE) {
		FUZZ_CHECK(++calls <= bound);
		FUZZ_CHECK(e == 0 || e == RT_EINPUT || e == -EIO ||
			   e == -ENOMEM);
		if (e < 0)
			continue;	/* as a careless caller would */
		check_frame(h, &f);
		if (!p.frames)
			p.first_seq = f.sequence;
		p.last_seq = f.sequence;
		p.frames++;
	}
	FUZZ_CHECK(rt_rtv_next(r, &f) == -EPIPE);
	FUZZ_CHECK(!h->n_frames || p.frames <= h->n_frames);
	return p;
}

/* Field by field: the struct has padding. */
static int same_header(const struct rt_rtv_header *a,
		       const struct rt_rtv_header *b)
{
	return a->fmt == b->fmt && a->width == b->width &&
	       a->height == b->height && a->fps_num == b->fps_num &&
	       a->fps_den == b->fps_den && a->n_frames == b->n_frames;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct rt_rtv_header ph;
	const struct rt_rtv_stats *st;
	rt_rtv_reader *r = NULL;
	struct pass a, b;
	int pe, e;

	put(data, size);
	pe = rt_rtv_probe(path, &ph);
	e = rt_rtv_open(path, &r);
	FUZZ_CHECK(e == 0 || e == RT_EINPUT);
	if (e < 0) {
		FUZZ_CHECK(pe == RT_EINPUT && !r);
		return 0;
	}
	FUZZ_CHECK(pe == 0 || pe == RT_EINPUT);
	if (pe == 0)
		FUZZ_CHECK(same_header(&ph, rt_rtv_header(r)));
	else	/* probe refuses what open reads: a take too short for its count */
		FUZZ_CHECK(rt_rtv_stats(r)->short_count);
	a = read_pass(r, size);
	st = rt_rtv_stats(r);
	FUZZ_CHECK(!st->missing || rt_rtv_header(r)->n_frames);
	FUZZ_CHECK(st->missing <= rt_rtv_header(r)->n_frames);
	FUZZ_CHECK(rt_rtv_rewind(r) == 0);
	b = read_pass(r, size);
	FUZZ_CHECK(a.frames == b.frames && a.first_seq == b.first_seq &&
		   a.last_seq == b.last_seq);
	rt_rtv_close(r);
	return 0;
}
