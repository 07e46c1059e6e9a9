/* test_vv4l2.c: the virtual V4L2 device (tests/vv4l2/, LD_PRELOADed),
 * driven the way a V4L2 client drives a camera: capabilities, format
 * negotiation, frame rates, controls and events, mmap streaming with
 * poll and with epoll, deterministic sequence numbers and timestamps,
 * every injected fault, unplug and replug under another node, the fake
 * sysfs tree.
 *
 * Each test runs in a child: the binary re-executes itself from
 * /proc/self/exe with LD_PRELOAD=<build>/libvv4l2.so and the test's
 * RT_VV4L2_* variables ("--case NAME DIR"), since the device reads its
 * configuration once per process. The parent (cmocka) writes the
 * fixtures (tiny MJPEG frames made with TurboJPEG, YUYV and gray ones)
 * into a temporary directory and asserts the child's exit status; the
 * child fails through cmocka's assertions, which exit non-zero outside
 * a running test. "--write-fixture PATH mjpeg|yuyv" writes a fixture for
 * tests/cli/test_v4l2_compliance.sh. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <limits.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <time.h>
#include <turbojpeg.h>
#include <unistd.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "capture/rtv.h"

#define W		64
#define H		48
#define N_FRAMES	12
#define BYID		"usb-VV4L2_Virtual_Camera_VV4L2-0001-video-index0"

extern char **environ;

static char g_dir[PATH_MAX];	/* fixtures, in the parent and the child */

/* ---- fixtures ---- */

static void pattern_rgb(uint8_t *rgb, int k)
{
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++) {
			uint8_t *p = rgb + 3 * (y * W + x);

			p[0] = (uint8_t)(x * 4 + k * 20);
			p[1] = (uint8_t)(y * 5);
			p[2] = (uint8_t)((x + y + k * 7) * 3);
		}
}

static int write_fixture(const char *path, enum rt_pixfmt fmt, int n)
{
	struct rt_rtv_header h = {
		.fmt = fmt, .width = W, .height = H, .fps_num = 60, .fps_den = 1,
	};
	rt_rtv_writer *w;
	tjhandle tj = tjInitCompress();
	uint8_t rgb[W * H * 3];
	uint8_t raw[W * H * 2];
	int e = rt_rtv_create(path, &h, &w);

	for (int k = 0; e == 0 && k < n; k++) {
		struct rt_frame f = {
			.width = W, .height = H, .fmt = fmt,
			.ts_us = k * 16667, .sequence = (uint32_t)k,
		};
		unsigned char *jpeg = NULL;
		unsigned long size = 0;

		if (fmt == RT_PIX_MJPEG) {
			pattern_rgb(rgb, k);
			if (tjCompress2(tj, rgb, W, 0, H, TJPF_RGB, &jpeg, &size,
					TJSAMP_420, 85, 0) < 0)
				e = -EIO;
			f.data = jpeg;
			f.size = size;
		} else {
			size_t px = (size_t)W * H * (fmt == RT_PIX_YUYV ? 2 : 1);

			for (size_t i = 0; i < px; i++)
				raw[i] = (uint8_t)(i * 3 + (size_t)k * 11);
			f.data = raw;
			f.size = px;
		}
		if (e == 0)
			e = rt_rtv_append(w, &f);
		tjFree(jpeg);
	}
	tjDestroy(tj);
	if (e < 0) {
		rt_rtv_abort(w);
		return e;
	}
	return rt_rtv_finish(w);
}

struct fixture {
	int		n;
	uint8_t		*data[N_FRAMES];
	size_t		size[N_FRAMES];
};

static void fixture_load(const char *name, struct fixture *fx)
{
	char path[PATH_MAX + 16];
	rt_rtv_reader *r;
	struct rt_frame f;

	snprintf(path, sizeof(path), "%s/%s", g_dir, name);
	assert_int_equal(rt_rtv_open(path, &r), 0);
	fx->n = 0;
	while (fx->n < N_FRAMES && rt_rtv_next(r, &f) == 0) {
		fx->data[fx->n] = malloc(f.size);
		memcpy(fx->data[fx->n], f.data, f.size);
		fx->size[fx->n++] = f.size;
	}
	rt_rtv_close(r);
	assert_int_equal(fx->n, N_FRAMES);
}

static void fixture_free(struct fixture *fx)
{
	for (int i = 0; i < fx->n; i++)
		free(fx->data[i]);
	fx->n = 0;
}

/* ---- a minimal V4L2 client ---- */

struct cam {
	int	fd;
	unsigned n;
	void	*map[VIDEO_MAX_FRAME];
	size_t	len[VIDEO_MAX_FRAME];
};

static int xioctl(int fd, unsigned long req, void *arg)
{
	return ioctl(fd, req, arg) < 0 ? -errno : 0;
}

