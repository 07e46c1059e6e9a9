/* dispatch.c: from a line to a reply: the method table handed to
 * protocol/ (rt_rpc_prepare, rt_rpc_run), and the routing of each method
 * by its kind (call.h): quick on the loop, long on the compute thread,
 * store on the storage thread; lines over RTD_PARSE_OFF_LOOP are parsed
 * on rt-parse first (parse.c), and a leaving client's queued long calls
 * are dropped (rtd_dispatch_cancel). Costs: a table lookup per line, plus
 * the handler. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "dispatch"
#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"

static const struct rtd_method_ext quick = { .kind = RTD_QUICK };

/* The method table: each method's name, handler and how it runs
 * (call.h), in one row. */
static const struct {
	const char	*name;
	rt_rpc_handler	handler;
	const struct rtd_method_ext *ext;
} table[] = {
	{ "hello", rtd_m_hello, &quick },
	{ "status", rtd_m_status, &quick },
	{ "camera.get", rtd_m_camera_get, &quick },
	{ "camera.set", rtd_m_camera_set, &quick },
	{ "subscribe", rtd_m_subscribe, &quick },
	{ "unsubscribe", rtd_m_unsubscribe, &quick },
	{ "take.start", rtd_m_take_start, &quick },
	{ "take.stop", rtd_m_take_stop, &rtd_ext_take_stop },
	{ "take.list", rtd_m_take_list, &quick },
	{ "take.get", rtd_m_take_get, &rtd_ext_take_get },
	{ "take.save", rtd_m_take_save, &rtd_ext_take_save },
	{ "take.rename", rtd_m_take_rename, &rtd_ext_take_rename },
	{ "take.delete", rtd_m_take_delete, &rtd_ext_take_delete },
	{ "take.export", rtd_m_take_export, &rtd_ext_take_export },
	{ "take.import", rtd_m_take_import, &rtd_ext_take_import },
	{ "correspond", rtd_m_correspond, &rtd_ext_correspond },
	{ "retime", rtd_m_retime, &rtd_ext_retime },
	{ "cancel", rtd_m_cancel, &quick },
};

/* protocol/'s view of the table (names and handlers, by the same index),
 * filled from it by rtd_dispatch_table. Its flags stay 0: the kind alone
 * says where a method runs. */
static struct rt_rpc_method rpc_methods[RT_ARRAY_SIZE(table)];

void rtd_dispatch_table(struct rt_rpc_table *ret)
{
	for (size_t i = 0; i < RT_ARRAY_SIZE(table); i++)
		rpc_methods[i] = (struct rt_rpc_method){
			.name = table[i].name, .handler = table[i].handler,
		};
	*ret = (struct rt_rpc_table){ rpc_methods, RT_ARRAY_SIZE(table) };
}

static const struct rtd_method_ext *ext_of(const struct rt_rpc_method *m)
{
	return table[m - rpc_methods].ext;
}

void rtd_reply(struct rtd *d, uint64_t client_id, char *line, size_t len)
{
	struct rtd_client *c = client_id ? rtd_client_find(d, client_id) : NULL;

	if (c && line)
		rtd_client_send_owned(c, line, len);
	else
		free(line);
}

/* ---- calls off the loop ---- */

static void call_free(struct rtd *d, struct rtd_call *call)
{
	if (call->ext && call->ext->free_data && call->data)
		call->ext->free_data(call->data);
	if (call->big)
		rtd_parse_dispose(d, &call->req);
	rt_rpc_request_clear(&call->req);
	free(call->reply);
	free(call);
}

static void call_run(struct rtd_job *j)
{
	struct rtd_call *call = (struct rtd_call *)j;

	/* The handler records its own return in call->status. */
	if (rt_rpc_run(&call->req, call, &call->reply, &call->reply_len) < 0)
		call->reply = NULL;
	/* Freed here, off the loop: a huge request's tree takes long to
	 * free; finish() and the reply need only call->data. */
	rt_rpc_request_clear(&call->req);
}

static void call_done(struct rtd_job *j, void *ctx)
{
	struct rtd_call *call = (struct rtd_call *)j;
	struct rtd *d = ctx;
	struct rtd_client *c = call->client_id ?
			       rtd_client_find(d, call->client_id) : NULL;

	if (call->kind == RTD_LONG)
		rtd_progress_untrack(d, call);
	if (j->cancelled) {
		/* Its client left before it ran: nothing to apply. */
		call_free(d, call);
		return;
	}
	if (call->ext->finish)
		call->ext->finish(d, call);
	if (c) {
		if (call->kind == RTD_LONG && c->inflight)
			c->inflight--;
		if (call->reply) {
			rtd_client_send(c, call->reply, call->reply_len);
		}
		if (call->kind == RTD_STORE)
			rtd_client_resume(c);
		else
			rtd_client_settle(c);
	}
	call_free(d, call);
}

