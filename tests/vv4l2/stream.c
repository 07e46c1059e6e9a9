/* stream.c: mmap streaming (vb2's rules, uvcvideo's choices) and the
 * producer thread that plays the fixture into the buffers.
 *
 * Buffers: one memfd holding n_bufs page-aligned slots; the mmap cookie
 * of buffer i is its offset, and the program's mmap maps the memfd there,
 * so frames reach it with no copy beyond ours. Buffers still mapped
 * when freed are orphaned, as vb2 does: the memory lives until unmapped.
 *
 * Timeline: slot k (= sequence number) has timestamp t0 + (k - k0) * P
 * on CLOCK_MONOTONIC, P the frame period, and shows fixture frame
 * f0 + floor((k - k0) * P / F), F the take's period; (k0, t0, f0) is
 * re-anchored when controls change P mid-stream. Realtime: slot k is
 * ready at its timestamp, and is lost (a sequence gap) if no buffer is
 * queued then, as on a camera. Fast: each slot waits for a buffer and is
 * ready at once, timestamps unchanged (so they run ahead of the clock).
 * Faults (README.md) apply per slot. Cost per frame: one copy of its
 * bytes (plus the reader's CRC), no allocation. */
#define RT_LOG_TAG "vv4l2"
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "base/rt_log.h"
#include "vv4l2.h"

#define CAP_TYPE	V4L2_BUF_TYPE_VIDEO_CAPTURE
#define BUF_CAPS	(V4L2_BUF_CAP_SUPPORTS_MMAP | \
			 V4L2_BUF_CAP_SUPPORTS_ORPHANED_BUFS)
#define MAX_MAPS	256

/* User mappings of buffers, for V4L2_BUF_FLAG_MAPPED. */
static struct {
	void		*addr;
	struct vv_dev	*dev;
	unsigned	index;
} maps[MAX_MAPS];
static atomic_uint n_maps;
static atomic_int unplugged;	/* RT_VV4L2_UNPLUG_AT fires once a process */

static size_t page_align(size_t n)
{
	size_t pg = (size_t)sysconf(_SC_PAGESIZE);

	return (n + pg - 1) / pg * pg;
}

/* ---- buffers ---- */

static void maps_forget(const struct vv_dev *d)
{
	for (unsigned i = 0; i < MAX_MAPS; i++)
		if (maps[i].addr && maps[i].dev == d) {
			maps[i].addr = NULL;
			atomic_fetch_sub(&n_maps, 1);
		}
}

static void bufs_free(struct vv_dev *d)
{
	maps_forget(d);
	/* The real munmap: ours would take vv_lock again. */
	if (d->mem)
		vv_real.munmap(d->mem, d->mem_size);
	if (d->memfd >= 0)
		vv_real.close(d->memfd);
	d->mem = NULL;
	d->memfd = -1;
	d->n_bufs = 0;
	d->n_queued = 0;
	d->n_done = 0;
}

static int bufs_alloc(struct vv_dev *d, unsigned n)
{
	size_t slot = page_align(d->sizeimage);

	d->memfd = memfd_create("vv4l2-buffers", MFD_CLOEXEC);
	if (d->memfd < 0)
		return -errno;
	d->mem_size = slot * n;
	if (ftruncate(d->memfd, (off_t)d->mem_size) < 0)
		goto fail;
	d->mem = vv_real.mmap(NULL, d->mem_size, PROT_READ | PROT_WRITE,
			      MAP_SHARED, d->memfd, 0);
	if (d->mem == MAP_FAILED) {
		d->mem = NULL;
		goto fail;
	}
	memset(d->bufs, 0, sizeof(d->bufs));
	for (unsigned i = 0; i < n; i++)
		d->bufs[i].offset = slot * i;
	d->n_bufs = n;
	d->alloc_gen++;
	return 0;
fail:
	bufs_free(d);
	return -ENOMEM;
}

static void fill_v4l2_buf(const struct vv_dev *d, unsigned i,
			  struct v4l2_buffer *b)
{
	const struct vv_buf *vb = &d->bufs[i];

