/* daemon.h: retimed's state and the functions its files share.
 *
 * Threads and who owns what:
 *   main ("retimed")  the epoll loop (loop.c): the listening socket, every
 *                     client connection and its queues (client.c), the take
 *                     list (takes.c) and the recording (record.c),
 *                     subscriptions and events (events.c), signals
 *                     (signalfd), the watchdog timer (timerfd) and sd_notify
 *                     (notify.c). Only this thread touches struct rtd.
 *   rt-capture, rt-analysis   the live pipeline (capture/live.h); they hand
 *                     samples to the loop through camera.c's queue.
 *   rt-compute        correspond, retime, import (worker.c), on data the
 *                     loop resolved beforehand (immutable signals, copied
 *                     params); results come back through an eventfd.
 *   rt-store          storage writes (save, rename, delete), in order, so
 *                     the loop never waits on fsync.
 *   rt-parse          the JSON parse (and the final free) of request lines
 *                     over RTD_PARSE_OFF_LOOP bytes: a 60 MB line takes
 *                     seconds to parse and must not hold the watchdog.
 * The result cache (cache.c) is the one structure the compute thread and
 * the loop share; it has its own mutex. */
#ifndef RT_DAEMON_DAEMON_H
#define RT_DAEMON_DAEMON_H

#include <jansson.h>
#include <stdint.h>
#include <sys/types.h>

#include "core/stream.h"
#include "daemon/cache.h"
#include "daemon/camera.h"
#include "daemon/config.h"
#include "daemon/take.h"
#include "daemon/worker.h"
#include "protocol/framing.h"
#include "protocol/rpc.h"

#ifndef RT_VERSION
#define RT_VERSION "0.1.0"
#endif
#define RTD_SERVER_NAME		"retimed " RT_VERSION

#define RTD_JOBS_MAX		256	/* queued jobs per worker */
#define RTD_FUTURE_MAX_US	(10 * 1000000LL)	/* t = 0 at most this ahead */
/* Lines longer than this are parsed on rt-parse (~4 ms of jansson). */
#define RTD_PARSE_OFF_LOOP	((size_t)256 << 10)

/* What an epoll event points at. */
enum rtd_src_kind {
	RTD_SRC_LISTEN,
	RTD_SRC_SIGNAL,
	RTD_SRC_TIMER,
	RTD_SRC_CAMERA,
	RTD_SRC_COMPUTE,
	RTD_SRC_STORE,
	RTD_SRC_PARSE,
	RTD_SRC_CLIENT,
};

struct rtd_src {
	enum rtd_src_kind kind;
};

enum {
	RTD_SUB_TAKE = 1u << 0,
	RTD_SUB_HEALTH = 1u << 1,
	RTD_SUB_SIGNAL = 1u << 2,
	RTD_SUB_MATCH = 1u << 3,	/* the live match preview (preview.h) */
};

struct rtd_client {
	struct rtd_src	src;		/* first: epoll's data.ptr */
	struct rtd *d;
	uint64_t	id;		/* never reused: jobs find their client */
	int		fd;
	struct rt_framer in;
	char		*out;		/* queued bytes [out_off, out_len) */
	size_t		out_off;
	size_t		out_len;
	size_t		out_cap;
	uint32_t	events;		/* epoll interest now */
	int		paused;		/* a storage call or a parse pending:
					 * lines wait */
	int		requested;	/* a complete line arrived */
	int64_t		connected_us;
	int64_t		line_begun_us;	/* the partial line's first byte, 0 */
	unsigned	inflight;	/* long calls running */
	int		closing;	/* flush what is queued, then close */
	int		dead;		/* closed; freed by rtd_client_reap */
	int		eof;		/* the client shut its side: close once
					 * its pending replies are written */
	int64_t		closing_since_us;
	int64_t		out_moved_us;	/* output last taken (or queued
					 * into an empty queue) */
	unsigned	subs;		/* RTD_SUB_* */
	double		signal_rate_hz;
	char		signal_roi[16];	/* "" = every column */
	int64_t		last_signal_us;
	pid_t		pid;
	uid_t		uid;
	gid_t		gid;
	struct rtd_client *prev;
	struct rtd_client *next;
};

