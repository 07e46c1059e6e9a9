/* usb.h: USB identity of cameras (usb.c): "usb:VID:PID[:SERIAL]" to
 * /dev/videoN and back, through libusb where it sees the bus and sysfs
 * always, and libusb hotplug. For the V4L2 backend (v4l2.c). */
#ifndef RT_CAPTURE_USB_H
#define RT_CAPTURE_USB_H

#include <stddef.h>
#include <stdint.h>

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