	memset(b, 0, sizeof(*b));
	b->index = i;
	b->type = CAP_TYPE;
	b->memory = V4L2_MEMORY_MMAP;
	b->m.offset = (uint32_t)vb->offset;
	b->length = d->sizeimage;
	b->field = V4L2_FIELD_NONE;
	b->bytesused = vb->bytesused;
	b->sequence = vb->sequence;
	b->timestamp.tv_sec = vb->ts_us / 1000000;
	b->timestamp.tv_usec = vb->ts_us % 1000000;
	b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC |
		   V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
	if (vb->n_maps)
		b->flags |= V4L2_BUF_FLAG_MAPPED;
	switch (vb->state) {
	case VV_BUF_QUEUED:
	case VV_BUF_ACTIVE:
		b->flags |= V4L2_BUF_FLAG_QUEUED;
		break;
	case VV_BUF_DONE:
		b->flags |= V4L2_BUF_FLAG_DONE | vb->flags;
		break;
	case VV_BUF_DEQUEUED:
		break;
	}
}

/* ---- producer ---- */

static int64_t slot_ns(const struct vv_dev *d, uint64_t k)
{
	return d->t0_ns + (int64_t)((__int128)(k - d->k0) * d->pn / d->pd);
}

static uint64_t slot_frame(const struct vv_dev *d, uint64_t k)
{
	/* P/F = (pn/pd) / (1e9 * fps_den / fps_num) */
	__int128 num = (__int128)(k - d->k0) * d->pn * d->hdr.fps_num;
	__int128 den = (__int128)d->pd * 1000000000 * d->hdr.fps_den;

	return d->f0 + (uint64_t)(num / den);
}

/* The period the sensor really runs at: the interval asked for, longer
 * when a manual exposure does not fit in it, doubled in a dim room
 * while auto exposure is on (RT_VV4L2_DIM). */
static void period(const struct vv_dev *d, int64_t *pn, int64_t *pd)
{
	int64_t exp_ns = (int64_t)d->exposure_abs * 100000;

	*pn = (int64_t)d->tpf_num * 1000000000;
	*pd = d->tpf_den;
	if (d->exposure_auto == V4L2_EXPOSURE_MANUAL) {
		if (exp_ns * *pd > *pn) {
			*pn = exp_ns;
			*pd = 1;
		}
	} else if (vv_cfg.dim) {
		*pn *= 2;
	}
}

static void reanchor(struct vv_dev *d, uint64_t k)
{
	d->t0_ns = slot_ns(d, k);
	d->f0 = slot_frame(d, k);
	d->k0 = k;
	period(d, &d->pn, &d->pd);
	d->retime = 0;
}

int vv_stream_period_changed(struct vv_dev *d)
{
	if (d->streaming) {
		d->retime = 1;
		pthread_cond_broadcast(&d->cond);
	}
	return 0;
}

/* Reader position, across loops: `next` is the absolute index of the
 * frame rt_rtv_next() gives next, `cycle` how far into the take it is. */
struct playhead {
	struct rt_frame	fr;
	uint64_t	next;
	uint64_t	cycle;
	int		warned;
};

/* Advances to absolute frame f (>= the last one). 0, or -EPIPE when the
 * take has ended (RT_VV4L2_LOOP=0) or holds no frame. */
static int seek_frame(struct vv_dev *d, struct playhead *ph, uint64_t f)
{
	while (ph->next <= f) {
		int e = rt_rtv_next(d->rtv, &ph->fr);

		if (e == 0) {
			ph->next++;
			ph->cycle++;
			continue;
		}
		if (e != -EPIPE && !ph->warned) {
			ph->warned = 1;
			rt_log(LOG_ERR, "%s: frame %llu: %s, the take ends there",
			       vv_cfg.source, (unsigned long long)ph->cycle,
			       rt_strerror(e));
		}
		if (!vv_cfg.loop || ph->cycle == 0 || rt_rtv_rewind(d->rtv) < 0)
			return -EPIPE;
		ph->cycle = 0;
	}
	return 0;
}

