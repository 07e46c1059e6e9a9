/* sysfs.c: the fake sysfs tree (RT_VV4L2_SYSFS=ROOT) through which a
 * program finds the camera by its USB identity, shaped like the kernel's
 * where a lookup walks it (README.md draws it):
 *   ROOT/class/video4linux/videoN/{name,dev,index,uevent}
 *   ROOT/class/video4linux/videoN/device -> ../../../bus/usb/devices/1-1:1.0
 *   ROOT/bus/usb/devices/1-1:1.0 -> 1-1/1-1:1.0      (the interface)
 *   ROOT/bus/usb/devices/1-1/{idVendor,idProduct,serial,...}
 *   ROOT/dev/char/81:N -> ../../class/video4linux/videoN
 * so both realpath(device)/.. and "device/../idVendor" reach the USB
 * device's attributes. Unplugging removes the node and the USB device;
 * replugging adds them back (the node under its new number, devnum+1).
 *
 * Files are written to a temporary name and renamed, so a reader in
 * another process never sees half a value. Runs inside our init too:
 * only the real libc, never our own wrappers. Errors are logged, since
 * a test looking the camera up would fail on them anyway. */
#define RT_LOG_TAG "vv4l2"
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/rt_log.h"
#include "vv4l2.h"

#define USB_DEV		"bus/usb/devices/1-1"
#define USB_IFACE	"1-1:1.0"

static int path_of(char *buf, size_t n, const char *fmt, va_list ap)
{
	int len = snprintf(buf, n, "%s/", vv_cfg.sysfs);
	int k;

	if (len < 0 || (size_t)len >= n)
		return -ENAMETOOLONG;
	k = vsnprintf(buf + len, n - (size_t)len, fmt, ap);
	return k < 0 || (size_t)(len + k) >= n ? -ENAMETOOLONG : 0;
}

static __attribute__((format(printf, 3, 4)))
int sys_path(char *buf, size_t n, const char *fmt, ...)
{
	va_list ap;
	int e;

	va_start(ap, fmt);
	e = path_of(buf, n, fmt, ap);
	va_end(ap);
	return e;
}

static int join(char *buf, size_t n, const char *dir, const char *name)
{
	int k = snprintf(buf, n, "%s/%s", dir, name);

	return k < 0 || (size_t)k >= n ? -ENAMETOOLONG : 0;
}

static int mkdir_p(const char *path)
{
	char tmp[PATH_MAX];

	if (strlen(path) >= sizeof(tmp))
		return -ENAMETOOLONG;
	strcpy(tmp, path);
	for (char *p = tmp + 1; *p; p++) {
		if (*p != '/')
			continue;
		*p = '\0';
		if (mkdir(tmp, 0755) < 0 && errno != EEXIST)
			return -errno;
		*p = '/';
	}
	return mkdir(tmp, 0755) < 0 && errno != EEXIST ? -errno : 0;
}

static int put_file(const char *dir, const char *name, const char *value)
{
	char path[PATH_MAX];
	char tmp[PATH_MAX + 32];
	size_t len = strlen(value);
	int fd;
	int e = 0;
	int k;

	if (join(path, sizeof(path), dir, name) < 0)
		return -ENAMETOOLONG;
	k = snprintf(tmp, sizeof(tmp), "%s.%d.tmp", path, (int)getpid());
	if (k < 0 || (size_t)k >= sizeof(tmp))
		return -ENAMETOOLONG;
	fd = vv_real.open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (fd < 0)
		return -errno;
	if (vv_real.write(fd, value, len) != (ssize_t)len)
		e = -EIO;
	vv_real.close(fd);
	if (!e && rename(tmp, path) < 0)
		e = -errno;
	if (e)
		unlink(tmp);
	return e;
}

static int put_link(const char *target, const char *link)
{
	if (symlink(target, link) == 0 || errno == EEXIST)
		return 0;
	return -errno;
}

