/* ioctl.c: the virtual camera's ioctls other than buffers: capabilities,
 * formats, frame sizes and intervals, streaming parameters, controls,
 * inputs and priorities, with the V4L2 core's and uvcvideo's rules for
 * what is cleared, clamped, refused and with which errno.
 *
 * The camera offers what its fixture holds: one pixel format (MJPEG, or
 * YUYV for YUYV and gray takes) at one size, at the take's rate and its
 * halves and quarters. Controls: the camera class, auto exposure (manual
 * or aperture priority, as UVC), exposure time (100 us units; in manual
 * mode a long exposure lowers the frame rate, as on a sensor) and
 * continuous autofocus. All O(1). */
#define RT_LOG_TAG "vv4l2"
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/utsname.h>

#include "base/rt_log.h"
#include "vv4l2.h"

#define CAP_TYPE	V4L2_BUF_TYPE_VIDEO_CAPTURE
#define N_INTERVALS	3	/* the take's rate, 1/2, 1/4 */

static void copy_name(char *dst, size_t n, const char *src)
{
	size_t len = strnlen(src, n - 1);

	memset(dst, 0, n);
	memcpy(dst, src, len);
}

/* ---- capabilities ---- */

static uint32_t kernel_version(void)
{
	struct utsname u;
	unsigned a = 0, b = 0, c = 0;

	if (uname(&u) == 0)
		sscanf(u.release, "%u.%u.%u", &a, &b, &c);
	return (a << 16) | (b << 8) | (c > 255 ? 255 : c);
}

static int querycap(struct v4l2_capability *c)
{
	memset(c, 0, sizeof(*c));
	copy_name((char *)c->driver, sizeof(c->driver), "vv4l2");
	copy_name((char *)c->card, sizeof(c->card), vv_cfg.card);
	copy_name((char *)c->bus_info, sizeof(c->bus_info),
		  "usb-0000:00:14.0-1");
	c->version = kernel_version();
	c->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING |
			 V4L2_CAP_EXT_PIX_FORMAT;
	c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
	return 0;
}

/* ---- formats ---- */

static int enum_fmt(const struct vv_dev *d, struct v4l2_fmtdesc *f)
{
	uint32_t index = f->index;
	uint32_t type = f->type;

	if (type != CAP_TYPE || index != 0)
		return -EINVAL;
	memset(f, 0, sizeof(*f));
	f->index = index;
	f->type = type;
	f->pixelformat = d->pixfmt;
	if (d->pixfmt == V4L2_PIX_FMT_MJPEG) {
		f->flags = V4L2_FMT_FLAG_COMPRESSED;
		copy_name((char *)f->description, sizeof(f->description),
			  "Motion-JPEG");
	} else {
		copy_name((char *)f->description, sizeof(f->description),
			  "YUYV 4:2:2");
	}
	return 0;
}

/* One format at one size: whatever was asked, this is the closest. */
static void fill_pix(const struct vv_dev *d, struct v4l2_pix_format *p)
{
	memset(p, 0, sizeof(*p));
	p->width = d->width;
	p->height = d->height;
	p->pixelformat = d->pixfmt;
	p->field = V4L2_FIELD_NONE;
	p->bytesperline = d->pixfmt == V4L2_PIX_FMT_YUYV ? 2 * d->width : 0;
	p->sizeimage = d->sizeimage;
	p->colorspace = V4L2_COLORSPACE_SRGB;
	p->priv = V4L2_PIX_FMT_PRIV_MAGIC;
	p->ycbcr_enc = V4L2_YCBCR_ENC_DEFAULT;
	p->quantization = V4L2_QUANTIZATION_DEFAULT;
	p->xfer_func = V4L2_XFER_FUNC_DEFAULT;
}

static int g_fmt(const struct vv_dev *d, struct v4l2_format *f)
{
	if (f->type != CAP_TYPE)
		return -EINVAL;
	memset(&f->fmt, 0, sizeof(f->fmt));
	fill_pix(d, &f->fmt.pix);
	return 0;
}

static int s_fmt(const struct vv_dev *d, struct v4l2_format *f, int set)
{
	if (f->type != CAP_TYPE)
		return -EINVAL;
	/* uvcvideo refuses a new format once buffers exist, even the same. */
	if (set && (d->n_bufs || d->streaming))
		return -EBUSY;
	return g_fmt(d, f);
}

