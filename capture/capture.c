/* capture.c: the public capture interface (capture.h): configuration
 * defaults, choosing a backend from the device string, and the thin
 * wrappers that enforce the borrow rules (one frame held at a time) and
 * keep the common counters before calling the backend's vtable
 * (backend.h). No allocation here beyond what backends do; each call
 * costs one indirect call. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define RT_LOG_TAG "capture"
#include "base/rt_log.h"
#include "base/rt_str.h"
#include "capture/backend.h"

void rt_capture_config_default(struct rt_capture_config *c)
{
	memset(c, 0, sizeof(*c));
	c->kind = RT_CAPTURE_AUTO;
	c->device = "/dev/video0";
	c->width = 1280;
	c->height = 720;
	c->fps = 60;
	c->fmt = RT_PIX_MJPEG;
	c->n_buffers = 16;
	c->timeout_ms = 1000;
	c->controls.auto_exposure_off = 1;
	c->controls.exposure_max_100us = 160;
	c->controls.focus_lock = 1;
	c->sysfs_root = "/sys";
	c->realtime = 0;
}

int rt_capture_backend_available(enum rt_capture_kind kind)
{
	switch (kind) {
	case RT_CAPTURE_AUTO:
	case RT_CAPTURE_V4L2:
	case RT_CAPTURE_FILE:
		return 1;
	case RT_CAPTURE_LIBCAMERA:
		return RT_WITH_LIBCAMERA;
	}
	return 0;
}

const char *rt_capture_kind_name(enum rt_capture_kind kind)
{
	switch (kind) {
	case RT_CAPTURE_AUTO:
		return "auto";
	case RT_CAPTURE_V4L2:
		return "v4l2";
	case RT_CAPTURE_LIBCAMERA:
		return "libcamera";
	case RT_CAPTURE_FILE:
		return "file";
	}
	return "unknown";
}

void rt_capture_base_init(rt_capture *c, const struct rt_capture_ops *ops,
			  const struct rt_capture_config *cfg,
			  enum rt_capture_kind kind)
{
	c->ops = ops;
	c->cfg = *cfg;
	rt_str_copy(c->device, sizeof(c->device),
			  cfg->device ? cfg->device : "");
	rt_str_copy(c->sysfs_root, sizeof(c->sysfs_root),
			  cfg->sysfs_root && *cfg->sysfs_root ? cfg->sysfs_root :
								"/sys");
	c->cfg.device = c->device;
	c->cfg.sysfs_root = c->sysfs_root;
	if (!c->cfg.n_buffers)
		c->cfg.n_buffers = 16;
	if (c->cfg.timeout_ms <= 0)
		c->cfg.timeout_ms = 1000;
	if (!(c->cfg.fps > 0))
		c->cfg.fps = 60;
	c->info.kind = kind;
	/* Cameras pace themselves; a file only when asked to. */
	c->info.realtime = kind != RT_CAPTURE_FILE || c->cfg.realtime;
	c->started = 0;
	c->held = NULL;
}

/* The backend a device string names: a USB identity or a character
 * device (a node, or a by-id link to one) is V4L2, and so is a missing
 * /dev/video* or /dev/v4l/ path (which then reports -ENOENT); libcamera
 * ids are prefixed; anything else (/dev/shm/take.rtv too) is a file. */
static enum rt_capture_kind kind_of(const char *dev)
{
	struct stat st;

	if (!dev || !*dev || !strncmp(dev, "usb:", 4))
		return RT_CAPTURE_V4L2;
	if (!strncmp(dev, "libcamera:", 10))
		return RT_CAPTURE_LIBCAMERA;
	if (stat(dev, &st) == 0)
		return S_ISCHR(st.st_mode) ? RT_CAPTURE_V4L2 : RT_CAPTURE_FILE;
	if (!strncmp(dev, "/dev/video", 10) || !strncmp(dev, "/dev/v4l/", 9))
		return RT_CAPTURE_V4L2;
	return RT_CAPTURE_FILE;
}

int rt_capture_open(const struct rt_capture_config *cfg, rt_capture **ret)
{
	enum rt_capture_kind kind = cfg->kind;

	if (kind == RT_CAPTURE_AUTO)
		kind = kind_of(cfg->device);
	switch (kind) {
	case RT_CAPTURE_V4L2:
		return rt_v4l2_open(cfg, ret);
	case RT_CAPTURE_FILE:
		if (!cfg->device || !*cfg->device)
			return -EINVAL;
		return rt_file_open(cfg, ret);
	case RT_CAPTURE_LIBCAMERA:
		return rt_libcam_capture_open(cfg, ret);
	case RT_CAPTURE_AUTO:
		break;
	}
	return -EINVAL;
}

int rt_capture_start(rt_capture *c)
{
	int r;

	if (c->started)
		return 0;
	r = c->ops->start(c);
	if (r == 0)
		c->started = 1;
	return r;
}

int rt_capture_stop(rt_capture *c)
{
	int r;

	if (!c->started)
		return 0;
	/* Stopping takes every buffer back from the caller too. */
	c->held = NULL;
	r = c->ops->stop(c);
	c->started = 0;
	return r;
}

int rt_capture_grab(rt_capture *c, const struct rt_frame **ret_frame)
{
	const struct rt_frame *f = NULL;
	int r;

	if (!c->started)
		return -EINVAL;
	if (c->held)
		return -EBUSY;
	r = c->ops->grab(c, &f);
	if (r < 0)
		return r;
	c->held = f;
	c->info.frames++;
	*ret_frame = f;
	return 0;
}

void rt_capture_release(rt_capture *c, const struct rt_frame *f)
{
	if (!f || f != c->held)
		return;
	c->held = NULL;
	c->ops->release(c, f);
}

int rt_capture_reopen(rt_capture *c)
{
	int r;

	c->held = NULL;
	r = c->ops->reopen(c);
	if (r == 0)
		c->info.reopens++;
	return r;
}

void rt_capture_get_info(const rt_capture *c, struct rt_capture_info *ret)
{
	*ret = c->info;
}

int rt_capture_read_controls(rt_capture *c, struct rt_capture_readback *ret)
{
	if (!c->ops->read_controls)
		return -ENOTSUP;
	return c->ops->read_controls(c, ret);
}

void rt_capture_free(rt_capture *c)
{
	if (!c)
		return;
	c->ops->destroy(c);
}
