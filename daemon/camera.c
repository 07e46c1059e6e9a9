/* camera.c: the capture + live pipeline behind the main loop (camera.h).
 *
 * Layout: a circular queue of RTD_CAM_QUEUE items (~1.1 KB each, about
 * 9 MB, allocated once), one mutex, one eventfd written only when the queue
 * goes from empty to non-empty (the main loop drains it all when woken).
 * Costs on the analysis thread per sample: one lock, one memcpy, at most
 * one eventfd write; per frame, one uncontended lock, plus the keeper's
 * copy of the frame while a take keeps its frames. Opening a camera runs
 * on the main loop (a V4L2 open and format negotiation: tens of ms), only
 * at start, on replug after an absence, on reconfiguration and every few
 * seconds while absent; camera.get reads the controls back there (a few
 * ioctls). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#define RT_LOG_TAG "camera"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "base/rt_time.h"
#include "daemon/camera.h"
#include "formats/fmt_common.h"

int64_t rtd_now_us(void)
{
	return rt_time_now_us();
}

const char *rtd_camera_state_name(enum rtd_cam_state s)
{
	switch (s) {
	case RTD_CAM_STREAMING:
		return "streaming";
	case RTD_CAM_IDLE:
		return "idle";
	case RTD_CAM_ERROR:
		return "error";
	case RTD_CAM_NONE:
	case RTD_CAM_ABSENT:
		break;
	}
	return "absent";
}

const char *rtd_pixfmt_fourcc(enum rt_pixfmt f)
{
	switch (f) {
	case RT_PIX_MJPEG:
		return "MJPG";
	case RT_PIX_YUYV:
		return "YUYV";
	case RT_PIX_GRAY:
		return "GREY";
	}
	return "?";
}

/* ---- the queue (analysis thread side) ---- */

static void push_item(struct rtd_camera *c, const struct rtd_cam_item *it)
{
	uint64_t one = 1;
	int wake = 0;

	atomic_store(&c->heartbeat_us, rtd_now_us());
	pthread_mutex_lock(&c->mu);
	if (c->q_count == RTD_CAM_QUEUE) {
		c->q_dropped++;
		pthread_mutex_unlock(&c->mu);
		rt_log_once(&c->warned_full, LOG_WARNING,
			    "main loop behind: dropping live samples (counted), ignoring");
		return;
	}
	c->queue[(c->q_head + c->q_count) % RTD_CAM_QUEUE] = *it;
	wake = c->q_count++ == 0;
	pthread_mutex_unlock(&c->mu);
	if (wake && write(c->efd, &one, sizeof(one)) < 0)
		rt_log_once(&c->warned_full, LOG_WARNING,
			    "eventfd write failed: %s, ignoring", strerror(errno));
}

/* The pipeline's generation travels in user via the camera itself: the
 * callbacks run only between rt_live_start and rt_live_stop of the
 * current pipeline, and generation changes only while none runs. */
static void on_sample(void *user, const struct rt_live_sample *s)
{
	struct rtd_camera *c = user;
	struct rtd_cam_item it = { .kind = RTD_CAM_SAMPLE,
				   .generation = c->generation,
				   .sample = *s };

	push_item(c, &it);
}

static void on_event(void *user, const struct rt_live_event *e)
{
	struct rtd_camera *c = user;
	struct rtd_cam_item it = { .kind = RTD_CAM_EVENT,
				   .generation = c->generation,
				   .event = *e };

	push_item(c, &it);
}

static void on_frame(void *user, const struct rt_frame *f)
{
	struct rtd_camera *c = user;

	pthread_mutex_lock(&c->keep_mu);
	if (c->keep)
		rt_keep_push(c->keep, f);
	pthread_mutex_unlock(&c->keep_mu);
}

void rtd_camera_keep(struct rtd_camera *c, rt_keep *k)
{
	pthread_mutex_lock(&c->keep_mu);
	c->keep = k;
	pthread_mutex_unlock(&c->keep_mu);
}

