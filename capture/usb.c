/* usb.c: finding a USB camera's video nodes by its identity
 * (VID:PID[:serial]) and telling a node's identity, through libusb where
 * it works and sysfs always (usb.h).
 *
 * Sysfs layout relied on (real kernels, and the fake tree tests use):
 *   ROOT/class/video4linux/videoN/device  -> the USB interface directory,
 *   whose ancestor holding idVendor/idProduct[/serial] is the USB device;
 *   its directory name ("1-1.2") is the device's bus-port path, the same
 *   name libusb's bus number and port numbers give;
 *   ROOT/class/video4linux/videoN/index   0 for a UVC camera's main node.
 * libusb lists what is on the bus (and reads serials sysfs lacks); sysfs
 * maps a device to its nodes. When libusb sees no device at all (no usbfs,
 * a sandbox) the sysfs tree alone is scanned.
 *
 * Costs: a scan reads a few small files per video node (tens of µs each);
 * libusb is initialized once, on first use. Limits: RT_USB_MAX_NODES nodes
 * per camera, 64 cameras on the bus considered. */
#include <dirent.h>
#include <errno.h>
#include <libusb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>

#define RT_LOG_TAG "usb"
#include "base/rt_log.h"
#include "base/rt_str.h"
#include "capture/usb.h"

#define MAX_BUS_MATCHES 64
#define MAX_SCAN_NODES 64

struct rt_usb {
	char		root[PATH_MAX];
	libusb_context	*ctx;
	int		ctx_tried;	/* libusb_init attempted */
	int		hp_armed;
	libusb_hotplug_callback_handle hp;
	int		arrived;	/* set by the hotplug callback */
};

/* One video node found in sysfs with the USB device it belongs to. */
struct node_ident {
	char		path[RT_NODE_PATH_MAX];	/* "/dev/videoN" */
	unsigned	num;			/* N */
	unsigned	index;			/* sysfs index attribute */
	struct rt_usb_id id;
};

int rt_usb_parse(const char *s, struct rt_usb_id *ret)
{
	struct rt_usb_id id;
	char *end;
	unsigned long v, p;

	if (strncmp(s, "usb:", 4))
		return -EINVAL;
	s += 4;
	v = strtoul(s, &end, 16);
	if (end == s || *end != ':' || v > 0xffff)
		return -EINVAL;
	s = end + 1;
	p = strtoul(s, &end, 16);
	if (end == s || (*end && *end != ':') || p > 0xffff)
		return -EINVAL;
	memset(&id, 0, sizeof(id));
	id.vid = (uint16_t)v;
	id.pid = (uint16_t)p;
	if (*end == ':') {
		if (strlen(end + 1) >= sizeof(id.serial))
			return -EINVAL;
		strcpy(id.serial, end + 1);
	}
	*ret = id;
	return 0;
}

void rt_usb_format(const struct rt_usb_id *id, char *buf, size_t n)
{
	snprintf(buf, n, "usb:%04x:%04x%s%s", id->vid, id->pid,
		 id->serial[0] ? ":" : "", id->serial);
}

int rt_usb_new(const char *sysfs_root, rt_usb **ret)
{
	rt_usb *u = calloc(1, sizeof(*u));

	if (!u)
		return -ENOMEM;
	rt_str_copy(u->root, sizeof(u->root),
			  sysfs_root && *sysfs_root ? sysfs_root : "/sys");
	*ret = u;
	return 0;
}

void rt_usb_free(rt_usb *u)
{
	if (!u)
		return;
	if (u->hp_armed)
		libusb_hotplug_deregister_callback(u->ctx, u->hp);
	if (u->ctx)
		libusb_exit(u->ctx);
	free(u);
}

static libusb_context *usb_ctx(rt_usb *u)
{
	if (!u->ctx_tried) {
		u->ctx_tried = 1;
		if (libusb_init(&u->ctx) < 0)
			u->ctx = NULL;	/* no usbfs here: sysfs only */
	}
	return u->ctx;
}

/* Reads a one-line sysfs attribute, trailing newline cut. 0 or -errno. */
static int read_attr(const char *dir, const char *name, char *buf, size_t n)
{
	char path[PATH_MAX + 64];
	FILE *f;
	size_t len;

	if (snprintf(path, sizeof(path), "%s/%s", dir, name) >= (int)sizeof(path))
		return -ENAMETOOLONG;
	f = fopen(path, "re");
	if (!f)
		return -errno;
	if (!fgets(buf, (int)n, f)) {
		fclose(f);
		return -EIO;
	}
	fclose(f);
	len = strcspn(buf, "\r\n");
	buf[len] = '\0';
	return 0;
}

static int read_hex16(const char *dir, const char *name, uint16_t *ret)
{
	char buf[32], *end;
	unsigned long v;
	int r = read_attr(dir, name, buf, sizeof(buf));

	if (r < 0)
		return r;
	v = strtoul(buf, &end, 16);
	if (end == buf || v > 0xffff)
		return -EINVAL;
	*ret = (uint16_t)v;
	return 0;
}

