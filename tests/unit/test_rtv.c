/* test_rtv.c: the recorded-take container: round trip, the CRC (zlib's),
 * a crash's torn last frame dropped and never returned, damage elsewhere
 * skipped once and counted (every flipped byte ends the read), a take cut
 * short reported, FIFOs refused, header and frame validation, rewind, abort, the
 * header alone (probe), the header's rate as a fraction. Files
 * live in a fresh temporary directory; takes are small synthetic frames
 * written through the writer, then damaged byte by byte. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "capture/rtv.h"

#define HDR	32
#define REC	24

static char dir[PATH_MAX];

static const char *tmp_path(const char *name)
{
	static char p[PATH_MAX + 64];

	snprintf(p, sizeof(p), "%s/%s", dir, name);
	return p;
}

/* Frame k of a take: k + 1 bytes of (k * 7 + i), so sizes and contents
 * all differ (MJPEG takes any size). */
static void frame_k(uint8_t *buf, int k, struct rt_frame *f)
{
	for (int i = 0; i <= k; i++)
		buf[i] = (uint8_t)(k * 7 + i);
	*f = (struct rt_frame){
		.data = buf, .size = (size_t)k + 1, .width = 8, .height = 4,
		.fmt = RT_PIX_MJPEG, .ts_us = 1000000 + k * 16667,
		.sequence = (uint32_t)(k * 2), .flags = k == 3 ? RT_FRAME_ERROR : 0,
	};
}

static const struct rt_rtv_header mjpeg_hdr = {
	.fmt = RT_PIX_MJPEG, .width = 8, .height = 4, .fps_num = 60,
	.fps_den = 1,
};

static void write_take(const char *path, int n, int finish)
{
	rt_rtv_writer *w;
	uint8_t buf[256];
	struct rt_frame f;

	assert_int_equal(rt_rtv_create(path, &mjpeg_hdr, &w), 0);
	for (int k = 0; k < n; k++) {
		frame_k(buf, k, &f);
		assert_int_equal(rt_rtv_append(w, &f), 0);
	}
	if (finish) {
		assert_int_equal(rt_rtv_finish(w), 0);
		return;
	}
	/* A crash: what was written stays, the count stays 0. Finish, then
	 * zero the count by hand, is the same file. */
	assert_int_equal(rt_rtv_finish(w), 0);
	{
		int fd = open(path, O_WRONLY);
		uint8_t zero[8] = { 0 };

		assert_true(fd >= 0);
		assert_int_equal(pwrite(fd, zero, 8, 24), 8);
		close(fd);
	}
}

/* Reads the whole take: the number of frames, the final return code. */
static int read_all(const char *path, int *ret_n)
{
	rt_rtv_reader *r;
	struct rt_frame f;
	uint8_t want[256];
	int e;
	int n = 0;

	assert_int_equal(rt_rtv_open(path, &r), 0);
	while ((e = rt_rtv_next(r, &f)) == 0) {
		struct rt_frame w;

		frame_k(want, n, &w);
		assert_int_equal(f.size, w.size);
		assert_memory_equal(f.data, want, w.size);
		assert_int_equal(f.ts_us, w.ts_us);
		assert_int_equal(f.sequence, w.sequence);
		assert_int_equal(f.flags, w.flags);
		assert_int_equal(f.fmt, RT_PIX_MJPEG);
		assert_int_equal(f.width, 8);
		n++;
	}
	rt_rtv_close(r);
	*ret_n = n;
	return e;
}

static off_t file_size(const char *path)
{
	struct stat st;

	assert_int_equal(stat(path, &st), 0);
	return st.st_size;
}

/* Offset of frame k's record (sizes 1, 2, 3, ...). */
static off_t rec_off(int k)
{
	return HDR + (off_t)k * REC + (off_t)k * (k + 1) / 2;
}

static void flip(const char *path, off_t at)
{
	int fd = open(path, O_RDWR);
	uint8_t b;

	assert_true(fd >= 0);
	assert_int_equal(pread(fd, &b, 1, at), 1);
	b ^= 0x40;
	assert_int_equal(pwrite(fd, &b, 1, at), 1);
	close(fd);
}

