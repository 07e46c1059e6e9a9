/* client.c: client connections: accept (SO_PEERCRED, the client caps:
 * max_clients, max_clients_per_uid), reading into the protocol's line
 * framer, the per-client output queue, and the time limits of a
 * connection that holds a slot without using it (first_request_s,
 * partial_line_s: checked on the loop's timer, so enforced within one
 * tick, at most 1 s, past the limit), and the budget of request bytes
 * held for all clients together (max_input_bytes). Costs beyond the I/O:
 * a walk of the client list at each accept (the uid count) and at each
 * 64 KiB read of a line already past 256 KiB (the budget).
 *
 * Sockets are non-blocking. A line to send is written at once when nothing
 * is queued (the common case costs one write); what the kernel does not
 * take is queued and EPOLLOUT armed until the queue drains. The queue is
 * one contiguous buffer [out_off, out_len), compacted when its front half
 * is spent. A client that does not read costs neither capture nor other
 * clients anything: once BACKLOG bytes wait for it (256 KiB, or half its
 * cap if smaller) its requests are no longer read or run, so the loop
 * spends no time building replies nobody takes; it is disconnected when
 * its queue would pass client_out_bytes (events still arrive) or when it
 * has taken nothing for client_stall_s seconds. Reads are bounded per
 * wakeup (64 KiB at a time, 16 reads) so one busy client cannot hold the
 * loop. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#define RT_LOG_TAG "client"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/daemon.h"

#define READ_CHUNK	((size_t)64 << 10)
#define READS_PER_WAKE	16
#define CLOSE_GRACE_US	(5 * 1000000LL)
#define BACKLOG		((size_t)256 << 10)
#define EVICT_AGE_US	(1000000LL)	/* idle that long: may make room */

/* Enough waits for c that its requests should wait too. */
static int backlogged(const struct rtd_client *c)
{
	size_t cap = c->d->cfg.client_out_bytes / 2;

	return c->out_len - c->out_off >= (cap < BACKLOG ? cap : BACKLOG);
}

static int run_lines(struct rtd_client *c);

/* ---- accept ---- */

static struct ucred peer_of(int fd)
{
	struct ucred cr = { .pid = 0, .uid = (uid_t)-1, .gid = (gid_t)-1 };
	socklen_t len = sizeof(cr);

	if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cr, &len) < 0)
		rt_log(LOG_WARNING, "SO_PEERCRED: %s, ignoring", strerror(errno));
	return cr;
}

/* One error line to a connection not taken, then close. */
static void refuse(int fd, const char *limit, uint64_t max, uint64_t value,
		   const char *what)
{
	struct rt_rpc_err err = { 0 };
	char *line = NULL;
	size_t len;

	rt_rpc_err_limit(&err, limit, max, value);
	rt_rpc_err_msg(&err, RT_ETOOBIG, "%s (%llu at most)", what,
		       (unsigned long long)max);
	if (rt_rpc_error_line(NULL, RT_ETOOBIG, &err, &line, &len) == 0) {
		/* Best effort: a fresh socket's buffer takes one short line. */
		if (write(fd, line, len) < 0)
			rt_log(LOG_DEBUG, "refused client: %s", strerror(errno));
		free(line);
	}
	rt_rpc_err_clear(&err);
	close(fd);
}

static unsigned clients_of(const struct rtd *d, uid_t uid)
{
	unsigned n = 0;

	for (const struct rtd_client *c = d->clients; c; c = c->next)
		n += !c->dead && c->uid == uid;
	return n;
}

static int cut_off(struct rtd_client *c, struct rt_rpc_err *err,
		   const char *why);

/* The server is full: the oldest connection that has sent no request
 * since it connected (EVICT_AGE_US ago at least, so a client between its
 * connect and its hello is safe) makes room for the new one, which is
 * then served at once rather than after first_request_s. 1 when one
 * went. */