static void gray_to_yuyv(uint8_t *dst, const struct rt_frame *fr)
{
	size_t n = (size_t)fr->width * fr->height;

	for (size_t i = 0; i < n; i++) {
		dst[2 * i] = fr->data[i];
		dst[2 * i + 1] = 128;
	}
}

/* Start of a JPEG's entropy-coded data (after SOS), or 0. */
static size_t jpeg_scan_start(const uint8_t *p, size_t n)
{
	for (size_t i = 2; i + 4 < n; i++)
		if (p[i] == 0xFF && p[i + 1] == 0xDA)
			return i + 2 + ((size_t)p[i + 2] << 8 | p[i + 3]);
	return 0;
}

/* Garbles bytes mid-picture, keeping SOI, headers and EOI: the JPEG
 * still parses and decodes wrong, as a bad USB transfer leaves it. */
static void corrupt(uint8_t *p, size_t n, int jpeg)
{
	size_t lo = jpeg ? jpeg_scan_start(p, n) : 0;
	size_t hi = jpeg ? n - 2 : n;
	size_t span, at;

	if (lo == 0 && jpeg)
		lo = n / 2;
	if (hi <= lo)
		return;
	span = (hi - lo) / 4 ? (hi - lo) / 4 : 1;
	span = span > 64 ? 64 : span;
	at = lo + (hi - lo - span) / 2;
	for (size_t i = at; i < at + span; i++) {
		p[i] ^= 0x55;
		if (p[i] == 0xFF)
			p[i] = 0xFE;
	}
}

/* Copies the frame into buffer b and applies slot k's faults. */
static void fill(struct vv_dev *d, struct vv_buf *b, const struct rt_frame *fr,
		 uint64_t k, int64_t ts_ns)
{
	uint8_t *dst = d->mem + b->offset;
	int jpeg = d->pixfmt == V4L2_PIX_FMT_MJPEG;
	size_t n;

	b->flags = 0;
	if (fr->fmt == RT_PIX_GRAY) {
		gray_to_yuyv(dst, fr);
		n = (size_t)fr->width * fr->height * 2;
	} else {
		n = fr->size;
		if (n > d->sizeimage) {	/* uvcvideo: overflow is an error */
			n = d->sizeimage;
			b->flags |= V4L2_BUF_FLAG_ERROR;
		}
		memcpy(dst, fr->data, n);
	}
	if (vv_frameset_has(&vv_cfg.corrupt, k))
		corrupt(dst, n, jpeg);
	if (vv_frameset_has(&vv_cfg.truncate, k))
		n = n * 3 / 5 ? n * 3 / 5 : 1;	/* cuts off EOI and more */
	if (vv_frameset_has(&vv_cfg.error, k))
		b->flags |= V4L2_BUF_FLAG_ERROR;
	if (vv_frameset_has(&vv_cfg.ts_jump, k))
		ts_ns += vv_cfg.ts_jump_ms * 1000000;
	b->bytesused = (uint32_t)n;
	b->sequence = (uint32_t)k;
	b->ts_us = ts_ns / 1000;
}

/* Waits (locked) until deadline on CLOCK_MONOTONIC, stop, or (when
 * on_retime) a period change. 0, or -1 on stop. */
static int wait_until(struct vv_dev *d, int64_t deadline, int on_retime)
{
	struct timespec ts = {
		.tv_sec = deadline / 1000000000,
		.tv_nsec = deadline % 1000000000,
	};

	while (!d->stop && !(on_retime && d->retime) && vv_now_ns() < deadline)
		pthread_cond_timedwait(&d->cond, &vv_lock, &ts);
	return d->stop ? -1 : 0;
}

/* Waits until slot k may be delivered. 0, 1 (the period changed before
 * the slot came: recompute it), -1 (stop). */
