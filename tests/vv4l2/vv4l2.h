/* vv4l2.h: internals of the virtual V4L2 device, an LD_PRELOAD library
 * that makes a userspace camera appear at /dev/videoN (see README.md).
 *
 * Files: interpose.c (the libc entry points, the fd table, the real libc
 * through dlsym(RTLD_NEXT)), config.c (the environment), device.c
 * (presence, unplug/replug, open/close, priorities), sysfs.c (the fake
 * sysfs tree), ioctl.c (everything but buffers and events), events.c
 * (control events), stream.c (buffers, queues, the producer thread).
 *
 * Locking: one mutex, vv_lock, guards every device and file handle; the
 * producer thread drops it only for file I/O and frame copies. Calls on
 * fds that are not ours never take it: the fd table and the presence of
 * the node are atomics, so unrelated I/O in the program stays lock-free.
 * Everything here but the interposed libc names has hidden visibility. */
#ifndef VV4L2_H
#define VV4L2_H

#include <linux/videodev2.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "capture/rtv.h"

#define VV_HIDDEN	__attribute__((visibility("hidden")))
#define VV_FD_MAX	65536		/* fds at or above are never ours */
#define VV_MAX_RANGES	32
#define VV_MAX_BUFS	VIDEO_MAX_FRAME
#define VV_MAJOR	81		/* the kernel's video4linux major */
#define VV_NAME_MAX	128

/* ---- configuration (config.c) ---- */

/* Frame indices a fault applies to: "3,10-12,every:50". */
struct vv_frameset {
	unsigned	n;
	struct {
		uint64_t lo;
		uint64_t hi;
	} r[VV_MAX_RANGES];
	uint64_t	every;		/* 0: none; else frames every-1, 2*every-1, ... */
};

struct vv_config {
	int		enabled;	/* RT_VV4L2_SOURCE set and every value valid */
	char		source[4096];
	char		path[VV_NAME_MAX];	/* /dev/videoN */
	unsigned	minor;
	char		replug_path[VV_NAME_MAX];
	unsigned	replug_minor;
	char		byid[VV_NAME_MAX + 32];	/* /dev/v4l/by-id/NAME or "" */
	char		card[32];
	char		sysfs[4096];	/* "" = no fake sysfs */
	uint16_t	usb_vid;
	uint16_t	usb_pid;
	char		usb_serial[64];
	int		realtime;
	int		loop;
	int		dim;		/* auto exposure halves the rate */
	uint32_t	max_fps;	/* 0 = honour any advertised rate */
	int64_t		unplug_at;	/* frame index, -1 = never */
	int64_t		replug_ms;	/* -1 = never comes back */
	struct vv_frameset drop;
	struct vv_frameset corrupt;
	struct vv_frameset truncate;
	struct vv_frameset error;
	struct vv_frameset slow;
	int64_t		slow_ms;
	struct vv_frameset ts_jump;
	int64_t		ts_jump_ms;
};

VV_HIDDEN extern struct vv_config vv_cfg;

/* Parses the environment once; logs and disables the device on a bad value. */
VV_HIDDEN void vv_config_load(void);
VV_HIDDEN int vv_frameset_has(const struct vv_frameset *s, uint64_t k);

/* ---- the real libc (interpose.c) ---- */

struct vv_real {
	int	(*open)(const char *, int, ...);
	int	(*openat)(int, const char *, int, ...);
	int	(*close)(int);
	int	(*ioctl)(int, unsigned long, ...);
	void	*(*mmap)(void *, size_t, int, int, int, off_t);
	int	(*munmap)(void *, size_t);
	ssize_t	(*read)(int, void *, size_t);
	ssize_t	(*write)(int, const void *, size_t);
	int	(*fstat)(int, struct stat *);
	int	(*fcntl)(int, int, ...);
	int	(*dup)(int);
	int	(*dup3)(int, int, int);
};

VV_HIDDEN extern struct vv_real vv_real;
VV_HIDDEN void vv_init(void);	/* real symbols, config, sysfs; idempotent */

/* ---- devices and file handles (device.c) ---- */

enum vv_buf_state { VV_BUF_DEQUEUED, VV_BUF_QUEUED, VV_BUF_ACTIVE, VV_BUF_DONE };

struct vv_buf {
	enum vv_buf_state state;
	size_t		offset;		/* in the memfd, also the mmap cookie */
	uint32_t	bytesused;
	uint32_t	sequence;
	uint32_t	flags;		/* V4L2_BUF_FLAG_ERROR or 0 */
	int64_t		ts_us;
	unsigned	n_maps;		/* live user mappings (FLAG_MAPPED) */
};

struct vv_fh;

struct vv_dev {
	unsigned	refs;		/* file handles, +1 while current */
	int		gone;		/* unplugged: every call is ENODEV */
	unsigned	minor;
	pthread_cond_t	cond;		/* any state change; CLOCK_MONOTONIC */
	struct vv_fh	*fhs;		/* open file handles, linked by next */

	rt_rtv_reader	*rtv;		/* owned by the producer while streaming */
	struct rt_rtv_header hdr;
	uint32_t	pixfmt;		/* V4L2_PIX_FMT_MJPEG or _YUYV */
	uint32_t	width;
	uint32_t	height;
	uint32_t	sizeimage;
	uint32_t	tpf_num;	/* timeperframe, seconds */
	uint32_t	tpf_den;

	int32_t		exposure_auto;	/* V4L2_EXPOSURE_MANUAL or _APERTURE_PRIORITY */
	int32_t		exposure_abs;	/* 100 us units */
	int32_t		focus_auto;
	int		retime;		/* controls changed the frame period */
	unsigned	prio_count[V4L2_PRIORITY_RECORD + 1];