static int evict_idle(struct rtd *d)
{
	struct rtd_client *old = NULL;
	struct rt_rpc_err err = { 0 };
	int64_t now = rtd_now_us();

	for (struct rtd_client *c = d->clients; c; c = c->next)
		if (!c->dead && !c->closing && !c->requested &&
		    now - c->connected_us > EVICT_AGE_US &&
		    (!old || c->connected_us < old->connected_us))
			old = c;
	if (!old)
		return 0;
	rt_log(LOG_WARNING, "client %llu (pid %d uid %u) closed for a new one: %zu clients and it sent no request in %.3g s",
	       (unsigned long long)old->id, (int)old->pid, (unsigned)old->uid,
	       d->n_clients, (double)(now - old->connected_us) / 1e6);
	rt_rpc_err_limit(&err, "max_clients", d->cfg.max_clients,
			 (uint64_t)d->n_clients + 1);
	rt_rpc_err_msg(&err, RT_ETOOBIG, "too many clients (%u at most): this connection sent no request and made room for a new one",
		       d->cfg.max_clients);
	cut_off(old, &err, "made room for a new client");
	/* A short error on an idle socket is written at once, and closes. */
	return d->n_clients < d->cfg.max_clients;
}

/* The client caps: max_clients_per_uid for each uid but root's (root
 * can stop the daemon anyway, and the system's own tools must get in),
 * then max_clients for all, where an idle connection may make room.
 * 1 when fd was refused. */
static int over_caps(struct rtd *d, int fd, const struct ucred *cr)
{
	unsigned mine = cr->uid == 0 ? 0 : clients_of(d, cr->uid);

	if (cr->uid != 0 && mine >= d->cfg.max_clients_per_uid) {
		rt_log(LOG_WARNING, "client of uid %u (pid %d) refused: %u clients of that uid, the limit",
		       (unsigned)cr->uid, (int)cr->pid, mine);
		refuse(fd, "max_clients_per_uid", d->cfg.max_clients_per_uid,
		       (uint64_t)mine + 1, "too many clients of this uid");
		return 1;
	}
	if (d->n_clients < d->cfg.max_clients || evict_idle(d))
		return 0;
	rt_log(LOG_WARNING, "client refused: %zu clients, the limit",
	       d->n_clients);
	refuse(fd, "max_clients", d->cfg.max_clients,
	       (uint64_t)d->n_clients + 1, "too many clients");
	return 1;
}

static int add_client(struct rtd *d, int fd, const struct ucred *cr)
{
	struct rtd_client *c = calloc(1, sizeof(*c));

	if (!c || rt_framer_init(&c->in, d->cfg.max_line_bytes) < 0) {
		free(c);
		return -ENOMEM;
	}
	c->src.kind = RTD_SRC_CLIENT;
	c->d = d;
	c->fd = fd;
	c->id = ++d->next_client_id;
	c->events = EPOLLIN;
	c->signal_rate_hz = RT_RPC_SIGNAL_RATE_DEFAULT_HZ;
	c->pid = cr->pid;
	c->uid = cr->uid;
	c->gid = cr->gid;
	c->connected_us = rtd_now_us();
	if (rtd_watch(d, fd, &c->src, c->events, 0) < 0) {
		rt_framer_clear(&c->in);
		free(c);
		return -errno;
	}
	c->next = d->clients;
	if (d->clients)
		d->clients->prev = c;
	d->clients = c;
	d->n_clients++;
	rt_log(LOG_INFO, "client %llu connected: pid %d uid %u gid %u",
	       (unsigned long long)c->id, (int)c->pid, (unsigned)c->uid,
	       (unsigned)c->gid);
	return 0;
}