static int wait_slot(struct vv_dev *d, uint64_t k, int64_t ts)
{
	int64_t delay = vv_frameset_has(&vv_cfg.slow, k)
		? vv_cfg.slow_ms * 1000000 : 0;

	if (vv_cfg.realtime) {
		if (wait_until(d, ts + delay, 1) < 0)
			return -1;
		return d->retime && vv_now_ns() < ts + delay;
	}
	while (!d->stop && !d->n_queued)
		pthread_cond_wait(&d->cond, &vv_lock);
	if (delay && wait_until(d, vv_now_ns() + delay, 0) < 0)
		return -1;
	return d->stop ? -1 : 0;
}

/* Delivers slot k into the oldest queued buffer, if any (locked; drops
 * the lock for the copy: the buffer is ACTIVE, ours alone). */
static void deliver(struct vv_dev *d, uint64_t k, int64_t ts,
		    const struct rt_frame *fr)
{
	static const char byte = 'f';
	struct vv_buf *b;
	unsigned i;

	if (vv_frameset_has(&vv_cfg.drop, k) || !d->n_queued)
		return;
	i = d->queued[0];
	memmove(d->queued, d->queued + 1, --d->n_queued * sizeof(d->queued[0]));
	b = &d->bufs[i];
	b->state = VV_BUF_ACTIVE;
	pthread_mutex_unlock(&vv_lock);
	fill(d, b, fr, k, ts);
	pthread_mutex_lock(&vv_lock);
	b->state = VV_BUF_DONE;
	d->done[d->n_done++] = i;
	if (d->owner && d->owner->peer >= 0)
		send(d->owner->peer, &byte, 1, MSG_DONTWAIT | MSG_NOSIGNAL);
	pthread_cond_broadcast(&d->cond);
}

static int unplug_now(uint64_t k)
{
	int no = 0;

	return vv_cfg.unplug_at >= 0 && k == (uint64_t)vv_cfg.unplug_at &&
	       atomic_compare_exchange_strong(&unplugged, &no, 1);
}

static void *producer(void *arg)
{
	struct vv_dev *d = arg;
	struct playhead ph = { .next = 0 };
	int ended = rt_rtv_rewind(d->rtv) < 0;

	pthread_mutex_lock(&vv_lock);
	while (!d->stop && !ended) {
		uint64_t k = d->k;
		uint64_t f;
		int64_t ts;
		int w;

		if (d->retime)
			reanchor(d, k);
		f = slot_frame(d, k);
		ts = slot_ns(d, k);
		pthread_mutex_unlock(&vv_lock);
		ended = seek_frame(d, &ph, f) < 0;
		pthread_mutex_lock(&vv_lock);
		if (ended)
			break;
		w = wait_slot(d, k, ts);
		if (w < 0)
			break;
		if (w > 0)
			continue;	/* the period changed before this slot */
		/* Unplugged when slot N is due: frames before it could be
		 * dequeued, those still undequeued are lost with the node. */
		if (unplug_now(k)) {
			vv_unplug(d);
			break;
		}
		deliver(d, k, ts, &ph.fr);
		d->k = k + 1;
	}
	/* A take that ended: the camera stays on and sends nothing. */
	while (!d->stop && !d->gone)
		pthread_cond_wait(&d->cond, &vv_lock);
	pthread_mutex_unlock(&vv_lock);
	return NULL;
}

/* ---- queue ioctls ---- */

/* STREAMOFF joins the producer without the lock: queue changes wait. */
static void wait_stable(struct vv_dev *d)
{
	while (d->joining)
		pthread_cond_wait(&d->cond, &vv_lock);
}

static void drain(int fd, unsigned n)
{
	char c;

	while (fd >= 0 && n-- && recv(fd, &c, 1, MSG_DONTWAIT) == 1)
		;
}

/* Stops the producer and returns every buffer to the program
 * (vb2's queue cancel). fd, when >= 0, is drained of ready bytes. */
static void stream_stop(struct vv_dev *d, int fd)
{
	if (d->thread_live) {
		pthread_t t = d->thread;

		d->stop = 1;
		d->joining = 1;
		pthread_cond_broadcast(&d->cond);
		pthread_mutex_unlock(&vv_lock);
		pthread_join(t, NULL);
		pthread_mutex_lock(&vv_lock);
		d->thread_live = 0;
		d->joining = 0;
	}
	d->streaming = 0;
	if (!d->gone)
		drain(fd, d->n_done);
	for (unsigned i = 0; i < d->n_bufs; i++)
		d->bufs[i].state = VV_BUF_DEQUEUED;
	d->n_queued = 0;
	d->n_done = 0;
	pthread_cond_broadcast(&d->cond);
}

