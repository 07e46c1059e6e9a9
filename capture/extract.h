/* extract.h: the impulse signals of a take, from frames to a table
 * (method.md §1): frames -> decode to the analysis size -> optical flow ->
 * per-ROI means (analysis/analyser.h, the live pipeline's own analyser) ->
 * time derivatives (analysis/deriv.h). Used offline by `retimectl signal`, by
 * tests and the accuracy report, and incrementally by the daemon.
 *
 * Samples: sample k comes from the frame pair (k, k+1) and is dated at the
 * pair's midpoint, (t_k + t_k+1) / 2, in seconds from the first frame: the
 * mean velocity over an interval estimates the velocity at its middle, so
 * derivatives taken on these times stay centred even where an interval is
 * longer (a dropped frame). A take of N frames gives N - 1 samples.
 *
 * Columns, per ROI (the whole frame first, then each other ROI):
 *   s_mag<sfx> = d m / dt, s_vy<sfx> = d vy / dt, s_vx<sfx> = d vx / dt
 * in ROI widths per second squared; <sfx> is "" for the whole frame and
 * "_<name>" for the others ("_left", "_right" by default). Column 0, `s`,
 * is the default signal: s_mag of the whole frame, the paper's signal
 * (s_vy would suit vertical bounces, but it cancels on symmetric gestures
 * such as open/close, and magnitude needs no knowledge of the gesture). */
#ifndef RT_CAPTURE_EXTRACT_H
#define RT_CAPTURE_EXTRACT_H

#include <stddef.h>
#include <stdint.h>

#include "analysis/analyser.h"
#include "analysis/deriv.h"
#include "capture/frame.h"
#include "vision/flow.h"

/* The default setting, live and offline (analysis/analyser.h). */
#define RT_EXTRACT_DEFAULT_WIDTH	RT_ANALYSIS_DEFAULT_WIDTH
#define RT_EXTRACT_DEFAULT_PRESET	RT_ANALYSIS_DEFAULT_PRESET

#define RT_EXTRACT_MAX_COLS	RT_DERIV_MAX_COLS
#define RT_EXTRACT_NAME_MAX	32	/* column name, with its NUL */
#define RT_EXTRACT_ALL_FRAMES	UINT64_MAX

struct rt_extract_opts {
	/* Analysis size: 0 x 0 = RT_EXTRACT_DEFAULT_WIDTH wide (or the input
	 * width if smaller), height by the input's aspect ratio; width only
	 * (height 0) = that width, height by aspect. Never above the input. */
	uint32_t	width;
	uint32_t	height;
	enum rt_flow_preset preset;
	/* ROIs besides the whole frame (which is always the first);
	 * n_rois == 0 = the left and right halves. */
	struct rt_roi	rois[RT_FLOW_MAX_ROIS - 1];
	size_t		n_rois;
	/* Frames [first_frame, last_frame] of the source, counted from 0;
	 * last_frame RT_EXTRACT_ALL_FRAMES = to the end. */
	uint64_t	first_frame;
	uint64_t	last_frame;
	/* Called after each frame read (done frames of total, 0 = unknown),
	 * on the extracting thread; a negative return stops the extraction
	 * with that code (a cancelled import: -ECANCELED). NULL = none. */
	int		(*progress)(void *ctx, uint64_t done, uint64_t total);
	void		*progress_ctx;
};

/* What the frames are. */
struct rt_extract_source {
	enum rt_pixfmt	fmt;
	uint32_t	width;
	uint32_t	height;
	double		fps;		/* nominal, for gap flags; 0 = unknown */
	uint64_t	n_frames;	/* frames it holds, for progress; 0 =
					 * unknown */
};

/* What an extraction did, for provenance and health. */
struct rt_extract_info {
	struct rt_extract_source src;
	uint32_t	width;		/* analysis size used */
	uint32_t	height;
	enum rt_flow_preset preset;
	uint64_t	frames;		/* frames used */
	uint64_t	skipped;	/* undecodable frames skipped */
	uint64_t	damaged;	/* decodable, but wrong on their own
					 * (vision/glitch.h): skipped */
	uint64_t	gaps;		/* samples flagged as gaps */
};

