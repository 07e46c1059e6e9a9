/* frame.c: names of the pixel formats. */
#include "capture/frame.h"

const char *rt_pixfmt_name(enum rt_pixfmt f)
{
	switch (f) {
	case RT_PIX_MJPEG:
		return "mjpeg";
	case RT_PIX_YUYV:
		return "yuyv";
	case RT_PIX_GRAY:
		return "gray";
	}
	return "unknown";
}