static int add_usb(unsigned devnum)
{
	char dir[PATH_MAX];
	char iface[PATH_MAX];
	char link[PATH_MAX];
	char v[80];
	int e = 0;

	if (sys_path(dir, sizeof(dir), USB_DEV) < 0 ||
	    sys_path(iface, sizeof(iface), USB_DEV "/" USB_IFACE) < 0 ||
	    sys_path(link, sizeof(link), "bus/usb/devices/" USB_IFACE) < 0)
		return -ENAMETOOLONG;
	e = mkdir_p(iface);
	snprintf(v, sizeof(v), "%04x\n", vv_cfg.usb_vid);
	e = e ? e : put_file(dir, "idVendor", v);
	snprintf(v, sizeof(v), "%04x\n", vv_cfg.usb_pid);
	e = e ? e : put_file(dir, "idProduct", v);
	if (!e && *vv_cfg.usb_serial) {
		snprintf(v, sizeof(v), "%s\n", vv_cfg.usb_serial);
		e = put_file(dir, "serial", v);
	}
	snprintf(v, sizeof(v), "%s\n", vv_cfg.card);
	e = e ? e : put_file(dir, "product", v);
	e = e ? e : put_file(dir, "manufacturer", "VV4L2\n");
	e = e ? e : put_file(dir, "busnum", "1\n");
	snprintf(v, sizeof(v), "%u\n", devnum);
	e = e ? e : put_file(dir, "devnum", v);
	e = e ? e : put_file(dir, "speed", "480\n");
	e = e ? e : put_file(iface, "bInterfaceClass", "0e\n");
	e = e ? e : put_file(iface, "bInterfaceNumber", "00\n");
	return e ? e : put_link("1-1/" USB_IFACE, link);
}

static int add_node(unsigned minor)
{
	char dir[PATH_MAX];
	char link[PATH_MAX];
	char chr[PATH_MAX];
	char v[96];
	int e;

	if (sys_path(dir, sizeof(dir), "class/video4linux/video%u", minor) < 0 ||
	    sys_path(link, sizeof(link), "class/video4linux/video%u/device",
		     minor) < 0 ||
	    sys_path(chr, sizeof(chr), "dev/char") < 0)
		return -ENAMETOOLONG;
	e = mkdir_p(dir);
	snprintf(v, sizeof(v), "%s\n", vv_cfg.card);
	e = e ? e : put_file(dir, "name", v);
	snprintf(v, sizeof(v), "%d:%u\n", VV_MAJOR, minor);
	e = e ? e : put_file(dir, "dev", v);
	e = e ? e : put_file(dir, "index", "0\n");
	snprintf(v, sizeof(v), "MAJOR=%d\nMINOR=%u\nDEVNAME=video%u\n",
		 VV_MAJOR, minor, minor);
	e = e ? e : put_file(dir, "uevent", v);
	e = e ? e : put_link("../../../bus/usb/devices/" USB_IFACE, link);
	e = e ? e : mkdir_p(chr);
	if (e)
		return e;
	snprintf(v, sizeof(v), "../../class/video4linux/video%u", minor);
	if (sys_path(link, sizeof(link), "dev/char/%d:%u", VV_MAJOR, minor) < 0)
		return -ENAMETOOLONG;
	return put_link(v, link);
}

void vv_sysfs_add(unsigned minor, unsigned devnum)
{
	int e = add_usb(devnum);

	if (!e)
		e = add_node(minor);
	if (e)
		rt_log(LOG_ERR, "RT_VV4L2_SYSFS '%s': cannot build the tree: %s",
		       vv_cfg.sysfs, strerror(-e));
}

/* Removes the files named, then the directory. */
static void remove_dir(const char *dir, const char *const *names)
{
	char p[PATH_MAX];

	for (; *names; names++)
		if (join(p, sizeof(p), dir, *names) == 0)
			unlink(p);
	rmdir(dir);
}

void vv_sysfs_remove(unsigned minor)
{
	static const char *const node[] = {
		"name", "dev", "index", "uevent", "device", NULL,
	};
	static const char *const usb[] = {
		"idVendor", "idProduct", "serial", "product", "manufacturer",
		"busnum", "devnum", "speed", NULL,
	};
	static const char *const iface[] = {
		"bInterfaceClass", "bInterfaceNumber", NULL,
	};
	char p[PATH_MAX];

	if (sys_path(p, sizeof(p), "dev/char/%d:%u", VV_MAJOR, minor) == 0)
		unlink(p);
	if (sys_path(p, sizeof(p), "class/video4linux/video%u", minor) == 0)
		remove_dir(p, node);
	if (sys_path(p, sizeof(p), "bus/usb/devices/" USB_IFACE) == 0)
		unlink(p);
	if (sys_path(p, sizeof(p), USB_DEV "/" USB_IFACE) == 0)
		remove_dir(p, iface);
	if (sys_path(p, sizeof(p), USB_DEV) == 0)
		remove_dir(p, usb);
}
