/* v4l2.c: the V4L2 backend: a UVC-style camera opened by node, by
 * /dev/v4l/by-id name or by USB identity; MJPEG or YUYV at the requested
 * size and rate; mmap streaming; every frame handed out in order with its
 * checked timestamp; unplug torn down fully and the same camera found
 * again, even under another /dev/videoN.
 *
 * Layout: struct rt_v4l2 embeds the common rt_capture first; n_bufs
 * driver buffers mapped read-only at open (REQBUFS, QUERYBUF, mmap) and
 * kept until free or unplug; the frame handed out points into one of them
 * and that buffer is queued again on release.
 *
 * Costs: one DQBUF (and at most one poll) per frame, one QBUF per release;
 * no copy and no allocation while streaming. Reading the controls back
 * (another thread) costs four QUERYCTRL and one G_EXT_CTRLS; fd_mu makes
 * the capture thread's teardown of an unplugged node wait for it, and is
 * never taken per frame. Opening scans sysfs once for the camera's
 * identity (a few file reads). Reopen after unplug rescans (or waits for
 * a libusb hotplug event) and renegotiates the recorded format: a few ms.
 *
 * Limits: single-planar capture only (what UVC gives); RT_V4L2_MAX_BUFS
 * buffers; one frame held by the caller at a time. */
#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#define RT_LOG_TAG "v4l2"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "base/rt_str.h"
#include "base/rt_time.h"
#include "capture/backend.h"
#include "capture/check.h"
#include "capture/usb.h"

#define RT_V4L2_MAX_BUFS	32
#define RT_V4L2_SCAN_US		1000000	/* rescan at least this often */
#define RT_V4L2_ARRIVAL_US	3000000	/* node appears after arrival */
#define RT_V4L2_NODES_MAX	64	/* /dev/videoN probed without sysfs */

struct v4l2_map {
	void	*mem;
	size_t	len;
};

enum {
	CTRL_EXPOSURE_AUTO,
	CTRL_EXPOSURE_PRIO,
	CTRL_EXPOSURE_ABS,
	CTRL_FOCUS_AUTO,
	CTRL_COUNT,
};

struct rt_v4l2 {
	rt_capture	base;
	int		fd;		/* -1 once torn down */
	pthread_mutex_t	fd_mu;		/* fd changes vs. read_controls */
	char		node[PATH_MAX];	/* node opened ("/dev/videoN") */
	char		byid[PATH_MAX];	/* by-id name asked for, or "" */
	struct rt_usb_id id;		/* USB identity, when known */
	int		have_id;
	rt_usb		*usb;
	int		watching;	/* libusb hotplug armed */
	int64_t		last_scan_us;
	int64_t		arrived_until_us;	/* scan at every call until */
	char		card[32];	/* QUERYCAP, identity of last resort */
	char		bus_info[32];

	/* Negotiated, kept for reopen. */
	uint32_t	pixfmt;		/* V4L2_PIX_FMT_* */
	uint32_t	width;
	uint32_t	height;
	uint32_t	bytesperline;
	double		fps;

	struct v4l2_map	bufs[RT_V4L2_MAX_BUFS];
	unsigned	n_bufs;
	int		streaming;
	int		gone;

	struct rt_frame	frame;		/* handed out */
	unsigned	frame_index;
	struct rt_seq_track seq;
	struct rt_ts_guard ts;

	atomic_int	warned_fps;
	atomic_int	warned_size;
	atomic_int	warned_fmt;
	atomic_int	warned_clock;
	atomic_int	warned_ts;
	atomic_int	warned_ahead;
	atomic_int	warned_rebase;
	atomic_int	warned_skip;	/* truncated */
	atomic_int	warned_flag;	/* flagged by the driver */
	atomic_int	warned_drop;
	atomic_int	warned_gone;
	atomic_int	warned_ctrl[CTRL_COUNT];
};

#define V4L2_OF(c) ((struct rt_v4l2 *)(c))

static int xioctl(int fd, unsigned long req, void *arg)
{
	int r;

	do
		r = ioctl(fd, req, arg);
	while (r < 0 && errno == EINTR);
	return r < 0 ? -errno : 0;
}

static uint32_t to_v4l2_fmt(enum rt_pixfmt f)
{
	return f == RT_PIX_YUYV ? V4L2_PIX_FMT_YUYV : V4L2_PIX_FMT_MJPEG;
}

static enum rt_pixfmt from_v4l2_fmt(uint32_t f)
{
	return f == V4L2_PIX_FMT_YUYV ? RT_PIX_YUYV : RT_PIX_MJPEG;
}

/* ---- opening a node ---- */

/* Opens path and checks it is a streaming capture device. The fd, or
 * -errno (-ENOTTY: not a capture node, e.g. UVC's metadata node). */