static int64_t now_us(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int64_t buf_us(const struct v4l2_buffer *b)
{
	return (int64_t)b->timestamp.tv_sec * 1000000 + b->timestamp.tv_usec;
}

static void cam_open(struct cam *c, const char *path, int flags)
{
	memset(c, 0, sizeof(*c));
	c->fd = open(path, O_RDWR | flags);
	assert_true(c->fd >= 0);
}

static void cam_start(struct cam *c, unsigned n)
{
	struct v4l2_requestbuffers rb = {
		.count = n, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
		.memory = V4L2_MEMORY_MMAP,
	};
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;

	assert_int_equal(xioctl(c->fd, VIDIOC_REQBUFS, &rb), 0);
	assert_int_equal(rb.count, n);
	c->n = rb.count;
	for (unsigned i = 0; i < c->n; i++) {
		struct v4l2_buffer b = {
			.index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
			.memory = V4L2_MEMORY_MMAP,
		};

		assert_int_equal(xioctl(c->fd, VIDIOC_QUERYBUF, &b), 0);
		c->len[i] = b.length;
		c->map[i] = mmap(NULL, b.length, PROT_READ, MAP_SHARED, c->fd,
				 b.m.offset);
		assert_true(c->map[i] != MAP_FAILED);
		assert_int_equal(xioctl(c->fd, VIDIOC_QBUF, &b), 0);
	}
	assert_int_equal(xioctl(c->fd, VIDIOC_STREAMON, &type), 0);
}

static int cam_qbuf(struct cam *c, unsigned i)
{
	struct v4l2_buffer b = {
		.index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
		.memory = V4L2_MEMORY_MMAP,
	};

	return xioctl(c->fd, VIDIOC_QBUF, &b);
}

/* Polls then dequeues: 0, -ETIMEDOUT, or DQBUF's error. */
static int cam_dq(struct cam *c, struct v4l2_buffer *b, int timeout_ms)
{
	struct pollfd p = { .fd = c->fd, .events = POLLIN };
	int r = poll(&p, 1, timeout_ms);

	if (r == 0)
		return -ETIMEDOUT;
	memset(b, 0, sizeof(*b));
	b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	b->memory = V4L2_MEMORY_MMAP;
	return xioctl(c->fd, VIDIOC_DQBUF, b);
}

static void cam_stop(struct cam *c)
{
	struct v4l2_requestbuffers rb = {
		.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP,
	};
	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;

	assert_int_equal(xioctl(c->fd, VIDIOC_STREAMOFF, &type), 0);
	for (unsigned i = 0; i < c->n; i++)
		munmap(c->map[i], c->len[i]);
	assert_int_equal(xioctl(c->fd, VIDIOC_REQBUFS, &rb), 0);
	assert_int_equal(close(c->fd), 0);
}

/* Dequeues n frames (requeueing each), recording sequence, timestamp,
 * bytes used and flags. */
struct got {
	uint32_t	seq;
	int64_t		ts_us;
	int64_t		at_us;	/* when DQBUF returned it */
	uint32_t	bytes;
	uint32_t	flags;
	uint8_t		data[W * H * 2];
};

static void cam_collect(struct cam *c, struct got *g, int n, int timeout_ms)
{
	for (int k = 0; k < n; k++) {
		struct v4l2_buffer b;

		assert_int_equal(cam_dq(c, &b, timeout_ms), 0);
		g[k].seq = b.sequence;
		g[k].ts_us = buf_us(&b);
		g[k].at_us = now_us();
		g[k].bytes = b.bytesused;
		g[k].flags = b.flags;
		assert_true(b.bytesused <= sizeof(g[k].data));
		memcpy(g[k].data, c->map[b.index], b.bytesused);
		assert_int_equal(b.field, V4L2_FIELD_NONE);
		assert_int_equal(b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK,
				 V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
		assert_int_equal(b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK,
				 V4L2_BUF_FLAG_TSTAMP_SRC_SOE);
		assert_int_equal(cam_qbuf(c, b.index), 0);
	}
}

static int64_t slot_us(uint64_t k, unsigned fps)
{
	return (int64_t)(k * 1000000 / fps);
}

/* ---- cases (run in the child) ---- */

static void case_caps(void)
{
	struct v4l2_capability cap;
	struct stat st;
	struct cam c;
	int pfd[2];

	cam_open(&c, "/dev/video0", 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCAP, &cap), 0);
	assert_string_equal((char *)cap.driver, "vv4l2");
	assert_string_equal((char *)cap.card, "VV4L2 Virtual Camera");
	assert_int_equal(cap.device_caps & (V4L2_CAP_VIDEO_CAPTURE |
					    V4L2_CAP_STREAMING | V4L2_CAP_READWRITE),
			 V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING);
	assert_true(cap.capabilities & V4L2_CAP_DEVICE_CAPS);
	assert_int_equal(fstat(c.fd, &st), 0);
	assert_true(S_ISCHR(st.st_mode));
	assert_int_equal(major(st.st_rdev), 81);
	assert_int_equal(minor(st.st_rdev), 0);
	assert_int_equal(stat("/dev/video0", &st), 0);
	assert_true(S_ISCHR(st.st_mode));
	assert_int_equal(access("/dev/video0", R_OK | W_OK), 0);
	assert_int_equal(stat("/dev//./video0", &st), 0);
	/* No read() on a streaming-only node. */
	{
		char ch;

		assert_int_equal(read(c.fd, &ch, 1), -1);
		assert_int_equal(errno, EINVAL);
	}
	/* Unknown ioctls, other nodes, other fds: untouched. */
	assert_int_equal(xioctl(c.fd, _IOC(_IOC_NONE, 'V', 0xff, 0), NULL),
			 -ENOTTY);
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCAP, NULL), -EFAULT);
	assert_int_equal(open("/dev/video1", O_RDWR), -1);
	assert_int_equal(errno, ENOENT);
	assert_int_equal(pipe(pfd), 0);
	assert_int_equal(xioctl(pfd[0], VIDIOC_QUERYCAP, &cap), -ENOTTY);
	close(pfd[0]);
	close(pfd[1]);
	/* A dup is the same open file. */
	{
		int d = dup(c.fd);

		assert_true(d >= 0);
		assert_int_equal(xioctl(d, VIDIOC_QUERYCAP, &cap), 0);
		assert_int_equal(close(c.fd), 0);
		assert_int_equal(xioctl(d, VIDIOC_QUERYCAP, &cap), 0);
		assert_int_equal(close(d), 0);
	}
	/* The node's kind, where v4l-utils looks it up. */
	{
		FILE *f = fopen("/sys/dev/char/81:0/uevent", "r");
		char line[128] = "";
		int found = 0;

		assert_non_null(f);
		while (fgets(line, sizeof(line), f))
			found |= !strcmp(line, "DEVNAME=video0\n");
		fclose(f);
		assert_true(found);
	}
}