void rtd_client_accept(struct rtd *d)
{
	/* Drain the backlog: epoll is level-triggered, but one wakeup for a
	 * burst of connections is cheaper. */
	for (int i = 0; i < 64; i++) {
		int fd = accept4(d->listen_fd, NULL, NULL,
				 SOCK_NONBLOCK | SOCK_CLOEXEC);
		struct ucred cr;

		if (fd < 0) {
			if (errno != EAGAIN && errno != EINTR)
				rt_log(LOG_WARNING, "accept: %s, ignoring", strerror(errno));
			return;
		}
		cr = peer_of(fd);
		if (over_caps(d, fd, &cr))
			continue;
		if (add_client(d, fd, &cr) < 0) {
			rt_log(LOG_ERR, "cannot take a client: out of memory");
			close(fd);
		}
	}
}

struct rtd_client *rtd_client_find(struct rtd *d, uint64_t id)
{
	for (struct rtd_client *c = d->clients; c; c = c->next)
		if (c->id == id && !c->dead)
			return c;
	return NULL;
}

/* Closing marks the client dead and stops its I/O; the memory goes in
 * rtd_client_reap() after the loop's batch of events, so a pointer held
 * by a caller up the stack (a handler broadcasting an event that cuts a
 * slow reader off) stays valid until then. */
void rtd_client_close(struct rtd_client *c, const char *why)
{
	struct rtd *d = c->d;

	if (c->dead)
		return;
	rt_log(LOG_INFO, "client %llu (pid %d) closed: %s",
	       (unsigned long long)c->id, (int)c->pid, why);
	epoll_ctl(d->epfd, EPOLL_CTL_DEL, c->fd, NULL);
	close(c->fd);
	c->fd = -1;
	c->dead = 1;
	d->n_clients--;
	d->n_dead++;
	/* Nobody will read what its queued calls would compute. */
	rtd_dispatch_cancel(d, c->id);
}

void rtd_client_reap(struct rtd *d)
{
	struct rtd_client *c, *next;

	if (!d->n_dead)
		return;
	for (c = d->clients; c; c = next) {
		next = c->next;
		if (!c->dead)
			continue;
		if (c->prev)
			c->prev->next = c->next;
		else
			d->clients = c->next;
		if (c->next)
			c->next->prev = c->prev;
		rt_framer_clear(&c->in);
		free(c->out);
		free(c);
	}
	d->n_dead = 0;
}

/* ---- output ---- */

static int set_events(struct rtd_client *c, uint32_t ev)
{
	if (c->dead)
		return -ECONNRESET;
	if (ev == c->events)
		return 0;
	c->events = ev;
	return rtd_watch(c->d, c->fd, &c->src, ev, 1);
}

static uint32_t wanted_events(const struct rtd_client *c)
{
	uint32_t ev = 0;

	if (!c->paused && !c->closing && !c->eof && !backlogged(c))
		ev |= EPOLLIN;
	if (c->out_len > c->out_off)
		ev |= EPOLLOUT;
	return ev;
}

/* Writes what is queued. 0, or -ECONNRESET when c was closed. */
static int flush_out(struct rtd_client *c)
{
	while (c->out_off < c->out_len) {
		ssize_t n = send(c->fd, c->out + c->out_off,
				 c->out_len - c->out_off, MSG_NOSIGNAL);

		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0 && errno == EAGAIN)
			break;
		if (n <= 0) {
			rtd_client_close(c, n < 0 ? strerror(errno) : "write failed");
			return -ECONNRESET;
		}
		c->out_off += (size_t)n;
		c->out_moved_us = rtd_now_us();
	}
	if (c->out_off == c->out_len)
		c->out_off = c->out_len = 0;
	if (c->closing && c->out_len == 0) {
		rtd_client_close(c, "after its error");
		return -ECONNRESET;
	}
	if (rtd_client_settle(c) < 0)
		return -ECONNRESET;
	/* Lines held back while the queue was full run now it drained. */
	if (!backlogged(c) && run_lines(c) < 0)
		return -ECONNRESET;
	return set_events(c, wanted_events(c));
}

int rtd_client_settle(struct rtd_client *c)
{
	if (c->eof && !c->paused && !c->inflight && c->out_len == c->out_off) {
		rtd_client_close(c, "end of stream");
		return -ECONNRESET;
	}
	return 0;
}