static int open_node(struct rt_v4l2 *v, const char *path)
{
	struct v4l2_capability cap;
	uint32_t caps;
	int fd, r;

	fd = open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	memset(&cap, 0, sizeof(cap));
	r = xioctl(fd, VIDIOC_QUERYCAP, &cap);
	if (r < 0) {
		close(fd);
		return r == -ENODEV ? r : -ENOTTY;
	}
	caps = cap.capabilities & V4L2_CAP_DEVICE_CAPS ? cap.device_caps :
							   cap.capabilities;
	if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
		close(fd);
		return -ENOTTY;
	}
	snprintf(v->card, sizeof(v->card), "%.*s", (int)sizeof(cap.card),
		 (const char *)cap.card);
	snprintf(v->bus_info, sizeof(v->bus_info), "%.*s",
		 (int)sizeof(cap.bus_info), (const char *)cap.bus_info);
	return fd;
}

/* The node behind a path: by-id names are symlinks to ../../videoN. */
static void resolve_node(const char *path, char *ret, size_t n)
{
	char buf[PATH_MAX];

	if (realpath(path, buf))
		rt_str_copy(ret, n, buf);
	else
		rt_str_copy(ret, n, path);
}

static int open_path(struct rt_v4l2 *v, const char *path)
{
	int fd = open_node(v, path);

	if (fd < 0)
		return fd;
	pthread_mutex_lock(&v->fd_mu);
	v->fd = fd;
	pthread_mutex_unlock(&v->fd_mu);
	resolve_node(path, v->node, sizeof(v->node));
	return 0;
}

/* First capture-capable node among the camera's (UVC gives a metadata
 * node too). */
static int open_by_usb(struct rt_v4l2 *v)
{
	char paths[RT_USB_MAX_NODES][RT_NODE_PATH_MAX];
	size_t n = 0;
	int r = rt_usb_find_nodes(v->usb, &v->id, paths, RT_USB_MAX_NODES, &n);

	v->last_scan_us = rt_time_now_us();
	if (r < 0)
		return -ENOENT;
	r = -ENOENT;
	for (size_t i = 0; i < n; i++) {
		r = open_path(v, paths[i]);
		if (r == 0)
			return 0;
	}
	return r;
}

/* Identity learned from sysfs, so a replug is found under any node. */
static void learn_identity(struct rt_v4l2 *v)
{
	struct rt_usb_id id;

	if (rt_usb_identify_node(v->usb, v->node, &id) == 0) {
		v->id = id;
		v->have_id = 1;
	}
}

/* ---- negotiation ---- */

static int enum_has_fmt(int fd, uint32_t pixfmt, int *ret_enumerable)
{
	struct v4l2_fmtdesc d;

	*ret_enumerable = 0;
	for (uint32_t i = 0; i < 64; i++) {
		memset(&d, 0, sizeof(d));
		d.index = i;
		d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		if (xioctl(fd, VIDIOC_ENUM_FMT, &d) < 0)
			break;
		*ret_enumerable = 1;
		if (d.pixelformat == pixfmt)
			return 1;
	}
	return 0;
}

/* S_FMT then G_FMT: what the driver really set. */
static int try_fmt(struct rt_v4l2 *v, uint32_t pixfmt, uint32_t w,
		   uint32_t h, struct v4l2_pix_format *ret)
{
	struct v4l2_format f;
	int r;

	memset(&f, 0, sizeof(f));
	f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	if (!w || !h) {
		r = xioctl(v->fd, VIDIOC_G_FMT, &f);
		if (r < 0)
			return r;
		w = f.fmt.pix.width;
		h = f.fmt.pix.height;
	}
	f.fmt.pix.width = w;
	f.fmt.pix.height = h;
	f.fmt.pix.pixelformat = pixfmt;
	f.fmt.pix.field = V4L2_FIELD_ANY;
	r = xioctl(v->fd, VIDIOC_S_FMT, &f);
	if (r < 0)
		return r;
	r = xioctl(v->fd, VIDIOC_G_FMT, &f);
	if (r < 0)
		return r;
	if (f.fmt.pix.pixelformat != pixfmt || !f.fmt.pix.width ||
	    !f.fmt.pix.height)
		return -EINVAL;
	*ret = f.fmt.pix;
	return 0;
}

static void keep_fmt(struct rt_v4l2 *v, const struct v4l2_pix_format *p)
{
	v->pixfmt = p->pixelformat;
	v->width = p->width;
	v->height = p->height;
	v->bytesperline = p->pixelformat == V4L2_PIX_FMT_YUYV ?
			  (p->bytesperline ? p->bytesperline : p->width * 2) : 0;
}

