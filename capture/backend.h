/* backend.h: what a capture backend implements behind capture.h: the
 * vtable every backend fills and the common part of a capture object
 * (which each backend embeds first), and the backends' constructors that
 * capture.c dispatches to. Only capture.c and the backends include it;
 * users of a capture object (live.c, extract.c, the daemon) see capture.h.
 *
 * C only (the libcamera shim has its own plain header, libcamera.h, and is
 * wrapped into this vtable by libcamera_cap.c). */
#ifndef RT_CAPTURE_BACKEND_H
#define RT_CAPTURE_BACKEND_H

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

#endif