static void case_formats_mjpeg(void)
{
	struct v4l2_fmtdesc fd = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
	struct v4l2_format f = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
	struct v4l2_frmsizeenum fs = { .pixel_format = V4L2_PIX_FMT_MJPEG };
	struct v4l2_frmivalenum fi = {
		.pixel_format = V4L2_PIX_FMT_MJPEG, .width = W, .height = H,
	};
	const uint32_t dens[] = { 60, 30, 15 };
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FMT, &fd), 0);
	assert_int_equal(fd.pixelformat, V4L2_PIX_FMT_MJPEG);
	assert_true(fd.flags & V4L2_FMT_FLAG_COMPRESSED);
	fd.index = 1;
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FMT, &fd), -EINVAL);
	/* YUYV at 720p on an MJPEG camera: the closest, as drivers answer. */
	f.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
	f.fmt.pix.width = 1280;
	f.fmt.pix.height = 720;
	assert_int_equal(xioctl(c.fd, VIDIOC_TRY_FMT, &f), 0);
	assert_int_equal(f.fmt.pix.pixelformat, V4L2_PIX_FMT_MJPEG);
	assert_int_equal(f.fmt.pix.width, W);
	assert_int_equal(f.fmt.pix.height, H);
	assert_int_equal(f.fmt.pix.field, V4L2_FIELD_NONE);
	assert_true(f.fmt.pix.sizeimage >= W * H * 2);
	assert_int_equal(xioctl(c.fd, VIDIOC_S_FMT, &f), 0);
	f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
	assert_int_equal(xioctl(c.fd, VIDIOC_G_FMT, &f), -EINVAL);
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FRAMESIZES, &fs), 0);
	assert_int_equal(fs.type, V4L2_FRMSIZE_TYPE_DISCRETE);
	assert_int_equal(fs.discrete.width, W);
	fs.index = 1;
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FRAMESIZES, &fs), -EINVAL);
	fs.index = 0;
	fs.pixel_format = V4L2_PIX_FMT_YUYV;
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FRAMESIZES, &fs), -EINVAL);
	for (unsigned i = 0; i < 3; i++) {
		fi.index = i;
		assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FRAMEINTERVALS, &fi), 0);
		assert_int_equal(fi.discrete.numerator, 1);
		assert_int_equal(fi.discrete.denominator, dens[i]);
	}
	fi.index = 3;
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FRAMEINTERVALS, &fi), -EINVAL);
	close(c.fd);
}

static void case_formats_yuyv(void)
{
	struct v4l2_fmtdesc fd = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
	struct v4l2_format f = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
	struct fixture fx;
	struct cam c;
	static struct got g[3];

	fixture_load("yuyv.rtv", &fx);
	cam_open(&c, "/dev/video0", 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_ENUM_FMT, &fd), 0);
	assert_int_equal(fd.pixelformat, V4L2_PIX_FMT_YUYV);
	f.fmt.pix.pixelformat = V4L2_PIX_FMT_MJPEG;
	assert_int_equal(xioctl(c.fd, VIDIOC_S_FMT, &f), 0);
	assert_int_equal(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
	assert_int_equal(f.fmt.pix.bytesperline, W * 2);
	assert_int_equal(f.fmt.pix.sizeimage, W * H * 2);
	cam_start(&c, 3);
	/* S_FMT once buffers exist: EBUSY, as uvcvideo says. */
	assert_int_equal(xioctl(c.fd, VIDIOC_S_FMT, &f), -EBUSY);
	cam_collect(&c, g, 3, 1000);
	for (int k = 0; k < 3; k++) {
		assert_int_equal(g[k].bytes, W * H * 2);
		assert_memory_equal(g[k].data, fx.data[k], W * H * 2);
	}
	cam_stop(&c);
	fixture_free(&fx);
}

/* A gray take is served as YUYV: its luma, neutral chroma. */
static void case_gray_as_yuyv(void)
{
	struct fixture fx;
	struct cam c;
	static struct got g[2];

	fixture_load("gray.rtv", &fx);
	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 2);
	cam_collect(&c, g, 2, 1000);
	for (int k = 0; k < 2; k++)
		for (int i = 0; i < W * H; i++) {
			assert_int_equal(g[k].data[2 * i], fx.data[k][i]);
			assert_int_equal(g[k].data[2 * i + 1], 128);
		}
	cam_stop(&c);
	fixture_free(&fx);
}

static void s_parm(int fd, uint32_t num, uint32_t den, uint32_t want_den)
{
	struct v4l2_streamparm p = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };

	p.parm.capture.timeperframe.numerator = num;
	p.parm.capture.timeperframe.denominator = den;
	assert_int_equal(xioctl(fd, VIDIOC_S_PARM, &p), 0);
	assert_int_equal(p.parm.capture.timeperframe.numerator, 1);
	assert_int_equal(p.parm.capture.timeperframe.denominator, want_den);
	assert_true(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME);
	memset(&p.parm, 0, sizeof(p.parm));
	assert_int_equal(xioctl(fd, VIDIOC_G_PARM, &p), 0);
	assert_int_equal(p.parm.capture.timeperframe.denominator, want_den);
}

static void case_parm(void)
{
	struct v4l2_streamparm p = { .type = V4L2_BUF_TYPE_VIDEO_CAPTURE };
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_G_PARM, &p), 0);
	assert_int_equal(p.parm.capture.timeperframe.numerator, 1);
	assert_int_equal(p.parm.capture.timeperframe.denominator, 60);
	s_parm(c.fd, 1, 30, 30);
	s_parm(c.fd, 1, 50, 60);	/* nearest advertised */
	s_parm(c.fd, 1, 10, 15);
	s_parm(c.fd, 0, 0, 60);		/* unset: the fastest */
	cam_start(&c, 2);
	p.parm.capture.timeperframe.numerator = 1;
	p.parm.capture.timeperframe.denominator = 30;
	assert_int_equal(xioctl(c.fd, VIDIOC_S_PARM, &p), -EBUSY);
	cam_stop(&c);
}

static int32_t g_ctrl(int fd, uint32_t id)
{
	struct v4l2_control c = { .id = id };

	assert_int_equal(xioctl(fd, VIDIOC_G_CTRL, &c), 0);
	return c.value;
}

static int s_ctrl(int fd, uint32_t id, int32_t v, int32_t *ret)
{
	struct v4l2_control c = { .id = id, .value = v };
	int e = xioctl(fd, VIDIOC_S_CTRL, &c);

	if (ret)
		*ret = c.value;
	return e;
}

/* What capture/v4l2.c's read-back does: every control in one
 * G_EXT_CTRLS, current then default values; a control the device lacks
 * fails the whole call before anything is read (error_idx = count). */
