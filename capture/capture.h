/* capture.h: capture backends behind one C interface (V4L2, libcamera,
 * video files). A backend yields every frame in order (never skipping to
 * the newest), each with its driver timestamp and sequence number; the
 * caller copies what it keeps and releases the frame promptly.
 *
 * Threading: one capture object is used from one thread at a time, but
 * for rt_capture_read_controls, which another thread may call while one
 * grabs. */
#ifndef RT_CAPTURE_CAPTURE_H
#define RT_CAPTURE_CAPTURE_H

#include <stddef.h>
#include <stdint.h>

#include "capture/frame.h"

typedef struct rt_capture rt_capture;

enum rt_capture_kind {
	RT_CAPTURE_AUTO = 0,	/* from the device string */
	RT_CAPTURE_V4L2,
	RT_CAPTURE_LIBCAMERA,
	RT_CAPTURE_FILE,
};

/* Camera controls applied at open and at every reopen (V4L2 camera class
 * controls); a negative value leaves the control as the driver has it. A
 * control the camera lacks is a warning, not an error. */
struct rt_capture_controls {
	int	auto_exposure_off;	/* 1: manual exposure at what auto exposure
					 * had chosen, capped below (keeps 60 fps in
					 * dim rooms); 0: auto, with
					 * exposure_auto_priority off */
	int32_t	exposure_max_100us;	/* cap on the manual exposure, 100 µs units */
	int	focus_lock;		/* 1: continuous autofocus off, 0: on */
};

/* The camera controls as the device reports them now, read back (not what
 * was asked for); each is -1 when the device lacks the control (or it is
 * disabled or write-only). */
struct rt_capture_readback {
	int	auto_exposure_off;	/* 1: manual exposure, 0: an auto mode */
	int32_t	exposure_100us;		/* exposure time in use, 100 µs units */
	int	exposure_auto_priority;	/* 1: auto exposure may lower the rate */
	int	focus_lock;		/* 1: continuous autofocus off, 0: on */
};

struct rt_capture_config {
	enum rt_capture_kind kind;
	/* V4L2: "/dev/video0", a /dev/v4l/by-id/ name, or "usb:VID:PID[:SERIAL]"
	 * (hex, found through libusb and sysfs); libcamera: a camera id or "";
	 * file: a path (.rtv recorded takes, or any file OpenCV reads). */
	const char	*device;
	uint32_t	width;		/* requested; 0 = driver default */
	uint32_t	height;
	double		fps;		/* requested frame rate, e.g. 60 */
	enum rt_pixfmt	fmt;		/* MJPEG or YUYV for cameras */
	unsigned	n_buffers;	/* mmap buffers, 0 = default (16: 267 ms
					 * of frames at 60 fps while the
					 * capture thread is not scheduled) */
	int		timeout_ms;	/* poll timeout per grab, 0 = 1000 */
	struct rt_capture_controls controls;
	const char	*sysfs_root;	/* "/sys" unless tests override */
	int		realtime;	/* file: 1 = pace at the file's rate */
};

/* What was negotiated, and health counters since open. */
struct rt_capture_info {
	enum rt_capture_kind kind;
	char		device[256];	/* the node or file actually opened */
	char		card[64];	/* driver's card name, if any */
	uint32_t	width;
	uint32_t	height;
	enum rt_pixfmt	fmt;
	double		fps;		/* what the driver really gave */
	uint64_t	frames;		/* frames delivered */
	uint64_t	dropped;	/* sequence gaps */
	uint64_t	errors;		/* flagged or truncated frames skipped */
	uint64_t	bad_timestamps;	/* backwards/future stamps replaced */
	uint64_t	reopens;	/* successful reopen after unplug */
	size_t		max_frame_size;	/* largest frame it can deliver, bytes
					 * (for callers that preallocate copies) */
	uint64_t	total_frames;	/* files: frames it holds (the video
					 * container's count may be an
					 * estimate), 0 = unknown or live */
	int		realtime;	/* 1: frames come at their own pace (a
					 * camera, a paced file); 0: as fast
					 * as they are read (a file unpaced) */
};

/* Defaults: AUTO, "/dev/video0", 1280x720 MJPEG at 60 fps, 16 buffers,
 * 1000 ms timeout, manual exposure capped at 16 ms (under a 60 fps frame
 * period, so dim rooms cost brightness, not frames), focus locked,
 * "/sys", no pacing. */
void rt_capture_config_default(struct rt_capture_config *c);

/* 1 when this build has the backend (libcamera is optional), else 0. */
int rt_capture_backend_available(enum rt_capture_kind kind);
const char *rt_capture_kind_name(enum rt_capture_kind kind);	/* "v4l2", ... */

/* Opens and configures the device (format, size, rate, controls) but does
 * not stream. AUTO: "usb:...", a character device, or a missing
 * /dev/video* or /dev/v4l/ path is V4L2; "libcamera:ID" is libcamera;
 * anything else is a file. 0, -ENOENT (no such device or file), -ENODEV
 * (libcamera: no camera at all), -EINVAL (format not supported, bad device
 * string), -ENOTSUP (libcamera not in this build), RT_EINPUT (a file no
 * reader understands), or -errno. Failures are logged here, once. */
int rt_capture_open(const struct rt_capture_config *cfg, rt_capture **ret);

int rt_capture_start(rt_capture *c);
int rt_capture_stop(rt_capture *c);

/* Next frame in order. Returns 0 (*ret_frame borrowed until
 * rt_capture_release), -EAGAIN (timeout), -ENODEV (unplugged: the device
 * is torn down; call rt_capture_reopen), -EPIPE (end of a file), -EBUSY
 * (the previous frame is still held), -EINVAL (not started). Frames
 * flagged as errors or truncated JPEGs are counted and skipped. */
int rt_capture_grab(rt_capture *c, const struct rt_frame **ret_frame);
void rt_capture_release(rt_capture *c, const struct rt_frame *f);

/* After -ENODEV: tries once to find the same camera again (by its USB
 * identity or by-id name, even under another /dev/videoN) and restart
 * streaming (if it was started) with the same negotiated format. 0, or
 * -ENODEV while it is still absent, -EINVAL if what came back cannot take
 * the same format, -ENOTSUP for files. Call it every 100-500 ms. */
int rt_capture_reopen(rt_capture *c);

void rt_capture_get_info(const rt_capture *c, struct rt_capture_info *ret);

/* Reads the controls back from the device (V4L2: VIDIOC_QUERYCTRL to see
 * which it has, then one VIDIOC_G_EXT_CTRLS, or VIDIOC_G_CTRL each for a
 * driver without extended controls). May run on another thread while one
 * grabs: the teardown of an unplugged device waits for it (a few ioctls).
 * 0, -ENODEV (unplugged, or not open), -ENOTSUP (files and libcamera:
 * nothing to read back; libcamera reports controls per request, which
 * this interface does not keep), or the ioctl's -errno. */
int rt_capture_read_controls(rt_capture *c, struct rt_capture_readback *ret);
void rt_capture_free(rt_capture *c);

#endif
