/* take.h: a take as the daemon holds it: its metadata (TakeMeta of
 * docs/protocol.md) and its signals, a table of derivative columns on the
 * take's own time base (t = 0 at the client's playback start).
 *
 * Ownership: the take list and every rtd_take belong to the main loop.
 * Signals are immutable once built and reference-counted (atomic), so the
 * worker thread can correspond or save them while the main loop goes on;
 * whoever holds a reference calls rtd_signals_unref once.
 * Memory: n * (n_cols + 1) doubles + n bytes per take (a 1-minute take at
 * 60 Hz with 3 ROIs: 3600 x 11 doubles, about 320 KB). */
#ifndef RT_DAEMON_TAKE_H
#define RT_DAEMON_TAKE_H

#include <jansson.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "capture/extract.h"

#define RTD_ID_MAX	64	/* "20261213-163757-3f2a" + NUL, with room */
#define RTD_NAME_MAX	256	/* bytes of UTF-8, with the NUL */
#define RTD_MAX_COLS	RT_EXTRACT_MAX_COLS

enum rtd_role { RTD_ROLE_REFERENCE = 0, RTD_ROLE_NEW };

struct rtd_signals {
	atomic_int	refs;
	size_t		n;		/* samples */
	size_t		n_cols;		/* value columns, `s` first */
	char		names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	double		*t;		/* n, seconds, strictly increasing */
	double		*v;		/* n * n_cols, row-major */
	uint8_t		*gap;		/* n */
	size_t		cap;		/* rows allocated (while building) */
};

struct rtd_cam_meta {
	char		device[256];
	uint32_t	width;
	uint32_t	height;
	char		format[8];		/* "MJPG", "YUYV", "GREY" */
	double		fps;
};

enum rtd_take_state {
	RTD_TAKE_SAVED = 0,
	RTD_TAKE_RECORDING,
	RTD_TAKE_STOPPED,			/* recording ended, being saved */
	RTD_TAKE_UNSAVED,			/* its save failed: in memory only,
						 * retried (takes.c) */
};

struct rtd_take_meta {
	char		id[RTD_ID_MAX];
	char		name[RTD_NAME_MAX];
	enum rtd_role	role;
	char		created_utc[64];	/* "2026-12-13T16:37:57.250Z" */
	double		duration_s;
	size_t		n_samples;
	double		rate_hz;		/* median sample rate */
	double		frame_at_t0;		/* animation frame at t = 0; NAN = not given */
	double		scene_fps;		/* NAN = not given */
	int64_t		playback_start_us;	/* client CLOCK_MONOTONIC; INT64_MIN = none */
	size_t		n_rois;			/* besides the whole frame */
	struct rt_roi	rois[RT_FLOW_MAX_ROIS - 1];
	uint8_t		roi_named[RT_FLOW_MAX_ROIS - 1];	/* given by name */
	size_t		n_cols;
	char		columns[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	int		has_camera;
	struct rtd_cam_meta camera;
	uint64_t	ring_drops;
	uint64_t	capture_drops;
	uint64_t	frame_drops;		/* frames not kept: queue full */
	uint64_t	loop_drops;		/* samples the main loop missed */
	int		interrupted;		/* ended before take.stop: camera
						 * lost, or its frames failed */
	int		has_frames;		/* frames.rtv kept */
	uint64_t	n_frames;		/* in frames.rtv */
	int		frames_errno;		/* why frames were not kept (run
						 * time only; 0 = none) */
	char		frames_error[96];	/* the same as text, stored; "" none */
	char		source[16];		/* "live", "import" */
	int64_t		owner_uid;		/* the client's uid that made it;
						 * -1: made before takes had
						 * owners (admins only change it) */
	enum rtd_take_state state;		/* not stored: the daemon's view */
};

struct rtd_take {
	struct rtd_take_meta meta;
	struct rtd_signals *sig;	/* one reference */
	int		busy;		/* a storage job on it is queued */
	int64_t		retry_us;	/* unsaved: next automatic save */
	int		save_err;	/* unsaved: why the last save failed */
	struct rtd_take	*next;
};

/* An empty table with these columns, one reference. NULL on ENOMEM. */
struct rtd_signals *rtd_signals_new(size_t n_cols,
				    const char (*names)[RT_EXTRACT_NAME_MAX]);
/* Appends a row (v: n_cols values). 0 or -ENOMEM. */
int rtd_signals_append(struct rtd_signals *s, double t, const double *v,
		       int gap);
struct rtd_signals *rtd_signals_ref(struct rtd_signals *s);
void rtd_signals_unref(struct rtd_signals *s);	/* NULL does nothing */
/* Index of the column, or -ENOENT. */
int rtd_signals_column(const struct rtd_signals *s, const char *name);

const char *rtd_role_name(enum rtd_role r);	/* "reference", "new" */
int rtd_role_parse(const char *s, enum rtd_role *ret);	/* 0 or -EINVAL */

/* A fresh take id from the wall clock and 16 random bits: [0-9a-f-]
 * only, never a path component from a name. */
void rtd_take_make_id(char id[RTD_ID_MAX]);
/* 1 when s looks like one of our ids (safe to use as a file name). */
int rtd_take_id_valid(const char *s);

/* Fills duration, n_samples, rate and columns from the signals. */
void rtd_take_meta_from_signals(struct rtd_take_meta *m,
				const struct rtd_signals *s);
/* An empty meta: NAN/INT64_MIN for what is not given, created now. */
void rtd_take_meta_init(struct rtd_take_meta *m);

/* The frames could not be kept (err < 0): no frames, and why. */
void rtd_take_meta_frames_failed(struct rtd_take_meta *m, int err);

/* TakeMeta as the protocol sends it (also meta.json, plus "format").
 * New reference or NULL on ENOMEM. */
json_t *rtd_take_meta_json(const struct rtd_take_meta *m);
/* The reverse, for meta.json. 0 or -EINVAL with err naming the field. */
int rtd_take_meta_parse(const json_t *j, struct rtd_take_meta *ret,
			char *err, size_t err_size);

#endif