static void read_back(int fd)
{
	struct v4l2_ext_control ec[3] = {
		{ .id = V4L2_CID_EXPOSURE_AUTO },
		{ .id = V4L2_CID_EXPOSURE_ABSOLUTE },
		{ .id = V4L2_CID_FOCUS_AUTO },
	};
	struct v4l2_ext_controls cs = {
		.which = V4L2_CTRL_WHICH_CUR_VAL, .count = 3, .controls = ec,
	};

	assert_int_equal(xioctl(fd, VIDIOC_G_EXT_CTRLS, &cs), 0);
	assert_int_equal(ec[0].value, V4L2_EXPOSURE_MANUAL);
	assert_int_equal(ec[1].value, 3);
	assert_int_equal(ec[2].value, 0);
	cs.which = V4L2_CTRL_WHICH_DEF_VAL;
	assert_int_equal(xioctl(fd, VIDIOC_G_EXT_CTRLS, &cs), 0);
	assert_int_equal(ec[0].value, V4L2_EXPOSURE_APERTURE_PRIORITY);
	assert_int_equal(ec[1].value, 156);
	assert_int_equal(ec[2].value, 1);
	cs.which = V4L2_CTRL_WHICH_CUR_VAL;
	ec[1].id = V4L2_CID_EXPOSURE_AUTO_PRIORITY;
	ec[1].value = 77;
	assert_int_equal(xioctl(fd, VIDIOC_G_EXT_CTRLS, &cs), -EINVAL);
	assert_int_equal(cs.error_idx, 3);
	assert_int_equal(ec[1].value, 77);
}

static void case_controls(void)
{
	struct v4l2_queryctrl q = { .id = V4L2_CID_EXPOSURE_AUTO };
	struct v4l2_querymenu m = { .id = V4L2_CID_EXPOSURE_AUTO };
	struct v4l2_ext_control ec[2] = {
		{ .id = V4L2_CID_EXPOSURE_ABSOLUTE, .value = 5000 },
		{ .id = V4L2_CID_FOCUS_AUTO, .value = 0 },
	};
	struct v4l2_ext_controls cs = {
		.which = V4L2_CTRL_WHICH_CUR_VAL, .count = 2, .controls = ec,
	};
	struct cam c;
	int32_t v;
	int n = 0;

	cam_open(&c, "/dev/video0", 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCTRL, &q), 0);
	assert_int_equal(q.type, V4L2_CTRL_TYPE_MENU);
	assert_int_equal(q.default_value, V4L2_EXPOSURE_APERTURE_PRIORITY);
	m.index = V4L2_EXPOSURE_AUTO;
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYMENU, &m), -EINVAL);
	m.index = V4L2_EXPOSURE_MANUAL;
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYMENU, &m), 0);
	/* Enumeration with NEXT_CTRL: the class and three controls. */
	for (q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
	     xioctl(c.fd, VIDIOC_QUERYCTRL, &q) == 0;
	     q.id |= V4L2_CTRL_FLAG_NEXT_CTRL)
		n++;
	assert_int_equal(n, 4);
	q.id = V4L2_CID_EXPOSURE_ABSOLUTE;
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCTRL, &q), 0);
	assert_true(q.flags & V4L2_CTRL_FLAG_INACTIVE);
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_AUTO,
				V4L2_EXPOSURE_AUTO, NULL), -EINVAL);
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_AUTO, 7, NULL), -ERANGE);
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_AUTO,
				V4L2_EXPOSURE_MANUAL, NULL), 0);
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCTRL, &q), 0);
	assert_false(q.flags & V4L2_CTRL_FLAG_INACTIVE);
	/* Extended: clamped to range, then read back. */
	assert_int_equal(xioctl(c.fd, VIDIOC_S_EXT_CTRLS, &cs), 0);
	assert_int_equal(ec[0].value, 2047);
	assert_int_equal(g_ctrl(c.fd, V4L2_CID_EXPOSURE_ABSOLUTE), 2047);
	assert_int_equal(g_ctrl(c.fd, V4L2_CID_FOCUS_AUTO), 0);
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_ABSOLUTE, 1, &v), 0);
	assert_int_equal(v, 3);
	/* A bad id: TRY names it, S says "before anything was applied". */
	ec[1].id = V4L2_CID_BRIGHTNESS;
	assert_int_equal(xioctl(c.fd, VIDIOC_TRY_EXT_CTRLS, &cs), -EINVAL);
	assert_int_equal(cs.error_idx, 1);
	assert_int_equal(xioctl(c.fd, VIDIOC_S_EXT_CTRLS, &cs), -EINVAL);
	assert_int_equal(cs.error_idx, 2);
	assert_int_equal(g_ctrl(c.fd, V4L2_CID_EXPOSURE_ABSOLUTE), 3);
	read_back(c.fd);
	close(c.fd);
}

/* A change from one handle is an event on the other, with POLLPRI. */
static void case_control_events(void)
{
	struct v4l2_event_subscription sub = {
		.type = V4L2_EVENT_CTRL, .id = V4L2_CID_FOCUS_AUTO,
		.flags = V4L2_EVENT_SUB_FL_SEND_INITIAL,
	};
	struct v4l2_event ev;
	struct pollfd p;
	struct cam a, b;

	cam_open(&a, "/dev/video0", O_NONBLOCK);
	cam_open(&b, "/dev/video0", 0);
	assert_int_equal(xioctl(a.fd, VIDIOC_SUBSCRIBE_EVENT, &sub), 0);
	p = (struct pollfd){ .fd = a.fd, .events = POLLPRI };
	assert_int_equal(poll(&p, 1, 0), 1);
	assert_true(p.revents & POLLPRI);
	assert_int_equal(xioctl(a.fd, VIDIOC_DQEVENT, &ev), 0);
	assert_int_equal(ev.id, V4L2_CID_FOCUS_AUTO);
	assert_int_equal(ev.u.ctrl.value, 1);
	assert_int_equal(xioctl(a.fd, VIDIOC_DQEVENT, &ev), -ENOENT);
	assert_int_equal(poll(&p, 1, 0), 0);
	assert_int_equal(s_ctrl(b.fd, V4L2_CID_FOCUS_AUTO, 0, NULL), 0);
	assert_int_equal(poll(&p, 1, 0), 1);
	assert_int_equal(xioctl(a.fd, VIDIOC_DQEVENT, &ev), 0);
	assert_int_equal(ev.u.ctrl.changes, V4L2_EVENT_CTRL_CH_VALUE);
	assert_int_equal(ev.u.ctrl.value, 0);
	close(a.fd);
	close(b.fd);
}

/* Realtime: 60 fps, each frame no earlier than its timestamp, the
 * fixture's bytes, sequence = slot, timestamps start + k/60 s. */
