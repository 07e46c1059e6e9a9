/* retime.h: libretime-client, the C client of the retimed daemon
 * (docs/protocol.md). Connects to the daemon's Unix socket, says hello,
 * makes synchronous calls with timeouts and receives events, either through
 * a callback run from rt_client_dispatch() or by polling rt_client_fd() and
 * popping them with rt_client_next_event().
 *
 * Conventions: functions return 0 or a negative errno; -EREMOTEIO means the
 * daemon answered with a JSON-RPC error, described in struct
 * rt_client_error (code, message, data); other failures are local
 * (-ETIMEDOUT, -ECONNRESET when the daemon closed, -EPROTO for a
 * malformed reply, -EMSGSIZE for a reply over max_line_bytes, -ENOMEM) and
 * also get a sentence in err->message.
 * err may be NULL everywhere. Outputs (ret_*) are untouched on failure;
 * json_t results are new references the caller releases with json_decref().
 * Optional arguments in the argument structs are pointers or NULL strings:
 * a zeroed struct means "all defaults" (the daemon's), so 0 never has to
 * mean "unset".
 *
 * Threads: an rt_client is used by one thread at a time; it never starts
 * threads, installs no signal handlers and never writes to stdout/stderr.
 * SIGPIPE is avoided with MSG_NOSIGNAL.
 * Costs: one request line and one reply line per call (O(their size));
 * events arriving during a call are queued (at most max_events, oldest
 * dropped and counted) and handed out afterwards, never from inside a call.
 * Link with pkg-config --libs libretime-client (it requires jansson). */
#ifndef RT_CLIENT_LIB_RETIME_H
#define RT_CLIENT_LIB_RETIME_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RT_CLIENT_API __attribute__((visibility("default")))

/* The protocol version this library speaks. */
#define RT_CLIENT_PROTOCOL	1

/* Defaults of struct rt_client_opts. */
#define RT_CLIENT_TIMEOUT_MS_DEFAULT	30000
#define RT_CLIENT_MAX_LINE_DEFAULT	((size_t)1 << 30)
#define RT_CLIENT_MAX_EVENTS_DEFAULT	4096

typedef struct rt_client rt_client;

struct rt_client_opts {
	const char	*socket_path;	/* NULL: rt_client_default_socket() */
	const char	*client_name;	/* hello's "client"; NULL: the library's */
	int		timeout_ms;	/* connect and each call; 0 = default,
					 * < 0 = wait forever */
	size_t		max_line_bytes;	/* reply lines; 0 = default (1 GiB) */
	size_t		max_events;	/* queued events; 0 = default */
};

struct rt_client_error {
	int	code;		/* the JSON-RPC code; 0 for a local failure */
	char	message[512];	/* one sentence, never empty after a failure */
	json_t	*data;		/* the error's data object, or NULL; owned */
};

RT_CLIENT_API void rt_client_error_clear(struct rt_client_error *err);

/* Names a return code of this library ("the daemon answered with an
 * error", "Connection timed out", ...). Never NULL. */
RT_CLIENT_API const char *rt_client_strerror(int r);

/* The socket path clients use without an explicit one: $RETIMED_SOCKET
 * when set and not empty, else $XDG_RUNTIME_DIR/retimed.sock when that
 * exists, else /run/retimed/retimed.sock. 0 or -ENAMETOOLONG. */
RT_CLIENT_API int rt_client_default_socket(char *buf, size_t size);

/* Connects and says hello (protocol RT_CLIENT_PROTOCOL). o may be NULL.
 * -errno of connect() (-ENOENT, -ECONNREFUSED, -EACCES: the message says
 * whether retimed runs), -ENAMETOOLONG, -ETIMEDOUT, -EREMOTEIO (the daemon
 * refused hello, e.g. -32010), -EPROTO. */
RT_CLIENT_API int rt_client_connect(const struct rt_client_opts *o,
				    rt_client **ret,
				    struct rt_client_error *err);

/* Closes the connection, drops queued events. NULL is fine. */
RT_CLIENT_API void rt_client_free(rt_client *c);

/* hello's result: {protocol, server, capabilities, limits}. Borrowed. */
RT_CLIENT_API const json_t *rt_client_server_info(const rt_client *c);

/* 1 when hello listed cap ("events.signal", ...), else 0. */
RT_CLIENT_API int rt_client_has_capability(const rt_client *c,
					   const char *cap);

/* The default timeout of later calls (0 = the library default, < 0 =
 * forever). Long methods (correspond, retime, import) may need more. */
RT_CLIENT_API void rt_client_set_timeout(rt_client *c, int timeout_ms);

/* Any method: params stolen (NULL = none); *ret_result a new reference.
 * timeout_ms 0 = the client's default, < 0 = forever; each event.progress
 * of the call starts it again (rt_client_on_progress). After -ETIMEDOUT
 * the client sends the daemon "cancel" for the call (a long one gives up:
 * a timed-out take.import leaves no take) and the connection stays usable
 * (the late reply is recognised by its id and dropped), unless the
 * request itself could be sent only in part; after
 * that, -ECONNRESET, -EPROTO or -EMSGSIZE it is broken and every later
 * call fails with -ENOTCONN. */
