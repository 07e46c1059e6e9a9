/* device.c: the virtual camera's life: which node exists, open and close
 * (file handles shared by dup'd fds, as open file descriptions are),
 * priorities, unplug and replug under another node.
 *
 * The camera is per process: each process that preloads us has its own.
 * A struct vv_dev is made at the first open while the node exists and
 * lives until it is gone (unplugged) and its last handle is closed; its
 * format, rate and controls persist across opens, as a driver's do.
 *
 * Each handle is one end of a socketpair; our end ("peer") is sent one
 * byte by the device at open, never read. When the camera is unplugged
 * we close the peer: a stream socket closed with unread data sets
 * ECONNRESET on the other end, so the program's fd polls
 * POLLERR | POLLHUP from then on, as a disconnected V4L2 node does.
 * Costs: an open is a socketpair and a calloc. */
#define RT_LOG_TAG "vv4l2"
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/sysmacros.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "base/rt_log.h"
#include "vv4l2.h"

pthread_mutex_t vv_lock = PTHREAD_MUTEX_INITIALIZER;
_Atomic(struct vv_fh *) vv_fds[VV_FD_MAX];

static atomic_int present_minor = -1;	/* node that exists now, -1 none */
static struct vv_dev *current;		/* the camera behind it, if opened */
static unsigned usb_devnum = 2;		/* as the USB core numbers devices */
static time_t born;			/* node times, for stat */

int64_t vv_now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

void vv_device_init(void)
{
	if (!vv_cfg.enabled)
		return;
	born = time(NULL);
	atomic_store(&present_minor, (int)vv_cfg.minor);
	if (*vv_cfg.sysfs)
		vv_sysfs_add(vv_cfg.minor, usb_devnum);
}

/* ---- paths ---- */

/* Lexical: "//", "/./" and "x/.." collapse, as the kernel's walk would
 * (our paths hold no symlinks but the by-id one, compared whole). */
static int normalize(const char *in, char *out, size_t n)
{
	size_t len = 0;

	for (const char *p = in; *p;) {
		const char *e;
		size_t seg;

		while (*p == '/')
			p++;
		e = p;
		while (*e && *e != '/')
			e++;
		seg = (size_t)(e - p);
		if (seg == 1 && p[0] == '.') {
			p = e;
			continue;
		}
		if (seg == 2 && p[0] == '.' && p[1] == '.') {
			while (len && out[len - 1] != '/')
				len--;
			if (len)
				len--;
			p = e;
			continue;
		}
		if (!seg)
			break;
		if (len + 1 + seg >= n)
			return -ENAMETOOLONG;
		out[len++] = '/';
		memcpy(out + len, p, seg);
		len += seg;
		p = e;
	}
	if (!len)
		out[len++] = '/';
	out[len] = '\0';
	return 0;
}

enum vv_path vv_path_kind(const char *path)
{
	char norm[VV_NAME_MAX + 64];
	int m;

	if (!path || strncmp(path, "/dev/", 5))
		return VV_PATH_NONE;
	vv_init();
	if (!vv_cfg.enabled || normalize(path, norm, sizeof(norm)) < 0)
		return VV_PATH_NONE;
	m = atomic_load(&present_minor);
	if (!strcmp(norm, vv_cfg.path))
		return m == (int)vv_cfg.minor ? VV_PATH_NODE : VV_PATH_ABSENT;
	if (!strcmp(norm, vv_cfg.replug_path))
		return m == (int)vv_cfg.replug_minor ? VV_PATH_NODE
						      : VV_PATH_ABSENT;
	if (*vv_cfg.byid && !strcmp(norm, vv_cfg.byid))
		return m >= 0 ? VV_PATH_LINK : VV_PATH_ABSENT;
	return VV_PATH_NONE;
}

int vv_node_path(char *buf, size_t n)
{
	int m = atomic_load(&present_minor);

	if (m < 0)
		return -ENOENT;
	snprintf(buf, n, "/dev/video%d", m);
	return 0;
}