static void round_trip(void **state)
{
	const char *p = tmp_path("take.rtv");
	rt_rtv_reader *r;
	struct rt_frame f;
	int n;

	(void)state;
	write_take(p, 10, 1);
	assert_int_equal(file_size(p), rec_off(10));
	assert_int_equal(read_all(p, &n), -EPIPE);
	assert_int_equal(n, 10);
	assert_int_equal(rt_rtv_open(p, &r), 0);
	assert_int_equal(rt_rtv_header(r)->n_frames, 10);
	assert_int_equal(rt_rtv_header(r)->fps_num, 60);
	assert_int_equal(rt_rtv_next(r, &f), 0);
	assert_int_equal(rt_rtv_next(r, &f), 0);
	assert_int_equal(f.sequence, 2);
	assert_int_equal(rt_rtv_rewind(r), 0);
	assert_int_equal(rt_rtv_next(r, &f), 0);
	assert_int_equal(f.sequence, 0);
	rt_rtv_close(r);
}

/* Python's zlib.crc32(b"123456789") == 0xCBF43926. */
static void crc_is_zlibs(void **state)
{
	const char *p = tmp_path("crc.rtv");
	struct rt_frame f = {
		.data = (const uint8_t *)"123456789", .size = 9, .width = 8,
		.height = 4, .fmt = RT_PIX_MJPEG,
	};
	rt_rtv_writer *w;
	uint8_t rec[REC];
	FILE *fp;

	(void)state;
	assert_int_equal(rt_rtv_create(p, &mjpeg_hdr, &w), 0);
	assert_int_equal(rt_rtv_append(w, &f), 0);
	assert_int_equal(rt_rtv_finish(w), 0);
	fp = fopen(p, "rb");
	assert_non_null(fp);
	assert_int_equal(fseek(fp, HDR, SEEK_SET), 0);
	assert_int_equal(fread(rec, 1, REC, fp), REC);
	fclose(fp);
	assert_int_equal((uint32_t)rec[20] | (uint32_t)rec[21] << 8 |
			 (uint32_t)rec[22] << 16 | (uint32_t)rec[23] << 24,
			 0xCBF43926u);
}

/* An unfinished take cut inside its last frame, or inside its last
 * record header: that frame is dropped, the rest read. */
static void torn_tail_dropped(void **state)
{
	const char *p = tmp_path("torn.rtv");
	int n;

	(void)state;
	for (off_t cut = 1; cut < REC + 10; cut += 3) {
		write_take(p, 10, 0);
		assert_int_equal(truncate(p, rec_off(10) - cut), 0);
		assert_int_equal(read_all(p, &n), -EPIPE);
		assert_int_equal(n, 9);
	}
	/* A bad CRC in the very last frame, nothing after it: torn too. */
	write_take(p, 10, 0);
	flip(p, rec_off(10) - 1);
	assert_int_equal(read_all(p, &n), -EPIPE);
	assert_int_equal(n, 9);
	/* An empty unfinished take: no frame, no error. */
	write_take(p, 0, 0);
	assert_int_equal(read_all(p, &n), -EPIPE);
	assert_int_equal(n, 0);
}

static void put_size(const char *path, off_t rec, uint32_t size)
{
	int fd = open(path, O_RDWR);
	uint8_t b[4] = { (uint8_t)size, (uint8_t)(size >> 8),
			 (uint8_t)(size >> 16), (uint8_t)(size >> 24) };

	assert_true(fd >= 0);
	assert_int_equal(pwrite(fd, b, 4, rec + 16), 4);
	close(fd);
}

/* n frames of 40 bytes, each FF D8 then k-dependent bytes (no FF), as
 * a camera's JPEGs start; rec[k]: record k's offset. */
static void write_jpeg_take(const char *path, int n, off_t *rec)
{
	rt_rtv_writer *w;
	uint8_t buf[40];

	assert_int_equal(rt_rtv_create(path, &mjpeg_hdr, &w), 0);
	for (int k = 0; k < n; k++) {
		struct rt_frame f = {
			.data = buf, .size = sizeof(buf), .width = 8, .height = 4,
			.fmt = RT_PIX_MJPEG, .ts_us = k * 16667,
			.sequence = (uint32_t)k,
		};

		buf[0] = 0xFF;
		buf[1] = 0xD8;
		for (size_t i = 2; i < sizeof(buf); i++)
			buf[i] = (uint8_t)((k * 13 + i) % 0xF0);
		rec[k] = HDR + (off_t)k * (REC + (off_t)sizeof(buf));
		assert_int_equal(rt_rtv_append(w, &f), 0);
	}
	assert_int_equal(rt_rtv_finish(w), 0);
}