/* The requested format first, the other one if the camera lacks it. */
static int negotiate_fmt(struct rt_v4l2 *v)
{
	const struct rt_capture_config *cfg = &v->base.cfg;
	uint32_t want = to_v4l2_fmt(cfg->fmt);
	uint32_t order[2] = { want, want == V4L2_PIX_FMT_MJPEG ?
				    V4L2_PIX_FMT_YUYV : V4L2_PIX_FMT_MJPEG };
	struct v4l2_pix_format p;
	int enumerable, r = -EINVAL;

	for (int i = 0; i < 2; i++) {
		if (!enum_has_fmt(v->fd, order[i], &enumerable) && enumerable)
			continue;
		r = try_fmt(v, order[i], cfg->width, cfg->height, &p);
		if (r == 0)
			break;
	}
	if (r < 0) {
		rt_log(LOG_ERR, "'%s': neither MJPEG nor YUYV at %ux%u: %s",
		       v->node, cfg->width, cfg->height, rt_strerror(r));
		return r == -ENODEV ? r : -EINVAL;
	}
	if (p.pixelformat != want)
		rt_log_once(&v->warned_fmt, LOG_WARNING,
			    "'%s': no %s, using %s, ignoring", v->node,
			    rt_pixfmt_name(cfg->fmt),
			    rt_pixfmt_name(from_v4l2_fmt(p.pixelformat)));
	if (cfg->width && cfg->height &&
	    (p.width != cfg->width || p.height != cfg->height))
		rt_log_once(&v->warned_size, LOG_WARNING,
			    "'%s': %ux%u requested, driver gives %ux%u, ignoring",
			    v->node, cfg->width, cfg->height, p.width, p.height);
	keep_fmt(v, &p);
	return 0;
}

/* The negotiated format again, after a replug: anything else is another
 * camera as far as the take is concerned. */
static int renegotiate_fmt(struct rt_v4l2 *v)
{
	struct v4l2_pix_format p;
	int r = try_fmt(v, v->pixfmt, v->width, v->height, &p);

	if (r < 0)
		return r;
	if (p.width != v->width || p.height != v->height) {
		rt_log(LOG_ERR, "'%s' came back giving %ux%u, not %ux%u",
		       v->node, p.width, p.height, v->width, v->height);
		return -EINVAL;
	}
	keep_fmt(v, &p);
	return 0;
}

static double parm_fps(const struct v4l2_streamparm *p)
{
	const struct v4l2_fract *t = &p->parm.capture.timeperframe;

	return t->numerator && t->denominator ?
	       (double)t->denominator / t->numerator : 0;
}