static int sys_attr(unsigned minor, const char *attr, char *buf, size_t n)
{
	if (!strcmp(attr, "uevent"))
		snprintf(buf, n, "MAJOR=%d\nMINOR=%u\nDEVNAME=video%u\n",
			 VV_MAJOR, minor, minor);
	else if (!strcmp(attr, "name"))
		snprintf(buf, n, "%s\n", vv_cfg.card);
	else if (!strcmp(attr, "dev"))
		snprintf(buf, n, "%d:%u\n", VV_MAJOR, minor);
	else if (!strcmp(attr, "index"))
		snprintf(buf, n, "0\n");
	else
		return 0;
	return 1;
}

/* Tools (v4l2-ctl, v4l2-compliance) learn a node's kind from
 * /sys/dev/char/81:N/uevent, whatever RT_VV4L2_SYSFS says. */
int vv_sys_file(const char *path, char *buf, size_t n)
{
	unsigned minor;
	int m;
	int at = 0;
	const char *attr;

	if (!path || strncmp(path, "/sys/", 5))
		return 0;
	vv_init();
	if (!vv_cfg.enabled)
		return 0;
	if (sscanf(path, "/sys/dev/char/81:%u/%n", &minor, &at) == 1 && at)
		attr = path + at;
	else if (sscanf(path, "/sys/class/video4linux/video%u/%n", &minor,
			&at) == 1 && at)
		attr = path + at;
	else
		return 0;
	if (minor != vv_cfg.minor && minor != vv_cfg.replug_minor)
		return 0;
	m = atomic_load(&present_minor);
	if (m != (int)minor)
		return -ENOENT;
	return sys_attr(minor, attr, buf, n) ? 1 : -ENOENT;
}

/* Owned by the caller so permission checks pass; 0660 like udev's. */
void vv_fill_stat(struct stat *st, int link)
{
	int m = atomic_load(&present_minor);

	memset(st, 0, sizeof(*st));
	st->st_dev = makedev(0, 5);
	st->st_ino = 1000 + (ino_t)(m < 0 ? vv_cfg.minor : (unsigned)m);
	st->st_nlink = 1;
	st->st_uid = getuid();
	st->st_gid = getgid();
	st->st_blksize = 4096;
	st->st_atim.tv_sec = st->st_mtim.tv_sec = st->st_ctim.tv_sec = born;
	if (link) {
		st->st_mode = S_IFLNK | 0777;
		st->st_size = (off_t)strlen("../../videoN");
	} else {
		st->st_mode = S_IFCHR | 0660;
		st->st_rdev = makedev(VV_MAJOR, m < 0 ? vv_cfg.minor : (unsigned)m);
	}
}

/* ---- priorities (the V4L2 core's rules) ---- */

enum v4l2_priority vv_prio_max(const struct vv_dev *d)
{
	for (int p = V4L2_PRIORITY_RECORD; p > V4L2_PRIORITY_BACKGROUND; p--)
		if (d->prio_count[p])
			return (enum v4l2_priority)p;
	return V4L2_PRIORITY_BACKGROUND;
}

int vv_prio_check(const struct vv_fh *fh)
{
	return fh->prio < vv_prio_max(fh->dev) ? -EBUSY : 0;
}

int vv_prio_set(struct vv_fh *fh, uint32_t prio)
{
	if (prio == V4L2_PRIORITY_UNSET)
		prio = V4L2_PRIORITY_DEFAULT;
	if (prio > V4L2_PRIORITY_RECORD)
		return -EINVAL;
	fh->dev->prio_count[fh->prio]--;
	fh->prio = (enum v4l2_priority)prio;
	fh->dev->prio_count[fh->prio]++;
	return 0;
}

/* ---- devices ---- */

static uint32_t mjpeg_sizeimage(uint32_t w, uint32_t h)
{
	/* What UVC cameras announce (dwMaxVideoFrameSize), with a floor so
	 * tiny test frames fit their JPEG headers. */
	uint64_t s = (uint64_t)w * h * 2;

	return (uint32_t)(s < 65536 ? 65536 : s);
}