RT_CLIENT_API int rt_client_call(rt_client *c, const char *method,
				 json_t *params, int timeout_ms,
				 json_t **ret_result,
				 struct rt_client_error *err);

/* ---- events ---- */

#define RT_CLIENT_EV_TAKE	(1u << 0)	/* event.take */
#define RT_CLIENT_EV_HEALTH	(1u << 1)	/* event.health */
#define RT_CLIENT_EV_SIGNAL	(1u << 2)	/* event.signal */
/* event.match, event.match_unmatched, event.match_ambiguous,
 * event.match_stopped: the live match preview of a take started with
 * preview_ref (capability "events.match") */
#define RT_CLIENT_EV_MATCH	(1u << 3)

/* signal_rate_hz 0 = the daemon's default (20); roi NULL = every column.
 * *ret_subscribed (may be NULL) gets the connection's whole set. */
RT_CLIENT_API int rt_client_subscribe(rt_client *c, unsigned events,
				      double signal_rate_hz, const char *roi,
				      unsigned *ret_subscribed,
				      struct rt_client_error *err);
/* events 0 = all. */
RT_CLIENT_API int rt_client_unsubscribe(rt_client *c, unsigned events,
					unsigned *ret_subscribed,
					struct rt_client_error *err);

/* method: "event.take", "event.health", "event.signal", "event.match",
 * "event.match_unmatched", "event.match_ambiguous", "event.match_stopped"
 * (or newer ones);
 * params borrowed for the duration of the callback. */
typedef void (*rt_client_event_cb)(void *userdata, const char *method,
				   const json_t *params);

/* event.progress of the call being waited on (docs/protocol.md,
 * "Progress": {id, done, total, rate, elapsed_s}), called from inside
 * rt_client_call; params borrowed. Each one also starts the call's
 * timeout again: a long import that moves never times out. */
typedef void (*rt_client_progress_cb)(void *userdata, const json_t *params);
RT_CLIENT_API void rt_client_on_progress(rt_client *c,
					 rt_client_progress_cb cb,
					 void *userdata);

/* Sets (or with NULL removes) the callback rt_client_dispatch() calls. */
RT_CLIENT_API void rt_client_on_event(rt_client *c, rt_client_event_cb cb,
				      void *userdata);

/* The socket, for poll()/select() in the caller's loop (POLLIN: call
 * rt_client_dispatch() or rt_client_next_event()). Also check
 * rt_client_pending_events(): events read during a call are already
 * queued and will not wake poll(). Do not read from or close it. */
RT_CLIENT_API int rt_client_fd(const rt_client *c);

RT_CLIENT_API size_t rt_client_pending_events(const rt_client *c);

/* Events dropped since connect because the queue was full. */
RT_CLIENT_API uint64_t rt_client_events_dropped(const rt_client *c);

/* Delivers the queued events to the callback; when none are queued, waits
 * up to timeout_ms (0 = don't wait, < 0 = forever) for more. Returns the
 * number delivered (without a callback they are discarded), or
 * -ECONNRESET (the daemon closed), -EPROTO, -EMSGSIZE, -ENOMEM. */
RT_CLIENT_API int rt_client_dispatch(rt_client *c, int timeout_ms);

/* Pops one event, waiting up to timeout_ms: 1 (*ret_method a copy to
 * free(), *ret_params a new reference or NULL), 0 (none in time), or the
 * errors of rt_client_dispatch(). */
RT_CLIENT_API int rt_client_next_event(rt_client *c, int timeout_ms,
				       char **ret_method, json_t **ret_params);

/* ---- methods (docs/protocol.md, "Methods"); results as documented ---- */

RT_CLIENT_API int rt_client_status(rt_client *c, json_t **ret,
				   struct rt_client_error *err);

RT_CLIENT_API int rt_client_camera_get(rt_client *c, json_t **ret,
				       struct rt_client_error *err);

struct rt_client_camera_set {
	const int	*auto_exposure_off;	/* NULL = leave as is */
	const int64_t	*exposure_max_100us;
	const int	*focus_lock;
};
RT_CLIENT_API int rt_client_camera_set(rt_client *c,
				       const struct rt_client_camera_set *a,
				       json_t **ret,
				       struct rt_client_error *err);

struct rt_client_take_start {
	const char	*role;			/* "reference" or "new" */
	const char	*name;
	const json_t	*rois;			/* array; NULL = default */
	const int64_t	*playback_start_us;	/* CLOCK_MONOTONIC µs; NULL = now */
	const double	*scene_fps;
	const double	*frame_at_t0;
	const int	*keep_frames;		/* NULL = the daemon's config */
};
/* The live match preview (capability "take.preview"): a take id to match
 * against while recording, the column (NULL = "s") and correspond-style
 * params (NULL = defaults). Its events come with RT_CLIENT_EV_MATCH. A
 * struct of its own, so struct rt_client_take_start keeps its size for
 * programs built against libretime-client.so.1 before it. */