struct rtd_rec;
struct rtd_recorder;

struct rtd_call;

struct rtd {
	struct rtd_config cfg;
	const char	*config_path;
	int		epfd;
	struct rtd_src	src_listen;
	struct rtd_src	src_signal;
	struct rtd_src	src_timer;
	struct rtd_src	src_camera;
	struct rtd_src	src_compute;
	struct rtd_src	src_store;
	struct rtd_src	src_parse;
	int		listen_fd;
	int		listen_activated;	/* from systemd: not ours to unlink */
	int		sig_fd;
	int		timer_fd;
	int64_t		tick_us;
	int64_t		start_us;
	int		stopping;
	int		reloading;		/* SIGHUP seen: rtd_loop_run returns */
	int		exit_code;

	struct rtd_camera cam;
	int64_t		cam_retry_us;		/* next open attempt */
	rtd_worker	*compute;
	rtd_worker	*store;
	rtd_worker	*parse;
	struct rtd_cache *cache;
	struct rt_rpc_table table;
	struct rt_rpc_limits limits;

	/* Takes (oldest first) and the recording. */
	struct rtd_take	*takes;
	size_t		n_takes;
	struct rtd_rec	*rec;
	int		have_interrupted;	/* for take.stop's -32009 */
	struct rtd_take_meta interrupted;

	/* The live signal and recent raw samples: record.c's alone. */
	struct rtd_recorder *recorder;

	struct rtd_client *clients;
	struct rtd_call	*running;		/* long calls (progress.c) */
	size_t		n_clients;		/* live ones */
	size_t		n_dead;			/* closed, not yet freed */
	uint64_t	next_client_id;
	size_t		parse_bytes;		/* line copies queued on rt-parse */

	/* Watchdog and status. */
	uint64_t	watchdog_usec;		/* 0 = not asked for */
	char		status[256];		/* last STATUS= sent */
};

/* ---- loop.c ---- */
/* Blocks SIGTERM/SIGINT/SIGHUP and makes the signalfd: before any thread
 * starts. 0 or -errno. */
int rtd_loop_signals(struct rtd *d);
int rtd_loop_init(struct rtd *d);
/* Serves events until SIGTERM/SIGINT (0) or SIGHUP (RTD_LOOP_RELOAD: the
 * caller reloads the config and runs the loop again), or -errno. */
#define RTD_LOOP_RELOAD	1
int rtd_loop_run(struct rtd *d);
void rtd_loop_fini(struct rtd *d);

/* ---- watch.c ---- */
/* (Re)registers fd for events, data.ptr = src. 0 or -errno. */
int rtd_watch(struct rtd *d, int fd, struct rtd_src *src, uint32_t events,
	      int modify);

/* ---- listen.c ---- */
/* The listening socket: from systemd (LISTEN_FDS) or made here at
 * cfg.socket_path with its mode and group. 0 or -errno (logged). */
int rtd_listen_open(struct rtd *d);
void rtd_listen_close(struct rtd *d);

/* ---- client.c ---- */
void rtd_client_accept(struct rtd *d);
void rtd_client_io(struct rtd_client *c, uint32_t events);
/* Queues a line (copied); over the cap the client is closed. 0 or
 * -ECONNRESET (closed: do not use c afterwards unless it is found again
 * by id). */
int rtd_client_send(struct rtd_client *c, const char *line, size_t len);
/* Takes ownership of line (malloc'd). */
int rtd_client_send_owned(struct rtd_client *c, char *line, size_t len);
void rtd_client_close(struct rtd_client *c, const char *why);
/* Frees closed clients: the loop calls it after each batch of events. */
void rtd_client_reap(struct rtd *d);
struct rtd_client *rtd_client_find(struct rtd *d, uint64_t id);
/* A paused client's queued lines are run now (after its storage call). */
void rtd_client_resume(struct rtd_client *c);
/* After a deferred reply: closes a client at EOF with nothing pending.
 * 0 or -ECONNRESET. */
int rtd_client_settle(struct rtd_client *c);
void rtd_client_tick(struct rtd *d, int64_t now_us);