static int dev_formats(struct vv_dev *d)
{
	const struct rt_rtv_header *h = rt_rtv_header(d->rtv);

	d->hdr = *h;
	d->width = h->width;
	d->height = h->height;
	switch (h->fmt) {
	case RT_PIX_MJPEG:
		d->pixfmt = V4L2_PIX_FMT_MJPEG;
		d->sizeimage = mjpeg_sizeimage(h->width, h->height);
		break;
	case RT_PIX_YUYV:
	case RT_PIX_GRAY:
		/* Gray takes are served as YUYV with neutral chroma: the
		 * luma is the picture, the format a real camera's. */
		if (h->width & 1)
			return -EINVAL;
		d->pixfmt = V4L2_PIX_FMT_YUYV;
		d->sizeimage = h->width * h->height * 2;
		break;
	default:
		return -EINVAL;
	}
	d->tpf_num = h->fps_den;
	d->tpf_den = h->fps_num;
	return 0;
}

static int dev_new(unsigned minor, struct vv_dev **ret)
{
	struct vv_dev *d = calloc(1, sizeof(*d));
	pthread_condattr_t ca;
	int e;

	if (!d)
		return -ENOMEM;
	e = rt_rtv_open(vv_cfg.source, &d->rtv);
	if (e == 0)
		e = dev_formats(d);
	if (e < 0) {
		rt_log(LOG_ERR, "RT_VV4L2_SOURCE '%s': %s", vv_cfg.source,
		       rt_strerror(e));
		rt_rtv_close(d->rtv);
		free(d);
		return -ENXIO;
	}
	pthread_condattr_init(&ca);
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	pthread_cond_init(&d->cond, &ca);
	pthread_condattr_destroy(&ca);
	d->minor = minor;
	d->memfd = -1;
	d->exposure_auto = V4L2_EXPOSURE_APERTURE_PRIORITY;
	d->exposure_abs = 156;
	d->focus_auto = 1;
	d->refs = 1;		/* held by `current` */
	*ret = d;
	return 0;
}

static void dev_unref(struct vv_dev *d)
{
	if (--d->refs)
		return;
	rt_rtv_close(d->rtv);
	pthread_cond_destroy(&d->cond);
	free(d);
}

/* ---- file handles ---- */

struct vv_fh *vv_fh_get(int fd)
{
	struct vv_fh *fh;

	if (fd < 0 || fd >= VV_FD_MAX)
		return NULL;
	fh = atomic_load(&vv_fds[fd]);
	if (!fh || fh->closed)
		return NULL;
	fh->busy++;
	return fh;
}

/* The last close: what vb2's release does for the queue owner. */
static void fh_release(struct vv_fh *fh)
{
	struct vv_dev *d = fh->dev;

	if (d->owner == fh)
		vv_queue_release(d, fh);
	for (struct vv_fh **p = &d->fhs; *p; p = &(*p)->next)
		if (*p == fh) {
			*p = fh->next;
			break;
		}
	d->prio_count[fh->prio]--;
	if (fh->peer >= 0)
		vv_real.close(fh->peer);
	free(fh);
	dev_unref(d);
}

void vv_fh_put(struct vv_fh *fh)
{
	if (--fh->busy == 0 && fh->closed)
		fh_release(fh);
}

/* Drops fd's reference (the table entry), the handle at its last one. */
static void fd_drop(int fd)
{
	struct vv_fh *fh = atomic_exchange(&vv_fds[fd], NULL);

	if (!fh || --fh->fd_refs)
		return;
	fh->closed = 1;
	pthread_cond_broadcast(&fh->dev->cond);	/* blocked DQBUFs give up */
	if (!fh->busy)
		fh_release(fh);
}

static int socket_pair(int flags, int sv[2])
{
	static const char byte = 'p';

	if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) < 0)
		return -errno;
	if (sv[0] >= VV_FD_MAX) {
		vv_real.close(sv[0]);
		vv_real.close(sv[1]);
		return -EMFILE;
	}
	if (!(flags & O_CLOEXEC))
		vv_real.fcntl(sv[0], F_SETFD, 0);
	if (flags & O_NONBLOCK)
		vv_real.fcntl(sv[0], F_SETFL, O_NONBLOCK);
	/* The unread byte that turns our close into ECONNRESET over there. */
	send(sv[0], &byte, 1, MSG_DONTWAIT | MSG_NOSIGNAL);
	return 0;
}

