/* flow.h: dense optical flow between consecutive analysis images (OpenCV
 * DIS behind a C++ shim, flow.cpp) reduced per region of interest to the
 * means method.md §1 asks for. C API only; nothing is thrown across it.
 *
 * Per ROI and frame pair (k, k+1): m = mean |flow|, vx, vy = mean flow
 * components (vy positive UP), each divided by the frame interval (from the
 * timestamps) and by the ROI width: ROI-widths per second. */
#ifndef RT_VISION_FLOW_H
#define RT_VISION_FLOW_H

#include <stddef.h>
#include <stdint.h>

#include "vision/image.h"

#define RT_FLOW_MAX_ROIS 8

enum rt_flow_preset {
	RT_FLOW_DIS_ULTRAFAST = 0,	/* the live default */
	RT_FLOW_DIS_FAST,
	RT_FLOW_DIS_MEDIUM,		/* high fidelity */
	RT_FLOW_FARNEBACK,		/* the authors' (0.5, 3, 15, 3, 5, 1.3) */
};

/* A rectangle in normalized image coordinates [0, 1], origin top-left. */
struct rt_roi {
	char	name[16];	/* "full", "left", "right", ... */
	double	x;
	double	y;
	double	w;
	double	h;
};

struct rt_flow_means {
	double	m;	/* mean magnitude, ROI widths / s */
	double	vx;
	double	vy;	/* up is positive */
};

typedef struct rt_flow rt_flow;

/* The default ROI set: whole frame, left half, right half. */
size_t rt_flow_default_rois(struct rt_roi *rois);	/* returns 3 */

int rt_flow_new(enum rt_flow_preset preset, uint32_t width, uint32_t height,
		const struct rt_roi *rois, size_t n_rois, rt_flow **ret);
void rt_flow_free(rt_flow *f);

/* Feeds the next image (ts_us: its timestamp). For every image after the
 * first, writes n_rois means for the pair (previous, this) and returns 1;
 * returns 0 for the first image; negative on error (-EINVAL for a
 * non-increasing timestamp or wrong size, -ENOMEM, RT_EFLOW). */
int rt_flow_push(rt_flow *f, const struct rt_gray *img, int64_t ts_us,
		 struct rt_flow_means *ret_means);

/* Forget the previous image (after a gap or a reopen). */
void rt_flow_reset(rt_flow *f);

#endif
