/* parse.c: request lines too big to parse on the main loop.
 *
 * A line over RTD_PARSE_OFF_LOOP bytes is copied out of the client's
 * framer and parsed on rt-parse (rt_rpc_prepare: the table is read-only,
 * jansson trees are per request); the client is paused meanwhile, so its
 * replies stay in order, and every other client, the watchdog and the
 * capture keep the loop. The parsed request then goes through the usual
 * dispatch on the loop. The free of a huge request (millions of json_t)
 * also runs on rt-parse: rtd_parse_dispose().
 *
 * Costs on the loop per huge line: one memcpy of the line (60 MB: ~20
 * ms) and two job round trips. rt-parse is FIFO: huge lines are parsed
 * one at a time, so at most one jansson tree is being built at once
 * (a 60 MB line of numbers peaks at ~1.3 GB); the copies waiting count
 * in d->parse_bytes, part of the max_input_bytes budget (client.c).
 * At stop the lines still queued are dropped unparsed (their clients are
 * closed unanswered): with four 60 MB lines queued retimed took 51 s to
 * exit, past the units' TimeoutStopSec (30 s); 4-9 s now, the one being
 * parsed finishing (test_service_limits). */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "parse"
#include "base/rt_log.h"
#include "daemon/call.h"

struct parse_job {
	struct rtd_job	job;		/* first: the worker's handle */
	struct rt_rpc_table table;
	char		*line;		/* NULL: a dispose job */
	size_t		len;
	int		r;
	struct rt_rpc_request req;
	char		*reply;
	size_t		reply_len;
};

static void parse_run(struct rtd_job *j)
{
	struct parse_job *pj = (struct parse_job *)j;

	if (!pj->line) {
		rt_rpc_request_clear(&pj->req);
		return;
	}
	pj->r = rt_rpc_prepare(&pj->table, pj->line, pj->len, &pj->req,
			       &pj->reply, &pj->reply_len);
	free(pj->line);
	pj->line = NULL;
}

static void parse_free(struct rtd *d, struct parse_job *pj)
{
	free(pj->line);
	free(pj->reply);
	rtd_parse_dispose(d, &pj->req);
	free(pj);
}

/* The client is back on the loop with its line parsed. */
static void parsed(struct rtd_client *c, struct parse_job *pj)
{
	c->paused = 0;
	if (pj->r < 0) {
		rtd_client_close(c, "out of memory for its request");
		return;
	}
	if (pj->r == 1) {
		if (pj->reply)
			rtd_client_send(c, pj->reply, pj->reply_len);
	} else if (rtd_dispatch_request(c, &pj->req, 1) < 0) {
		return;
	}
	if (c->dead || c->paused)
		return;
	rtd_client_resume(c);
	if (!c->dead)
		rtd_client_settle(c);
}

static void parse_done(struct rtd_job *j, void *ctx)
{
	struct parse_job *pj = (struct parse_job *)j;
	struct rtd *d = ctx;
	struct rtd_client *c;

	if (pj->table.methods)
		d->parse_bytes -= pj->len;
	if (!j->cancelled && pj->table.methods) {
		c = rtd_client_find(d, j->owner);
		if (c)
			parsed(c, pj);
	}
	parse_free(d, pj);
}

int rtd_parse_submit(struct rtd_client *c, const char *line, size_t len)
{
	struct parse_job *pj = calloc(1, sizeof(*pj));

	if (pj)
		pj->line = malloc(len + 1);
	if (!pj || !pj->line) {
		free(pj);
		return -ENOMEM;
	}
	memcpy(pj->line, line, len + 1);
	pj->len = len;
	pj->table = c->d->table;
	pj->job.run = parse_run;
	pj->job.done = parse_done;
	pj->job.owner = c->id;
	if (rtd_worker_submit(c->d->parse, &pj->job) < 0) {
		free(pj->line);
		free(pj);
		return -EAGAIN;
	}
	c->paused = 1;
	c->d->parse_bytes += len;
	return 0;
}

size_t rtd_parse_drop_queued(struct rtd *d)
{
	size_t n = 0;

	if (!d->parse)
		return 0;
	for (struct rtd_client *c = d->clients; c; c = c->next)
		n += rtd_worker_cancel(d->parse, c->id);
	if (n)
		rt_log(LOG_INFO, "stopping: %zu queued request line%s dropped "
		       "unparsed", n, n == 1 ? "" : "s");
	return n;
}

void rtd_parse_dispose(struct rtd *d, struct rt_rpc_request *req)
{
	struct parse_job *pj;

	if (!req->root && !req->params && !req->id)
		return;
	pj = d->parse ? calloc(1, sizeof(*pj)) : NULL;
	if (pj) {
		pj->req = *req;
		pj->job.run = parse_run;
		pj->job.done = parse_done;
		if (rtd_worker_submit(d->parse, &pj->job) == 0) {
			memset(req, 0, sizeof(*req));
			return;
		}
		free(pj);
	}
	rt_rpc_request_clear(req);
}