size_t rtd_camera_drain(struct rtd_camera *c, struct rtd_cam_item *out,
			size_t max)
{
	uint64_t n;
	size_t k = 0;

	if (read(c->efd, &n, sizeof(n)) < 0 && errno != EAGAIN)
		return 0;
	pthread_mutex_lock(&c->mu);
	while (k < max && c->q_count) {
		out[k++] = c->queue[c->q_head];
		c->q_head = (c->q_head + 1) % RTD_CAM_QUEUE;
		c->q_count--;
	}
	pthread_mutex_unlock(&c->mu);
	return k;
}

/* ---- lifecycle ---- */

int rtd_camera_init(struct rtd_camera *c, struct rtd_config *cfg)
{
	memset(c, 0, sizeof(*c));
	c->efd = -1;
	c->cfg = cfg;
	c->controls = cfg->controls;
	c->state = rtd_config_no_camera(cfg) ? RTD_CAM_NONE : RTD_CAM_ABSENT;
	c->queue = calloc(RTD_CAM_QUEUE, sizeof(*c->queue));
	if (!c->queue)
		return -ENOMEM;
	c->efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (c->efd < 0) {
		free(c->queue);
		return -errno;
	}
	pthread_mutex_init(&c->mu, NULL);
	pthread_mutex_init(&c->keep_mu, NULL);
	atomic_init(&c->heartbeat_us, rtd_now_us());
	c->stream_start_us = -1;
	return 0;
}

void rtd_camera_fini(struct rtd_camera *c)
{
	rtd_camera_close(c);
	if (c->efd >= 0)
		close(c->efd);
	pthread_mutex_destroy(&c->mu);
	pthread_mutex_destroy(&c->keep_mu);
	free(c->queue);
	c->queue = NULL;
	c->efd = -1;
}

static void live_config(const struct rtd_camera *c, const struct rt_roi *rois,
			size_t n_rois, struct rt_live_config *lc)
{
	rt_live_config_default(lc);
	lc->analysis_width = c->cfg->analysis_width;
	lc->analysis_height = c->cfg->analysis_height;
	lc->preset = c->cfg->preset;
	lc->n_rois = n_rois;
	memcpy(lc->rois, rois, n_rois * sizeof(*rois));
	lc->fps_low_ratio = c->cfg->fps_low_ratio;
	lc->on_sample = on_sample;
	lc->on_event = on_event;
	lc->on_frame = on_frame;
	lc->user = (void *)c;
}

static int start_live(struct rtd_camera *c, const struct rt_roi *rois,
		      size_t n_rois)
{
	struct rt_live_config lc;
	int r;

	live_config(c, rois, n_rois, &lc);
	c->generation++;
	r = rt_live_new(c->cap, &lc, &c->live);
	if (r == 0) {
		r = rt_live_start(c->live);
		if (r < 0) {
			rt_live_free(c->live);
			c->live = NULL;
		}
	}
	c->stream_start_us = -1;
	if (r == 0) {
		c->n_rois = n_rois;
		memcpy(c->rois, rois, n_rois * sizeof(*rois));
		atomic_store(&c->heartbeat_us, rtd_now_us());
	}
	return r;
}

static void capture_config(const struct rtd_camera *c,
			   struct rt_capture_config *cc)
{
	rt_capture_config_default(cc);
	cc->kind = c->cfg->backend;
	cc->device = c->cfg->device;
	cc->width = c->cfg->width;
	cc->height = c->cfg->height;
	cc->fps = c->cfg->fps;
	cc->fmt = c->cfg->format;
	cc->controls = c->controls;
	cc->realtime = c->cfg->realtime;
}

static void open_failed(struct rtd_camera *c, int r)
{
	int absent = r == -ENOENT || r == -ENODEV || r == -ENXIO;

	/* Retried every few seconds: say it once per kind of failure. */
	if (r != c->last_error)
		rt_log(absent ? LOG_NOTICE : LOG_ERR, "camera '%s': %s%s",
		       c->cfg->device, rt_strerror(r),
		       absent ? " (absent: retrying)" : "");
	c->last_error = r;
	c->state = absent ? RTD_CAM_ABSENT : RTD_CAM_ERROR;
}