/* Reads a take to its end whatever next says, as a careless caller would:
 * frames, skips (RT_EINPUT) and calls counted. The reader must end within
 * (size - 32) / 24 + 2 calls (rtv.h); the loop is bounded a little past
 * that, so a reader that stops advancing fails here instead of hanging. */
struct loop_result {
	int		frames;
	int		einput;
	int		last;	/* the code before -EPIPE, 0 if none */
	struct rt_rtv_stats st;
};

static struct loop_result read_loop(const char *path)
{
	struct loop_result lr = { 0 };
	long bound = (long)(file_size(path) - HDR) / REC + 2;
	rt_rtv_reader *r;
	struct rt_frame f;
	long calls = 0;
	int e;

	assert_int_equal(rt_rtv_open(path, &r), 0);
	while ((e = rt_rtv_next(r, &f)) != -EPIPE) {
		assert_true(++calls <= bound);
		lr.frames += e == 0;
		lr.einput += e == RT_EINPUT;
		if (e < 0)
			lr.last = e;
	}
	assert_int_equal(rt_rtv_next(r, &f), -EPIPE);	/* ended stays ended */
	lr.st = *rt_rtv_stats(r);
	rt_rtv_close(r);
	return lr;
}

/* A bad record is skipped once and counted, the records after it read;
 * a finished take cut short gives what it holds and says so once. */
static void damage_skipped(void **state)
{
	const char *p = tmp_path("bad.rtv");
	struct loop_result lr;

	(void)state;
	for (int fin = 0; fin <= 1; fin++) {
		/* A flipped byte inside frame 4: a CRC mismatch. */
		write_take(p, 10, fin);
		flip(p, rec_off(4) + REC + 2);
		lr = read_loop(p);
		assert_int_equal(lr.frames, 9);
		assert_int_equal(lr.einput, 1);
		assert_int_equal(lr.st.skipped, 1);
		assert_int_equal(lr.st.missing, 0);
	}
	/* A finished take with a bad CRC in its last frame. */
	write_take(p, 10, 1);
	flip(p, rec_off(10) - 1);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 9);
	assert_int_equal(lr.st.skipped, 1);
	/* A finished take cut inside its last frame, at a record boundary,
	 * and half copied. */
	write_take(p, 10, 1);
	assert_int_equal(truncate(p, rec_off(10) - 2), 0);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 9);
	assert_int_equal(lr.einput, 1);
	assert_int_equal(lr.st.missing, 1);
	write_take(p, 10, 1);
	assert_int_equal(truncate(p, rec_off(9)), 0);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 9);
	assert_int_equal(lr.st.missing, 1);
	write_take(p, 10, 1);
	assert_int_equal(truncate(p, rec_off(5)), 0);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 5);
	assert_int_equal(lr.einput, 1);
	assert_int_equal(lr.st.missing, 5);
	assert_true(lr.st.short_count);
	/* An MJPEG size field pointing past the file's end: nothing after it
	 * can be found, the take is short by the rest. */
	write_take(p, 10, 1);
	flip(p, rec_off(6) + 19);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 6);
	assert_int_equal(lr.st.missing, 4);
	/* A zero size in frames that are no JPEGs: no record to search for,
	 * the take ends there. */
	write_take(p, 10, 1);
	put_size(p, rec_off(6), 0);
	lr = read_loop(p);
	assert_int_equal(lr.frames, 6);
	assert_int_equal(lr.st.missing, 4);
}

/* MJPEG frames start with a JPEG's SOI (FF D8): past a bad record the
 * next good one is searched for, so a wrong size field (zero, past the
 * end, one bit off) costs that frame alone. */