struct rt_client_preview {
	const char	*ref;
	const char	*column;
	const json_t	*params;
};
/* *ret_take: the TakeMeta. rt_client_take_start_ex (pv NULL = no
 * preview) gives the whole result ({take, preview?: {ref, column,
 * ref_impulses}}). */
RT_CLIENT_API int rt_client_take_start(rt_client *c,
				       const struct rt_client_take_start *a,
				       json_t **ret_take,
				       struct rt_client_error *err);
RT_CLIENT_API int rt_client_take_start_ex(rt_client *c,
					  const struct rt_client_take_start *a,
					  const struct rt_client_preview *pv,
					  json_t **ret_result,
					  struct rt_client_error *err);
RT_CLIENT_API int rt_client_take_stop(rt_client *c, json_t **ret_take,
				      struct rt_client_error *err);
/* *ret_takes: the array of TakeMeta. */
RT_CLIENT_API int rt_client_take_list(rt_client *c, json_t **ret_takes,
				      struct rt_client_error *err);
/* *ret: {take, signals?}. */
RT_CLIENT_API int rt_client_take_get(rt_client *c, const char *id,
				     int signals, json_t **ret,
				     struct rt_client_error *err);
/* An "unsaved" take (its save failed) saved again now; a saved take is
 * answered as it is. */
RT_CLIENT_API int rt_client_take_save(rt_client *c, const char *id,
				      json_t **ret_take,
				      struct rt_client_error *err);
RT_CLIENT_API int rt_client_take_rename(rt_client *c, const char *id,
					const char *name, json_t **ret_take,
					struct rt_client_error *err);
RT_CLIENT_API int rt_client_take_delete(rt_client *c, const char *id,
					struct rt_client_error *err);
/* "cancel": this connection's long call request_id gives up (what
 * rt_client_call does itself after a timeout, as a notification).
 * *ret_cancelled (may be NULL): 1 when such a call was running or
 * queued. */
RT_CLIENT_API int rt_client_cancel(rt_client *c, int64_t request_id,
				   int *ret_cancelled,
				   struct rt_client_error *err);
/* *ret_csv: the signal CSV (free()); *ret_meta (may be NULL): TakeMeta. */
RT_CLIENT_API int rt_client_take_export(rt_client *c, const char *id,
					char **ret_csv, json_t **ret_meta,
					struct rt_client_error *err);

struct rt_client_take_import {
	const char	*name;
	const char	*role;
	const char	*path;		/* a file the daemon reads, or */
	const char	*csv;		/* signal CSV text (exactly one) */
	const double	*frame_at_t0;
	const double	*scene_fps;
	const json_t	*rois;
};
RT_CLIENT_API int rt_client_take_import(rt_client *c,
					const struct rt_client_take_import *a,
					json_t **ret_take,
					struct rt_client_error *err);

/* A take for correspond/retime: a take id, or an inline signal object
 * {"t": [...], COLUMN: [...]} (rt_client_signal_json()). */
struct rt_client_take_ref {
	const char	*id;
	const json_t	*signal;
};

/* {"t": t[0..n), column (NULL = "s"): v[0..n)}. New reference or NULL. */
RT_CLIENT_API json_t *rt_client_signal_json(const double *t, const double *v,
					    size_t n, const char *column);

struct rt_client_correspond {
	struct rt_client_take_ref ref;
	struct rt_client_take_ref new_;
	const char	*column;	/* NULL = "s" */
	const json_t	*params;	/* {NAME: VALUE} of core/params.h */
};
/* *ret: the correspondence object of formats/result_json.h. */
RT_CLIENT_API int rt_client_correspond(rt_client *c,
				       const struct rt_client_correspond *a,
				       json_t **ret,
				       struct rt_client_error *err);

struct rt_client_retime {
	struct rt_client_take_ref ref;
	struct rt_client_take_ref new_;
	const json_t	*curves;		/* a curves document (required) */
	const char	*column;
	const double	*ref_frame_at_t0;	/* NULL = the take's */
	const double	*new_frame_at_t0;
	const double	*regularization;
	const char *const *channels;		/* n_channels names; NULL = all */
	size_t		n_channels;
	const int	*time_only_handles;
	const json_t	*params;
	const int	*amplitude;		/* also scale values by the
						 * impulses' gains (matches
						 * then carry "gain") */
};
/* *ret: the retime document (curves + matches, edits, warp, ...). */
RT_CLIENT_API int rt_client_retime(rt_client *c,
				   const struct rt_client_retime *a,
				   json_t **ret, struct rt_client_error *err);

#ifdef __cplusplus
}
#endif

#endif