static int queue_bytes(struct rtd_client *c, const char *line, size_t len)
{
	size_t queued = c->out_len - c->out_off;

	/* One message bigger than the cap still goes to a client that keeps
	 * up (nothing queued); a client that does not is cut off. */
	if (!queued)
		c->out_moved_us = rtd_now_us();
	if (queued && queued + len > c->d->cfg.client_out_bytes) {
		rt_log(LOG_WARNING, "client %llu (pid %d) stopped reading: %zu bytes queued, cap %zu",
		       (unsigned long long)c->id, (int)c->pid, queued,
		       c->d->cfg.client_out_bytes);
		rtd_client_close(c, "output queue over client_out_bytes");
		return -ECONNRESET;
	}
	if (c->out_off && c->out_off >= c->out_len / 2) {
		memmove(c->out, c->out + c->out_off, queued);
		c->out_off = 0;
		c->out_len = queued;
	}
	if (c->out_len + len > c->out_cap) {
		size_t cap = c->out_cap ? c->out_cap : 4096;
		char *p;

		while (cap < c->out_len + len)
			cap *= 2;
		p = realloc(c->out, cap);
		if (!p) {
			rtd_client_close(c, "out of memory for its output");
			return -ECONNRESET;
		}
		c->out = p;
		c->out_cap = cap;
	}
	memcpy(c->out + c->out_len, line, len);
	c->out_len += len;
	return 0;
}

int rtd_client_send(struct rtd_client *c, const char *line, size_t len)
{
	if (c->dead)
		return -ECONNRESET;
	if (c->out_len == c->out_off) {
		/* Fast path: straight to the socket, queue the rest. */
		ssize_t n = send(c->fd, line, len, MSG_NOSIGNAL | MSG_DONTWAIT);

		if (n < 0 && errno != EAGAIN && errno != EINTR) {
			rtd_client_close(c, strerror(errno));
			return -ECONNRESET;
		}
		if (n > 0) {
			line += n;
			len -= (size_t)n;
		}
		if (len == 0)
			return c->closing ? flush_out(c) : 0;
	}
	if (queue_bytes(c, line, len) < 0)
		return -ECONNRESET;
	return set_events(c, wanted_events(c));
}

int rtd_client_send_owned(struct rtd_client *c, char *line, size_t len)
{
	int r = rtd_client_send(c, line, len);

	free(line);
	return r;
}

/* ---- input ---- */

/* One -32007 error (id null) naming limit, then the connection closes
 * once it is written (or CLOSE_GRACE_US passed). 0 or -ECONNRESET. */
static int cut_off(struct rtd_client *c, struct rt_rpc_err *err,
		   const char *why)
{
	char *line = NULL;
	size_t len;

	c->closing = 1;
	c->closing_since_us = rtd_now_us();
	if (rt_rpc_error_line(NULL, RT_ETOOBIG, err, &line, &len) < 0) {
		rt_rpc_err_clear(err);
		rtd_client_close(c, why);
		return -ECONNRESET;
	}
	rt_rpc_err_clear(err);
	return rtd_client_send_owned(c, line, len) < 0 ? -ECONNRESET :
		flush_out(c);
}

/* The line cap. */
static int over_limit(struct rtd_client *c)
{
	struct rt_rpc_err err = { 0 };

	rt_rpc_err_limit(&err, "max_line_bytes", c->d->cfg.max_line_bytes,
			 (uint64_t)c->d->cfg.max_line_bytes + 1);
	rt_rpc_err_msg(&err, RT_ETOOBIG, "line longer than %zu bytes",
		       c->d->cfg.max_line_bytes);
	rt_log(LOG_WARNING, "client %llu (pid %d) sent a line over %zu bytes: closing it",
	       (unsigned long long)c->id, (int)c->pid, c->d->cfg.max_line_bytes);
	return cut_off(c, &err, "line over max_line_bytes");
}

/* A time limit (first_request_s, partial_line_s): data {limit, max,
 * value} in seconds. */