static int enum_framesizes(const struct vv_dev *d,
			   struct v4l2_frmsizeenum *s)
{
	if (s->index != 0 || s->pixel_format != d->pixfmt)
		return -EINVAL;
	s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
	s->discrete.width = d->width;
	s->discrete.height = d->height;
	memset(s->reserved, 0, sizeof(s->reserved));
	return 0;
}

static uint32_t gcd32(uint32_t a, uint32_t b)
{
	while (b) {
		uint32_t t = a % b;

		a = b;
		b = t;
	}
	return a;
}

/* i-th interval: the take's frame period times 1, 2, 4, reduced. */
static struct v4l2_fract interval(const struct vv_dev *d, unsigned i)
{
	uint32_t num = d->hdr.fps_den << i;
	uint32_t den = d->hdr.fps_num;
	uint32_t g = gcd32(num, den);

	return (struct v4l2_fract){ .numerator = num / g, .denominator = den / g };
}

static int enum_frameintervals(const struct vv_dev *d,
			       struct v4l2_frmivalenum *v)
{
	if (v->index >= N_INTERVALS || v->pixel_format != d->pixfmt ||
	    v->width != d->width || v->height != d->height)
		return -EINVAL;
	v->type = V4L2_FRMIVAL_TYPE_DISCRETE;
	v->discrete = interval(d, v->index);
	memset(v->reserved, 0, sizeof(v->reserved));
	return 0;
}

/* ---- streaming parameters ---- */

static int g_parm(const struct vv_dev *d, struct v4l2_streamparm *p)
{
	if (p->type != CAP_TYPE)
		return -EINVAL;
	memset(&p->parm, 0, sizeof(p->parm));
	p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
	p->parm.capture.timeperframe.numerator = d->tpf_num;
	p->parm.capture.timeperframe.denominator = d->tpf_den;
	return 0;
}

static double fps_of(struct v4l2_fract f)
{
	return (double)f.denominator / f.numerator;
}

/* The nearest advertised interval, as uvcvideo picks; then the faulty
 * camera's ceiling (RT_VV4L2_MAX_FPS): the fastest one under it. */
static struct v4l2_fract pick_interval(const struct vv_dev *d,
				       struct v4l2_fract want)
{
	double fps = want.numerator && want.denominator ? fps_of(want) : 1e9;
	unsigned best = 0;

	for (unsigned i = 1; i < N_INTERVALS; i++) {
		double e = fps_of(interval(d, i)) - fps;
		double eb = fps_of(interval(d, best)) - fps;

		if ((e < 0 ? -e : e) < (eb < 0 ? -eb : eb))
			best = i;
	}
	while (vv_cfg.max_fps && best + 1 < N_INTERVALS &&
	       fps_of(interval(d, best)) > vv_cfg.max_fps + 1e-9)
		best++;
	return interval(d, best);
}

static int s_parm(struct vv_dev *d, struct v4l2_streamparm *p)
{
	struct v4l2_fract f;

	if (p->type != CAP_TYPE)
		return -EINVAL;
	if (d->streaming)
		return -EBUSY;
	f = pick_interval(d, p->parm.capture.timeperframe);
	d->tpf_num = f.numerator;
	d->tpf_den = f.denominator;
	return g_parm(d, p);
}

/* ---- controls ---- */

struct ctrl_desc {
	uint32_t	id;
	uint32_t	type;
	const char	*name;
	int32_t		min;
	int32_t		max;
	int32_t		step;
	int32_t		def;
	uint32_t	flags;
	uint64_t	menu_skip;	/* menu indices that do not exist */
};

/* Sorted by id, for NEXT_CTRL enumeration. */
static const struct ctrl_desc ctrls[] = {
	{ V4L2_CID_CAMERA_CLASS, V4L2_CTRL_TYPE_CTRL_CLASS, "Camera Controls",
	  0, 0, 0, 0, V4L2_CTRL_FLAG_READ_ONLY | V4L2_CTRL_FLAG_WRITE_ONLY, 0 },
	{ V4L2_CID_EXPOSURE_AUTO, V4L2_CTRL_TYPE_MENU, "Auto Exposure",
	  0, 3, 1, V4L2_EXPOSURE_APERTURE_PRIORITY, 0,
	  (1u << V4L2_EXPOSURE_AUTO) | (1u << V4L2_EXPOSURE_SHUTTER_PRIORITY) },
	{ V4L2_CID_EXPOSURE_ABSOLUTE, V4L2_CTRL_TYPE_INTEGER,
	  "Exposure Time, Absolute", 3, 2047, 1, 156, 0, 0 },
	{ V4L2_CID_FOCUS_AUTO, V4L2_CTRL_TYPE_BOOLEAN,
	  "Focus, Automatic Continuous", 0, 1, 1, 1, 0, 0 },
};