static void mjpeg_resync(void **state)
{
	const char *p = tmp_path("jpeg.rtv");
	static const uint32_t sizes[] = { 0, 1u << 30, 40 + 7, 40 - 8 };
	off_t rec[11];

	(void)state;
	for (size_t i = 0; i < sizeof(sizes) / sizeof(sizes[0]); i++) {
		struct loop_result lr;

		write_jpeg_take(p, 10, rec);
		put_size(p, rec[4], sizes[i]);
		lr = read_loop(p);
		assert_int_equal(lr.frames, 9);
		assert_int_equal(lr.st.skipped, 1);
		assert_int_equal(lr.st.missing, 0);
	}
}

/* Every single flipped byte of a take, header and records: the reader
 * opens or refuses it, and when open ends within its bound. */
static void every_flip_ends(void **state)
{
	const char *p = tmp_path("flips.rtv");
	off_t size;

	(void)state;
	write_take(p, 12, 1);
	size = file_size(p);
	for (off_t at = 0; at < size; at++) {
		rt_rtv_reader *r;

		write_take(p, 12, 1);
		flip(p, at);
		if (rt_rtv_open(p, &r) < 0)
			continue;
		rt_rtv_close(r);
		(void)read_loop(p);
	}
	/* The same over JPEG-like frames, where the reader searches. */
	{
		off_t rec[12];

		write_jpeg_take(p, 12, rec);
		size = file_size(p);
		for (off_t at = 0; at < size; at++) {
			struct loop_result lr;
			rt_rtv_reader *r;

			write_jpeg_take(p, 12, rec);
			flip(p, at);
			if (rt_rtv_open(p, &r) < 0)
				continue;
			rt_rtv_close(r);
			lr = read_loop(p);
			/* One byte costs at most the frame it is in. */
			if (at >= HDR)
				assert_true(lr.frames >= 11);
		}
	}
}

/* A raw take whose size field is wrong: the record size is known, so the
 * frames after it are found. */
static void raw_size_skipped(void **state)
{
	const char *p = tmp_path("rawbad.rtv");
	struct rt_rtv_header h = {
		.fmt = RT_PIX_GRAY, .width = 4, .height = 2, .fps_num = 30,
		.fps_den = 1,
	};
	uint8_t px[8] = { 9, 8, 7 };
	struct rt_frame f = {
		.data = px, .size = 8, .width = 4, .height = 2, .stride = 4,
		.fmt = RT_PIX_GRAY,
	};
	struct loop_result lr;
	rt_rtv_writer *w;

	(void)state;
	assert_int_equal(rt_rtv_create(p, &h, &w), 0);
	for (int k = 0; k < 5; k++) {
		f.ts_us = k * 33333;
		assert_int_equal(rt_rtv_append(w, &f), 0);
	}
	assert_int_equal(rt_rtv_finish(w), 0);
	flip(p, HDR + 2 * (REC + 8) + 16);	/* frame 2's size: 8 ^ 0x40 */
	lr = read_loop(p);
	assert_int_equal(lr.frames, 4);
	assert_int_equal(lr.st.skipped, 1);
	assert_int_equal(lr.st.missing, 0);
	/* Cut: the exact size a raw take needs tells at open. */
	assert_int_equal(truncate(p, HDR + 3 * (REC + 8)), 0);
	lr = read_loop(p);
	assert_true(lr.st.short_count);
	assert_int_equal(lr.st.missing, 2);
	{
		struct rt_rtv_header ph;

		assert_int_equal(rt_rtv_probe(p, &ph), RT_EINPUT);
	}
}

/* A FIFO (no writer: a plain open would wait forever), a directory:
 * refused at once. */
static void not_regular_refused(void **state)
{
	const char *p = tmp_path("fifo.rtv");
	struct rt_rtv_header h;
	rt_rtv_reader *r = NULL;

	(void)state;
	assert_int_equal(mkfifo(p, 0600), 0);
	assert_int_equal(rt_rtv_open(p, &r), RT_ENOTREG);
	assert_int_equal(rt_rtv_probe(p, &h), RT_ENOTREG);
	assert_int_equal(rt_rtv_open(dir, &r), -EISDIR);
	assert_null(r);
	unlink(p);
}