struct rt_extract_sample {
	double		t_s;		/* seconds from the first frame */
	uint64_t	frame;		/* k: the pair's first frame, counted
					 * from the first frame used (by the
					 * source's sequence numbers) */
	int		gap;		/* 1: its pair or a neighbour's is a
					 * gap (analysis/analyser.h: frames
					 * missing, a glitch dropped, an
					 * interval over 1.5 nominal periods,
					 * a restart of the flow) */
	double		v[RT_EXTRACT_MAX_COLS];
};

struct rt_extract_table {
	size_t		n;		/* samples */
	size_t		n_cols;		/* value columns, `s` first */
	char		names[RT_EXTRACT_MAX_COLS][RT_EXTRACT_NAME_MAX];
	double		*t_s;		/* n */
	uint64_t	*frame;		/* n */
	uint8_t		*gap;		/* n */
	double		*v;		/* n * n_cols, row-major */
	struct rt_extract_info info;
};

void rt_extract_opts_default(struct rt_extract_opts *o);

/* Parses "NAME=X,Y,W,H" (normalized coordinates) into *ret. 0 or -EINVAL
 * (bad syntax, an invalid name or rectangle, or a reserved name: "full",
 * the whole frame, and "s"). */
int rt_extract_parse_roi(const char *text, struct rt_roi *ret);

/* ---- incremental: frames in, samples out ---- */

typedef struct rt_extractor rt_extractor;

/* 0, -EINVAL (bad options or sizes), -ENOMEM, RT_EFLOW. */
int rt_extractor_new(const struct rt_extract_opts *o,
		     const struct rt_extract_source *src, rt_extractor **ret);
void rt_extractor_free(rt_extractor *x);

/* Column names (n_cols of them, `s` first), valid while x lives. */
size_t rt_extractor_columns(const rt_extractor *x,
			    const char (**ret_names)[RT_EXTRACT_NAME_MAX]);
void rt_extractor_get_info(const rt_extractor *x, struct rt_extract_info *ret);

/* Feeds the next frame; it is not kept (copy nothing, release it after).
 * Returns 1 and fills *ret when a sample is complete (samples lag frames
 * by three: extract.c), 0 when not yet, RT_EINPUT when the frame cannot be decoded or
 * has the wrong size or an error flag (counted and skipped: feed the next
 * one), -EINVAL for a timestamp not after the previous frame's. */
int rt_extractor_push(rt_extractor *x, const struct rt_frame *f,
		      struct rt_extract_sample *ret);
/* The last samples, once the frames are over: call until it returns 0
 * (1: one was written). */
int rt_extractor_flush(rt_extractor *x, struct rt_extract_sample *ret);

/* ---- whole takes ---- */

/* The next frame of a source: 0, -EPIPE at the end, RT_EINPUT for a
 * frame it skipped (counted in info.skipped), other negative codes to
 * stop. Each call must move the source on (capture/rtv.h's reader does):
 * RT_EXTRACT_MAX_BAD RT_EINPUT in a row without a frame end the take
 * with RT_EINPUT, so a source stuck on one bad record cannot spin the
 * caller forever. *ret is borrowed until the next call. */
#define RT_EXTRACT_MAX_BAD	10000
typedef int (*rt_extract_next_fn)(void *ctx, struct rt_frame *ret);

/* Runs every frame of a source through an extractor into *ret (fresh
 * arrays, freed with rt_extract_table_clear). 0, RT_ESHORT (fewer than 2
 * samples), -ENOMEM, or the source's or extractor's error. */
int rt_extract_frames(rt_extract_next_fn next, void *ctx,
		      const struct rt_extract_source *src,
		      const struct rt_extract_opts *o,
		      struct rt_extract_table *ret);

/* A file through the capture file backend (capture.h, kind FILE): a
 * recorded take (.rtv, by its magic) or any video OpenCV's FFmpeg backend
 * reads, as fast as it decodes. Frames the backend skips (flagged,
 * truncated) are counted in info.skipped. Also -ENOENT (-errno), RT_EINPUT
 * (neither), reported by code only. */
int rt_extract_file(const char *path, const struct rt_extract_opts *o,
		    struct rt_extract_table *ret);

/* Index of the column called name, or -ENOENT. */
int rt_extract_table_column(const struct rt_extract_table *t,
			    const char *name);
void rt_extract_table_clear(struct rt_extract_table *t);

#endif