static const char *const exposure_menu[] = {
	[V4L2_EXPOSURE_MANUAL] = "Manual Mode",
	[V4L2_EXPOSURE_APERTURE_PRIORITY] = "Aperture Priority Mode",
};

static const struct ctrl_desc *ctrl_find(uint32_t id)
{
	for (size_t i = 0; i < sizeof(ctrls) / sizeof(ctrls[0]); i++)
		if (ctrls[i].id == id)
			return &ctrls[i];
	return NULL;
}

/* The control after id (V4L2_CTRL_FLAG_NEXT_CTRL); none is compound. */
static const struct ctrl_desc *ctrl_lookup(uint32_t id)
{
	uint32_t next = id & (V4L2_CTRL_FLAG_NEXT_CTRL |
			      V4L2_CTRL_FLAG_NEXT_COMPOUND);
	uint32_t base = id & ~next;

	if (!next)
		return ctrl_find(id);
	if (!(next & V4L2_CTRL_FLAG_NEXT_CTRL))
		return NULL;
	for (size_t i = 0; i < sizeof(ctrls) / sizeof(ctrls[0]); i++)
		if (ctrls[i].id > base)
			return &ctrls[i];
	return NULL;
}

static int32_t *ctrl_value(struct vv_dev *d, uint32_t id)
{
	switch (id) {
	case V4L2_CID_EXPOSURE_AUTO:
		return &d->exposure_auto;
	case V4L2_CID_EXPOSURE_ABSOLUTE:
		return &d->exposure_abs;
	case V4L2_CID_FOCUS_AUTO:
		return &d->focus_auto;
	}
	return NULL;
}

/* Exposure time does nothing while auto exposure runs: UVC says so. */
static uint32_t ctrl_flags(const struct vv_dev *d, const struct ctrl_desc *c)
{
	uint32_t f = c->flags;

	if (c->id == V4L2_CID_EXPOSURE_ABSOLUTE &&
	    d->exposure_auto != V4L2_EXPOSURE_MANUAL)
		f |= V4L2_CTRL_FLAG_INACTIVE;
	return f;
}

static int queryctrl(const struct vv_dev *d, struct v4l2_queryctrl *q)
{
	const struct ctrl_desc *c = ctrl_lookup(q->id);

	if (!c)
		return -EINVAL;
	memset(q, 0, sizeof(*q));
	q->id = c->id;
	q->type = c->type;
	copy_name((char *)q->name, sizeof(q->name), c->name);
	q->minimum = c->min;
	q->maximum = c->max;
	q->step = c->step;
	q->default_value = c->def;
	q->flags = ctrl_flags(d, c);
	return 0;
}

static int query_ext_ctrl(const struct vv_dev *d, struct v4l2_query_ext_ctrl *q)
{
	const struct ctrl_desc *c = ctrl_lookup(q->id);

	if (!c)
		return -EINVAL;
	memset(q, 0, sizeof(*q));
	q->id = c->id;
	q->type = c->type;
	copy_name(q->name, sizeof(q->name), c->name);
	q->minimum = c->min;
	q->maximum = c->max;
	q->step = (uint64_t)c->step;
	q->default_value = c->def;
	q->flags = ctrl_flags(d, c);
	q->elem_size = c->type == V4L2_CTRL_TYPE_CTRL_CLASS ? 0 : 4;
	q->elems = 1;
	return 0;
}

static int querymenu(struct v4l2_querymenu *m)
{
	const struct ctrl_desc *c = ctrl_find(m->id);
	uint32_t i = m->index;

	if (!c || c->type != V4L2_CTRL_TYPE_MENU || i < (uint32_t)c->min ||
	    i > (uint32_t)c->max || (c->menu_skip >> i & 1))
		return -EINVAL;
	memset(m->name, 0, sizeof(m->name));
	copy_name((char *)m->name, sizeof(m->name), exposure_menu[i]);
	m->reserved = 0;
	return 0;
}

