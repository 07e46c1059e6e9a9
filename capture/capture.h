/* capture.h: capture backends behind one C interface (V4L2, libcamera,
 * video files). A backend yields every frame in order (never skipping to
 * the newest), each with its driver timestamp and sequence number; the
 * caller copies what it keeps and releases the frame promptly.
 *
 * Threading: one capture object is used from one thread at a time. */
#ifndef RT_CAPTURE_CAPTURE_H
#define RT_CAPTURE_CAPTURE_H

#include <stdint.h>

#include "capture/frame.h"

typedef struct rt_capture rt_capture;

enum rt_capture_kind {
	RT_CAPTURE_AUTO = 0,	/* from the device string */
	RT_CAPTURE_V4L2,
	RT_CAPTURE_LIBCAMERA,
	RT_CAPTURE_FILE,
};

/* Camera controls applied at open (V4L2 user/camera class controls);
 * a negative value leaves the control as the driver has it. */
struct rt_capture_controls {
	int	auto_exposure_off;	/* 1: manual exposure (keeps 60 fps in dim rooms) */
	int32_t	exposure_max_100us;	/* cap on the exposure time, 100 µs units */
	int	focus_lock;		/* 1: continuous autofocus off */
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
	unsigned	n_buffers;	/* mmap buffers, 0 = default (8) */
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
};

void rt_capture_config_default(struct rt_capture_config *c);

/* Opens and configures the device (format, size, rate, controls) but does
 * not stream. 0, -ENOENT (no such device), -ENODEV, -EINVAL (format not
 * supported), RT_E* or -errno. */
int rt_capture_open(const struct rt_capture_config *cfg, rt_capture **ret);

int rt_capture_start(rt_capture *c);
int rt_capture_stop(rt_capture *c);

/* Next frame in order. Returns 0 (*ret_frame borrowed until
 * rt_capture_release), -EAGAIN (timeout), -ENODEV (unplugged: the device
 * is torn down; call rt_capture_reopen), -EPIPE (end of a file). Frames
 * flagged as errors or truncated JPEGs are counted and skipped. */
int rt_capture_grab(rt_capture *c, const struct rt_frame **ret_frame);
void rt_capture_release(rt_capture *c, const struct rt_frame *f);

/* After -ENODEV: tries once to find the same camera again (by its USB
 * identity or by-id name, even under another /dev/videoN) and restart
 * streaming. 0, or -ENODEV while it is still absent. */
int rt_capture_reopen(rt_capture *c);

void rt_capture_get_info(const rt_capture *c, struct rt_capture_info *ret);
void rt_capture_free(rt_capture *c);

#endif
