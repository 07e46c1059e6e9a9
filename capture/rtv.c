/* rtv.c: the recorded-take container (.rtv), see rtv.h for the layout.
 *
 * Reader: a FILE with a 1 MiB stdio buffer and one growable frame buffer
 * (at most RT_RTV_MAX_FRAME), so a take of any length streams in O(frame)
 * memory; each frame costs one copy and one CRC pass.
 * Writer: a plain fd behind a 1 MiB buffer of our own; frames larger than
 * the buffer go straight out with writev. rt_rtv_finish() patches the
 * frame count at offset 24, fsyncs the file and its directory.
 *
 * CRC32 is the IEEE 802.3 one (zlib's crc32(), Python's zlib.crc32), done
 * here slicing-by-8 from a table built once: no -lz for the preload and
 * every program that links capture/, at ~2 GB/s, i.e. ~1 ms a 1080p YUYV
 * frame, a few % of a core at 60 fps.
 *
 * What counts as damage: in a take whose count is still 0 (the writer
 * never finished), a record cut short or failing its CRC at the very end
 * of the file is the crash's half-written frame: dropped, the take ends
 * there (-EPIPE). Any other bad record is skipped (RT_EINPUT, counted),
 * the reader past it: a raw format's record has one size, so a wrong size
 * field still tells where the next record starts. A finished take that
 * ends before its count ends with one RT_EINPUT (stats.missing). */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "base/rt_file.h"
#include "capture/rtv.h"

#define RTV_MAGIC	"RTV1"
#define RTV_HDR_SIZE	32
#define RTV_REC_SIZE	24
#define RTV_COUNT_OFF	24		/* u64 frame count in the header */
#define RTV_MAX_DIM	16384u		/* pixels, either side */
#define RTV_WBUF	((size_t)1 << 20)
#define RTV_RESYNC_TRIES 16		/* CRCs tried to find a good record again */

struct rt_rtv_reader {
	FILE			*f;
	struct rt_rtv_header	h;
	uint64_t		file_size;	/* at open: a growing file is not followed */
	uint64_t		pos;		/* offset of the next record */
	uint64_t		index;		/* records read (or skipped) since the start */
	int			done;		/* ended: -EPIPE from now on */
	struct rt_rtv_stats	stats;
	uint8_t			*buf;
	size_t			cap;
};

struct rt_rtv_writer {
	int			fd;
	char			*path;
	struct rt_rtv_header	h;
	uint8_t			*buf;
	size_t			used;
	uint64_t		n;
	int			failed;		/* a write failed: the file is unusable */
};

/* ---- CRC32 (reflected, polynomial 0xEDB88320), slicing-by-8 ---- */

static uint32_t crc_table[8][256];
static pthread_once_t crc_once = PTHREAD_ONCE_INIT;

static void crc_init(void)
{
	for (uint32_t i = 0; i < 256; i++) {
		uint32_t c = i;

		for (int k = 0; k < 8; k++)
			c = (c >> 1) ^ (0xEDB88320u & -(c & 1));
		crc_table[0][i] = c;
	}
	for (uint32_t i = 0; i < 256; i++)
		for (int t = 1; t < 8; t++)
			crc_table[t][i] = (crc_table[t - 1][i] >> 8) ^
					  crc_table[0][crc_table[t - 1][i] & 0xff];
}

static uint32_t crc32_ieee(const uint8_t *p, size_t n)
{
	uint32_t c = 0xFFFFFFFFu;

	pthread_once(&crc_once, crc_init);
	/* Eight bytes a step, assembled bytewise: no alignment or
	 * endianness assumption about p. */
	for (; n >= 8; n -= 8, p += 8) {
		uint32_t lo = c ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 |
				   (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);

		c = crc_table[7][lo & 0xff] ^ crc_table[6][(lo >> 8) & 0xff] ^
		    crc_table[5][(lo >> 16) & 0xff] ^ crc_table[4][lo >> 24] ^
		    crc_table[3][p[4]] ^ crc_table[2][p[5]] ^
		    crc_table[1][p[6]] ^ crc_table[0][p[7]];
	}
	while (n--)
		c = (c >> 8) ^ crc_table[0][(c ^ *p++) & 0xff];
	return ~c;
}

