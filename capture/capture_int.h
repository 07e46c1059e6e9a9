/* capture_int.h: what the capture backends share behind capture.h: the
 * vtable every backend fills, the common part of a capture object (which
 * each backend embeds first), the frame checks (truncated JPEG, sequence
 * gaps, untrustworthy timestamps) and the USB identity helpers (usb.c).
 *
 * C only (the libcamera shim has its own plain header, libcamera.h, and is
 * wrapped into this vtable by libcamera_cap.c). */
#ifndef RT_CAPTURE_CAPTURE_INT_H
#define RT_CAPTURE_CAPTURE_INT_H

#include <limits.h>
#include <stddef.h>
#include <stdint.h>

#include "capture/capture.h"

struct rt_capture_ops {
	const char *name;
	int (*start)(rt_capture *c);
	int (*stop)(rt_capture *c);
	int (*grab)(rt_capture *c, const struct rt_frame **ret_frame);
	void (*release)(rt_capture *c, const struct rt_frame *f);
	int (*reopen)(rt_capture *c);
	/* NULL: -ENOTSUP. Called from any thread (capture.h). */
	int (*read_controls)(rt_capture *c, struct rt_capture_readback *ret);
	void (*destroy)(rt_capture *c);	/* frees the whole object */
};

/* The common part; a backend's struct starts with it. */
struct rt_capture {
	const struct rt_capture_ops *ops;
	struct rt_capture_config cfg;	/* strings point at the copies below */
	char		device[PATH_MAX];
	char		sysfs_root[PATH_MAX];
	struct rt_capture_info info;
	int		started;	/* rt_capture_start called, not stopped */
	const struct rt_frame *held;	/* borrowed by the caller, or NULL */
};

/* Copies cfg (and its strings) into c and fills info.kind. */
void rt_capture_base_init(rt_capture *c, const struct rt_capture_ops *ops,
			  const struct rt_capture_config *cfg,
			  enum rt_capture_kind kind);

/* Backends: each returns the object through *ret (its base), or an error
 * it has already logged. */
int rt_v4l2_open(const struct rt_capture_config *cfg, rt_capture **ret);
int rt_file_open(const struct rt_capture_config *cfg, rt_capture **ret);
int rt_libcam_capture_open(const struct rt_capture_config *cfg,
			   rt_capture **ret);

int64_t rt_capture_now_us(void);	/* CLOCK_MONOTONIC */
/* Copies src into dst[n], cut to fit, always terminated. */
void rt_capture_strcpy(char *dst, size_t n, const char *src);

/* ---- frame checks, shared by every backend ---- */

/* Smallest MJPEG frame taken as possibly whole: SOI, quantization, frame
 * and scan headers and EOI already take more. */
#define RT_JPEG_MIN_BYTES	100
/* Cameras may pad after the EOI marker; it is looked for this far back. */
#define RT_JPEG_EOI_WINDOW	1024

/* 0 when data looks like a whole JPEG (SOI first, EOI near the end, not
 * too small), -EBADMSG otherwise. Entropy-coded data stuffs every 0xFF
 * with 0x00, so FF D9 near the end is the real EOI, not scan bytes. */
int rt_jpeg_check(const uint8_t *data, size_t size);

/* 0 when a frame of fmt, w x h, size bytes is usable; -EBADMSG when it is
 * truncated or flagged; stride 0 means packed. */
int rt_frame_check(const struct rt_frame *f);

/* Sequence numbers: gaps are frames the driver dropped. */
struct rt_seq_track {
	int		have;
	uint32_t	last;
};

/* Frames missing between the previous sequence and seq (0 for the first,
 * and after a restart whose numbers went backwards). */
uint32_t rt_seq_gap(struct rt_seq_track *t, uint32_t seq);