/* The core's validation: integers clamp to range and step, booleans
 * normalize, menus refuse (ERANGE out of range, EINVAL a hole). */
static int ctrl_validate(const struct ctrl_desc *c, int32_t *v)
{
	switch (c->type) {
	case V4L2_CTRL_TYPE_INTEGER: {
		int64_t x = *v < c->min ? c->min : *v > c->max ? c->max : *v;

		x = c->min + (x - c->min + c->step / 2) / c->step * c->step;
		*v = (int32_t)(x > c->max ? x - c->step : x);
		return 0;
	}
	case V4L2_CTRL_TYPE_BOOLEAN:
		*v = !!*v;
		return 0;
	case V4L2_CTRL_TYPE_MENU:
		if (*v < c->min || *v > c->max)
			return -ERANGE;
		return (c->menu_skip >> *v & 1) ? -EINVAL : 0;
	}
	return -EACCES;
}

int vv_ctrl_event_fill(const struct vv_dev *d, uint32_t id,
		       uint32_t changes, struct v4l2_event *ev)
{
	const struct ctrl_desc *c = ctrl_find(id);

	if (!c)
		return -EINVAL;
	memset(ev, 0, sizeof(*ev));
	ev->type = V4L2_EVENT_CTRL;
	ev->id = id;
	ev->u.ctrl.changes = changes;
	ev->u.ctrl.type = c->type;
	ev->u.ctrl.flags = ctrl_flags(d, c);
	ev->u.ctrl.minimum = c->min;
	ev->u.ctrl.maximum = c->max;
	ev->u.ctrl.step = c->step;
	ev->u.ctrl.default_value = c->def;
	if (c->type != V4L2_CTRL_TYPE_CTRL_CLASS)
		ev->u.ctrl.value = *ctrl_value((struct vv_dev *)d, id);
	return 0;
}

static void ctrl_event(struct vv_dev *d, const struct vv_fh *from,
		       uint32_t id, uint32_t changes)
{
	struct v4l2_event ev;

	if (vv_ctrl_event_fill(d, id, changes, &ev) == 0)
		vv_event_ctrl(d, from, &ev);
}

static void ctrl_store(struct vv_dev *d, const struct vv_fh *from,
		       uint32_t id, int32_t v)
{
	int32_t *p = ctrl_value(d, id);

	if (*p == v)
		return;
	*p = v;
	ctrl_event(d, from, id, V4L2_EVENT_CTRL_CH_VALUE);
	/* Exposure time turns (in)active with auto exposure. */
	if (id == V4L2_CID_EXPOSURE_AUTO)
		ctrl_event(d, NULL, V4L2_CID_EXPOSURE_ABSOLUTE,
			   V4L2_EVENT_CTRL_CH_FLAGS);
	if (id == V4L2_CID_EXPOSURE_AUTO || id == V4L2_CID_EXPOSURE_ABSOLUTE)
		vv_stream_period_changed(d);
}

static int g_ctrl(struct vv_dev *d, struct v4l2_control *c)
{
	const struct ctrl_desc *cd = ctrl_find(c->id);

	if (!cd)
		return -EINVAL;
	if (cd->flags & V4L2_CTRL_FLAG_WRITE_ONLY)
		return -EACCES;
	c->value = *ctrl_value(d, c->id);
	return 0;
}

static int s_ctrl(struct vv_fh *fh, struct v4l2_control *c)
{
	struct vv_dev *d = fh->dev;
	const struct ctrl_desc *cd = ctrl_find(c->id);
	int32_t v = c->value;
	int e;

	if (!cd)
		return -EINVAL;
	if (cd->flags & V4L2_CTRL_FLAG_READ_ONLY)
		return -EACCES;
	e = ctrl_validate(cd, &v);
	if (e < 0)
		return e;
	ctrl_store(d, fh, c->id, v);
	c->value = v;
	return 0;
}

/* ---- extended controls ---- */

enum { EXT_G, EXT_S, EXT_TRY };

static int which_valid(uint32_t which)
{
	return which == V4L2_CTRL_WHICH_CUR_VAL ||
	       which == V4L2_CTRL_WHICH_DEF_VAL ||
	       which == V4L2_CTRL_CLASS_CAMERA;
}

