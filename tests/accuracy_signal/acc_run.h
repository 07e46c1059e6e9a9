/* acc_run.h: what the signal accuracy measurement (accuracy_signal.c)
 * hands to its report writer (acc_report.c): the settings tried, and per
 * clip and setting the figures of acc_metrics.h. Plain data. */
#ifndef RT_TESTS_ACC_RUN_H
#define RT_TESTS_ACC_RUN_H

#include <stddef.h>
#include <stdint.h>

#include "vision/flow.h"

#define ACC_MAX_SETTINGS	20
#define ACC_N_CLIPS		5
#define ACC_N_ROI		3	/* full, left, right: the acceptance ROIs */
#define ACC_MAX_IMPULSES	3	/* "the largest impulses": per clip and ROI */
#define ACC_IMPULSE_REL		0.5	/* of the largest |s| */
#define ACC_IMPULSE_SEP		3	/* samples between impulses */
#define ACC_IMPULSE_SHARE	0.5	/* a found impulse: at least half as
					 * prominent as the reference's */
#define ACC_TOL_FRAMES		1

/* Targets of issue 6. */
#define ACC_TARGET_MEAN_R	0.95
#define ACC_TARGET_MIN_R	0.9

extern const char *const acc_clip_names[ACC_N_CLIPS];
extern const char *const acc_roi_label[ACC_N_ROI];

struct acc_setting {
	enum rt_flow_preset preset;
	uint32_t	w;
	uint32_t	h;
	int		smooth;		/* 1: [1 2 1] / 4 on the signal */
};

/* What one setting gave on one clip. */
struct acc_result {
	double	r[ACC_N_ROI];
	size_t	n_imp[ACC_N_ROI];	/* reference impulses */
	size_t	hits[ACC_N_ROI];	/* ... found ±1 */
	int	missed[ACC_N_ROI][ACC_MAX_IMPULSES];	/* their frames */
	int	top_ref[ACC_N_ROI];	/* frame of the largest impulse */
	int	top_cand[ACC_N_ROI];
	double	ms_per_frame;		/* thread CPU, whole extraction */
	double	r_authors;		/* crop s_mag vs the authors' */
	double	rms_ratio;		/* ours / theirs, px/frame/s */
};

/* The authors' crop and frames of each clip, for the report. */
struct acc_clip_info {
	int	x1, x2, y1, y2;
	int	start, stop;
	size_t	n_frames;
	size_t	n_samples;
	size_t	gaps;
	double	fps;
	double	ref_ms;			/* reference ms/frame */
};

struct acc_run {
	const char	*dir;
	const char	*report;	/* NULL = standard output */
	size_t		step;		/* frames: every step-th */
	char		cmd[512];
	struct acc_setting set[ACC_MAX_SETTINGS];
	size_t		n_set;
	size_t		def;		/* index of the default setting */
	struct acc_result res[ACC_N_CLIPS][ACC_MAX_SETTINGS];
	struct acc_clip_info clip[ACC_N_CLIPS];
};

/* Writes the report; 1 when the default setting meets the targets, 0 when
 * not, -1 when the file cannot be written (message on stderr). */
int acc_report_write(const struct acc_run *R);

#endif
