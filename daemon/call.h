/* call.h: a request that runs off the main loop, and the per-method hooks
 * around it.
 *
 * Every handler's ctx is the call (struct rtd_call). Kinds (dispatch.c's
 * table):
 *   quick  the handler runs on the loop, call->client its client;
 *   long   correspond, retime, take.import: prepare() on the loop gathers
 *          what the handler needs (signal references, the take's frame at
 *          t = 0) into call->data, the handler runs on the compute thread
 *          and touches nothing else (call->client is NULL), finish() on the
 *          loop applies what it produced (a new take), then the reply is
 *          sent. At most client_inflight per connection.
 *   store  take.stop, take.save, take.rename, take.delete, and take.get
 *          and take.export (big replies, methods_read.c): the same, on the storage
 *          thread; the connection's later lines wait until the reply is
 *          sent, so its replies stay in order.
 * The handler's reply line is built where it runs (rt_rpc_run). */
#ifndef RT_DAEMON_CALL_H
#define RT_DAEMON_CALL_H

#include <stdatomic.h>

#include "daemon/daemon.h"

enum rtd_kind { RTD_QUICK, RTD_LONG, RTD_STORE };

struct rtd_call {
	struct rtd_job	job;		/* first: the worker's handle */
	struct rtd	*d;		/* quick handlers, prepare, finish */
	struct rtd_client *client;	/* quick calls only (on the loop) */
	uint64_t	client_id;
	enum rtd_kind	kind;
	struct rt_rpc_request req;
	char		*reply;
	size_t		reply_len;
	int		status;		/* the handler's return, for finish */
	const struct rtd_method_ext *ext;
	void		*data;		/* the method's, freed by free_data */
	int		big;		/* parsed on rt-parse: freed there too */
	/* progress.c: published by the handler, read on the loop */
	_Atomic uint64_t prog_done;
	_Atomic uint64_t prog_total;
	_Atomic int	cancel;		/* its client left: stop */
	int		want_progress;	/* the request asked (progress: true) */
	uint64_t	prog_sent;	/* loop: done at the last event */
	int64_t		started_us;
	json_t		*prog_id;	/* the request's id, the loop's copy */
	struct rtd_call	*run_next;	/* the loop's list of long calls */
};

/* ---- progress.c ---- */
/* Long calls from their start to their reply (dispatch.c). */
void rtd_progress_track(struct rtd *d, struct rtd_call *call,
			const json_t *id, int64_t now_us);
void rtd_progress_untrack(struct rtd *d, struct rtd_call *call);
/* On the handler's thread: done of total (0 = unknown) so far. */
void rtd_progress_set(struct rtd_call *call, uint64_t done, uint64_t total);
/* 1 when the call's client left: the handler should give up. */
int rtd_progress_cancelled(const struct rtd_call *call);
void rtd_progress_cancel_client(struct rtd *d, uint64_t client_id);
/* The long call of client_id with request id id: how many were told. */
size_t rtd_progress_cancel_call(struct rtd *d, uint64_t client_id,
				const json_t *id);
/* The loop's tick: event.progress for every call that moved. */
void rtd_progress_tick(struct rtd *d, int64_t now_us);

struct rtd_method_ext {
	enum rtd_kind	kind;
	/* On the loop before the job: 0 to run it, or an error code (err
	 * filled) answered at once. */
	int		(*prepare)(struct rtd *d, struct rtd_call *call,
				   struct rt_rpc_err *err);
	/* On the loop after the handler ran. */
	void		(*finish)(struct rtd *d, struct rtd_call *call);
	void		(*free_data)(void *data);
};

/* A parsed request from c (taken: *req is left cleared): run on the loop
 * or started as a call. big: from rt-parse, so freed there. 0 or
 * -ECONNRESET (c closed). */
int rtd_dispatch_request(struct rtd_client *c, struct rt_rpc_request *req,
			 int big);

/* ---- parse.c ---- */
/* Queues line (copied) to rt-parse and pauses c. 0, -ENOMEM, -EAGAIN. */
int rtd_parse_submit(struct rtd_client *c, const char *line, size_t len);
/* At stop: drops the lines queued by clients, unparsed (they complete
 * cancelled; one being parsed finishes). Returns how many. */
size_t rtd_parse_drop_queued(struct rtd *d);
/* Frees req on rt-parse (inline if that cannot be queued); *req is
 * cleared. */
void rtd_parse_dispose(struct rtd *d, struct rt_rpc_request *req);

/* Per-method hooks (methods_*.c). */
extern const struct rtd_method_ext rtd_ext_take_stop;
extern const struct rtd_method_ext rtd_ext_take_save;
extern const struct rtd_method_ext rtd_ext_take_get;
extern const struct rtd_method_ext rtd_ext_take_export;
extern const struct rtd_method_ext rtd_ext_take_rename;
extern const struct rtd_method_ext rtd_ext_take_delete;
extern const struct rtd_method_ext rtd_ext_take_import;
extern const struct rtd_method_ext rtd_ext_correspond;
extern const struct rtd_method_ext rtd_ext_retime;

/* Handlers (rt_rpc_handler); ctx is the struct rtd_call. */
int rtd_m_hello(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		struct rt_rpc_err *err);
int rtd_m_status(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err);
int rtd_m_camera_get(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err);
int rtd_m_camera_set(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err);
int rtd_m_subscribe(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err);
int rtd_m_unsubscribe(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_start(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_stop(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_list(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_get(void *ctx, const struct rt_rpc_request *req,
		   json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_save(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_rename(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_delete(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_export(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err);
int rtd_m_take_import(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err);
int rtd_m_correspond(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err);
int rtd_m_retime(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err);
int rtd_m_cancel(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err);

#endif