/* From a node's sysfs directory up to the USB device holding idVendor. */
static int usb_ancestor(const char *node_dir, struct rt_usb_id *ret)
{
	char link[PATH_MAX + 16], dir[PATH_MAX];
	struct rt_usb_id id;

	if (snprintf(link, sizeof(link), "%s/device", node_dir) >=
	    (int)sizeof(link) || !realpath(link, dir))
		return -ENOENT;
	for (;;) {
		char *slash;

		memset(&id, 0, sizeof(id));
		if (read_hex16(dir, "idVendor", &id.vid) == 0 &&
		    read_hex16(dir, "idProduct", &id.pid) == 0)
			break;
		slash = strrchr(dir, '/');
		if (!slash || slash == dir)
			return -ENOENT;
		*slash = '\0';
	}
	if (read_attr(dir, "serial", id.serial, sizeof(id.serial)) < 0)
		id.serial[0] = '\0';
	rt_str_copy(id.port, sizeof(id.port), strrchr(dir, '/') + 1);
	*ret = id;
	return 0;
}

static int node_number(const char *name, unsigned *ret)
{
	char *end;
	unsigned long n;

	if (strncmp(name, "video", 5) || !name[5])
		return -EINVAL;
	n = strtoul(name + 5, &end, 10);
	if (*end || n > 4095)
		return -EINVAL;
	*ret = (unsigned)n;
	return 0;
}

static int ident_one(rt_usb *u, const char *name, struct node_ident *ret)
{
	char dir[PATH_MAX + 32], buf[16];
	struct node_ident n;

	memset(&n, 0, sizeof(n));
	if (node_number(name, &n.num) < 0)
		return -EINVAL;
	if (snprintf(dir, sizeof(dir), "%s/class/video4linux/%s", u->root,
		     name) >= (int)sizeof(dir) || usb_ancestor(dir, &n.id) < 0)
		return -ENOENT;
	n.index = read_attr(dir, "index", buf, sizeof(buf)) == 0 ?
		  (unsigned)strtoul(buf, NULL, 10) : 0;
	if (snprintf(n.path, sizeof(n.path), "/dev/%s", name) >=
	    (int)sizeof(n.path))
		return -ENAMETOOLONG;
	*ret = n;
	return 0;
}

int rt_usb_identify_node(rt_usb *u, const char *node, struct rt_usb_id *ret)
{
	const char *name = strrchr(node, '/');
	struct node_ident n;
	int r;

	r = ident_one(u, name ? name + 1 : node, &n);
	if (r < 0)
		return -ENOENT;
	*ret = n.id;
	return 0;
}

/* Every USB video node in sysfs; *ret_n of them (at most max). */
static int scan_nodes(rt_usb *u, struct node_ident *out, size_t max,
		      size_t *ret_n)
{
	char dir[PATH_MAX + 32];
	struct dirent *de;
	size_t n = 0;
	DIR *d;

	if (snprintf(dir, sizeof(dir), "%s/class/video4linux", u->root) >=
	    (int)sizeof(dir))
		return -ENAMETOOLONG;
	d = opendir(dir);
	if (!d)
		return -ENOENT;
	while ((de = readdir(d)) && n < max)
		if (ident_one(u, de->d_name, &out[n]) == 0)
			n++;
	closedir(d);
	*ret_n = n;
	return 0;
}

/* A serial libusb can read when sysfs has none (root, or udev rules). */
static void libusb_serial(libusb_device *dev, uint8_t i_serial, char *buf,
			  size_t n)
{
	libusb_device_handle *h;

	if (!i_serial || libusb_open(dev, &h) < 0)
		return;
	if (libusb_get_string_descriptor_ascii(h, i_serial, (unsigned char *)buf,
					       (int)n) < 0)
		buf[0] = '\0';
	libusb_close(h);
}

/* The bus-port name sysfs gives a libusb device: "BUS-P1.P2...". */
static void libusb_port_name(libusb_device *dev, char *buf, size_t n)
{
	uint8_t ports[8];
	int np = libusb_get_port_numbers(dev, ports, (int)sizeof(ports));
	int len = snprintf(buf, n, "%u-", libusb_get_bus_number(dev));

	for (int i = 0; i < np && len > 0 && (size_t)len < n; i++)
		len += snprintf(buf + len, n - (size_t)len, i ? ".%u" : "%u",
				ports[i]);
}

/* Devices on the bus matching id, by port name; -ENODEV when libusb sees
 * no device at all (then sysfs decides alone). */
static int bus_matches(rt_usb *u, const struct rt_usb_id *id,
		       struct rt_usb_id *out, size_t max, size_t *ret_n)
{
	libusb_context *ctx = usb_ctx(u);
	libusb_device **list;
	ssize_t cnt;
	size_t n = 0;