/* ---- little-endian fields ---- */

static void put32(uint8_t *p, uint32_t v)
{
	for (int i = 0; i < 4; i++)
		p[i] = (uint8_t)(v >> (8 * i));
}

static void put64(uint8_t *p, uint64_t v)
{
	for (int i = 0; i < 8; i++)
		p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t get32(const uint8_t *p)
{
	return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
	       (uint32_t)p[3] << 24;
}

static uint64_t get64(const uint8_t *p)
{
	return (uint64_t)get32(p) | (uint64_t)get32(p + 4) << 32;
}

/* ---- shared validation ---- */

static int header_valid(const struct rt_rtv_header *h)
{
	if (h->fmt != RT_PIX_MJPEG && h->fmt != RT_PIX_YUYV &&
	    h->fmt != RT_PIX_GRAY)
		return 0;
	if (!h->width || !h->height || h->width > RTV_MAX_DIM ||
	    h->height > RTV_MAX_DIM)
		return 0;
	/* YUYV pairs pixels: an odd width has no valid frame. */
	if (h->fmt == RT_PIX_YUYV && (h->width & 1))
		return 0;
	return h->fps_num && h->fps_den;
}

/* Raw formats have exactly one valid size; MJPEG anything but empty. */
static int frame_size_valid(const struct rt_rtv_header *h, uint64_t size)
{
	uint64_t px = (uint64_t)h->width * h->height;

	if (!size || size > RT_RTV_MAX_FRAME)
		return 0;
	switch (h->fmt) {
	case RT_PIX_YUYV:
		return size == 2 * px;
	case RT_PIX_GRAY:
		return size == px;
	case RT_PIX_MJPEG:
		return 1;
	}
	return 0;
}

static uint32_t frame_stride(const struct rt_rtv_header *h)
{
	switch (h->fmt) {
	case RT_PIX_YUYV:
		return 2 * h->width;
	case RT_PIX_GRAY:
		return h->width;
	case RT_PIX_MJPEG:
		break;
	}
	return 0;
}

/* ---- reader ---- */

static int parse_header(const uint8_t *b, struct rt_rtv_header *h)
{
	if (memcmp(b, RTV_MAGIC, 4))
		return RT_EINPUT;
	h->fmt = (enum rt_pixfmt)get32(b + 4);
	h->width = get32(b + 8);
	h->height = get32(b + 12);
	h->fps_num = get32(b + 16);
	h->fps_den = get32(b + 20);
	h->n_frames = get64(b + RTV_COUNT_OFF);
	return header_valid(h) ? 0 : RT_EINPUT;
}

/* The smallest file that holds a finished take's n_frames records:
 * exact for the raw formats, one byte a frame for MJPEG. */
static int holds_count(const struct rt_rtv_header *h, uint64_t file_size)
{
	uint64_t rec = RTV_REC_SIZE + (frame_stride(h) ?
				       (uint64_t)frame_stride(h) * h->height : 1);

	return h->n_frames <= (file_size - RTV_HDR_SIZE) / rec;
}

static int read_header(rt_rtv_reader *r)
{
	uint8_t b[RTV_HDR_SIZE];

	if (fread(b, 1, sizeof(b), r->f) != sizeof(b))
		return ferror(r->f) ? -EIO : RT_EINPUT;
	return parse_header(b, &r->h);
}

int rt_rtv_probe(const char *path, struct rt_rtv_header *ret)
{
	struct rt_rtv_header h;
	uint8_t b[RTV_HDR_SIZE];
	struct stat st;
	int fd = rt_file_open_read(path), e = 0;

	if (fd < 0)
		return fd;
	if (fstat(fd, &st) < 0)
		e = -errno;
	else if (st.st_size < RTV_HDR_SIZE)
		e = RT_EINPUT;
	else if (pread(fd, b, sizeof(b), 0) != (ssize_t)sizeof(b))
		e = -EIO;
	else if ((e = parse_header(b, &h)) == 0 &&
		 !holds_count(&h, (uint64_t)st.st_size))
		e = RT_EINPUT;	/* cut short: a half-copied take */
	if (e == 0)
		*ret = h;
	close(fd);
	return e;
}

int rt_rtv_open(const char *path, rt_rtv_reader **ret)
{
	rt_rtv_reader *r = calloc(1, sizeof(*r));
	struct stat st;
	int e;

	if (!r)
		return -ENOMEM;
	e = rt_file_fopen_read(path, &r->f);
	if (e < 0) {
		free(r);
		return e;
	}
	/* Bigger than the default so a 720p YUYV frame is a few reads. */
	setvbuf(r->f, NULL, _IOFBF, RTV_WBUF);
	if (fstat(fileno(r->f), &st) < 0) {
		e = -errno;
		goto out_close;
	}
	r->file_size = (uint64_t)st.st_size;
	if (r->file_size < RTV_HDR_SIZE) {
		e = RT_EINPUT;
		goto out_close;
	}
	e = read_header(r);
	if (e < 0)
		goto out_close;
	r->stats.short_count = r->h.n_frames &&
			       !holds_count(&r->h, r->file_size);
	r->pos = RTV_HDR_SIZE;
	*ret = r;
	return 0;
out_close:
	fclose(r->f);
	free(r);
	return e;
}

const struct rt_rtv_header *rt_rtv_header(const rt_rtv_reader *r)
{
	return &r->h;
}

const struct rt_rtv_stats *rt_rtv_stats(const rt_rtv_reader *r)
{
	return &r->stats;
}

static int reserve(rt_rtv_reader *r, size_t size)
{
	uint8_t *p;

	if (size <= r->cap)
		return 0;
	p = realloc(r->buf, size);
	if (!p)
		return -ENOMEM;
	r->buf = p;
	r->cap = size;
	return 0;
}

/* The reader ends: code e now, -EPIPE on every later call, so no caller
 * loop can spin on an error whatever it does with it. */
static int finish(rt_rtv_reader *r, int e)
{
	r->done = 1;
	return e;
}

/* The file ends before the header's count: counted, reported once. */
static int cut_short(rt_rtv_reader *r)
{
	r->stats.missing = r->h.n_frames - r->index;
	return finish(r, RT_EINPUT);
}

/* A record cannot be read whole: the torn tail of an unfinished take ends
 * it quietly, a finished take is cut short. */
static int bad_tail(rt_rtv_reader *r)
{
	if (r->h.n_frames == 0) {
		r->stats.torn = 1;
		return finish(r, -EPIPE);
	}
	return cut_short(r);
}

/* A damaged record inside the file: skipped once, counted; the reader
 * moves to next (past the record) so the following call reads on. */
static int skip_record(rt_rtv_reader *r, uint64_t next)
{
	if (fseeko(r->f, (off_t)next, SEEK_SET) < 0)
		return finish(r, -errno);
	r->pos = next;
	r->index++;
	r->stats.skipped++;
	return RT_EINPUT;
}

/* Where a raw record whose size field does not fit the format ends:
 * raw formats have one record size, so only the field is wrong and the
 * records after it are found. 0 when that is past the file's end. */
static uint64_t raw_end(const rt_rtv_reader *r)
{
	uint64_t end = r->pos + RTV_REC_SIZE +
		       (uint64_t)frame_stride(&r->h) * r->h.height;

	return end <= r->file_size ? end : 0;
}

/* 1 when a whole good MJPEG record starts at q: a size that fits, inside
 * the file, the payload a JPEG (SOI, FF D8) whose CRC matches. */
static int good_at(rt_rtv_reader *r, uint64_t q)
{
	uint8_t b[RTV_REC_SIZE];
	uint64_t size;

	if (pread(fileno(r->f), b, sizeof(b), (off_t)q) != (ssize_t)sizeof(b))
		return 0;
	size = get32(b + 16);
	if (!frame_size_valid(&r->h, size) ||
	    q + RTV_REC_SIZE + size > r->file_size || reserve(r, size) < 0 ||
	    pread(fileno(r->f), r->buf, size, (off_t)(q + RTV_REC_SIZE)) !=
		    (ssize_t)size)
		return 0;
	return crc32_ieee(r->buf, size) == get32(b + 20);
}

/* An MJPEG record's size cannot be trusted once the record is bad (one
 * flipped bit in it skips whole frames, or lands inside one): the next
 * good record is searched for after the bad one's header, JPEG starts
 * (FF D8) as candidates, within one largest record and at most
 * RTV_RESYNC_TRIES CRCs, so a search costs at most ~64 MB read and a few
 * CRCs. The offset found, or 0 (none: the take ends here). */
static uint64_t resync(rt_rtv_reader *r)
{
	uint8_t chunk[65536];
	uint64_t from = r->pos + RTV_REC_SIZE;	/* first payload byte seen */
	uint64_t stop = r->pos + RTV_REC_SIZE + RT_RTV_MAX_FRAME;
	int tries = 0;

	if (stop > r->file_size)
		stop = r->file_size;
	while (from + 1 < stop && tries < RTV_RESYNC_TRIES) {
		size_t want = stop - from < sizeof(chunk) ? (size_t)(stop - from) :
							  sizeof(chunk);
		ssize_t got = pread(fileno(r->f), chunk, want, (off_t)from);

		if (got < 2)
			return 0;
		for (ssize_t i = 0; i + 1 < got && tries < RTV_RESYNC_TRIES; i++) {
			uint64_t q = from + (uint64_t)i - RTV_REC_SIZE;

			if (chunk[i] != 0xFF || chunk[i + 1] != 0xD8 ||
			    from + (uint64_t)i < r->pos + 2 * RTV_REC_SIZE)
				continue;
			tries++;
			if (good_at(r, q))
				return q;
		}
		from += (uint64_t)got - 1;	/* an FF at the chunk's end */
	}
	return 0;
}

/* A bad record: skipped to the next good one (MJPEG: searched for; raw:
 * the fixed size), else to where its own size says it ends (claimed, 0
 * when that is not inside the file), else the take ends here. */
static int skip_bad(rt_rtv_reader *r, uint64_t claimed)
{
	uint64_t next = r->h.fmt == RT_PIX_MJPEG ? resync(r) : raw_end(r);

	if (!next)
		next = claimed;
	return next ? skip_record(r, next) : bad_tail(r);
}

static int read_record(rt_rtv_reader *r, struct rt_frame *ret_frame)
{
	uint8_t b[RTV_REC_SIZE];
	uint64_t size, end;
	int e;

	if (r->pos + RTV_REC_SIZE > r->file_size)
		return bad_tail(r);
	if (fread(b, 1, sizeof(b), r->f) != sizeof(b))
		return ferror(r->f) ? finish(r, -EIO) : bad_tail(r);
	size = get32(b + 16);
	end = r->pos + RTV_REC_SIZE + size;
	if (!frame_size_valid(&r->h, size) || end > r->file_size)
		return skip_bad(r, 0);
	e = reserve(r, size);
	if (e < 0)
		return finish(r, e);
	if (fread(r->buf, 1, size, r->f) != size)
		return ferror(r->f) ? finish(r, -EIO) : bad_tail(r);
	if (crc32_ieee(r->buf, size) != get32(b + 20)) {
		/* The torn last frame of an unfinished take, or damage. */
		if (r->h.n_frames == 0 && end == r->file_size)
			return bad_tail(r);
		return skip_bad(r, end);
	}
	r->pos = end;
	r->index++;
	*ret_frame = (struct rt_frame){
		.data = r->buf,
		.size = size,
		.width = r->h.width,
		.height = r->h.height,
		.stride = frame_stride(&r->h),
		.fmt = r->h.fmt,
		.ts_us = (int64_t)get64(b),
		.sequence = get32(b + 8),
		.flags = get32(b + 12),
	};
	return 0;
}

int rt_rtv_next(rt_rtv_reader *r, struct rt_frame *ret_frame)
{
	if (r->done || (r->h.n_frames && r->index >= r->h.n_frames))
		return -EPIPE;
	/* The end, or a finished take cut short. After a skip the count of
	 * records passed is a guess (a search may pass several): short only
	 * when the file's size said so at open. */
	if (r->pos >= r->file_size)
		return r->h.n_frames && (!r->stats.skipped || r->stats.short_count) ?
		       cut_short(r) : finish(r, -EPIPE);
	return read_record(r, ret_frame);
}

int rt_rtv_rewind(rt_rtv_reader *r)
{
	if (fseeko(r->f, RTV_HDR_SIZE, SEEK_SET) < 0)
		return -errno;
	r->pos = RTV_HDR_SIZE;
	r->index = 0;
	r->done = 0;
	r->stats = (struct rt_rtv_stats){ .short_count = r->stats.short_count };
	return 0;
}

void rt_rtv_close(rt_rtv_reader *r)
{
	if (!r)
		return;
	fclose(r->f);
	free(r->buf);
	free(r);
}

/* ---- writer ---- */

static int write_all(int fd, const void *p, size_t n)
{
	const uint8_t *b = p;

	while (n) {
		ssize_t k = write(fd, b, n);

		if (k < 0 && errno == EINTR)
			continue;
		if (k < 0)
			return -errno;
		b += k;
		n -= (size_t)k;
	}
	return 0;
}

/* Like write_all, for a record header and its payload in one syscall
 * (the usual case), falling back to plain writes on a short writev. */
static int writev_all(int fd, const uint8_t *hdr, const uint8_t *data,
		      size_t size)
{
	struct iovec iov[2] = {
		{ .iov_base = (void *)hdr, .iov_len = RTV_REC_SIZE },
		{ .iov_base = (void *)data, .iov_len = size },
	};
	ssize_t k;

	do
		k = writev(fd, iov, 2);
	while (k < 0 && errno == EINTR);
	if (k < 0)
		return -errno;
	if ((size_t)k < RTV_REC_SIZE) {
		int e = write_all(fd, hdr + k, RTV_REC_SIZE - (size_t)k);

		return e < 0 ? e : write_all(fd, data, size);
	}
	k -= RTV_REC_SIZE;
	return write_all(fd, data + k, size - (size_t)k);
}

static int flush_buf(rt_rtv_writer *w)
{
	int e = write_all(w->fd, w->buf, w->used);

	w->used = 0;
	return e;
}

int rt_rtv_create(const char *path, const struct rt_rtv_header *h,
		  rt_rtv_writer **ret)
{
	rt_rtv_writer *w;
	uint8_t b[RTV_HDR_SIZE];
	int e;

	if (!header_valid(h))
		return -EINVAL;
	w = calloc(1, sizeof(*w));
	if (!w)
		return -ENOMEM;
	w->h = *h;
	w->h.n_frames = 0;
	w->buf = malloc(RTV_WBUF);
	w->path = strdup(path);
	if (!w->buf || !w->path) {
		e = -ENOMEM;
		goto out_free;
	}
	w->fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (w->fd < 0) {
		e = -errno;
		goto out_free;
	}
	memcpy(b, RTV_MAGIC, 4);
	put32(b + 4, (uint32_t)h->fmt);
	put32(b + 8, h->width);
	put32(b + 12, h->height);
	put32(b + 16, h->fps_num);
	put32(b + 20, h->fps_den);
	put64(b + RTV_COUNT_OFF, 0);	/* patched by rt_rtv_finish */
	memcpy(w->buf, b, sizeof(b));
	w->used = sizeof(b);
	*ret = w;
	return 0;
out_free:
	free(w->path);
	free(w->buf);
	free(w);
	return e;
}

static int frame_matches(const rt_rtv_writer *w, const struct rt_frame *f)
{
	return f->fmt == w->h.fmt && f->width == w->h.width &&
	       f->height == w->h.height && frame_size_valid(&w->h, f->size) &&
	       f->data;
}

int rt_rtv_append(rt_rtv_writer *w, const struct rt_frame *f)
{
	uint8_t rec[RTV_REC_SIZE];
	size_t need = RTV_REC_SIZE + f->size;
	int e;

	if (w->failed)
		return -EIO;
	if (!frame_matches(w, f))
		return -EINVAL;
	put64(rec, (uint64_t)f->ts_us);
	put32(rec + 8, f->sequence);
	put32(rec + 12, f->flags);
	put32(rec + 16, (uint32_t)f->size);
	put32(rec + 20, crc32_ieee(f->data, f->size));
	if (w->used + need > RTV_WBUF) {
		e = flush_buf(w);
		if (e < 0)
			goto fail;
	}
	if (need > RTV_WBUF) {
		e = writev_all(w->fd, rec, f->data, f->size);
		if (e < 0)
			goto fail;
	} else {
		memcpy(w->buf + w->used, rec, RTV_REC_SIZE);
		memcpy(w->buf + w->used + RTV_REC_SIZE, f->data, f->size);
		w->used += need;
	}
	w->n++;
	return 0;
fail:
	/* Part of a record may be on disk: the reader drops it as a torn
	 * tail, and nothing may follow it. */
	w->failed = 1;
	return e;
}

/* The directory entry of a new file is durable only once its directory
 * is synced; filesystems that cannot sync a directory say EINVAL. */
static int sync_dir(const char *path)
{
	char dir[PATH_MAX];
	const char *slash = strrchr(path, '/');
	int fd;
	int e = 0;

	if (!slash) {
		strcpy(dir, ".");
	} else if (slash == path) {
		strcpy(dir, "/");
	} else {
		size_t n = (size_t)(slash - path);

		if (n >= sizeof(dir))
			return -ENAMETOOLONG;
		memcpy(dir, path, n);
		dir[n] = '\0';
	}
	fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	if (fsync(fd) < 0 && errno != EINVAL)
		e = -errno;
	close(fd);
	return e;
}

int rt_rtv_finish(rt_rtv_writer *w)
{
	uint8_t b[8];
	int e = w->failed ? -EIO : flush_buf(w);

	put64(b, w->n);
	if (e == 0) {
		ssize_t k = pwrite(w->fd, b, sizeof(b), RTV_COUNT_OFF);

		if (k != (ssize_t)sizeof(b))
			e = k < 0 ? -errno : -EIO;
	}
	if (e == 0 && fsync(w->fd) < 0)
		e = -errno;
	if (close(w->fd) < 0 && e == 0)
		e = -errno;
	if (e == 0)
		e = sync_dir(w->path);
	free(w->path);
	free(w->buf);
	free(w);
	return e;
}

void rt_rtv_abort(rt_rtv_writer *w)
{
	if (!w)
		return;
	close(w->fd);
	unlink(w->path);
	free(w->path);
	free(w->buf);
	free(w);
}

/* ---- rate ---- */

void rt_rtv_rate(double fps, uint32_t *ret_num, uint32_t *ret_den)
{
	/* Convergents p/q of fps's continued fraction, from p-2/q-2 = 0/1
	 * and p-1/q-1 = 1/0. */
	uint64_t p0 = 0, q0 = 1, p1 = 1, q1 = 0;
	double x = fps;

	/* No libm: the preload links none (x > 0, so a cast is a floor). */
	if (!(fps > 0) || fps > UINT32_MAX) {
		*ret_num = 30;
		*ret_den = 1;
		return;
	}
	for (int i = 0; i < 40; i++) {
		double a = (double)(uint64_t)x, err;
		uint64_t p2 = (uint64_t)a * p1 + p0, q2 = (uint64_t)a * q1 + q0;

		if (p2 > UINT32_MAX || q2 > 100000)
			break;
		p0 = p1;
		q0 = q1;
		p1 = p2;
		q1 = q2;
		err = fps - (double)p1 / (double)q1;
		if ((err < 0 ? -err : err) <= 1e-9 * fps || x - a < 1e-12)
			break;
		x = 1 / (x - a);
	}
	*ret_num = (uint32_t)p1;
	*ret_den = (uint32_t)q1;
}