/* Up-front checks of control i: exists, in the class asked for, and
 * readable (G) or writable (S, TRY). */
static int ext_check(const struct v4l2_ext_controls *cs, uint32_t i, int op,
		     const struct ctrl_desc **ret)
{
	const struct ctrl_desc *c = ctrl_find(cs->controls[i].id);

	if (!c)
		return -EINVAL;
	if (cs->which != V4L2_CTRL_WHICH_CUR_VAL &&
	    cs->which != V4L2_CTRL_WHICH_DEF_VAL &&
	    V4L2_CTRL_ID2WHICH(c->id) != cs->which)
		return -EINVAL;
	if (op == EXT_G && (c->flags & V4L2_CTRL_FLAG_WRITE_ONLY))
		return -EACCES;
	if (op != EXT_G && (c->flags & V4L2_CTRL_FLAG_READ_ONLY))
		return -EACCES;
	*ret = c;
	return 0;
}

/* The core's error_idx: the failing index for TRY, count for G and S
 * when the failure came before any control was touched. */
static int ext_ctrls(struct vv_fh *fh, struct v4l2_ext_controls *cs, int op)
{
	struct vv_dev *d = fh->dev;
	const struct ctrl_desc *c[16];
	int32_t v[16];
	uint32_t n = cs->count;
	int e = 0;

	cs->error_idx = n;
	if (!which_valid(cs->which) ||
	    (op != EXT_G && cs->which == V4L2_CTRL_WHICH_DEF_VAL))
		return -EINVAL;
	if (n == 0)
		return 0;
	if (n > V4L2_CID_MAX_CTRLS)
		return -ENOMEM;
	if (!cs->controls)
		return -EFAULT;
	if (n > 16)	/* more than we have, so some id repeats or is unknown */
		return -EINVAL;
	for (uint32_t i = 0; i < n && !e; i++) {
		e = ext_check(cs, i, op, &c[i]);
		if (!e && op != EXT_G) {
			v[i] = cs->controls[i].value;
			e = ctrl_validate(c[i], &v[i]);
		}
		if (e)
			cs->error_idx = op == EXT_TRY ? i : n;
	}
	if (e)
		return e;
	for (uint32_t i = 0; i < n; i++) {
		if (op == EXT_G)
			cs->controls[i].value = cs->which == V4L2_CTRL_WHICH_DEF_VAL
				? c[i]->def : *ctrl_value(d, c[i]->id);
		else
			cs->controls[i].value = v[i];
		if (op == EXT_S)
			ctrl_store(d, fh, c[i]->id, v[i]);
	}
	return 0;
}

/* ---- inputs ---- */

static int enuminput(struct v4l2_input *in)
{
	uint32_t index = in->index;

	if (index != 0)
		return -EINVAL;
	memset(in, 0, sizeof(*in));
	copy_name((char *)in->name, sizeof(in->name), "Camera 1");
	in->type = V4L2_INPUT_TYPE_CAMERA;
	return 0;
}

/* ---- dispatch ---- */

/* What the core refuses to a handle below the highest priority. */
static int prio_checked(unsigned cmd)
{
	switch (cmd) {
	case VIDIOC_S_FMT:
	case VIDIOC_S_PARM:
	case VIDIOC_S_CTRL:
	case VIDIOC_S_EXT_CTRLS:
	case VIDIOC_S_INPUT:
	case VIDIOC_S_PRIORITY:
	case VIDIOC_REQBUFS:
	case VIDIOC_CREATE_BUFS:
	case VIDIOC_STREAMON:
	case VIDIOC_STREAMOFF:
		return 1;
	}
	return 0;
}