/* S_PARM at the requested rate, then G_PARM: the rate really given. */
static int negotiate_rate(struct rt_v4l2 *v)
{
	double want = v->base.cfg.fps;
	struct v4l2_streamparm p;
	double got;

	memset(&p, 0, sizeof(p));
	p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	if (xioctl(v->fd, VIDIOC_G_PARM, &p) == 0 &&
	    (p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
		/* 1/60, or 1000/59940 for fractional rates like 59.94 */
		p.parm.capture.timeperframe.numerator = 1000;
		p.parm.capture.timeperframe.denominator =
			(uint32_t)(want * 1000 + 0.5);
		if (want == (double)(uint32_t)want) {
			p.parm.capture.timeperframe.numerator = 1;
			p.parm.capture.timeperframe.denominator = (uint32_t)want;
		}
		if (xioctl(v->fd, VIDIOC_S_PARM, &p) < 0)
			rt_log(LOG_DEBUG, "'%s': S_PARM refused", v->node);
	}
	memset(&p, 0, sizeof(p));
	p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	got = xioctl(v->fd, VIDIOC_G_PARM, &p) == 0 ? parm_fps(&p) : 0;
	if (!(got > 0)) {
		rt_log_once(&v->warned_fps, LOG_WARNING,
			    "'%s': driver does not report its frame rate, assuming %g fps, ignoring",
			    v->node, want);
		got = want;
	} else if (got < want * 0.995) {
		rt_log_once(&v->warned_fps, LOG_WARNING,
			    "'%s': %g fps requested, driver gives %g fps (%s %ux%u); timing follows the real rate",
			    v->node, want, got,
			    rt_pixfmt_name(from_v4l2_fmt(v->pixfmt)), v->width,
			    v->height);
	}
	v->fps = got;
	return 0;
}

/* Sets one control, clamped to its range; a missing or refused control is
 * a warning (once per control), never a failure. */
static void set_ctrl(struct rt_v4l2 *v, int which, uint32_t id,
		     const char *name, int32_t value)
{
	struct v4l2_queryctrl q;
	struct v4l2_control c;
	int r;

	memset(&q, 0, sizeof(q));
	q.id = id;
	if (xioctl(v->fd, VIDIOC_QUERYCTRL, &q) < 0 ||
	    (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
		rt_log_once(&v->warned_ctrl[which], LOG_WARNING,
			    "'%s': no %s control, ignoring", v->node, name);
		return;
	}
	if (value < q.minimum)
		value = q.minimum;
	if (value > q.maximum)
		value = q.maximum;
	c.id = id;
	c.value = value;
	r = xioctl(v->fd, VIDIOC_S_CTRL, &c);
	if (r < 0)
		rt_log_once(&v->warned_ctrl[which], LOG_WARNING,
			    "'%s': setting %s to %d failed (%s), ignoring",
			    v->node, name, value, rt_strerror(r));
}

static int32_t get_ctrl(struct rt_v4l2 *v, uint32_t id, int32_t dflt)
{
	struct v4l2_control c = { .id = id };

	return xioctl(v->fd, VIDIOC_G_CTRL, &c) == 0 ? c.value : dflt;
}

/* Manual exposure keeps what auto exposure had chosen, capped: a bright
 * room keeps its short exposure, a dim one gets the cap, and the rate
 * never halves. With auto exposure on, the camera may still not lower the
 * frame rate (exposure_auto_priority off). */
static void apply_controls(struct rt_v4l2 *v)
{
	const struct rt_capture_controls *k = &v->base.cfg.controls;

	if (k->auto_exposure_off == 1) {
		int32_t cur = get_ctrl(v, V4L2_CID_EXPOSURE_ABSOLUTE, -1);

		set_ctrl(v, CTRL_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_AUTO,
			 "exposure_auto", V4L2_EXPOSURE_MANUAL);
		if (k->exposure_max_100us >= 0 &&
		    (cur < 0 || cur > k->exposure_max_100us))
			cur = k->exposure_max_100us;
		if (cur >= 0)
			set_ctrl(v, CTRL_EXPOSURE_ABS,
				 V4L2_CID_EXPOSURE_ABSOLUTE,
				 "exposure_time_absolute", cur);
	} else if (k->auto_exposure_off == 0) {
		set_ctrl(v, CTRL_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_AUTO,
			 "exposure_auto", V4L2_EXPOSURE_APERTURE_PRIORITY);
		set_ctrl(v, CTRL_EXPOSURE_PRIO, V4L2_CID_EXPOSURE_AUTO_PRIORITY,
			 "exposure_auto_priority", 0);
	}
	if (k->focus_lock >= 0)
		set_ctrl(v, CTRL_FOCUS_AUTO, V4L2_CID_FOCUS_AUTO,
			 "focus_automatic_continuous", !k->focus_lock);
}

/* ---- buffers and streaming ---- */

static void unmap_bufs(struct rt_v4l2 *v)
{
	for (unsigned i = 0; i < v->n_bufs; i++)
		if (v->bufs[i].mem && v->bufs[i].mem != MAP_FAILED)
			munmap(v->bufs[i].mem, v->bufs[i].len);
	memset(v->bufs, 0, sizeof(v->bufs));
	v->n_bufs = 0;
}

static int map_buf(struct rt_v4l2 *v, unsigned i)
{
	struct v4l2_buffer b;
	int r;

	memset(&b, 0, sizeof(b));
	b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	b.memory = V4L2_MEMORY_MMAP;
	b.index = i;
	r = xioctl(v->fd, VIDIOC_QUERYBUF, &b);
	if (r < 0)
		return r;
	v->bufs[i].len = b.length;
	v->bufs[i].mem = mmap(NULL, b.length, PROT_READ, MAP_SHARED, v->fd,
			      b.m.offset);
	if (v->bufs[i].mem == MAP_FAILED) {
		v->bufs[i].mem = NULL;
		return -errno;
	}
	return 0;
}

static int alloc_bufs(struct rt_v4l2 *v)
{
	struct v4l2_requestbuffers rb;
	unsigned want = v->base.cfg.n_buffers;
	size_t biggest = 0;
	int r;

	memset(&rb, 0, sizeof(rb));
	rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	rb.memory = V4L2_MEMORY_MMAP;
	rb.count = want > RT_V4L2_MAX_BUFS ? RT_V4L2_MAX_BUFS : want;
	r = xioctl(v->fd, VIDIOC_REQBUFS, &rb);
	if (r < 0)
		return r;
	/* One is with the caller at a time; two keep the driver filling. */
	if (rb.count < 3 || rb.count > RT_V4L2_MAX_BUFS) {
		rt_log(LOG_ERR, "'%s': driver gives %u buffers, need 3 to %u",
		       v->node, rb.count, RT_V4L2_MAX_BUFS);
		return -ENOMEM;
	}
	v->n_bufs = rb.count;
	for (unsigned i = 0; i < v->n_bufs; i++) {
		r = map_buf(v, i);
		if (r < 0) {
			unmap_bufs(v);
			return r;
		}
		if (v->bufs[i].len > biggest)
			biggest = v->bufs[i].len;
	}
	v->base.info.max_frame_size = biggest;
	return 0;
}

static int queue_buf(struct rt_v4l2 *v, unsigned i)
{
	struct v4l2_buffer b;

	memset(&b, 0, sizeof(b));
	b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	b.memory = V4L2_MEMORY_MMAP;
	b.index = i;
	return xioctl(v->fd, VIDIOC_QBUF, &b);
}

static int stream_on(struct rt_v4l2 *v)
{
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	int r;

	for (unsigned i = 0; i < v->n_bufs; i++) {
		r = queue_buf(v, i);
		if (r < 0)
			return r;
	}
	r = xioctl(v->fd, VIDIOC_STREAMON, &type);
	if (r < 0)
		return r;
	v->streaming = 1;
	/* A new stream numbers its frames afresh: not a gap. */
	memset(&v->seq, 0, sizeof(v->seq));
	return 0;
}

static void stream_off(struct rt_v4l2 *v)
{
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;

	if (v->streaming && v->fd >= 0)
		xioctl(v->fd, VIDIOC_STREAMOFF, &type);
	v->streaming = 0;
}

/* Everything the device holds, released: the node may be gone already. */
static void teardown(struct rt_v4l2 *v)
{
	stream_off(v);
	unmap_bufs(v);
	pthread_mutex_lock(&v->fd_mu);
	if (v->fd >= 0)
		close(v->fd);
	v->fd = -1;
	pthread_mutex_unlock(&v->fd_mu);
}

static void fill_info(struct rt_v4l2 *v)
{
	struct rt_capture_info *in = &v->base.info;

	rt_str_copy(in->device, sizeof(in->device), v->node);
	rt_str_copy(in->card, sizeof(in->card), v->card);
	in->width = v->width;
	in->height = v->height;
	in->fmt = from_v4l2_fmt(v->pixfmt);
	in->fps = v->fps;
}

/* Format, rate, controls and buffers on a freshly opened node. */
static int configure(struct rt_v4l2 *v, int again)
{
	int r = again ? renegotiate_fmt(v) : negotiate_fmt(v);

	if (r < 0)
		return r;
	r = negotiate_rate(v);
	if (r < 0)
		return r;
	apply_controls(v);
	r = alloc_bufs(v);
	if (r < 0) {
		rt_log(LOG_ERR, "'%s': cannot map buffers: %s", v->node,
		       rt_strerror(r));
		return r;
	}
	if (!again)
		rt_ts_guard_init(&v->ts, v->fps, 1);
	else
		rt_ts_guard_reset(&v->ts);
	fill_info(v);
	return 0;
}

/* ---- frames ---- */

static void mark_gone(struct rt_v4l2 *v, const char *why)
{
	teardown(v);
	v->gone = 1;
	rt_log_once(&v->warned_gone, LOG_WARNING,
		    "'%s' (%s) disappeared (%s), waiting for it to come back",
		    v->node, v->card, why);
}

static int is_gone_errno(int r)
{
	return r == -ENODEV || r == -ENXIO || r == -EIO || r == -EBADF;
}

static int64_t stamp_us(struct rt_v4l2 *v, const struct v4l2_buffer *b,
			int64_t now)
{
	if ((b->flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) !=
	    V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
		rt_log_once(&v->warned_clock, LOG_WARNING,
			    "'%s': timestamps not from the monotonic clock, using dequeue times, ignoring",
			    v->node);
		return now;
	}
	return (int64_t)b->timestamp.tv_sec * 1000000 + b->timestamp.tv_usec;
}

/* Counts what a dequeued buffer says about the stream; 0 when it is a
 * frame to hand out, -EBADMSG when it is to be skipped. */
static int take_buf(struct rt_v4l2 *v, const struct v4l2_buffer *b)
{
	struct rt_frame *f = &v->frame;
	uint32_t gap = rt_seq_gap(&v->seq, b->sequence);
	int64_t now = rt_time_now_us();
	int bad;

	if (gap) {
		v->base.info.dropped += gap;
		rt_log_once(&v->warned_drop, LOG_NOTICE,
			    "'%s': driver dropped %u frame(s) before #%u (counted)",
			    v->node, gap, b->sequence);
	}
	f->data = v->bufs[b->index].mem;
	f->size = b->bytesused <= v->bufs[b->index].len ?
		  b->bytesused : v->bufs[b->index].len;
	f->width = v->width;
	f->height = v->height;
	f->stride = v->bytesperline;
	f->fmt = from_v4l2_fmt(v->pixfmt);
	f->sequence = b->sequence;
	f->flags = b->flags & V4L2_BUF_FLAG_ERROR ? RT_FRAME_ERROR : 0;
	if (rt_frame_check(f) < 0) {
		v->base.info.errors++;
		rt_log_once(f->flags ? &v->warned_flag : &v->warned_skip,
			    LOG_WARNING,
			    "'%s': frame #%u %s, skipping such frames (counted)",
			    v->node, b->sequence,
			    f->flags ? "flagged as bad by the driver" :
				       "truncated or not a JPEG");
		return -EBADMSG;
	}
	f->ts_us = rt_ts_guard_apply(&v->ts, stamp_us(v, b, now), b->sequence,
				     now, &bad);
	if (bad) {
		v->base.info.bad_timestamps++;
		rt_log_once(&v->warned_ts, LOG_WARNING,
			    "'%s': frame #%u has a timestamp out of order, estimating such stamps (counted)",
			    v->node, b->sequence);
	}
	if (v->ts.n_rebases)
		rt_log_once(&v->warned_rebase, LOG_WARNING,
			    "'%s': the driver's clock stepped by %+lld ms, following it from frame #%u",
			    v->node, (long long)(-v->ts.rebased_by_us / 1000),
			    b->sequence);
	if (v->ts.ahead_mode)
		rt_log_once(&v->warned_ahead, LOG_NOTICE,
			    "'%s': timestamps run ahead of the clock (a replay?), checking only their order",
			    v->node);
	v->frame_index = b->index;
	return 0;
}

/* Waits for the next buffer until deadline. 0, -EAGAIN, or -ENODEV when
 * the device went away. */
static int wait_frame(struct rt_v4l2 *v, int64_t deadline_us)
{
	struct pollfd p = { .fd = v->fd, .events = POLLIN };
	int64_t left = deadline_us - rt_time_now_us();
	int r;

	if (left <= 0)
		return -EAGAIN;
	r = poll(&p, 1, (int)((left + 999) / 1000));
	if (r < 0)
		return errno == EINTR ? 0 : -errno;
	if (r == 0)
		return -EAGAIN;
	if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
		mark_gone(v, p.revents & POLLHUP ? "hang-up" : "poll error");
		return -ENODEV;
	}
	return 0;
}

static int v4l2_grab(rt_capture *c, const struct rt_frame **ret)
{
	struct rt_v4l2 *v = V4L2_OF(c);
	int64_t deadline = rt_time_now_us() +
			   (int64_t)c->cfg.timeout_ms * 1000;

	if (v->gone || v->fd < 0)
		return -ENODEV;
	for (;;) {
		struct v4l2_buffer b;
		int r;

		memset(&b, 0, sizeof(b));
		b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		b.memory = V4L2_MEMORY_MMAP;
		r = xioctl(v->fd, VIDIOC_DQBUF, &b);
		if (r == -EAGAIN) {
			r = wait_frame(v, deadline);
			if (r < 0)
				return r;
			continue;
		}
		if (is_gone_errno(r)) {
			mark_gone(v, rt_strerror(r));
			return -ENODEV;
		}
		if (r < 0)
			return r;
		if (b.index >= v->n_bufs) {
			c->info.errors++;
			continue;
		}
		if (take_buf(v, &b) == 0) {
			*ret = &v->frame;
			return 0;
		}
		queue_buf(v, b.index);	/* skipped: back to the driver now */
	}
}

static void v4l2_release(rt_capture *c, const struct rt_frame *f)
{
	struct rt_v4l2 *v = V4L2_OF(c);

	(void)f;
	/* A failure shows up at the next DQBUF or poll, which tears down. */
	if (v->fd >= 0 && v->streaming)
		queue_buf(v, v->frame_index);
}

static int v4l2_start(rt_capture *c)
{
	struct rt_v4l2 *v = V4L2_OF(c);
	int r;

	if (v->gone || v->fd < 0)
		return -ENODEV;
	r = stream_on(v);
	if (is_gone_errno(r)) {
		mark_gone(v, rt_strerror(r));
		return -ENODEV;
	}
	if (r < 0)
		rt_log(LOG_ERR, "'%s': cannot start streaming: %s", v->node,
		       rt_strerror(r));
	return r;
}

static int v4l2_stop(rt_capture *c)
{
	stream_off(V4L2_OF(c));
	return 0;
}

/* ---- finding the camera again ---- */

static int reopen_node(struct rt_v4l2 *v, const char *path)
{
	int r = open_path(v, path);

	if (r < 0)
		return r;
	r = configure(v, 1);
	if (r == 0 && v->base.started)
		r = stream_on(v);
	if (r < 0)
		teardown(v);
	return r;
}

/* Last resort for a non-USB node without sysfs: the same card on the same
 * bus, under any /dev/videoN. */
static int reopen_by_caps(struct rt_v4l2 *v)
{
	char card[32], bus[32], path[RT_NODE_PATH_MAX];

	if (!v->card[0] || !v->bus_info[0])
		return -ENODEV;
	memcpy(card, v->card, sizeof(card));
	memcpy(bus, v->bus_info, sizeof(bus));
	for (unsigned n = 0; n < RT_V4L2_NODES_MAX; n++) {
		int fd;

		snprintf(path, sizeof(path), "/dev/video%u", n);
		fd = open_node(v, path);
		if (fd < 0)
			continue;
		close(fd);
		if (!strcmp(card, v->card) && !strcmp(bus, v->bus_info) &&
		    reopen_node(v, path) == 0)
			return 0;
		memcpy(v->card, card, sizeof(card));
		memcpy(v->bus_info, bus, sizeof(bus));
	}
	return -ENODEV;
}

/* With hotplug, a scan is due for a few seconds after the device arrived
 * (its node appears once the driver has bound it), and once a second in
 * case an event was missed; without hotplug, at every call. */
static int scan_due(struct rt_v4l2 *v)
{
	int64_t now = rt_time_now_us();

	if (!v->watching)
		return 1;
	if (rt_usb_arrived(v->usb) == 1)
		v->arrived_until_us = now + RT_V4L2_ARRIVAL_US;
	return now < v->arrived_until_us ||
	       now - v->last_scan_us >= RT_V4L2_SCAN_US;
}

static int reopen_by_usb(struct rt_v4l2 *v)
{
	char paths[RT_USB_MAX_NODES][RT_NODE_PATH_MAX];
	size_t n = 0;

	if (!scan_due(v))
		return -ENODEV;
	v->last_scan_us = rt_time_now_us();
	if (rt_usb_find_nodes(v->usb, &v->id, paths, RT_USB_MAX_NODES, &n) < 0)
		return -ENODEV;
	for (size_t i = 0; i < n; i++)
		if (reopen_node(v, paths[i]) == 0)
			return 0;
	return -ENODEV;
}

static int try_reopen(struct rt_v4l2 *v)
{
	if (v->have_id && reopen_by_usb(v) == 0)
		return 0;
	if (v->byid[0] && reopen_node(v, v->byid) == 0)
		return 0;
	if (!v->have_id && !v->byid[0]) {
		if (reopen_node(v, v->base.device) == 0)
			return 0;
		return reopen_by_caps(v);
	}
	return -ENODEV;
}

static int v4l2_reopen(rt_capture *c)
{
	struct rt_v4l2 *v = V4L2_OF(c);
	char old[PATH_MAX];
	int r;

	if (!v->gone)
		return 0;
	memcpy(old, v->node, sizeof(old));
	r = try_reopen(v);
	if (r < 0)
		return r;
	v->gone = 0;
	rt_log_rearm(&v->warned_gone);
	rt_log(LOG_NOTICE, "'%s' is back as '%s'", old, v->node);
	return 0;
}

static void v4l2_destroy(rt_capture *c)
{
	struct rt_v4l2 *v = V4L2_OF(c);

	teardown(v);
	rt_usb_free(v->usb);
	pthread_mutex_destroy(&v->fd_mu);
	free(v);
}

/* ---- controls read back ---- */

static const uint32_t readback_ids[] = {
	V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_ABSOLUTE,
	V4L2_CID_EXPOSURE_AUTO_PRIORITY, V4L2_CID_FOCUS_AUTO,
};
#define N_READBACK (sizeof(readback_ids) / sizeof(readback_ids[0]))

/* 1 when the device has control id and it can be read. */
static int readable_ctrl(int fd, uint32_t id)
{
	struct v4l2_queryctrl q = { .id = id };

	return xioctl(fd, VIDIOC_QUERYCTRL, &q) == 0 &&
	       !(q.flags & (V4L2_CTRL_FLAG_DISABLED | V4L2_CTRL_FLAG_WRITE_ONLY));
}

/* The values of the controls in ec[n], in one call when the driver has
 * extended controls (one consistent snapshot), else one by one. */
static int get_values(int fd, struct v4l2_ext_control *ec, uint32_t n)
{
	struct v4l2_ext_controls cs = {
		.which = V4L2_CTRL_WHICH_CUR_VAL, .count = n, .controls = ec,
	};
	int r;

	if (!n)
		return 0;
	r = xioctl(fd, VIDIOC_G_EXT_CTRLS, &cs);
	if (r != -ENOTTY)
		return r;
	for (uint32_t i = 0; i < n; i++) {
		struct v4l2_control c = { .id = ec[i].id };

		r = xioctl(fd, VIDIOC_G_CTRL, &c);
		if (r < 0)
			return r;
		ec[i].value = c.value;
	}
	return 0;
}

static void readback_store(struct rt_capture_readback *rb, uint32_t id,
			   int32_t value)
{
	switch (id) {
	case V4L2_CID_EXPOSURE_AUTO:
		rb->auto_exposure_off = value == V4L2_EXPOSURE_MANUAL;
		break;
	case V4L2_CID_EXPOSURE_ABSOLUTE:
		rb->exposure_100us = value;
		break;
	case V4L2_CID_EXPOSURE_AUTO_PRIORITY:
		rb->exposure_auto_priority = value != 0;
		break;
	case V4L2_CID_FOCUS_AUTO:
		rb->focus_lock = value == 0;
		break;
	}
}

static int read_locked(int fd, struct rt_capture_readback *ret)
{
	struct v4l2_ext_control ec[N_READBACK];
	struct rt_capture_readback rb = { -1, -1, -1, -1 };
	uint32_t n = 0;
	int r;

	memset(ec, 0, sizeof(ec));
	for (size_t i = 0; i < N_READBACK; i++)
		if (readable_ctrl(fd, readback_ids[i]))
			ec[n++].id = readback_ids[i];
	r = get_values(fd, ec, n);
	if (r < 0)
		return r;
	for (uint32_t i = 0; i < n; i++)
		readback_store(&rb, ec[i].id, ec[i].value);
	*ret = rb;
	return 0;
}

static int v4l2_read_controls(rt_capture *c, struct rt_capture_readback *ret)
{
	struct rt_v4l2 *v = V4L2_OF(c);
	int r = -ENODEV;

	pthread_mutex_lock(&v->fd_mu);
	if (v->fd >= 0)
		r = read_locked(v->fd, ret);
	pthread_mutex_unlock(&v->fd_mu);
	return r;
}

static const struct rt_capture_ops v4l2_ops = {
	.name = "v4l2",
	.start = v4l2_start,
	.stop = v4l2_stop,
	.grab = v4l2_grab,
	.release = v4l2_release,
	.reopen = v4l2_reopen,
	.read_controls = v4l2_read_controls,
	.destroy = v4l2_destroy,
};

/* ---- open ---- */

static int open_device(struct rt_v4l2 *v)
{
	const char *dev = v->base.device;
	int r;

	if (!strncmp(dev, "usb:", 4)) {
		r = rt_usb_parse(dev, &v->id);
		if (r < 0) {
			rt_log(LOG_ERR, "'%s': not usb:VID:PID[:SERIAL]", dev);
			return r;
		}
		v->have_id = 1;
		r = open_by_usb(v);
	} else {
		if (!strncmp(dev, "/dev/v4l/", 9))
			rt_str_copy(v->byid, sizeof(v->byid), dev);
		r = open_path(v, dev);
		if (r == 0)
			learn_identity(v);
	}
	if (r < 0)
		rt_log(LOG_ERR, "'%s': %s", dev,
		       r == -ENOTTY ? "not a streaming capture device" :
				      rt_strerror(r));
	return r;
}

/* A USB camera is watched for hotplug; polling by identity otherwise. */
static void arm_hotplug(struct rt_v4l2 *v)
{
	if (v->have_id)
		v->watching = rt_usb_watch(v->usb, &v->id) == 0;
}

int rt_v4l2_open(const struct rt_capture_config *cfg, rt_capture **ret)
{
	struct rt_v4l2 *v = calloc(1, sizeof(*v));
	int r;

	if (!v)
		return -ENOMEM;
	rt_capture_base_init(&v->base, &v4l2_ops, cfg, RT_CAPTURE_V4L2);
	if (!v->base.device[0])
		rt_str_copy(v->base.device, sizeof(v->base.device),
				  "/dev/video0");
	v->fd = -1;
	pthread_mutex_init(&v->fd_mu, NULL);
	r = rt_usb_new(v->base.sysfs_root, &v->usb);
	if (r < 0)
		goto out_free;
	r = open_device(v);
	if (r < 0)
		goto out_free;
	r = configure(v, 0);
	if (r < 0)
		goto out_close;
	arm_hotplug(v);
	rt_log(LOG_INFO, "'%s' (%s): %s %ux%u at %g fps, %u buffers", v->node,
	       v->card, rt_pixfmt_name(v->base.info.fmt), v->width, v->height,
	       v->fps, v->n_bufs);
	*ret = &v->base;
	return 0;
out_close:
	teardown(v);
out_free:
	rt_usb_free(v->usb);
	pthread_mutex_destroy(&v->fd_mu);
	free(v);
	return r;
}