void rtd_dispatch_cancel(struct rtd *d, uint64_t client_id)
{
	size_t n = 0;

	if (d->compute)
		n += rtd_worker_cancel(d->compute, client_id);
	if (d->parse)
		n += rtd_worker_cancel(d->parse, client_id);
	rtd_progress_cancel_client(d, client_id);
	if (n)
		rt_log(LOG_INFO, "client %llu left: %zu queued job%s dropped",
		       (unsigned long long)client_id, n, n == 1 ? "" : "s");
}

static int call_submit(struct rtd *d, struct rtd_call *call)
{
	int r;

	call->job.run = call_run;
	call->job.done = call_done;
	call->job.owner = call->client_id;
	call->d = d;
	/* Before the submit: the worker frees the request once it ran. */
	if (call->kind == RTD_LONG)
		rtd_progress_track(d, call, call->req.id, rtd_now_us());
	r = rtd_worker_submit(call->kind == RTD_STORE ? d->store : d->compute,
			      &call->job);
	if (r < 0 && call->kind == RTD_LONG)
		rtd_progress_untrack(d, call);
	return r;
}

static int reply_error(struct rtd_client *c, const json_t *id, int r,
		       struct rt_rpc_err *err)
{
	char *line = NULL;
	size_t len;

	if (!id) {
		rt_rpc_err_clear(err);
		return 0;
	}
	if (rt_rpc_error_line(id, r, err, &line, &len) < 0) {
		rt_rpc_err_clear(err);
		return 0;
	}
	return rtd_client_send_owned(c, line, len);
}

static int start_call(struct rtd_client *c, struct rt_rpc_request *req,
		      const struct rtd_method_ext *ext, int big)
{
	struct rtd *d = c->d;
	struct rt_rpc_err err = { 0 };
	struct rtd_call *call;
	int r;

	if (ext->kind == RTD_LONG && c->inflight >= d->limits.client_inflight) {
		rt_rpc_err_limit(&err, "client_inflight", d->limits.client_inflight,
				 (uint64_t)c->inflight + 1);
		r = reply_error(c, req->id, RT_ETOOBIG, &err);
		rtd_parse_dispose(d, req);
		return r;
	}
	call = calloc(1, sizeof(*call));
	if (!call) {
		r = reply_error(c, req->id, -ENOMEM, &err);
		rtd_parse_dispose(d, req);
		return r;
	}
	call->d = d;
	call->client_id = c->id;
	call->kind = ext->kind;
	call->ext = ext;
	call->big = big;
	call->req = *req;
	memset(req, 0, sizeof(*req));
	r = ext->prepare ? ext->prepare(d, call, &err) : 0;
	if (r == 0) {
		r = call_submit(d, call);
		if (r < 0)
			rt_rpc_err_msg(&err, -EBUSY, "busy: the server's work queue is full");
		r = r < 0 ? -EBUSY : 0;
	}
	if (r < 0) {
		r = reply_error(c, call->req.id, r, &err);
		call_free(d, call);
		return r;
	}
	if (call->kind == RTD_LONG)
		c->inflight++;
	else
		c->paused = 1;	/* later lines wait for this reply */
	return 0;
}

int rtd_dispatch_request(struct rtd_client *c, struct rt_rpc_request *req,
			 int big)
{
	const struct rtd_method_ext *ext = ext_of(req->def);
	struct rt_rpc_request keep = { 0 };
	struct rtd_call call;
	char *reply = NULL;
	size_t rlen = 0;
	int r;

	if (ext->kind != RTD_QUICK)
		return start_call(c, req, ext, big);
	/* rt_rpc_run frees the request: with a reference of our own to a
	 * huge tree that is a decrement, and the free goes to rt-parse. */
	if (big)
		keep.root = json_incref(req->root);
	call = (struct rtd_call){
		.d = c->d, .client = c, .client_id = c->id, .kind = RTD_QUICK,
		.ext = ext,
	};
	r = rt_rpc_run(req, &call, &reply, &rlen);
	rtd_parse_dispose(c->d, &keep);
	if (r < 0) {
		rtd_client_close(c, "out of memory for its reply");
		return -ECONNRESET;
	}
	return reply ? rtd_client_send_owned(c, reply, rlen) : 0;
}

int rtd_dispatch_line(struct rtd_client *c, const char *line, size_t len)
{
	struct rt_rpc_request req = { 0 };
	char *reply = NULL;
	size_t rlen = 0;
	int r;

	if (len > RTD_PARSE_OFF_LOOP && c->d->parse) {
		r = rtd_parse_submit(c, line, len);
		if (r == 0)
			return 0;
		rt_log(LOG_WARNING, "client %llu: cannot queue its %zu-byte line: %s, parsing it here",
		       (unsigned long long)c->id, len, strerror(-r));
	}
	r = rt_rpc_prepare(&c->d->table, line, len, &req, &reply, &rlen);
	if (r < 0) {
		rtd_client_close(c, "out of memory for its request");
		return -ECONNRESET;
	}
	if (r == 1)
		return reply ? rtd_client_send_owned(c, reply, rlen) : 0;
	return rtd_dispatch_request(c, &req, 0);
}