static void headers_validated(void **state)
{
	const char *p = tmp_path("hdr.rtv");
	struct rt_rtv_header h = mjpeg_hdr;
	rt_rtv_reader *r = NULL;
	rt_rtv_writer *w = NULL;
	FILE *f;

	(void)state;
	assert_int_equal(rt_rtv_open(tmp_path("missing.rtv"), &r), -ENOENT);
	f = fopen(p, "wb");
	fputs("not a take at all, but long enough to hold a header", f);
	fclose(f);
	assert_int_equal(rt_rtv_open(p, &r), RT_EINPUT);
	assert_int_equal(truncate(p, 10), 0);
	assert_int_equal(rt_rtv_open(p, &r), RT_EINPUT);
	assert_int_equal(rt_rtv_open(dir, &r), -EISDIR);
	assert_null(r);
	h.fps_num = 0;
	assert_int_equal(rt_rtv_create(p, &h, &w), -EINVAL);
	h = mjpeg_hdr;
	h.fmt = RT_PIX_YUYV;
	h.width = 7;
	assert_int_equal(rt_rtv_create(p, &h, &w), -EINVAL);
	h.fmt = (enum rt_pixfmt)9;
	h.width = 8;
	assert_int_equal(rt_rtv_create(p, &h, &w), -EINVAL);
	assert_null(w);
	/* A bad format in the file itself. */
	write_take(p, 1, 1);
	flip(p, 4);
	assert_int_equal(rt_rtv_open(p, &r), RT_EINPUT);
}

/* Raw frames must hold exactly one picture; other mismatches refused. */
static void frames_validated(void **state)
{
	const char *p = tmp_path("raw.rtv");
	struct rt_rtv_header h = {
		.fmt = RT_PIX_YUYV, .width = 4, .height = 2, .fps_num = 30,
		.fps_den = 1,
	};
	uint8_t px[16] = { 1, 2, 3 };
	struct rt_frame f = {
		.data = px, .size = 16, .width = 4, .height = 2,
		.stride = 8, .fmt = RT_PIX_YUYV,
	};
	rt_rtv_writer *w;
	rt_rtv_reader *r;
	struct rt_frame g;

	(void)state;
	assert_int_equal(rt_rtv_create(p, &h, &w), 0);
	assert_int_equal(rt_rtv_append(w, &f), 0);
	f.size = 15;
	assert_int_equal(rt_rtv_append(w, &f), -EINVAL);
	f.size = 16;
	f.fmt = RT_PIX_MJPEG;
	assert_int_equal(rt_rtv_append(w, &f), -EINVAL);
	f.fmt = RT_PIX_YUYV;
	f.width = 8;
	assert_int_equal(rt_rtv_append(w, &f), -EINVAL);
	assert_int_equal(rt_rtv_finish(w), 0);
	assert_int_equal(rt_rtv_open(p, &r), 0);
	assert_int_equal(rt_rtv_next(r, &g), 0);
	assert_int_equal(g.size, 16);
	assert_int_equal(g.stride, 8);
	assert_memory_equal(g.data, px, 16);
	assert_int_equal(rt_rtv_next(r, &g), -EPIPE);
	rt_rtv_close(r);
}

/* Frames bigger than the writer's buffer go out directly, in order. */
static void big_frames(void **state)
{
	const char *p = tmp_path("big.rtv");
	struct rt_rtv_header h = {
		.fmt = RT_PIX_YUYV, .width = 1280, .height = 720,
		.fps_num = 60, .fps_den = 1,
	};
	size_t n = 1280 * 720 * 2;
	uint8_t *px = malloc(n);
	rt_rtv_writer *w;
	rt_rtv_reader *r;
	struct rt_frame f = {
		.data = px, .size = n, .width = 1280, .height = 720,
		.fmt = RT_PIX_YUYV,
	};

	(void)state;
	assert_int_equal(rt_rtv_create(p, &h, &w), 0);
	for (int k = 0; k < 3; k++) {
		memset(px, k + 1, n);
		f.sequence = (uint32_t)k;
		assert_int_equal(rt_rtv_append(w, &f), 0);
	}
	assert_int_equal(rt_rtv_finish(w), 0);
	assert_int_equal(rt_rtv_open(p, &r), 0);
	for (int k = 0; k < 3; k++) {
		assert_int_equal(rt_rtv_next(r, &f), 0);
		assert_int_equal(f.sequence, k);
		assert_int_equal(f.data[0], k + 1);
		assert_int_equal(f.data[n - 1], k + 1);
	}
	assert_int_equal(rt_rtv_next(r, &f), -EPIPE);
	rt_rtv_close(r);
	free(px);
}