static void case_stream_poll(void)
{
	static struct got g[N_FRAMES + 6];
	struct fixture fx;
	struct cam c;
	int n = N_FRAMES + 6;

	fixture_load("mjpeg.rtv", &fx);
	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, n, 1000);
	for (int k = 0; k < n; k++) {
		assert_int_equal(g[k].seq, k);
		assert_int_equal(g[k].ts_us - g[0].ts_us, slot_us(k, 60));
		assert_true(g[k].at_us >= g[k].ts_us);
		assert_true(g[k].ts_us <= now_us());
		/* Looping: slot k shows fixture frame k mod N. */
		assert_int_equal(g[k].bytes, fx.size[k % N_FRAMES]);
		assert_memory_equal(g[k].data, fx.data[k % N_FRAMES], g[k].bytes);
		assert_false(g[k].flags & V4L2_BUF_FLAG_ERROR);
	}
	/* Paced: the last frame came no earlier than 17/60 s after the first
	 * was captured. */
	assert_true(g[n - 1].at_us - g[0].ts_us >= slot_us(n - 1, 60));
	cam_stop(&c);
	fixture_free(&fx);
}

/* Fast mode through epoll, non-blocking DQBUF, EAGAIN once drained. */
static void case_stream_epoll_fast(void)
{
	struct epoll_event ev = { .events = EPOLLIN };
	struct v4l2_buffer b;
	struct cam c;
	int64_t t0;
	int ep = epoll_create1(0);
	int k = 0;

	cam_open(&c, "/dev/video0", O_NONBLOCK);
	assert_int_equal(epoll_ctl(ep, EPOLL_CTL_ADD, c.fd, &ev), 0);
	cam_start(&c, 4);
	t0 = now_us();
	while (k < 120) {
		assert_int_equal(epoll_wait(ep, &ev, 1, 1000), 1);
		assert_true(ev.events & EPOLLIN);
		memset(&b, 0, sizeof(b));
		b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		b.memory = V4L2_MEMORY_MMAP;
		assert_int_equal(xioctl(c.fd, VIDIOC_DQBUF, &b), 0);
		assert_int_equal(b.sequence, k);
		assert_true(b.flags & V4L2_BUF_FLAG_MAPPED);
		k++;
		if (k < 117)
			assert_int_equal(cam_qbuf(&c, b.index), 0);
	}
	/* Two seconds of video in well under that: not paced. */
	assert_true(now_us() - t0 < 1000000);
	/* Every queued buffer came back: nothing left, and it says so. */
	assert_int_equal(xioctl(c.fd, VIDIOC_DQBUF, &b), -EAGAIN);
	assert_int_equal(epoll_wait(ep, &ev, 1, 50), 0);
	close(ep);
	cam_stop(&c);
}

/* RT_VV4L2_LOOP=0: the take ends, the camera stays on and sends nothing. */
static void case_no_loop(void)
{
	static struct got g[N_FRAMES];
	struct v4l2_buffer b;
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, N_FRAMES, 1000);
	assert_int_equal(cam_dq(&c, &b, 200), -ETIMEDOUT);
	cam_stop(&c);
}

/* Dropped slots are sequence gaps; the rest keep their timestamps. */
static void case_fault_drop(void)
{
	static struct got g[8];
	const uint32_t want[] = { 0, 1, 2, 5, 6, 7, 8, 10 };
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 8, 1000);
	for (int k = 0; k < 8; k++) {
		assert_int_equal(g[k].seq, want[k]);
		assert_int_equal(g[k].ts_us - g[0].ts_us, slot_us(want[k], 60));
	}
	cam_stop(&c);
}

static int is_jpeg_whole(const uint8_t *p, size_t n)
{
	return n > 4 && p[0] == 0xFF && p[1] == 0xD8 && p[n - 2] == 0xFF &&
	       p[n - 1] == 0xD9;
}

static void case_fault_jpeg(void)
{
	static struct got g[5];
	struct fixture fx;
	struct cam c;

	fixture_load("mjpeg.rtv", &fx);
	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 5, 1000);
	/* 1: corrupt, whole size, markers kept, bytes differ. */
	assert_int_equal(g[1].bytes, fx.size[1]);
	assert_true(is_jpeg_whole(g[1].data, g[1].bytes));
	assert_memory_not_equal(g[1].data, fx.data[1], g[1].bytes);
	/* 2: truncated before EOI, a prefix of the frame. */
	assert_true(g[2].bytes < fx.size[2]);
	assert_false(is_jpeg_whole(g[2].data, g[2].bytes));
	assert_memory_equal(g[2].data, fx.data[2], g[2].bytes);
	/* 3: flagged, bytes intact. */
	assert_true(g[3].flags & V4L2_BUF_FLAG_ERROR);
	assert_memory_equal(g[3].data, fx.data[3], fx.size[3]);
	/* The others untouched. */
	for (int k = 0; k < 5; k += 4) {
		assert_int_equal(g[k].bytes, fx.size[k]);
		assert_memory_equal(g[k].data, fx.data[k], g[k].bytes);
		assert_false(g[k].flags & V4L2_BUF_FLAG_ERROR);
	}
	cam_stop(&c);
	fixture_free(&fx);
}

/* RT_VV4L2_MAX_FPS=30: S_PARM 60 gives 30, frames come at 30, showing
 * every other fixture frame. */
static void case_fault_fps(void)
{
	static struct got g[5];
	struct fixture fx;
	struct cam c;

	fixture_load("mjpeg.rtv", &fx);
	cam_open(&c, "/dev/video0", 0);
	s_parm(c.fd, 1, 60, 30);
	cam_start(&c, 4);
	cam_collect(&c, g, 5, 1000);
	for (int k = 0; k < 5; k++) {
		assert_int_equal(g[k].seq, k);
		assert_int_equal(g[k].ts_us - g[0].ts_us, slot_us(k, 30));
		assert_memory_equal(g[k].data, fx.data[2 * k], g[k].bytes);
	}
	assert_true(g[4].at_us - g[0].ts_us >= slot_us(4, 30));
	cam_stop(&c);
	fixture_free(&fx);
}

/* Frame 2 comes 150 ms late with its true timestamp; the next ones
 * follow at once, in order. */
static void case_fault_slow(void)
{
	static struct got g[5];
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 5, 1000);
	for (int k = 0; k < 5; k++)
		assert_int_equal(g[k].ts_us - g[0].ts_us, slot_us(k, 60));
	assert_true(g[2].at_us - g[2].ts_us >= 150000);
	assert_true(g[1].at_us - g[1].ts_us < 100000);
	cam_stop(&c);
}

