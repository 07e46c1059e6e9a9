/* libcamera_cap.c: the libcamera backend as a capture.h vtable, over the
 * C interface of the C++ shim (libcamera.h). The shim hands frames over
 * from libcamera's thread through its ring; here they get the same checks
 * as V4L2 frames (flagged or truncated skipped, sequence gaps counted,
 * which includes the shim's ring drops, timestamps guarded). A disconnect
 * frees the shim entirely (libcamera allows one camera manager per
 * process) and reopen starts a new one looking for the same camera id.
 *
 * Built without libcamera (RT_WITH_LIBCAMERA=0), opening says so and
 * returns -ENOTSUP. Costs: nothing beyond the shim's copy. */
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "libcamera"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "base/rt_str.h"
#include "base/rt_time.h"
#include "capture/backend.h"
#include "capture/check.h"
#include "capture/libcamera.h"

#if RT_WITH_LIBCAMERA

struct rt_lcap {
	rt_capture	base;
	rt_libcam	*lc;		/* NULL once disconnected */
	struct rt_libcam_params p;
	char		id[128];	/* the camera opened, for reopen */
	struct rt_frame	frame;
	struct rt_seq_track seq;
	struct rt_ts_guard ts;
	atomic_int	warned_ctrl;
	atomic_int	warned_skip;
	atomic_int	warned_ts;
	atomic_int	warned_gone;
};

#define LCAP_OF(c) ((struct rt_lcap *)(c))

static void fill_info(struct rt_lcap *l)
{
	struct rt_capture_info *in = &l->base.info;
	struct rt_libcam_info li;

	rt_libcam_get_info(l->lc, &li);
	if (snprintf(in->device, sizeof(in->device), "libcamera:%s", li.id) < 0)
		in->device[0] = '\0';
	rt_str_copy(in->card, sizeof(in->card), li.id);
	in->width = li.width;
	in->height = li.height;
	in->fmt = li.fmt;
	in->fps = li.fps;
	in->max_frame_size = li.max_frame_size;
}

static int lcap_start(rt_capture *c)
{
	struct rt_lcap *l = LCAP_OF(c);
	struct rt_libcam_info li;
	int r;

	if (!l->lc)
		return -ENODEV;
	r = rt_libcam_start(l->lc);
	if (r < 0) {
		rt_log(LOG_ERR, "'%s': cannot start: %s", l->id, rt_strerror(r));
		return r;
	}
	memset(&l->seq, 0, sizeof(l->seq));
	rt_libcam_get_info(l->lc, &li);
	if (li.ignored[0])
		rt_log_once(&l->warned_ctrl, LOG_WARNING,
			    "'%s': no %s control, ignoring", l->id, li.ignored);
	return 0;
}

static int lcap_stop(rt_capture *c)
{
	struct rt_lcap *l = LCAP_OF(c);

	return l->lc ? rt_libcam_stop(l->lc) : 0;
}

static void gone(struct rt_lcap *l)
{
	rt_libcam_free(l->lc);
	l->lc = NULL;
	rt_log_once(&l->warned_gone, LOG_WARNING,
		    "'%s' disconnected, waiting for it to come back", l->id);
}

/* Counts and checks one frame from the ring; 0 to hand it out. */
static int take(struct rt_lcap *l)
{
	struct rt_capture_info *in = &l->base.info;
	int64_t now = rt_time_now_us();
	int bad;

	in->dropped += rt_seq_gap(&l->seq, l->frame.sequence);
	if (rt_frame_check(&l->frame) < 0) {
		in->errors++;
		rt_log_once(&l->warned_skip, LOG_WARNING,
			    "'%s': frame #%u flagged or truncated, skipping such frames (counted)",
			    l->id, l->frame.sequence);
		return -EBADMSG;
	}
	l->frame.ts_us = rt_ts_guard_apply(&l->ts, l->frame.ts_us,
					   l->frame.sequence, now, &bad);
	if (bad) {
		in->bad_timestamps++;
		rt_log_once(&l->warned_ts, LOG_WARNING,
			    "'%s': frame #%u stamped out of order, estimating such stamps (counted)",
			    l->id, l->frame.sequence);
	}
	return 0;
}