void vv_queue_release(struct vv_dev *d, struct vv_fh *fh)
{
	(void)fh;
	wait_stable(d);
	stream_stop(d, -1);
	bufs_free(d);
	d->owner = NULL;
}

static int reqbufs(struct vv_fh *fh, struct v4l2_requestbuffers *rb)
{
	struct vv_dev *d = fh->dev;
	unsigned n;
	int e;

	if (rb->type != CAP_TYPE)
		return -EINVAL;
	rb->capabilities = BUF_CAPS;
	rb->flags = 0;
	memset(rb->reserved, 0, sizeof(rb->reserved));
	if (rb->memory != V4L2_MEMORY_MMAP)
		return -EINVAL;
	if (d->owner && d->owner != fh)
		return -EBUSY;
	if (d->streaming)
		return -EBUSY;
	bufs_free(d);
	d->owner = NULL;
	if (rb->count == 0)
		return 0;
	n = rb->count > VV_MAX_BUFS ? VV_MAX_BUFS : rb->count;
	e = bufs_alloc(d, n);
	if (e < 0)
		return e;
	d->owner = fh;
	rb->count = n;
	return 0;
}

static int buf_check(const struct vv_dev *d, const struct v4l2_buffer *b)
{
	if (b->type != CAP_TYPE || b->index >= d->n_bufs)
		return -EINVAL;
	return 0;
}

static int querybuf(struct vv_dev *d, struct v4l2_buffer *b)
{
	int e = buf_check(d, b);

	if (e < 0)
		return e;
	fill_v4l2_buf(d, b->index, b);
	return 0;
}

static int qbuf(struct vv_fh *fh, struct v4l2_buffer *b)
{
	struct vv_dev *d = fh->dev;
	struct vv_buf *vb;
	int e = buf_check(d, b);

	if (e < 0)
		return e;
	if (d->owner != fh)
		return -EBUSY;
	if (b->memory != V4L2_MEMORY_MMAP)
		return -EINVAL;
	if (b->flags & V4L2_BUF_FLAG_REQUEST_FD)
		return -EBADR;	/* no request API, as vb2 says */
	vb = &d->bufs[b->index];
	if (vb->state != VV_BUF_DEQUEUED)
		return -EINVAL;
	vb->state = VV_BUF_QUEUED;
	vb->bytesused = 0;
	vb->sequence = 0;
	vb->flags = 0;
	vb->ts_us = 0;
	d->queued[d->n_queued++] = b->index;
	pthread_cond_broadcast(&d->cond);
	fill_v4l2_buf(d, b->index, b);
	return 0;
}

static int dqbuf(struct vv_fh *fh, int fd, struct v4l2_buffer *b)
{
	struct vv_dev *d = fh->dev;
	unsigned i;
	char c;

	if (b->type != CAP_TYPE || b->memory != V4L2_MEMORY_MMAP)
		return -EINVAL;
	if (d->owner && d->owner != fh)
		return -EBUSY;
	for (;;) {
		if (d->gone)
			return -ENODEV;
		if (fh->closed)
			return -EBADF;
		if (!d->streaming)
			return -EINVAL;
		if (d->n_done)
			break;
		if (vv_real.fcntl(fd, F_GETFL) & O_NONBLOCK)
			return -EAGAIN;
		pthread_cond_wait(&d->cond, &vv_lock);
	}
	i = d->done[0];
	memmove(d->done, d->done + 1, --d->n_done * sizeof(d->done[0]));
	recv(fd, &c, 1, MSG_DONTWAIT);
	/* vb2 reports the dequeued state: no DONE, ERROR kept. */
	d->bufs[i].state = VV_BUF_DEQUEUED;
	fill_v4l2_buf(d, i, b);
	b->flags |= d->bufs[i].flags;
	return 0;
}