static void case_fault_ts_jump(void)
{
	static struct got g[6];
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 6, 1000);
	assert_int_equal(g[3].ts_us - g[0].ts_us, slot_us(3, 60) - 100000);
	assert_true(g[3].ts_us < g[2].ts_us);
	assert_int_equal(g[4].ts_us - g[0].ts_us, slot_us(4, 60));
	cam_stop(&c);
}

/* Dim room: auto exposure halves the rate while G_PARM still says 60;
 * manual exposure brings 60 back, a long one slows it again. */
static void case_fault_dim(void)
{
	static struct got g[12];
	int64_t d;
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 3, 1000);
	assert_int_equal(g[2].ts_us - g[1].ts_us, slot_us(2, 30) - slot_us(1, 30));
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_AUTO,
				V4L2_EXPOSURE_MANUAL, NULL), 0);
	/* Frames already timed keep their period: look past the buffers. */
	cam_collect(&c, g, 12, 1000);
	d = g[11].ts_us - g[10].ts_us;
	assert_true(d == 16666 || d == 16667);
	assert_int_equal(s_ctrl(c.fd, V4L2_CID_EXPOSURE_ABSOLUTE, 500, NULL), 0);
	cam_collect(&c, g, 12, 1000);
	assert_int_equal(g[11].ts_us - g[10].ts_us, 50000);
	cam_stop(&c);
}

static void read_sys(const char *root, const char *rel, char *buf, size_t n)
{
	char path[PATH_MAX * 2];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s", root, rel);
	f = fopen(path, "r");
	assert_non_null(f);
	assert_non_null(fgets(buf, (int)n, f));
	fclose(f);
}

static int sys_exists(const char *root, const char *rel)
{
	char path[PATH_MAX * 2];
	struct stat st;

	snprintf(path, sizeof(path), "%s/%s", root, rel);
	return stat(path, &st) == 0;
}

/* USB identity through the fake sysfs, the way a backend finds it. */
static void check_sysfs(const char *root, unsigned minor)
{
	char rel[128];
	char v[128];
	char path[PATH_MAX * 2];
	char real[PATH_MAX];

	snprintf(rel, sizeof(rel), "class/video4linux/video%u/device/../idVendor",
		 minor);
	read_sys(root, rel, v, sizeof(v));
	assert_string_equal(v, "1d6b\n");
	snprintf(rel, sizeof(rel), "class/video4linux/video%u/device/../idProduct",
		 minor);
	read_sys(root, rel, v, sizeof(v));
	assert_string_equal(v, "0102\n");
	snprintf(rel, sizeof(rel), "class/video4linux/video%u/device/../serial",
		 minor);
	read_sys(root, rel, v, sizeof(v));
	assert_string_equal(v, "VV4L2-0001\n");
	snprintf(rel, sizeof(rel), "class/video4linux/video%u/dev", minor);
	read_sys(root, rel, v, sizeof(v));
	snprintf(rel, sizeof(rel), "81:%u\n", minor);
	assert_string_equal(v, rel);
	snprintf(path, sizeof(path), "%s/class/video4linux/video%u/device", root,
		 minor);
	assert_non_null(realpath(path, real));
	assert_non_null(strstr(real, "/bus/usb/devices/1-1/1-1:1.0"));
}

static void wait_for(const char *path, int present, int ms)
{
	struct stat st;

	for (int i = 0; i < ms / 10 && (stat(path, &st) == 0) != present; i++)
		usleep(10000);
	assert_int_equal(stat(path, &st) == 0, present);
}

/* Unplug at frame 5: ENODEV, POLLERR|POLLHUP, the node and its sysfs
 * gone; back 200 ms later as /dev/video1, by-id following it. */
static void case_unplug_replug(void)
{
	const char *sys = getenv("RT_VV4L2_SYSFS");
	static struct got g[5];
	struct epoll_event ev = { .events = EPOLLIN };
	struct v4l2_capability cap;
	struct v4l2_buffer b;
	struct pollfd p;
	char link[64] = "";
	char real[PATH_MAX];
	struct cam c;
	int ep = epoll_create1(0);

	check_sysfs(sys, 0);
	assert_true(readlink("/dev/v4l/by-id/" BYID, link, sizeof(link)) > 0);
	assert_string_equal(link, "../../video0");
	cam_open(&c, "/dev/v4l/by-id/" BYID, 0);
	assert_int_equal(epoll_ctl(ep, EPOLL_CTL_ADD, c.fd, &ev), 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 5, 1000);
	assert_int_equal(cam_dq(&c, &b, 1000), -ENODEV);
	p = (struct pollfd){ .fd = c.fd, .events = POLLIN };
	assert_int_equal(poll(&p, 1, 0), 1);
	assert_int_equal(p.revents & (POLLERR | POLLHUP), POLLERR | POLLHUP);
	assert_int_equal(epoll_wait(ep, &ev, 1, 0), 1);
	assert_true(ev.events & EPOLLERR);
	assert_true(ev.events & EPOLLHUP);
	assert_int_equal(xioctl(c.fd, VIDIOC_QUERYCAP, &cap), -ENODEV);
	assert_true(mmap(NULL, c.len[0], PROT_READ, MAP_SHARED, c.fd, 0) ==
		    MAP_FAILED);
	assert_int_equal(errno, ENODEV);
	assert_int_equal(open("/dev/video0", O_RDWR), -1);
	assert_int_equal(errno, ENOENT);
	assert_int_equal(open("/dev/v4l/by-id/" BYID, O_RDWR), -1);
	assert_int_equal(errno, ENOENT);
	assert_false(sys_exists(sys, "class/video4linux/video0"));
	assert_false(sys_exists(sys, "bus/usb/devices/1-1"));
	/* Teardown works on a dead node; old mappings stay readable. */
	assert_int_equal(((volatile uint8_t *)c.map[0])[0], 0xFF);
	for (unsigned i = 0; i < c.n; i++)
		munmap(c.map[i], c.len[i]);
	assert_int_equal(close(c.fd), 0);
	close(ep);

	wait_for("/dev/video1", 1, 2000);
	assert_int_equal(access("/dev/video0", F_OK), -1);
	check_sysfs(sys, 1);
	assert_true(readlink("/dev/v4l/by-id/" BYID, link, sizeof(link)) > 0);
	assert_string_equal(link, "../../video1");
	assert_non_null(realpath("/dev/v4l/by-id/" BYID, real));
	assert_string_equal(real, "/dev/video1");
	cam_open(&c, "/dev/v4l/by-id/" BYID, 0);
	cam_start(&c, 4);
	cam_collect(&c, g, 3, 1000);
	assert_int_equal(g[0].seq, 0);
	assert_int_equal(g[2].seq, 2);
	cam_stop(&c);
}