static int ioctl_info(struct vv_fh *fh, unsigned cmd, void *arg)
{
	struct vv_dev *d = fh->dev;

	switch (cmd) {
	case VIDIOC_QUERYCAP:
		return querycap(arg);
	case VIDIOC_ENUM_FMT:
		return enum_fmt(d, arg);
	case VIDIOC_G_FMT:
		return g_fmt(d, arg);
	case VIDIOC_S_FMT:
		return s_fmt(d, arg, 1);
	case VIDIOC_TRY_FMT:
		return s_fmt(d, arg, 0);
	case VIDIOC_ENUM_FRAMESIZES:
		return enum_framesizes(d, arg);
	case VIDIOC_ENUM_FRAMEINTERVALS:
		return enum_frameintervals(d, arg);
	case VIDIOC_G_PARM:
		return g_parm(d, arg);
	case VIDIOC_S_PARM:
		return s_parm(d, arg);
	case VIDIOC_ENUMINPUT:
		return enuminput(arg);
	case VIDIOC_G_INPUT:
		*(int *)arg = 0;
		return 0;
	case VIDIOC_S_INPUT:
		return *(int *)arg == 0 ? 0 : -EINVAL;
	case VIDIOC_G_PRIORITY:
		/* The core answers the device's highest, not the handle's. */
		*(uint32_t *)arg = vv_prio_max(d);
		return 0;
	case VIDIOC_S_PRIORITY:
		return vv_prio_set(fh, *(uint32_t *)arg);
	}
	return -ENOTTY;
}

static int ioctl_ctrl(struct vv_fh *fh, unsigned cmd, void *arg)
{
	struct vv_dev *d = fh->dev;

	switch (cmd) {
	case VIDIOC_QUERYCTRL:
		return queryctrl(d, arg);
	case VIDIOC_QUERY_EXT_CTRL:
		return query_ext_ctrl(d, arg);
	case VIDIOC_QUERYMENU:
		return querymenu(arg);
	case VIDIOC_G_CTRL:
		return g_ctrl(d, arg);
	case VIDIOC_S_CTRL:
		return s_ctrl(fh, arg);
	case VIDIOC_G_EXT_CTRLS:
		return ext_ctrls(fh, arg, EXT_G);
	case VIDIOC_S_EXT_CTRLS:
		return ext_ctrls(fh, arg, EXT_S);
	case VIDIOC_TRY_EXT_CTRLS:
		return ext_ctrls(fh, arg, EXT_TRY);
	}
	return -ENOTTY;
}

/* Every request we answer; the rest (including known numbers with another
 * size) are ENOTTY, whatever their argument. */
static int known(unsigned cmd)
{
	static const unsigned cmds[] = {
		VIDIOC_QUERYCAP, VIDIOC_ENUM_FMT, VIDIOC_G_FMT, VIDIOC_S_FMT,
		VIDIOC_TRY_FMT, VIDIOC_ENUM_FRAMESIZES,
		VIDIOC_ENUM_FRAMEINTERVALS, VIDIOC_G_PARM, VIDIOC_S_PARM,
		VIDIOC_ENUMINPUT, VIDIOC_G_INPUT, VIDIOC_S_INPUT,
		VIDIOC_G_PRIORITY, VIDIOC_S_PRIORITY, VIDIOC_QUERYCTRL,
		VIDIOC_QUERY_EXT_CTRL, VIDIOC_QUERYMENU, VIDIOC_G_CTRL,
		VIDIOC_S_CTRL, VIDIOC_G_EXT_CTRLS, VIDIOC_S_EXT_CTRLS,
		VIDIOC_TRY_EXT_CTRLS, VIDIOC_SUBSCRIBE_EVENT,
		VIDIOC_UNSUBSCRIBE_EVENT, VIDIOC_DQEVENT, VIDIOC_REQBUFS,
		VIDIOC_QUERYBUF, VIDIOC_QBUF, VIDIOC_DQBUF, VIDIOC_STREAMON,
		VIDIOC_STREAMOFF,
	};

	for (size_t i = 0; i < sizeof(cmds) / sizeof(cmds[0]); i++)
		if (cmds[i] == cmd)
			return 1;
	return 0;
}

int vv_ioctl(struct vv_fh *fh, int fd, unsigned cmd, void *arg)
{
	int e;

	if (!known(cmd))
		return -ENOTTY;
	/* An unregistered node answers nothing else. */
	if (fh->dev->gone)
		return -ENODEV;
	if (!arg)
		return -EFAULT;
	if (prio_checked(cmd) && (e = vv_prio_check(fh)) < 0)
		return e;
	e = ioctl_info(fh, cmd, arg);
	if (e == -ENOTTY)
		e = ioctl_ctrl(fh, cmd, arg);
	if (e == -ENOTTY)
		e = vv_ioctl_event(fh, fd, cmd, arg);
	if (e == -ENOTTY)
		e = vv_ioctl_stream(fh, fd, cmd, arg);
	return e;
}