int rtd_camera_open(struct rtd_camera *c, const struct rt_roi *rois,
		    size_t n_rois)
{
	struct rt_capture_config cc;
	int r;

	if (c->state == RTD_CAM_NONE)
		return -ENODEV;
	rtd_camera_close(c);
	capture_config(c, &cc);
	r = rt_capture_open(&cc, &c->cap);
	if (r == 0) {
		rt_capture_get_info(c->cap, &c->info);
		c->have_info = 1;
		r = start_live(c, rois, n_rois);
	}
	if (r < 0) {
		rtd_camera_close(c);
		open_failed(c, r);
		return r;
	}
	c->state = RTD_CAM_STREAMING;
	c->last_error = 0;
	rt_log(LOG_INFO, "camera %s (%s): %ux%u %s at %.3g fps, %zu ROI%s",
	       c->info.device, c->info.card[0] ? c->info.card : "no card name",
	       c->info.width, c->info.height, rtd_pixfmt_fourcc(c->info.fmt),
	       c->info.fps, n_rois, n_rois == 1 ? "" : "s");
	return 0;
}

void rtd_camera_close(struct rtd_camera *c)
{
	if (c->live) {
		rt_live_free(c->live);
		c->live = NULL;
	}
	if (c->cap) {
		rt_capture_get_info(c->cap, &c->info);
		rt_capture_free(c->cap);
		c->cap = NULL;
	}
	if (c->state == RTD_CAM_STREAMING)
		c->state = RTD_CAM_IDLE;
}

int rtd_camera_set_rois(struct rtd_camera *c, const struct rt_roi *rois,
			size_t n_rois)
{
	struct rt_roi old[RT_FLOW_MAX_ROIS];
	size_t n_old = c->n_rois;
	int r;

	if (!c->cap || !c->live)
		return -ENODEV;
	memcpy(old, c->rois, sizeof(old));
	rt_live_free(c->live);
	c->live = NULL;
	r = start_live(c, rois, n_rois);
	if (r < 0) {
		rt_log(LOG_ERR, "analysis with %zu ROIs failed: %s", n_rois,
		       rt_strerror(r));
		if (start_live(c, old, n_old) < 0)
			rtd_camera_close(c);
	}
	return r;
}

int rtd_camera_open_default(struct rtd_camera *c)
{
	struct rt_roi rois[RT_FLOW_MAX_ROIS], def[3];
	size_t n = rt_flow_default_rois(def);

	memcpy(rois, def, sizeof(def));
	if (c->cfg->n_rois) {
		memcpy(&rois[1], c->cfg->rois, c->cfg->n_rois * sizeof(*rois));
		n = 1 + c->cfg->n_rois;
	}
	return rtd_camera_open(c, rois, n);
}

int rtd_camera_set_controls(struct rtd_camera *c,
			    const struct rt_capture_controls *ctl)
{
	struct rt_roi rois[RT_FLOW_MAX_ROIS];
	size_t n = c->n_rois;

	memcpy(rois, c->rois, sizeof(rois));
	c->controls = *ctl;
	return rtd_camera_open(c, rois, n);
}

void rtd_camera_on_event(struct rtd_camera *c, const struct rt_live_event *e)
{
	switch (e->kind) {
	case RT_LIVE_UNPLUG:
		c->state = RTD_CAM_ABSENT;
		break;
	case RT_LIVE_REPLUG:
		c->state = RTD_CAM_STREAMING;
		if (c->cap)
			rt_capture_get_info(c->cap, &c->info);
		break;
	case RT_LIVE_END:
		c->state = RTD_CAM_IDLE;
		break;
	case RT_LIVE_ERROR:
		c->state = RTD_CAM_ERROR;
		c->last_error = e->error;
		break;
	case RT_LIVE_FPS_LOW:
	case RT_LIVE_FPS_OK:
		break;
	}
}

int rtd_camera_alive(struct rtd_camera *c, int64_t now_us)
{
	if (c->state != RTD_CAM_STREAMING || !c->live)
		return 1;
	return now_us - atomic_load(&c->heartbeat_us) < RTD_CAM_STALL_US;
}

/* ---- JSON ---- */