/* One owner per queue; the core's priorities. */
static void case_multi_open(void)
{
	struct v4l2_requestbuffers rb = {
		.count = 2, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
		.memory = V4L2_MEMORY_MMAP,
	};
	uint32_t prio = V4L2_PRIORITY_RECORD;
	struct cam a, b;

	cam_open(&a, "/dev/video0", 0);
	cam_open(&b, "/dev/video0", 0);
	assert_int_equal(xioctl(a.fd, VIDIOC_REQBUFS, &rb), 0);
	assert_int_equal(xioctl(b.fd, VIDIOC_REQBUFS, &rb), -EBUSY);
	assert_int_equal(xioctl(a.fd, VIDIOC_S_PRIORITY, &prio), 0);
	assert_int_equal(s_ctrl(b.fd, V4L2_CID_FOCUS_AUTO, 0, NULL), -EBUSY);
	assert_int_equal(xioctl(b.fd, VIDIOC_G_PRIORITY, &prio), 0);
	assert_int_equal(prio, V4L2_PRIORITY_RECORD);
	/* Closing the owner frees the queue for the other. */
	close(a.fd);
	assert_int_equal(xioctl(b.fd, VIDIOC_REQBUFS, &rb), 0);
	close(b.fd);
}

struct hammer {
	int fd;
	atomic_int stop;
	int errors;
};

static void *hammer_main(void *arg)
{
	struct hammer *h = arg;
	struct v4l2_capability cap;
	struct v4l2_control ctl = { .id = V4L2_CID_EXPOSURE_ABSOLUTE };

	while (!atomic_load(&h->stop)) {
		h->errors += xioctl(h->fd, VIDIOC_QUERYCAP, &cap) != 0;
		h->errors += xioctl(h->fd, VIDIOC_G_CTRL, &ctl) != 0;
	}
	return NULL;
}

/* The capture thread dequeues while another thread queries. */
static void case_threads(void)
{
	static struct got g[60];
	struct hammer h = { .errors = 0 };
	pthread_t t;
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	h.fd = c.fd;
	cam_start(&c, 4);
	assert_int_equal(pthread_create(&t, NULL, hammer_main, &h), 0);
	cam_collect(&c, g, 60, 1000);
	atomic_store(&h.stop, 1);
	pthread_join(t, NULL);
	assert_int_equal(h.errors, 0);
	for (int k = 0; k < 60; k++)
		assert_int_equal(g[k].seq, k);
	cam_stop(&c);
}

/* Realtime: with no buffer queued when a frame is due, it is lost. */
static void case_overrun(void)
{
	struct v4l2_buffer b;
	uint32_t first;
	struct cam c;

	cam_open(&c, "/dev/video0", 0);
	cam_start(&c, 1);
	assert_int_equal(cam_dq(&c, &b, 1000), 0);
	first = b.sequence;
	usleep(100000);		/* ~6 slots without our only buffer */
	assert_int_equal(cam_qbuf(&c, b.index), 0);
	assert_int_equal(cam_dq(&c, &b, 1000), 0);
	assert_int_equal(first, 0);
	assert_true(b.sequence >= 5);
	cam_stop(&c);
}

/* ---- the parent: one child per case ---- */

struct tcase {
	const char	*name;
	void		(*fn)(void);
	const char	*fixture;
	const char	*env[6];
};

static const struct tcase cases[] = {
	{ "caps", case_caps, "mjpeg.rtv", { NULL } },
	{ "formats_mjpeg", case_formats_mjpeg, "mjpeg.rtv", { NULL } },
	{ "formats_yuyv", case_formats_yuyv, "yuyv.rtv", { NULL } },
	{ "gray_as_yuyv", case_gray_as_yuyv, "gray.rtv", { NULL } },
	{ "parm", case_parm, "mjpeg.rtv", { NULL } },
	{ "controls", case_controls, "mjpeg.rtv", { NULL } },
	{ "control_events", case_control_events, "mjpeg.rtv", { NULL } },
	{ "stream_poll", case_stream_poll, "mjpeg.rtv", { NULL } },
	{ "stream_epoll_fast", case_stream_epoll_fast, "mjpeg.rtv",
	  { "RT_VV4L2_REALTIME=0", NULL } },
	{ "no_loop", case_no_loop, "mjpeg.rtv",
	  { "RT_VV4L2_LOOP=0", "RT_VV4L2_REALTIME=0", NULL } },
	{ "fault_drop", case_fault_drop, "mjpeg.rtv",
	  { "RT_VV4L2_DROP=3,every:5", "RT_VV4L2_REALTIME=0", NULL } },
	{ "fault_jpeg", case_fault_jpeg, "mjpeg.rtv",
	  { "RT_VV4L2_CORRUPT=1", "RT_VV4L2_TRUNCATE=2", "RT_VV4L2_ERROR=3",
	    "RT_VV4L2_REALTIME=0", NULL } },
	{ "fault_fps", case_fault_fps, "mjpeg.rtv",
	  { "RT_VV4L2_MAX_FPS=30", NULL } },
	{ "fault_slow", case_fault_slow, "mjpeg.rtv",
	  { "RT_VV4L2_SLOW=2", "RT_VV4L2_SLOW_MS=150", NULL } },
	{ "fault_ts_jump", case_fault_ts_jump, "mjpeg.rtv",
	  { "RT_VV4L2_TS_JUMP=3", "RT_VV4L2_TS_JUMP_MS=-100",
	    "RT_VV4L2_REALTIME=0", NULL } },
	{ "fault_dim", case_fault_dim, "mjpeg.rtv",
	  { "RT_VV4L2_DIM=1", "RT_VV4L2_REALTIME=0", NULL } },
	{ "unplug_replug", case_unplug_replug, "mjpeg.rtv",
	  { "RT_VV4L2_UNPLUG_AT=5", "RT_VV4L2_REPLUG_MS=200",
	    "RT_VV4L2_BYID=" BYID, "RT_VV4L2_SYSFS=@sysfs", NULL } },
	{ "multi_open", case_multi_open, "mjpeg.rtv", { NULL } },
	{ "threads", case_threads, "mjpeg.rtv",
	  { "RT_VV4L2_REALTIME=0", NULL } },
	{ "overrun", case_overrun, "mjpeg.rtv", { NULL } },
};

