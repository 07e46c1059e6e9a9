/* camera.h: the camera as the daemon runs it: one capture (capture.h)
 * feeding the live pipeline (live.h: the "rt-capture" and "rt-analysis"
 * threads), whose samples and health events are handed to the main loop
 * through a bounded queue and an eventfd.
 *
 * Ownership: the main loop owns struct rtd_camera and calls every
 * function here; the analysis thread only runs the callbacks, which copy
 * into the queue (under a mutex held for a memcpy) and never block on the
 * main loop. While a take keeps its frames, the frame callback hands each
 * frame to that take's keeper (capture/keep.h: a copy into its queue,
 * never file I/O), under keep_mu so that detaching it is immediate. A full queue (the loop stalled for more than
 * RTD_CAM_QUEUE samples) drops the newest item, counted and logged once.
 *
 * Liveness: every callback stamps a heartbeat; while streaming, no
 * heartbeat for RTD_CAM_STALL_US means the capture side is stuck and
 * rtd_camera_alive() says so (the watchdog stops being fed). While the
 * camera is absent (unplugged, not found) the capture thread is waiting
 * for it and counts as alive. */
#ifndef RT_DAEMON_CAMERA_H
#define RT_DAEMON_CAMERA_H

#include <jansson.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>

#include "capture/capture.h"
#include "capture/keep.h"
#include "capture/live.h"
#include "daemon/config.h"

#define RTD_CAM_QUEUE		8192		/* items, ~2 min at 60 Hz */
#define RTD_CAM_STALL_US	(5 * 1000000LL)

enum rtd_cam_state {
	RTD_CAM_NONE = 0,	/* no camera configured */
	RTD_CAM_ABSENT,		/* not found or unplugged */
	RTD_CAM_STREAMING,
	RTD_CAM_IDLE,		/* a file source that ended */
	RTD_CAM_ERROR,		/* failed for good; reopened later */
};

enum rtd_cam_item_kind { RTD_CAM_SAMPLE, RTD_CAM_EVENT };

struct rtd_cam_item {
	enum rtd_cam_item_kind kind;
	unsigned	generation;	/* pipeline it came from */
	union {
		struct rt_live_sample sample;
		struct rt_live_event event;
	};
};

struct rtd_camera {
	struct rtd_config *cfg;		/* borrowed, the daemon's */
	struct rt_capture_controls controls;	/* as requested now */
	rt_capture	*cap;
	rt_live		*live;
	enum rtd_cam_state state;
	struct rt_capture_info info;	/* at open; counters refreshed */
	int		have_info;	/* info describes a camera we had */
	int		last_error;	/* of the last open, 0 = none */
	unsigned	generation;	/* bumped per pipeline */
	int64_t		stream_start_us;	/* first frame of this stream, -1
						 * until a sample told (the loop sets it) */
	size_t		n_rois;		/* the pipeline's, whole frame first */
	struct rt_roi	rois[RT_FLOW_MAX_ROIS];

	pthread_mutex_t	mu;		/* guards the queue */
	struct rtd_cam_item *queue;	/* RTD_CAM_QUEUE, circular */
	size_t		q_head;
	size_t		q_count;
	uint64_t	q_dropped;	/* samples the main loop never saw:
					 * it fell RTD_CAM_QUEUE behind */
	int		efd;		/* eventfd: items waiting */
	atomic_llong	heartbeat_us;
	atomic_int	warned_full;

	pthread_mutex_t	keep_mu;	/* guards keep against the analysis thread */
	rt_keep		*keep;		/* borrowed: the recording's, or NULL */
};

/* Allocates the queue and the eventfd; opens nothing yet. 0 or -errno. */
int rtd_camera_init(struct rtd_camera *c, struct rtd_config *cfg);
void rtd_camera_fini(struct rtd_camera *c);

/* Opens the configured device and starts the pipeline with rois
 * (n >= 1, whole frame first). 0 (streaming), -ENOENT/-ENODEV (absent),
 * other codes (error); the state says which, and the failure is logged
 * once per kind until an open succeeds. */
/* rtd_camera_open with the default set: the whole frame, then the
 * [analysis] ROIs of the config, or the left and right halves. */
int rtd_camera_open_default(struct rtd_camera *c);
int rtd_camera_open(struct rtd_camera *c, const struct rt_roi *rois,
		    size_t n_rois);
void rtd_camera_close(struct rtd_camera *c);

/* Restarts the pipeline with another ROI set (same capture). 0 or the
 * code; on failure the old set is back when it can be. */
int rtd_camera_set_rois(struct rtd_camera *c, const struct rt_roi *rois,
			size_t n_rois);

/* Reopens with new controls. 0 or the open's code. */
int rtd_camera_set_controls(struct rtd_camera *c,
			    const struct rt_capture_controls *ctl);

/* Frames from now on go to k (NULL: to nobody). When it returns, the
 * analysis thread no longer touches the previous keeper. */
void rtd_camera_keep(struct rtd_camera *c, rt_keep *k);

/* Moves up to max queued items into out; returns how many. Reads the
 * eventfd first, so call it until it returns less than max. */
size_t rtd_camera_drain(struct rtd_camera *c, struct rtd_cam_item *out,
			size_t max);

/* Applies a health event to the state (the main loop calls it for each
 * event item of the current generation). */
void rtd_camera_on_event(struct rtd_camera *c, const struct rt_live_event *e);

/* 1 when the capture side is alive (see above). */
int rtd_camera_alive(struct rtd_camera *c, int64_t now_us);

/* The protocol's camera object. New reference or NULL. */
/* Samples dropped because the main loop fell behind (q_dropped). */
uint64_t rtd_camera_loop_drops(struct rtd_camera *c);
json_t *rtd_camera_json(struct rtd_camera *c);
/* camera.get's answer: the controls read back from the device, the cap
 * and what was requested (docs/protocol.md). */
json_t *rtd_camera_controls_json(const struct rtd_camera *c);
const char *rtd_camera_state_name(enum rtd_cam_state s);
/* "MJPG", "YUYV", "GREY" (V4L2 fourcc spelling, as docs/protocol.md). */
const char *rtd_pixfmt_fourcc(enum rt_pixfmt f);

int64_t rtd_now_us(void);	/* CLOCK_MONOTONIC */

#endif