static void timed_out(struct rtd_client *c, const char *limit, double max_s,
		      double waited_s, const char *what)
{
	struct rt_rpc_err err = { 0 };

	rt_rpc_err_msg(&err, RT_ETOOBIG, "limit exceeded: %s is %.3g s: %s",
		       limit, max_s, what);
	rt_rpc_err_data(&err, "limit", json_string(limit));
	rt_rpc_err_data(&err, "max", json_real(max_s));
	rt_rpc_err_data(&err, "value", json_real(waited_s));
	rt_log(LOG_WARNING, "client %llu (pid %d uid %u): %s after %.3g s: closing it",
	       (unsigned long long)c->id, (int)c->pid, (unsigned)c->uid, what,
	       waited_s);
	cut_off(c, &err, limit);
}

/* Runs the complete lines held, until paused. 0 or -ECONNRESET. */
static int run_lines(struct rtd_client *c)
{
	const char *line;
	size_t len;
	int r;

	while (!c->paused && !c->closing && !c->dead && !backlogged(c)) {
		r = rt_framer_next(&c->in, &line, &len);
		if (r == 0)
			return 0;
		if (r == RT_ETOOBIG)
			return over_limit(c);
		c->requested = 1;
		if (rtd_dispatch_line(c, line, len) < 0)
			return -ECONNRESET;
	}
	return 0;
}

/* When the partial line began, for partial_line_s: now when this read
 * ended a line (the rest is a new one) or started one. */
static void note_partial(struct rtd_client *c, int ended_one)
{
	if (!rt_framer_partial(&c->in))
		c->line_begun_us = 0;
	else if (ended_one || !c->line_begun_us)
		c->line_begun_us = rtd_now_us();
}

/* Request bytes held for all clients: their framers' buffers and the
 * line copies waiting on rt-parse. O(clients). */
static size_t input_bytes(const struct rtd *d)
{
	size_t n = d->parse_bytes;

	for (const struct rtd_client *c = d->clients; c; c = c->next)
		n += c->in.cap;
	return n;
}

/* max_input_bytes: the whole daemon's, so 64 connections each sending a
 * line just under max_line_bytes cannot take 4 GiB. The one that would
 * grow a big line (past RTD_PARSE_OFF_LOOP) past the budget is cut; small
 * lines always get through. 1 when c was cut. */
static int over_budget(struct rtd_client *c)
{
	struct rt_rpc_err err = { 0 };
	size_t held;

	if (rt_framer_partial(&c->in) <= RTD_PARSE_OFF_LOOP ||
	    (held = input_bytes(c->d)) <= c->d->cfg.max_input_bytes)
		return 0;
	rt_rpc_err_limit(&err, "max_input_bytes", c->d->cfg.max_input_bytes, held);
	rt_rpc_err_msg(&err, RT_ETOOBIG, "limit exceeded: max_input_bytes is %zu: the server holds %zu bytes of requests",
		       c->d->cfg.max_input_bytes, held);
	rt_log(LOG_WARNING, "client %llu (pid %d uid %u): its line would take the requests held past max_input_bytes (%zu): closing it",
	       (unsigned long long)c->id, (int)c->pid, (unsigned)c->uid,
	       c->d->cfg.max_input_bytes);
	cut_off(c, &err, "max_input_bytes");
	return 1;
}

/* Reads what is there (bounded). 1 at EOF, 0, or -ECONNRESET. */
static int read_some(struct rtd_client *c)
{
	for (int i = 0; i < READS_PER_WAKE; i++) {
		size_t line_start;
		char *p;
		ssize_t n;
		int r;

		if (over_budget(c))
			return c->dead ? -ECONNRESET : 0;
		r = rt_framer_space(&c->in, READ_CHUNK, &p);

		if (r == RT_ETOOBIG)
			return 0;	/* run_lines answers and closes */
		if (r < 0) {
			rtd_client_close(c, "out of memory for its input");
			return -ECONNRESET;
		}
		n = read(c->fd, p, READ_CHUNK);
		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0 && errno == EAGAIN)
			return 0;
		if (n <= 0)
			return 1;
		line_start = c->in.line_start;
		if (rt_framer_commit(&c->in, (size_t)n) == RT_ETOOBIG)
			return 0;
		note_partial(c, line_start != c->in.line_start);
		if ((size_t)n < READ_CHUNK)
			return 0;
	}
	return 0;
}