	/* The queue (vb2's rules): owner, buffers, FIFOs of indices. */
	struct vv_fh	*owner;
	unsigned	n_bufs;
	struct vv_buf	bufs[VV_MAX_BUFS];
	unsigned	alloc_gen;	/* bumped at every (re)allocation */
	int		memfd;
	uint8_t		*mem;
	size_t		mem_size;
	unsigned	queued[VV_MAX_BUFS];
	unsigned	n_queued;
	unsigned	done[VV_MAX_BUFS];
	unsigned	n_done;

	/* Streaming: the producer thread and its timeline. */
	int		streaming;
	int		stop;
	int		joining;	/* STREAMOFF is joining the producer */
	int		thread_live;
	pthread_t	thread;
	uint64_t	k;		/* next frame slot = sequence number */
	uint64_t	k0;		/* timeline anchor: slot, time, fixture index */
	int64_t		t0_ns;
	uint64_t	f0;
	int64_t		pn;		/* frame period pn/pd ns */
	int64_t		pd;
};

#define VV_MAX_SUBS	8
#define VV_MAX_EVENTS	16

struct vv_fh {
	struct vv_dev	*dev;
	struct vv_fh	*next;
	int		peer;		/* our end of the socketpair, -1 once unplugged */
	unsigned	fd_refs;	/* fds (dups) naming this handle */
	unsigned	busy;		/* calls in flight */
	int		closed;
	enum v4l2_priority prio;
	/* Control events (events.c): subscriptions and the pending queue. */
	struct v4l2_event_subscription subs[VV_MAX_SUBS];
	unsigned	n_subs;
	struct v4l2_event evq[VV_MAX_EVENTS];
	unsigned	n_ev;
	uint32_t	ev_seq;
};

VV_HIDDEN extern pthread_mutex_t vv_lock;
VV_HIDDEN extern _Atomic(struct vv_fh *) vv_fds[VV_FD_MAX];

/* What a path names: VV_PATH_NONE (not ours), the node, or the by-id link;
 * VV_PATH_ABSENT for our paths while the device is unplugged. */
enum vv_path { VV_PATH_NONE, VV_PATH_NODE, VV_PATH_LINK, VV_PATH_ABSENT };
VV_HIDDEN enum vv_path vv_path_kind(const char *path);
VV_HIDDEN int vv_node_path(char *buf, size_t n);	/* current /dev/videoN */
/* The real /sys files that describe our node (uevent, name, dev, index):
 * 1 and the content in buf, 0 not ours, -ENOENT ours but unplugged. */
VV_HIDDEN int vv_sys_file(const char *path, char *buf, size_t n);
VV_HIDDEN void vv_fill_stat(struct stat *st, int link);

VV_HIDDEN void vv_device_init(void);		/* presence, fake sysfs */
VV_HIDDEN struct vv_fh *vv_fh_get(int fd);	/* locked; +busy, or NULL */
VV_HIDDEN void vv_fh_put(struct vv_fh *fh);	/* locked */
VV_HIDDEN int vv_dev_open(int flags);		/* fd or -errno */
VV_HIDDEN int vv_dev_close(int fd);		/* 0 or -errno */
VV_HIDDEN void vv_dev_alias(int fd, int nfd);	/* nfd is a dup of fd */
VV_HIDDEN void vv_dev_forget(int fd);		/* the kernel closes fd for us */
VV_HIDDEN void vv_unplug(struct vv_dev *d);	/* locked */
VV_HIDDEN int vv_prio_check(const struct vv_fh *fh);	/* 0 or -EBUSY */
VV_HIDDEN enum v4l2_priority vv_prio_max(const struct vv_dev *d);
VV_HIDDEN int vv_prio_set(struct vv_fh *fh, uint32_t prio);

VV_HIDDEN void vv_sysfs_add(unsigned minor, unsigned devnum);
VV_HIDDEN void vv_sysfs_remove(unsigned minor);

/* ---- ioctls (ioctl.c, stream.c) ---- */

VV_HIDDEN int vv_ioctl(struct vv_fh *fh, int fd, unsigned cmd, void *arg);
VV_HIDDEN int vv_ioctl_stream(struct vv_fh *fh, int fd, unsigned cmd,
			      void *arg);
VV_HIDDEN int vv_stream_period_changed(struct vv_dev *d);
VV_HIDDEN void vv_queue_release(struct vv_dev *d, struct vv_fh *fh);
VV_HIDDEN void *vv_mmap(struct vv_fh *fh, void *addr, size_t len, int prot,
			int flags, off_t off, int *ret_err);
VV_HIDDEN int vv_munmap_track(void *addr, size_t len);

/* ---- control events (events.c) ---- */

VV_HIDDEN int vv_ioctl_event(struct vv_fh *fh, int fd, unsigned cmd,
			     void *arg);
/* A control's value or flags changed (changes: V4L2_EVENT_CTRL_CH_*);
 * queues events for its subscribers but `from` (unless it asked for
 * feedback). ev carries the control's new state. */
VV_HIDDEN void vv_event_ctrl(struct vv_dev *d, const struct vv_fh *from,
			     const struct v4l2_event *ev);
/* POLLPRI for poll/select: 1 when fd is ours with events pending. */
VV_HIDDEN int vv_fd_has_event(int fd);
/* Fills ev->u.ctrl for control id (ioctl.c); -EINVAL if unknown. */
VV_HIDDEN int vv_ctrl_event_fill(const struct vv_dev *d, uint32_t id,
				 uint32_t changes, struct v4l2_event *ev);

VV_HIDDEN int64_t vv_now_ns(void);

#endif