/* Timestamps: a stamp that is not later than the previous one, or later
 * than now (check_future: a camera stamps a frame before it is dequeued),
 * is replaced by an estimate (previous + nominal period x frames elapsed,
 * never past now). After RT_TS_REBASE bad stamps in a row that advance
 * steadily among themselves, the clock is taken to have stepped and the
 * stamps are rebased by a fixed offset onto the estimate, so a driver
 * whose clock jumped once does not leave every later frame estimated.
 *
 * A source whose stamps run ahead of the clock from its first frames, one
 * period apart (a replay as fast as it is read, like the virtual device's
 * fast mode), keeps a timeline of its own: then only the order is checked
 * (ahead_mode). A real camera never gets there: its frames are never
 * ahead of now. */
#define RT_TS_REBASE		8
#define RT_TS_FUTURE_SLACK_US	1000
#define RT_TS_PROBE_FRAMES	8

struct rt_ts_guard {
	int		have;
	int		check_future;	/* 0 for files: stamps from another boot */
	int		ahead_mode;	/* 1: the source runs ahead, order only */
	uint64_t	n_seen;		/* frames since init or reset */
	int64_t		period_us;	/* nominal frame period */
	int64_t		last_us;	/* last stamp handed out */
	uint32_t	last_seq;
	int64_t		offset_us;	/* added to raw stamps after a rebase */
	int64_t		prev_raw_us;
	unsigned	n_bad_run;	/* consecutive replaced stamps */
	int64_t		rebased_by_us;	/* last rebase step, for the log */
	unsigned	n_rebases;
};

void rt_ts_guard_init(struct rt_ts_guard *g, double fps, int check_future);
/* A new stream (after a reopen): a new timeline, same rules. */
void rt_ts_guard_reset(struct rt_ts_guard *g);
/* Returns the stamp to use; *ret_bad = 1 when raw_us was replaced. */
int64_t rt_ts_guard_apply(struct rt_ts_guard *g, int64_t raw_us,
			  uint32_t seq, int64_t now_us, int *ret_bad);

/* ---- USB identity (usb.c) ---- */

#define RT_USB_SERIAL_MAX	128
#define RT_USB_MAX_NODES	8
#define RT_NODE_PATH_MAX	64

struct rt_usb_id {
	uint16_t	vid;
	uint16_t	pid;
	char		serial[RT_USB_SERIAL_MAX];	/* "" = any */
	char		port[64];	/* sysfs device name ("1-1.2"), "" unknown */
};

typedef struct rt_usb rt_usb;

/* "usb:VID:PID[:SERIAL]" (hex VID and PID). 0 or -EINVAL. */
int rt_usb_parse(const char *s, struct rt_usb_id *ret);
void rt_usb_format(const struct rt_usb_id *id, char *buf, size_t n);

/* A USB context: libusb where it initializes, sysfs (under sysfs_root)
 * always. Never fails for lack of libusb; -ENOMEM only. */
int rt_usb_new(const char *sysfs_root, rt_usb **ret);
void rt_usb_free(rt_usb *u);

/* The video nodes ("/dev/videoN") of the camera with identity id, main
 * node first (sysfs "index" 0), at most max. libusb lists the devices on
 * the bus and sysfs maps each to its nodes; when libusb sees none (a
 * sandbox, no permission) the sysfs tree alone is scanned. 0 with
 * *ret_n >= 1, or -ENOENT. */
int rt_usb_find_nodes(rt_usb *u, const struct rt_usb_id *id,
		      char (*ret_paths)[RT_NODE_PATH_MAX], size_t max,
		      size_t *ret_n);

/* The USB identity of a node ("/dev/video3" or "video3") from sysfs.
 * 0, -ENOENT (not a USB device, or no sysfs). */
int rt_usb_identify_node(rt_usb *u, const char *node,
			 struct rt_usb_id *ret);

/* Arms a libusb hotplug callback for id's VID:PID. 0, or -ENOTSUP when
 * libusb has no hotplug here (then callers poll by identity). */
int rt_usb_watch(rt_usb *u, const struct rt_usb_id *id);
/* Handles pending hotplug events without blocking: 1 when the device
 * arrived since the last call, 0 if not, -ENOTSUP when not armed. */
int rt_usb_arrived(rt_usb *u);

#endif