static int streamon(struct vv_fh *fh, const uint32_t *type)
{
	struct vv_dev *d = fh->dev;

	if (*type != CAP_TYPE)
		return -EINVAL;
	if (d->owner && d->owner != fh)
		return -EBUSY;
	if (!d->n_bufs)
		return -EINVAL;
	if (d->streaming)
		return 0;
	d->streaming = 1;
	d->stop = 0;
	d->k = 0;
	d->k0 = 0;
	d->f0 = 0;
	d->t0_ns = vv_now_ns() / 1000 * 1000;	/* whole microseconds */
	period(d, &d->pn, &d->pd);
	d->retime = 0;
	if (pthread_create(&d->thread, NULL, producer, d)) {
		d->streaming = 0;
		return -ENOMEM;
	}
	d->thread_live = 1;
	return 0;
}

static int streamoff(struct vv_fh *fh, int fd, const uint32_t *type)
{
	struct vv_dev *d = fh->dev;

	if (*type != CAP_TYPE)
		return -EINVAL;
	if (d->owner && d->owner != fh)
		return -EBUSY;
	stream_stop(d, fd);
	return 0;
}

int vv_ioctl_stream(struct vv_fh *fh, int fd, unsigned cmd, void *arg)
{
	struct vv_dev *d = fh->dev;

	wait_stable(d);
	if (d->gone)	/* it may have gone while we waited */
		return -ENODEV;
	switch (cmd) {
	case VIDIOC_REQBUFS:
		return reqbufs(fh, arg);
	case VIDIOC_QUERYBUF:
		return querybuf(d, arg);
	case VIDIOC_QBUF:
		return qbuf(fh, arg);
	case VIDIOC_DQBUF:
		return dqbuf(fh, fd, arg);
	case VIDIOC_STREAMON:
		return streamon(fh, arg);
	case VIDIOC_STREAMOFF:
		return streamoff(fh, fd, arg);
	}
	return -ENOTTY;
}

/* ---- mmap ---- */

static int map_record(void *addr, struct vv_dev *d, unsigned index)
{
	for (unsigned i = 0; i < MAX_MAPS; i++)
		if (!maps[i].addr) {
			maps[i].addr = addr;
			maps[i].dev = d;
			maps[i].index = index;
			atomic_fetch_add(&n_maps, 1);
			return 0;
		}
	return -ENOMEM;
}

void *vv_mmap(struct vv_fh *fh, void *addr, size_t len, int prot, int flags,
	      off_t off, int *ret_err)
{
	struct vv_dev *d = fh->dev;
	int type = flags & MAP_TYPE;
	void *p;

	*ret_err = EINVAL;
	if (d->gone) {
		*ret_err = ENODEV;
		return MAP_FAILED;
	}
	/* vb2: shared, readable for capture, within one buffer. */
	if ((type != MAP_SHARED && type != MAP_SHARED_VALIDATE) ||
	    !(prot & PROT_READ) || !len || len > page_align(d->sizeimage))
		return MAP_FAILED;
	for (unsigned i = 0; i < d->n_bufs; i++) {
		if ((off_t)d->bufs[i].offset != off)
			continue;
		p = vv_real.mmap(addr, len, prot, flags, d->memfd, off);
		if (p == MAP_FAILED) {
			*ret_err = errno;
			return p;
		}
		if (map_record(p, d, i) == 0)
			d->bufs[i].n_maps++;
		return p;
	}
	return MAP_FAILED;
}

int vv_munmap_track(void *addr, size_t len)
{
	(void)len;
	if (!atomic_load(&n_maps))
		return 0;
	pthread_mutex_lock(&vv_lock);
	for (unsigned i = 0; i < MAX_MAPS; i++)
		if (maps[i].addr == addr) {
			maps[i].addr = NULL;
			atomic_fetch_sub(&n_maps, 1);
			maps[i].dev->bufs[maps[i].index].n_maps--;
			break;
		}
	pthread_mutex_unlock(&vv_lock);
	return 0;
}