int vv_dev_open(int flags)
{
	struct vv_fh *fh;
	int sv[2];
	int m;
	int e;

	pthread_mutex_lock(&vv_lock);
	m = atomic_load(&present_minor);
	e = m < 0 ? -ENOENT : 0;
	if (!e && !current)
		e = dev_new((unsigned)m, &current);
	fh = e ? NULL : calloc(1, sizeof(*fh));
	if (!e && !fh)
		e = -ENOMEM;
	if (!e)
		e = socket_pair(flags, sv);
	if (e < 0) {
		free(fh);
		pthread_mutex_unlock(&vv_lock);
		return e;
	}
	fh->dev = current;
	fh->peer = sv[1];
	fh->fd_refs = 1;
	fh->prio = V4L2_PRIORITY_DEFAULT;
	fh->next = current->fhs;
	current->fhs = fh;
	current->refs++;
	current->prio_count[fh->prio]++;
	atomic_store(&vv_fds[sv[0]], fh);
	pthread_mutex_unlock(&vv_lock);
	return sv[0];
}

int vv_dev_close(int fd)
{
	pthread_mutex_lock(&vv_lock);
	fd_drop(fd);
	pthread_mutex_unlock(&vv_lock);
	return vv_real.close(fd) < 0 ? -errno : 0;
}

void vv_dev_forget(int fd)
{
	pthread_mutex_lock(&vv_lock);
	fd_drop(fd);
	pthread_mutex_unlock(&vv_lock);
}

void vv_dev_alias(int fd, int nfd)
{
	struct vv_fh *fh;

	if (nfd < 0 || nfd >= VV_FD_MAX) {
		rt_log(LOG_WARNING, "dup of the device to fd %d: beyond the "
		       "table, the copy is a plain socket, ignoring", nfd);
		return;
	}
	pthread_mutex_lock(&vv_lock);
	fh = atomic_load(&vv_fds[fd]);
	if (fh && !fh->closed) {
		fh->fd_refs++;
		atomic_store(&vv_fds[nfd], fh);
	}
	pthread_mutex_unlock(&vv_lock);
}

/* ---- unplug, replug ---- */

static void *replug_main(void *arg)
{
	struct timespec ts = {
		.tv_sec = vv_cfg.replug_ms / 1000,
		.tv_nsec = (vv_cfg.replug_ms % 1000) * 1000000,
	};

	(void)arg;
	while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, &ts) == EINTR)
		;
	pthread_mutex_lock(&vv_lock);
	usb_devnum++;
	if (*vv_cfg.sysfs)
		vv_sysfs_add(vv_cfg.replug_minor, usb_devnum);
	atomic_store(&present_minor, (int)vv_cfg.replug_minor);
	pthread_mutex_unlock(&vv_lock);
	rt_log(LOG_INFO, "camera back as %s", vv_cfg.replug_path);
	return NULL;
}

void vv_unplug(struct vv_dev *d)
{
	pthread_attr_t a;
	pthread_t t;

	rt_log(LOG_INFO, "unplugging /dev/video%u at frame %llu", d->minor,
	       (unsigned long long)d->k);
	d->gone = 1;
	for (struct vv_fh *fh = d->fhs; fh; fh = fh->next)
		if (fh->peer >= 0) {
			vv_real.close(fh->peer);
			fh->peer = -1;
		}
	atomic_store(&present_minor, -1);
	if (*vv_cfg.sysfs)
		vv_sysfs_remove(d->minor);
	if (current == d) {
		current = NULL;
		d->refs--;	/* still held by the handles, at least the owner's */
	}
	pthread_cond_broadcast(&d->cond);
	if (vv_cfg.replug_ms < 0)
		return;
	pthread_attr_init(&a);
	pthread_attr_setdetachstate(&a, PTHREAD_CREATE_DETACHED);
	if (pthread_create(&t, &a, replug_main, NULL))
		rt_log(LOG_ERR, "cannot start the replug timer, the camera "
		       "stays away");
	pthread_attr_destroy(&a);
}
