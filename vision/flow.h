/* flow.h: dense optical flow between consecutive analysis images (OpenCV
 * DIS behind a C++ shim, flow.cpp) reduced per region of interest to the
 * means method.md §1 asks for. C API only; nothing is thrown across it.
 *
 * Per ROI and frame pair (k, k+1): m = mean |flow|, vx, vy = mean flow
 * components (vy positive UP), each divided by the frame interval (from the
 * timestamps) and by the ROI width: ROI-widths per second.
 *
 * Threads: OpenCV's thread count is process-wide. The daemon gives the flow
 * one core, so the first rt_flow_new() sets it to 1 unless
 * rt_flow_set_threads() was called before; a single thread also makes the
 * per-thread CPU clock account for all of the flow's work. */
#ifndef RT_VISION_FLOW_H
#define RT_VISION_FLOW_H

#include <stddef.h>
#include <stdint.h>

#include "vision/image.h"

#define RT_FLOW_MAX_ROIS 8

enum rt_flow_preset {
	RT_FLOW_DIS_ULTRAFAST = 0,	/* flow at 1/4 of the image: the
					 * low-cost setting at 320 wide */
	RT_FLOW_DIS_FAST,		/* 1/4, with variational refinement */
	RT_FLOW_DIS_MEDIUM,		/* 1/2, refined: high fidelity */
	RT_FLOW_FARNEBACK,		/* the authors' (0.5, 3, 15, 3, 5, 1.3) */
	RT_FLOW_DIS_FINE,		/* ULTRAFAST's search carried down to
					 * the full image (flow at 1/1): the
					 * default at 256 wide
					 * (docs/accuracy-signal.md) */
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

/* OpenCV worker threads for everything in this process (n >= 1; 1 = run
 * in the calling thread). 0 or -EINVAL. */
int rt_flow_set_threads(int n);

/* OpenCV's version string ("4.6.0"), for reports. */
const char *rt_flow_opencv_version(void);

/* "ultrafast", "fast", "medium", "farneback", "fine"; NULL for others. */
const char *rt_flow_preset_name(enum rt_flow_preset p);
/* The preset called name (as above). 0 or -EINVAL. */
int rt_flow_preset_parse(const char *name, enum rt_flow_preset *ret);

/* Checks one ROI: finite, inside [0, 1], w and h > 0, a name of 1-15
 * characters from [A-Za-z0-9_-]. 0 or -EINVAL. */
int rt_roi_check(const struct rt_roi *roi);

/* width x height images (each side >= 16); 1..RT_FLOW_MAX_ROIS ROIs, each
 * covering at least one pixel (rounded to whole pixels). 0, -EINVAL,
 * -ENOMEM, RT_EFLOW. */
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

/* Thread CPU time of the last rt_flow_push, when profiling is on (off by
 * default: two clock reads per push). For benchmarks and health stats. */
struct rt_flow_costs {
	int64_t	flow_ns;	/* the dense flow */
	int64_t	reduce_ns;	/* the per-ROI means */
};

void rt_flow_set_profiling(rt_flow *f, int on);
void rt_flow_last_costs(const rt_flow *f, struct rt_flow_costs *ret);

#endif