	if (!ctx)
		return -ENODEV;
	cnt = libusb_get_device_list(ctx, &list);
	if (cnt <= 0) {
		if (cnt == 0)
			libusb_free_device_list(list, 1);
		return -ENODEV;
	}
	for (ssize_t i = 0; i < cnt && n < max; i++) {
		struct libusb_device_descriptor dd;
		struct rt_usb_id m;
		char dir[PATH_MAX + 96];

		if (libusb_get_device_descriptor(list[i], &dd) < 0 ||
		    dd.idVendor != id->vid || dd.idProduct != id->pid)
			continue;
		memset(&m, 0, sizeof(m));
		m.vid = dd.idVendor;
		m.pid = dd.idProduct;
		libusb_port_name(list[i], m.port, sizeof(m.port));
		if (snprintf(dir, sizeof(dir), "%s/bus/usb/devices/%s", u->root,
			     m.port) >= (int)sizeof(dir) ||
		    read_attr(dir, "serial", m.serial, sizeof(m.serial)) < 0)
			libusb_serial(list[i], dd.iSerialNumber, m.serial,
				      sizeof(m.serial));
		if (id->serial[0] && strcmp(id->serial, m.serial))
			continue;
		out[n++] = m;
	}
	libusb_free_device_list(list, 1);
	*ret_n = n;
	return 0;
}

static int ident_matches(const struct rt_usb_id *want,
			 const struct rt_usb_id *have)
{
	return want->vid == have->vid && want->pid == have->pid &&
	       (!want->serial[0] || !strcmp(want->serial, have->serial));
}

/* Main node (index 0) first, then by node number. */
static int node_cmp(const void *a, const void *b)
{
	const struct node_ident *x = a, *y = b;

	if (x->index != y->index)
		return x->index < y->index ? -1 : 1;
	return x->num < y->num ? -1 : x->num > y->num;
}

static int on_bus(const struct node_ident *n, const struct rt_usb_id *bus,
		  size_t n_bus)
{
	for (size_t i = 0; i < n_bus; i++)
		if (!strcmp(n->id.port, bus[i].port))
			return 1;
	return 0;
}

int rt_usb_find_nodes(rt_usb *u, const struct rt_usb_id *id,
		      char (*ret_paths)[RT_NODE_PATH_MAX], size_t max,
		      size_t *ret_n)
{
	struct node_ident nodes[MAX_SCAN_NODES], keep[MAX_SCAN_NODES];
	struct rt_usb_id bus[MAX_BUS_MATCHES];
	size_t n_nodes = 0, n_keep = 0, n_bus = 0;
	int use_bus;

	if (scan_nodes(u, nodes, MAX_SCAN_NODES, &n_nodes) < 0)
		return -ENOENT;
	use_bus = bus_matches(u, id, bus, MAX_BUS_MATCHES, &n_bus) == 0;
	for (size_t i = 0; i < n_nodes; i++) {
		if (!ident_matches(id, &nodes[i].id))
			continue;
		if (use_bus && n_bus && !on_bus(&nodes[i], bus, n_bus))
			continue;
		keep[n_keep++] = nodes[i];
	}
	if (!n_keep)
		return -ENOENT;
	qsort(keep, n_keep, sizeof(keep[0]), node_cmp);
	/* The same port as before wins among identical serial-less cameras. */
	for (size_t i = 1; id->port[0] && i < n_keep; i++)
		if (!strcmp(keep[i].id.port, id->port) &&
		    keep[i].index == keep[0].index) {
			struct node_ident t = keep[i];

			memmove(&keep[1], &keep[0], i * sizeof(keep[0]));
			keep[0] = t;
			break;
		}
	for (size_t i = 0; i < n_keep && i < max; i++)
		rt_str_copy(ret_paths[i], RT_NODE_PATH_MAX, keep[i].path);
	*ret_n = n_keep < max ? n_keep : max;
	return 0;
}

static int LIBUSB_CALL on_hotplug(libusb_context *ctx, libusb_device *dev,
				  libusb_hotplug_event ev, void *ud)
{
	rt_usb *u = ud;

	(void)ctx;
	(void)dev;
	if (ev == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED)
		u->arrived = 1;
	return 0;	/* stay registered */
}

int rt_usb_watch(rt_usb *u, const struct rt_usb_id *id)
{
	libusb_context *ctx = usb_ctx(u);

	if (u->hp_armed)
		return 0;
	libusb_device **list;
	ssize_t n;

	if (!ctx || !libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG))
		return -ENOTSUP;
	/* A libusb that sees no device at all (no usbfs, a sandbox) would
	 * report no arrival either: poll by identity instead. */
	n = libusb_get_device_list(ctx, &list);
	if (n >= 0)
		libusb_free_device_list(list, 1);
	if (n <= 0)
		return -ENOTSUP;
	if (libusb_hotplug_register_callback(ctx,
			LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED, 0, id->vid,
			id->pid, LIBUSB_HOTPLUG_MATCH_ANY, on_hotplug, u,
			&u->hp) != LIBUSB_SUCCESS)
		return -ENOTSUP;
	u->hp_armed = 1;
	return 0;
}

int rt_usb_arrived(rt_usb *u)
{
	struct timeval zero = { 0, 0 };
	int a;

	if (!u->hp_armed)
		return -ENOTSUP;
	libusb_handle_events_timeout_completed(u->ctx, &zero, NULL);
	a = u->arrived;
	u->arrived = 0;
	return a;
}