static void abort_removes(void **state)
{
	const char *p = tmp_path("aborted.rtv");
	rt_rtv_writer *w;
	uint8_t buf[8];
	struct rt_frame f;

	(void)state;
	assert_int_equal(rt_rtv_create(p, &mjpeg_hdr, &w), 0);
	frame_k(buf, 2, &f);
	assert_int_equal(rt_rtv_append(w, &f), 0);
	rt_rtv_abort(w);
	assert_int_equal(access(p, F_OK), -1);
	rt_rtv_abort(NULL);
	rt_rtv_close(NULL);
	assert_int_equal(rt_rtv_create(tmp_path("no/such/dir.rtv"), &mjpeg_hdr,
				       &w), -ENOENT);
}

static int setup(void **state)
{
	const char *t = getenv("TMPDIR");

	(void)state;
	snprintf(dir, sizeof(dir), "%s/test_rtv.XXXXXX", t ? t : "/tmp");
	return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[PATH_MAX + 16];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	return system(cmd) == 0 ? 0 : -1;
}

/* The header alone: a finished take's count, 0 for an unfinished one,
 * the same refusals as opening. */
static void probe_header(void **state)
{
	struct rt_rtv_header h;
	const char *p = tmp_path("probe.rtv");
	FILE *f;

	(void)state;
	write_take(p, 7, 1);
	assert_int_equal(rt_rtv_probe(p, &h), 0);
	assert_int_equal(h.n_frames, 7);
	assert_int_equal(h.width, 8);
	assert_int_equal(h.fmt, RT_PIX_MJPEG);
	write_take(p, 7, 0);
	assert_int_equal(rt_rtv_probe(p, &h), 0);
	assert_int_equal(h.n_frames, 0);
	assert_int_equal(rt_rtv_probe(tmp_path("none.rtv"), &h), -ENOENT);
	assert_int_equal(rt_rtv_probe(dir, &h), -EISDIR);
	f = fopen(p, "w");
	assert_non_null(f);
	fputs("RTV2 and more than thirty-two bytes of text", f);
	fclose(f);
	assert_int_equal(rt_rtv_probe(p, &h), RT_EINPUT);
}

/* Rates known as doubles come back as the fractions drivers use, so a
 * replay of a kept take has the camera's exact period. */
static void rate_fraction(void **state)
{
	static const struct { double fps; uint32_t num, den; } cases[] = {
		{ 60000.0 / 1001, 60000, 1001 }, { 30000.0 / 1001, 30000, 1001 },
		{ 60, 60, 1 }, { 25, 25, 1 }, { 59.94, 2997, 50 },
		{ 7.5, 15, 2 }, { 0, 30, 1 }, { -1, 30, 1 },
	};
	uint32_t num, den;

	(void)state;
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		rt_rtv_rate(cases[i].fps, &num, &den);
		assert_int_equal(num, cases[i].num);
		assert_int_equal(den, cases[i].den);
	}
	/* Irrational: close, with a bounded denominator. */
	rt_rtv_rate(3.14159265358979, &num, &den);
	assert_true(den <= 100000);
	assert_true((double)num / den - 3.14159265358979 < 1e-9 &&
		    3.14159265358979 - (double)num / den < 1e-9);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(round_trip),
		cmocka_unit_test(crc_is_zlibs),
		cmocka_unit_test(torn_tail_dropped),
		cmocka_unit_test(damage_skipped),
		cmocka_unit_test(every_flip_ends),
		cmocka_unit_test(mjpeg_resync),
		cmocka_unit_test(raw_size_skipped),
		cmocka_unit_test(not_regular_refused),
		cmocka_unit_test(headers_validated),
		cmocka_unit_test(frames_validated),
		cmocka_unit_test(big_frames),
		cmocka_unit_test(abort_removes),
		cmocka_unit_test(probe_header),
		cmocka_unit_test(rate_fraction),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
