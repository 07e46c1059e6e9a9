/* plot.h: the pictures a user looks at first (cairo, PNG or SVG by the
 * output file's extension): both signals with matched impulses joined, the
 * cost map with the DTW path and the peaks, ΔE along the path, and the
 * curves before and after retiming. */
#ifndef RT_CLIENT_PLOT_H
#define RT_CLIENT_PLOT_H

#include "core/correspond.h"
#include "core/curves.h"
#include "core/retime.h"

struct rt_plot_input {
	const struct rt_corr	*corr;		/* required */
	const struct rt_curveset *before;	/* may be NULL: no curve panel */
	const struct rt_retime_out *after;	/* may be NULL */
	const char		*title;		/* may be NULL */
	double			ref_frame_at_t0; /* take time -> animation frame */
	double			new_frame_at_t0;
	double			delta_e_min;	/* ΔE threshold drawn in panel (c),
						 * std units; <= 0 or NaN: 2, the
						 * method's default */
};

/* Figure size: PNG pixels, SVG points. */
#define RT_PLOT_WIDTH	1600
#define RT_PLOT_HEIGHT	1200

/* Writes the figure to path (.png or .svg, case-insensitive). Frames are
 * frame_at_t0 + t_s * fps, fps from the curves (before, else after).
 * 0, -EINVAL (unknown extension, NULL path, in or corr), -EIO (cairo failed
 * to write; no partial file is left), -ENOMEM. Time and memory are
 * O(n_ref + n_new + n_path + keys + figure pixels): no N x M table. */
int rt_plot_write(const char *path, const struct rt_plot_input *in);

#endif