uint64_t rtd_camera_loop_drops(struct rtd_camera *c)
{
	uint64_t n;

	pthread_mutex_lock(&c->mu);
	n = c->q_dropped;
	pthread_mutex_unlock(&c->mu);
	return n;
}

json_t *rtd_camera_json(struct rtd_camera *c)
{
	struct rt_live_stats st = { 0 };
	const struct rt_capture_info *in = &c->info;

	if (c->live)
		rt_live_get_stats(c->live, &st);
	if (!c->have_info)
		return json_pack("{s:s,s:o,s:n,s:n,s:n,s:n,s:n,s:n,s:n,s:n,s:n,s:n}",
				 "state", rtd_camera_state_name(c->state),
				 "device", c->state == RTD_CAM_NONE ? json_null() :
					   json_string(c->cfg->device),
				 "card", "width", "height", "format",
				 "fps_negotiated", "fps", "frames", "drops",
				 "errors", "stream_start_us");
	return json_pack("{s:s,s:s,s:s,s:I,s:I,s:s,s:o,s:o,s:I,s:{s:I,s:I,s:I},s:I,s:o}",
			 "state", rtd_camera_state_name(c->state),
			 "device", in->device, "card", in->card,
			 "width", (json_int_t)in->width,
			 "height", (json_int_t)in->height,
			 "format", rtd_pixfmt_fourcc(in->fmt),
			 "fps_negotiated", rt_json_number(in->fps),
			 "fps", rt_json_number(c->live ? st.fps : 0),
			 "frames", (json_int_t)st.frames,
			 "drops", "ring", (json_int_t)st.ring_drops,
			 "capture", (json_int_t)st.capture_drops,
			 "loop", (json_int_t)rtd_camera_loop_drops(c),
			 "errors", (json_int_t)st.errors,
			 "stream_start_us", c->stream_start_us < 0 ? json_null() :
				json_integer(c->stream_start_us));
}

static json_t *control_json(int v)
{
	return v < 0 ? json_null() : json_boolean(v);
}

static json_t *int_json(int32_t v)
{
	return v < 0 ? json_null() : json_integer(v);
}

static json_t *requested_json(const struct rt_capture_controls *k)
{
	return json_pack("{s:o,s:o,s:o}",
			 "auto_exposure_off", control_json(k->auto_exposure_off),
			 "exposure_max_100us", int_json(k->exposure_max_100us),
			 "focus_lock", control_json(k->focus_lock));
}

/* Why nothing was read back, for the answer. */
static const char *unreadable(const struct rtd_camera *c, int r)
{
	if (r == -ENOTSUP)
		return c->info.kind == RT_CAPTURE_LIBCAMERA ?
		       "not readable: libcamera reports controls per request, not read back" :
		       "not readable: a file source has no controls";
	if (!c->cap || r == -ENODEV)
		return "not readable: the camera is absent";
	return rt_strerror(r);
}

/* The controls are read from the device at each call, not remembered:
 * a driver may clamp, refuse or change them (auto exposure moves the
 * exposure time), and what it holds is what counts. */
json_t *rtd_camera_controls_json(const struct rtd_camera *c)
{
	struct rt_capture_readback rb = { -1, -1, -1, -1 };
	int r = c->cap ? rt_capture_read_controls(c->cap, &rb) : -ENODEV;
	json_t *j;

	if (r < 0)
		rb = (struct rt_capture_readback){ -1, -1, -1, -1 };
	j = json_pack("{s:o,s:o,s:o,s:o,s:o,s:b,s:o}",
		      "auto_exposure_off", control_json(rb.auto_exposure_off),
		      "exposure_100us", int_json(rb.exposure_100us),
		      "exposure_auto_priority", control_json(rb.exposure_auto_priority),
		      "focus_lock", control_json(rb.focus_lock),
		      "exposure_max_100us", int_json(c->controls.exposure_max_100us),
		      "read_back", r == 0,
		      "requested", requested_json(&c->controls));
	if (j && r < 0)
		json_object_set_new(j, "read_back_error", json_string(unreadable(c, r)));
	return j;
}