/* ---- dispatch.c ---- */
/* One complete line from c. 0, or -ECONNRESET when c was closed. A line
 * over RTD_PARSE_OFF_LOOP is copied to rt-parse and c paused until it is
 * parsed and dispatched. */
int rtd_dispatch_line(struct rtd_client *c, const char *line, size_t len);
/* A client that left: its queued long calls and parses are dropped. */
void rtd_dispatch_cancel(struct rtd *d, uint64_t client_id);
/* Sends a reply line to the client with that id, if still there. */
void rtd_reply(struct rtd *d, uint64_t client_id, char *line, size_t len);
/* The method table, for protocol/'s lookups. */
void rtd_dispatch_table(struct rt_rpc_table *ret);

/* ---- events.c ---- */
void rtd_event_take(struct rtd *d, const char *state,
		    const struct rtd_take_meta *m);
void rtd_event_health(struct rtd *d, const char *reason);
/* The live signal: one derivative sample of every live column. */
void rtd_event_signal(struct rtd *d, const struct rt_stream_sample *s);
/* event.match, event.match_unmatched, event.match_stopped to the `match`
 * subscribers; takes params' reference (NULL: nothing sent). */
void rtd_event_match(struct rtd *d, const char *method, json_t *params);

/* ---- record.c ---- */
/* The recorder's state (history, live signal): 0 or -ENOMEM. */
int rtd_record_init(struct rtd *d);
void rtd_record_fini(struct rtd *d);
/* Opens the configured camera with the default ROI set, the recorder's
 * state started afresh. 0 or its code. */
int rtd_record_open_camera(struct rtd *d);
/* The timer: a camera that failed to open (not one the capture thread
 * waits for after an unplug) is tried again every few seconds. */
void rtd_record_camera_tick(struct rtd *d, int64_t now_us);
/* Camera items: samples to history, the live signal and the recording;
 * health events to the camera state, subscribers and the recording. */
void rtd_record_items(struct rtd *d);
/* Starts a take (params already checked); keep_frames: its raw frames
 * stream to STATE/tmp/<id>/frames.rtv while it records; preview (may be
 * NULL, owned from here on in every case): the live match preview the
 * take feeds (preview.h). 0, -EBUSY, -ENODEV, -ENOMEM, -EINVAL (the
 * preview's column is not one of the take's), a storage error (the
 * frames file). */
struct rtd_preview;
int rtd_record_start(struct rtd *d, const struct rtd_take_meta *m,
		     const struct rt_roi *rois, size_t n_rois, int64_t t0_us,
		     int keep_frames, struct rtd_preview *preview,
		     struct rtd_take_meta *ret, struct rt_rpc_err *err);
/* Ends the take: *ret_meta and *ret_sig (one reference) to save, and
 * *ret_keep, the frame keeper (NULL when frames are not kept), which the
 * caller owns in every case, RT_ESHORT included. 0 or -ESRCH (none),
 * RT_ESHORT (fewer than 2 samples: dropped). */
int rtd_record_stop(struct rtd *d, struct rtd_take_meta *ret_meta,
		    struct rtd_signals **ret_sig, rt_keep **ret_keep);
/* The recording's meta so far, or NULL. */
const struct rtd_take_meta *rtd_record_meta(struct rtd *d);
/* The recording's t = 0 (CLOCK_MONOTONIC, us); only while d->rec. */
int64_t rtd_record_t0_us(const struct rtd *d);
/* Before take.stop: the samples of frames captured before stop_us, as
 * they arrive (up to 50 ms). */
void rtd_record_catch_up(struct rtd *d, int64_t stop_us);
/* Stops and saves a recording at exit or when the camera went away. */
void rtd_record_end(struct rtd *d, int interrupted);
void rtd_record_tick(struct rtd *d, int64_t now_us);

/* ---- notify.c ---- */
void rtd_notify_ready(struct rtd *d);
void rtd_notify_status(struct rtd *d);
void rtd_notify_watchdog(struct rtd *d, int64_t now_us);
void rtd_notify_stopping(void);
void rtd_notify_reloading(void);
/* The watchdog's period from the environment (0 = off). */
uint64_t rtd_notify_watchdog_usec(void);

#endif
