/* libcamera.h: a plain C interface to the libcamera shim (libcamera.cpp,
 * C++17, built only when pkg-config finds libcamera). No C++ type appears
 * here and nothing is thrown across it.
 *
 * libcamera completes requests on its own thread; the shim copies each
 * completed frame into a ring of preallocated slots there and queues the
 * request again at once, and rt_libcam_next() takes frames out of the ring
 * on the caller's thread, oldest first. A full ring drops its oldest frame
 * (counted by rt_libcam_ring_drops).
 *
 * Limits: one rt_libcam per process at a time (libcamera allows a single
 * CameraManager); one stream; single-plane MJPEG or YUYV. */
#ifndef RT_CAPTURE_LIBCAMERA_H
#define RT_CAPTURE_LIBCAMERA_H

#include <stddef.h>
#include <stdint.h>

#include "capture/frame.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rt_libcam rt_libcam;

struct rt_libcam_params {
	const char	*camera_id;	/* "" or NULL: the first camera */
	uint32_t	width;		/* 0: the pipeline's default */
	uint32_t	height;
	double		fps;		/* asked through FrameDurationLimits */
	enum rt_pixfmt	fmt;		/* MJPEG or YUYV */
	unsigned	n_buffers;	/* requests in flight, 0 = 4 */
	int		auto_exposure_off;	/* as rt_capture_controls */
	int32_t		exposure_max_100us;
	int		focus_lock;
};

struct rt_libcam_info {
	char		id[128];	/* the camera opened */
	uint32_t	width;
	uint32_t	height;
	uint32_t	stride;
	enum rt_pixfmt	fmt;
	double		fps;		/* from frame durations when reported */
	size_t		max_frame_size;
	unsigned	n_cameras;	/* cameras the manager listed */
	char		ignored[128];	/* controls it lacks, after start */
};

/* Starts a camera manager and acquires and configures the camera. 0,
 * -ENODEV (libcamera lists no camera at all), -ENOENT (no camera with that
 * id), -EINVAL (neither format at that size), -EBUSY, -ENOMEM, -EIO.
 * On failure a one-line explanation is written to err (if err_len > 0). */
int rt_libcam_open(const struct rt_libcam_params *p, rt_libcam **ret,
		   char *err, size_t err_len);
void rt_libcam_get_info(const rt_libcam *l, struct rt_libcam_info *ret);

int rt_libcam_start(rt_libcam *l);
int rt_libcam_stop(rt_libcam *l);

/* The oldest frame in the ring, waiting up to timeout_ms. 0 (*ret valid
 * until rt_libcam_done), -EAGAIN, -ENODEV (disconnected), -EINVAL (not
 * started), -EBUSY (previous frame not done). */
int rt_libcam_next(rt_libcam *l, int timeout_ms, struct rt_frame *ret);
void rt_libcam_done(rt_libcam *l);

uint64_t rt_libcam_ring_drops(const rt_libcam *l);
void rt_libcam_free(rt_libcam *l);

#ifdef __cplusplus
}
#endif

#endif