void rtd_client_io(struct rtd_client *c, uint32_t events)
{
	int eof = 0;

	if (c->dead)
		return;
	if (events & EPOLLOUT) {
		if (flush_out(c) < 0)
			return;
	}
	if ((events & (EPOLLIN | EPOLLHUP | EPOLLERR)) && !c->paused &&
	    !c->closing && !c->eof) {
		eof = read_some(c);
		if (eof < 0)
			return;
		if (run_lines(c) < 0)
			return;
	}
	if ((events & EPOLLERR) || ((events & EPOLLHUP) && !(events & EPOLLIN))) {
		rtd_client_close(c, "hang-up");
		return;
	}
	if (eof) {
		/* Replies still owed (a long call, a save) go out first. */
		c->eof = 1;
		if (rtd_client_settle(c) == 0)
			set_events(c, wanted_events(c));
	}
}

void rtd_client_resume(struct rtd_client *c)
{
	char *p;

	if (c->dead)
		return;
	c->paused = 0;
	/* Its partial line waited for us, not the other way round. */
	if (c->line_begun_us)
		c->line_begun_us = rtd_now_us();
	if (run_lines(c) < 0)
		return;
	/* After a huge line, an idle client must not keep its buffer (and
	 * its share of max_input_bytes): asking for room compacts the
	 * framer and gives an emptied big buffer back. */
	if (c->in.cap > RTD_PARSE_OFF_LOOP)
		(void)rt_framer_space(&c->in, 1, &p);
	set_events(c, wanted_events(c));
}

/* A connection that holds a slot without using it: no complete line
 * within first_request_s of connecting, or a line begun partial_line_s
 * ago and still not ended (only while we read it: a paused or
 * backlogged client's line waits for us). */
static void check_idle(struct rtd_client *c, int64_t now_us)
{
	const struct rtd_config *cfg = &c->d->cfg;
	double age_s = (double)(now_us - c->connected_us) / 1e6;
	double line_s = (double)(now_us - c->line_begun_us) / 1e6;

	if (c->closing)
		return;
	if (!c->requested && age_s > cfg->first_request_s)
		timed_out(c, "first_request_s", cfg->first_request_s, age_s,
			  "no complete request since it connected");
	else if (c->line_begun_us && !c->paused && !backlogged(c) &&
		 line_s > cfg->partial_line_s)
		timed_out(c, "partial_line_s", cfg->partial_line_s, line_s,
			  "a line begun and not ended");
}

void rtd_client_tick(struct rtd *d, int64_t now_us)
{
	struct rtd_client *c, *next;

	int64_t stall_us = (int64_t)(d->cfg.client_stall_s * 1e6);

	/* A client told to go that never reads its error goes anyway; one
	 * that takes nothing of its output for client_stall_s goes too. */
	for (c = d->clients; c; c = next) {
		next = c->next;
		if (c->dead)
			continue;
		if (c->closing && now_us - c->closing_since_us > CLOSE_GRACE_US)
			rtd_client_close(c, "did not read its error in time");
		else if (c->out_len > c->out_off &&
			 now_us - c->out_moved_us > stall_us) {
			rt_log(LOG_WARNING, "client %llu (pid %d) stopped reading: %zu bytes untaken for %.3g s",
			       (unsigned long long)c->id, (int)c->pid,
			       c->out_len - c->out_off, d->cfg.client_stall_s);
			rtd_client_close(c, "output untaken for client_stall_s");
		} else {
			check_idle(c, now_us);
		}
	}
}
