/* live.h: the live pipeline from an opened capture to flow samples:
 *
 *   capture thread ("rt-capture"): grabs every frame, copies it into a
 *     free slot of a bounded ring (all slots allocated at rt_live_new),
 *     releases the frame at once and never waits for the analysis; when
 *     the ring is full the oldest frame not yet analysed is dropped and
 *     counted (a reported drop: the samples keep their own timestamps);
 *     on unplug it reports, then calls rt_capture_reopen periodically.
 *     (A file replayed without pacing waits instead: nothing is live, so
 *     nothing needs dropping; see ring_policy.)
 *   analysis thread ("rt-analysis"): drives the analyser
 *     (analysis/analyser.h, the same code as offline extraction: decode to
 *     the analysis size, the glitch hold, the flow, per-ROI means, the
 *     pair's date and gap) and hands out one sample per frame pair, in
 *     order, through on_sample; health events go through
 *     on_event, ordered with the samples (an UNPLUG comes after the
 *     samples of the frames captured before it). With on_frame set, each
 *     frame it takes from the ring is first handed out raw (bytes, format,
 *     timestamp, sequence), so a caller can keep the frames a take's
 *     samples came from (capture/keep.h).
 *
 * Every callback runs on the analysis thread only, never on the capture
 * thread (which must never wait); they may be slow (that shows up as ring
 * drops, counted), but must not call rt_live_stop.
 * Threads stop on an atomic flag and block every signal. */
#ifndef RT_CAPTURE_LIVE_H
#define RT_CAPTURE_LIVE_H

#include <stddef.h>
#include <stdint.h>

#include "capture/capture.h"
#include "vision/flow.h"

typedef struct rt_live rt_live;

struct rt_live_sample {
	int64_t		ts_us;		/* the later frame of the pair */
	uint32_t	sequence;	/* its sequence number */
	int64_t		first_ts_us;	/* the earlier frame of the pair */
	int64_t		mid_us;		/* the sample's date: the pair's
					 * midpoint (analysis/analyser.h) */
	size_t		n_rois;
	struct rt_flow_means means[RT_FLOW_MAX_ROIS];	/* config order */
	int		gap;		/* analysis/analyser.h's: frames
					 * missing between the pair (dropped,
					 * skipped, a glitch, an interval over
					 * 1.5 periods), or the first pair
					 * after the flow restarted (unplug,
					 * a pause over max_gap_s) */
	int64_t		latency_us;	/* emission time minus ts_us (camera)
					 * or minus the grab time (file) */
};

enum rt_live_event_kind {
	RT_LIVE_UNPLUG = 1,	/* camera gone: the take is interrupted */
	RT_LIVE_REPLUG,		/* found again and streaming */
	RT_LIVE_FPS_LOW,	/* achieved rate < fps_low_ratio x negotiated */
	RT_LIVE_FPS_OK,		/* back to at least halfway above the ratio */
	RT_LIVE_END,		/* a file source ended: no more samples */
	RT_LIVE_ERROR,		/* capture failed for good (error) */
};

struct rt_live_event {
	enum rt_live_event_kind kind;
	int64_t		ts_us;		/* CLOCK_MONOTONIC when it happened */
	double		fps;		/* FPS_*: the rate over the window */
	int		error;		/* ERROR: the code */
};

enum rt_live_ring_policy {
	RT_LIVE_RING_AUTO = 0,	/* WAIT for a file replayed without pacing,
				 * DROP for everything live */
	RT_LIVE_RING_DROP,	/* full ring: the oldest waiting frame goes */
	RT_LIVE_RING_WAIT,	/* full ring: the capture thread waits (an
				 * offline replay loses nothing) */
};

struct rt_live_config {
	uint32_t	analysis_width;	/* 0: RT_ANALYSIS_DEFAULT_WIDTH, 256
					 * (or the frame's, if smaller) */
	uint32_t	analysis_height;	/* 0: from the aspect ratio (144 for 16:9) */
	enum rt_flow_preset preset;	/* RT_ANALYSIS_DEFAULT_PRESET, fine */
	size_t		n_rois;		/* 0: full, left, right */
	struct rt_roi	rois[RT_FLOW_MAX_ROIS];
	unsigned	ring_slots;	/* frames waiting for analysis, 0 = 16 */
	enum rt_live_ring_policy ring_policy;
	double		fps_window_s;	/* health window, 0 = 2 s */
	double		fps_low_ratio;	/* 0 = 0.9 */
	int		reopen_interval_ms;	/* 0 = 200 */
	double		max_gap_s;	/* a longer pause restarts the flow,
					 * 0 = RT_ANALYSIS_MAX_GAP_S, 0.25 s */
	int		rt_priority;	/* SCHED_FIFO priority (1-99) for both
					 * threads, so a loaded machine does not
					 * starve them; 0 = normal scheduling.
					 * Needs CAP_SYS_NICE or RLIMIT_RTPRIO;
					 * without, a warning and normal
					 * scheduling */
	void		(*on_sample)(void *user, const struct rt_live_sample *s);
	void		(*on_event)(void *user, const struct rt_live_event *e);
	/* Optional: every frame the analysis takes from the ring, before it
	 * is decoded, in order (frames the ring dropped never come here;
	 * frames that then fail to decode do). f->data is valid during the
	 * call only. Called before the on_sample of the pair it ends. */
	void		(*on_frame)(void *user, const struct rt_frame *f);
	void		*user;
};

struct rt_live_stats {
	uint64_t	frames;		/* captured into the ring */
	uint64_t	analysed;	/* decoded and pushed to the flow */
	uint64_t	samples;	/* handed to on_sample */
	uint64_t	ring_drops;	/* dropped because the ring was full */
	uint64_t	capture_drops;	/* sequence gaps from the backend */
	uint64_t	errors;		/* skipped by the backend + failed here */
	uint64_t	decode_errors;	/* of which: failed to decode or flow,
					 * or glitches dropped */
	uint64_t	oversized;	/* of which: larger than a ring slot */
	uint64_t	bad_timestamps;
	uint64_t	unplugs;
	uint64_t	reopens;
	double		fps;		/* achieved over the last window */
	double		fps_negotiated;
	int64_t		latency_p50_us;	/* frame-to-sample, 20 µs resolution */
	int64_t		latency_p99_us;
	int64_t		latency_max_us;
	int64_t		cpu_capture_ns;	/* thread CPU time of each thread */
	int64_t		cpu_analysis_ns;
};

void rt_live_config_default(struct rt_live_config *c);

/* Preallocates everything for cap's negotiated format (ring slots, the
 * decoder, the flow). cap is borrowed: it must stay open until
 * rt_live_free and must not be used elsewhere while the threads run.
 * 0, -EINVAL, -ENOMEM, RT_EFLOW. */
int rt_live_new(rt_capture *cap, const struct rt_live_config *cfg,
		rt_live **ret);

/* Starts streaming and both threads. 0 or the capture's error. */
int rt_live_start(rt_live *l);

/* Stops both threads (the capture thread within the capture's grab
 * timeout; frames already in the ring are still analysed) and stops
 * streaming. Safe to call twice. */
void rt_live_stop(rt_live *l);

/* Waits until the source has ended (END or ERROR emitted and every frame
 * before it analysed). 0, or -ETIMEDOUT. timeout_ms < 0 waits forever. */
int rt_live_wait(rt_live *l, int timeout_ms);

/* A consistent-enough snapshot, callable from any thread. */
void rt_live_get_stats(rt_live *l, struct rt_live_stats *ret);

/* Stops if needed and frees; the capture stays the caller's. */
void rt_live_free(rt_live *l);

#endif