static int lcap_grab(rt_capture *c, const struct rt_frame **ret)
{
	struct rt_lcap *l = LCAP_OF(c);
	int64_t deadline = rt_time_now_us() +
			   (int64_t)c->cfg.timeout_ms * 1000;

	for (;;) {
		int64_t left = deadline - rt_time_now_us();
		int r;

		if (!l->lc)
			return -ENODEV;
		if (left <= 0)
			return -EAGAIN;
		r = rt_libcam_next(l->lc, (int)((left + 999) / 1000), &l->frame);
		if (r == -ENODEV) {
			gone(l);
			return r;
		}
		if (r < 0)
			return r;
		if (take(l) == 0) {
			*ret = &l->frame;
			return 0;
		}
		rt_libcam_done(l->lc);
	}
}

static void lcap_release(rt_capture *c, const struct rt_frame *f)
{
	struct rt_lcap *l = LCAP_OF(c);

	(void)f;
	if (l->lc)
		rt_libcam_done(l->lc);
}

static int lcap_reopen(rt_capture *c)
{
	struct rt_lcap *l = LCAP_OF(c);
	struct rt_capture_info *in = &c->info;
	struct rt_libcam_params p = l->p;
	char err[256] = "";
	int r;

	if (l->lc)
		return 0;
	p.camera_id = l->id;
	p.width = in->width;
	p.height = in->height;
	p.fmt = in->fmt;
	r = rt_libcam_open(&p, &l->lc, err, sizeof(err));
	if (r < 0)
		return -ENODEV;
	fill_info(l);
	if (in->width != p.width || in->height != p.height || in->fmt != p.fmt) {
		rt_log(LOG_ERR, "'%s' came back with another format", l->id);
		gone(l);
		return -EINVAL;
	}
	if (c->started && (r = lcap_start(c)) < 0) {
		gone(l);
		return r == -ENODEV ? r : -EINVAL;
	}
	rt_log_rearm(&l->warned_gone);
	rt_log(LOG_NOTICE, "'%s' is back", l->id);
	return 0;
}

static void lcap_destroy(rt_capture *c)
{
	struct rt_lcap *l = LCAP_OF(c);

	rt_libcam_free(l->lc);
	free(l);
}

static const struct rt_capture_ops lcap_ops = {
	.name = "libcamera",
	.start = lcap_start,
	.stop = lcap_stop,
	.grab = lcap_grab,
	.release = lcap_release,
	.reopen = lcap_reopen,
	.destroy = lcap_destroy,
};

static void params_of(const rt_capture *c, struct rt_libcam_params *p)
{
	const char *id = c->device;

	if (!strncmp(id, "libcamera:", 10))
		id += 10;
	memset(p, 0, sizeof(*p));
	p->camera_id = id;
	p->width = c->cfg.width;
	p->height = c->cfg.height;
	p->fps = c->cfg.fps;
	p->fmt = c->cfg.fmt;
	p->n_buffers = c->cfg.n_buffers;
	p->auto_exposure_off = c->cfg.controls.auto_exposure_off;
	p->exposure_max_100us = c->cfg.controls.exposure_max_100us;
	p->focus_lock = c->cfg.controls.focus_lock;
}

int rt_libcam_capture_open(const struct rt_capture_config *cfg,
			   rt_capture **ret)
{
	struct rt_lcap *l = calloc(1, sizeof(*l));
	struct rt_libcam_info li;
	char err[256] = "";
	int r;

	if (!l)
		return -ENOMEM;
	rt_capture_base_init(&l->base, &lcap_ops, cfg, RT_CAPTURE_LIBCAMERA);
	params_of(&l->base, &l->p);
	r = rt_libcam_open(&l->p, &l->lc, err, sizeof(err));
	if (r < 0) {
		rt_log(LOG_ERR, "%s", err[0] ? err : rt_strerror(r));
		free(l);
		return r;
	}
	rt_libcam_get_info(l->lc, &li);
	rt_str_copy(l->id, sizeof(l->id), li.id);
	fill_info(l);
	rt_ts_guard_init(&l->ts, l->base.info.fps, 1);
	rt_log(LOG_INFO, "'%s': %s %ux%u", l->id,
	       rt_pixfmt_name(l->base.info.fmt), li.width, li.height);
	*ret = &l->base;
	return 0;
}

#else /* !RT_WITH_LIBCAMERA */

int rt_libcam_capture_open(const struct rt_capture_config *cfg,
			   rt_capture **ret)
{
	(void)ret;
	rt_log(LOG_ERR, "'%s': this build has no libcamera support (libcamera was not found at build time)",
	       cfg->device ? cfg->device : "");
	return -ENOTSUP;
}

#endif
