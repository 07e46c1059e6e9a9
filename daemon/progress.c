/* progress.c: how far a long call has got, for the client waiting on it
 * (docs/protocol.md, "Progress"), and stopping it when that client left.
 *
 * The handler on the compute thread publishes frames done and the total
 * on its call (atomics: rtd_progress_set); the loop keeps the long calls
 * it started in a list (rtd_progress_track, _untrack from dispatch.c) and
 * on each tick (at most 1 s apart, loop.c) sends the calling connection
 * event.progress {id, done, total, rate, elapsed_s} for each call that
 * asked for it (progress: true) and moved since the last one. A connection that closes has its running
 * calls' cancel flag raised (rtd_progress_cancel_client): the handler
 * polls it (rtd_progress_cancelled) between frames and gives up, so a
 * client that timed out and hung up leaves no take behind. Costs: O(long
 * calls) per tick, a notification line per moving call. */
#include <stdlib.h>

#include "daemon/call.h"
#include "formats/fmt_common.h"

void rtd_progress_track(struct rtd *d, struct rtd_call *call,
			const json_t *id, int64_t now_us)
{
	call->prog_id = id ? json_deep_copy(id) : NULL;
	call->started_us = now_us;
	call->run_next = d->running;
	d->running = call;
}

void rtd_progress_untrack(struct rtd *d, struct rtd_call *call)
{
	for (struct rtd_call **p = &d->running; *p; p = &(*p)->run_next)
		if (*p == call) {
			*p = call->run_next;
			break;
		}
	json_decref(call->prog_id);
	call->prog_id = NULL;
}

void rtd_progress_set(struct rtd_call *call, uint64_t done, uint64_t total)
{
	atomic_store_explicit(&call->prog_total, total, memory_order_relaxed);
	atomic_store_explicit(&call->prog_done, done, memory_order_release);
}

int rtd_progress_cancelled(const struct rtd_call *call)
{
	return atomic_load_explicit(&call->cancel, memory_order_acquire);
}

void rtd_progress_cancel_client(struct rtd *d, uint64_t client_id)
{
	for (struct rtd_call *c = d->running; c; c = c->run_next)
		if (c->client_id == client_id)
			atomic_store_explicit(&c->cancel, 1, memory_order_release);
}

size_t rtd_progress_cancel_call(struct rtd *d, uint64_t client_id,
				const json_t *id)
{
	size_t n = 0;

	for (struct rtd_call *c = d->running; c; c = c->run_next)
		if (c->client_id == client_id && c->prog_id &&
		    json_equal(c->prog_id, id)) {
			atomic_store_explicit(&c->cancel, 1,
					      memory_order_release);
			n++;
		}
	return n;
}

static void send_progress(struct rtd *d, struct rtd_call *call,
			  uint64_t done, int64_t now_us)
{
	struct rtd_client *c = rtd_client_find(d, call->client_id);
	uint64_t total = atomic_load_explicit(&call->prog_total,
					      memory_order_relaxed);
	double el = (double)(now_us - call->started_us) / 1e6;
	char *line = NULL;
	size_t len;
	json_t *p;

	if (!c || c->dead || !call->prog_id || !call->want_progress)
		return;
	p = json_pack("{s:O,s:I,s:o,s:o,s:o}", "id", call->prog_id,
		      "done", (json_int_t)done,
		      "total", total ? json_integer((json_int_t)total) : json_null(),
		      "rate", rt_json_number(el > 0 ? (double)done / el : 0),
		      "elapsed_s", rt_json_number(el));
	/* The line takes p. */
	if (p && rt_rpc_notification_line("event.progress", p, &line, &len) == 0)
		rtd_client_send_owned(c, line, len);
}

void rtd_progress_tick(struct rtd *d, int64_t now_us)
{
	for (struct rtd_call *c = d->running; c; c = c->run_next) {
		uint64_t done = atomic_load_explicit(&c->prog_done,
						     memory_order_acquire);

		if (done == c->prog_sent)
			continue;
		c->prog_sent = done;
		send_progress(d, c, done, now_us);
	}
}