static const struct tcase *case_find(const char *name)
{
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++)
		if (!strcmp(cases[i].name, name))
			return &cases[i];
	return NULL;
}

static void preload_path(char *buf, size_t n)
{
	char exe[PATH_MAX];
	ssize_t len = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
	char *slash;

	assert_true(len > 0);
	exe[len] = '\0';
	for (int i = 0; i < 2; i++) {	/* BUILD/tests/test_vv4l2 -> BUILD */
		slash = strrchr(exe, '/');
		assert_non_null(slash);
		*slash = '\0';
	}
	assert_true(snprintf(buf, n, "%s/libvv4l2.so", exe) < (int)n);
}

/* The child's environment: ours without RT_VV4L2_* and LD_PRELOAD, then
 * the preload, the fixture and the case's own; "@sysfs" is a fresh dir. */
static char **child_env(const struct tcase *tc, char *store, size_t n)
{
	static char *env[512];
	size_t used = 0;
	int k = 0;
	char so[PATH_MAX];

	preload_path(so, sizeof(so));
	for (char **e = environ; *e && k < 480; e++)
		if (strncmp(*e, "RT_VV4L2_", 9) && strncmp(*e, "LD_PRELOAD=", 11) &&
		    strncmp(*e, "ASAN_OPTIONS=", 13))
			env[k++] = *e;
#define ADD(...)							\
	do {								\
		env[k++] = store + used;				\
		used += (size_t)snprintf(store + used, n - used,	\
					 __VA_ARGS__) + 1;		\
	} while (0)
	ADD("LD_PRELOAD=%s", so);
	ADD("RT_VV4L2_SOURCE=%s/%s", g_dir, tc->fixture);
	/* An ASan test binary would refuse a library loaded before its
	 * runtime; the order is deliberate here. */
	ADD("ASAN_OPTIONS=verify_asan_link_order=0%s%s",
	    getenv("ASAN_OPTIONS") ? ":" : "",
	    getenv("ASAN_OPTIONS") ? getenv("ASAN_OPTIONS") : "");
	for (int i = 0; tc->env[i]; i++) {
		if (!strcmp(tc->env[i], "RT_VV4L2_SYSFS=@sysfs"))
			ADD("RT_VV4L2_SYSFS=%s/sysfs-%s", g_dir, tc->name);
		else
			ADD("%s", tc->env[i]);
	}
#undef ADD
	assert_true(used < n);
	env[k] = NULL;
	return env;
}

static void run_case(void **state)
{
	const struct tcase *tc = *state;
	static char store[16384];
	char **env = child_env(tc, store, sizeof(store));
	char *argv[] = { "test_vv4l2", "--case", (char *)tc->name, g_dir, NULL };
	int status;
	pid_t pid;

	fflush(stdout);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		execve("/proc/self/exe", argv, env);
		_exit(127);
	}
	assert_int_equal(waitpid(pid, &status, 0), pid);
	if (WIFSIGNALED(status))
		print_error("case %s: killed by signal %d\n", tc->name,
			    WTERMSIG(status));
	assert_true(WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
}

static int group_setup(void **state)
{
	char path[PATH_MAX + 16];
	const char *tmp = getenv("TMPDIR");

	(void)state;
	snprintf(g_dir, sizeof(g_dir), "%s/test_vv4l2.XXXXXX", tmp ? tmp : "/tmp");
	if (!mkdtemp(g_dir))
		return -1;
	snprintf(path, sizeof(path), "%s/mjpeg.rtv", g_dir);
	if (write_fixture(path, RT_PIX_MJPEG, N_FRAMES) < 0)
		return -1;
	snprintf(path, sizeof(path), "%s/yuyv.rtv", g_dir);
	if (write_fixture(path, RT_PIX_YUYV, N_FRAMES) < 0)
		return -1;
	snprintf(path, sizeof(path), "%s/gray.rtv", g_dir);
	return write_fixture(path, RT_PIX_GRAY, N_FRAMES) < 0 ? -1 : 0;
}

static int group_teardown(void **state)
{
	char cmd[PATH_MAX + 16];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", g_dir);
	return system(cmd) == 0 ? 0 : -1;
}

static void child_case(void **state)
{
	((const struct tcase *)*state)->fn();
}

/* The case under cmocka, so a failed assertion says where; TAP output,
 * which tests/run.sh does not count as the parent's results. */
static int child_main(const char *name, const char *dir)
{
	const struct tcase *tc = case_find(name);
	struct CMUnitTest t = {
		.name = name, .test_func = child_case, .initial_state = (void *)tc,
	};

	if (!tc || !getenv("LD_PRELOAD")) {
		fprintf(stderr, "test_vv4l2: no case '%s' or no preload\n", name);
		return 2;
	}
	snprintf(g_dir, sizeof(g_dir), "%s", dir);
	alarm(20);	/* a hang fails the case instead of the run */
	cmocka_set_message_output(CM_OUTPUT_TAP);
	return _cmocka_run_group_tests(name, &t, 1, NULL, NULL) ? 1 : 0;
}

int main(int argc, char **argv)
{
	struct CMUnitTest tests[sizeof(cases) / sizeof(cases[0])];

	if (argc == 4 && !strcmp(argv[1], "--case"))
		return child_main(argv[2], argv[3]);
	if (argc == 4 && !strcmp(argv[1], "--write-fixture"))
		return write_fixture(argv[2], strcmp(argv[3], "yuyv")
				     ? RT_PIX_MJPEG : RT_PIX_YUYV, N_FRAMES) < 0;
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++)
		tests[i] = (struct CMUnitTest){
			.name = cases[i].name,
			.test_func = run_case,
			.initial_state = (void *)&cases[i],
		};
	return _cmocka_run_group_tests("vv4l2", tests,
				       sizeof(tests) / sizeof(tests[0]),
				       group_setup, group_teardown);
}
