/* client.c: libretime-client's connection: socket path resolution,
 * connect + hello, one synchronous call at a time with a deadline, and
 * the event queue (docs/protocol.md).
 *
 * The socket stays blocking (callers may poll it as they like); every
 * read and write here is MSG_DONTWAIT, after poll().
 * Layout: the socket feeds a line framer (protocol/framing.h) capped at
 * max_line_bytes; each line is parsed by rt_rpc_parse_reply(). A call
 * writes its request line while also draining what the daemon sends (so
 * a large request and a stream of events cannot deadlock), then reads
 * until the reply carrying its id. Events met on the way go to a ring of
 * at most max_events (oldest dropped, counted); replies with other ids
 * (late answers to timed-out calls) are dropped.
 * Costs: O(bytes) per call; poll() per wake-up; no threads. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "base/rt_time.h"
#include "client/lib/client_int.h"
#include "protocol/framing.h"
#include "protocol/rpc.h"

#define READ_CHUNK	((size_t)64 << 10)

/* ---- errors ---- */

void rt_client_error_clear(struct rt_client_error *err)
{
	if (!err)
		return;
	json_decref(err->data);
	memset(err, 0, sizeof(*err));
}

const char *rt_client_strerror(int r)
{
	if (r == -EREMOTEIO)
		return "the daemon answered with an error";
	if (r == -ENOTCONN)
		return "the connection to the daemon is broken";
	return rt_strerror(r);
}

int client_fail(struct rt_client_error *err, int r, const char *fmt, ...)
{
	va_list ap;

	if (!err)
		return r;
	json_decref(err->data);
	err->data = NULL;
	err->code = 0;
	va_start(ap, fmt);
	vsnprintf(err->message, sizeof(err->message), fmt, ap);
	va_end(ap);
	return r;
}

/* ---- time ---- */

/* timeout_ms < 0: no deadline (-1). */
static int64_t deadline_of(int timeout_ms)
{
	return timeout_ms < 0 ? -1 : rt_time_now_ms() + timeout_ms;
}

/* What to hand poll() for a deadline. */
static int wait_ms(int64_t deadline)
{
	int64_t left;

	if (deadline < 0)
		return -1;
	left = deadline - rt_time_now_ms();
	if (left <= 0)
		return 0;
	return left > 1000000000 ? 1000000000 : (int)left;
}

/* ---- socket path and connect ---- */

int rt_client_default_socket(char *buf, size_t size)
{
	const char *env = getenv("RETIMED_SOCKET");
	const char *xdg = getenv("XDG_RUNTIME_DIR");
	struct stat st;
	int n;

	if (env && *env)
		n = snprintf(buf, size, "%s", env);
	else {
		n = -1;
		if (xdg && *xdg) {
			n = snprintf(buf, size, "%s/retimed.sock", xdg);
			if (n >= 0 && (size_t)n < size && stat(buf, &st) < 0)
				n = -1;
		}
		if (n < 0)
			n = snprintf(buf, size, "%s", "/run/retimed/retimed.sock");
	}
	if (n < 0 || (size_t)n >= size)
		return -ENAMETOOLONG;
	return 0;
}

static const char *connect_hint(int r)
{
	switch (r) {
	case -ENOENT:
	case -ECONNREFUSED:
		return " (is retimed running? see $RETIMED_SOCKET)";
	case -EACCES:
	case -EPERM:
		return " (is this user in the retimed group?)";
	default:
		return "";
	}
}

/* A Unix socket's connect() fails with EAGAIN while the listener's
 * backlog is full (a daemon that stopped accepting): retried every 10 ms
 * until the deadline rather than blocking for ever. */
static int connect_until(int fd, const struct sockaddr_un *sa, int64_t deadline)
{
	for (;;) {
		struct pollfd p = { .fd = fd, .events = POLLOUT };
		int soerr = 0;
		socklen_t len = sizeof(soerr);

		if (connect(fd, (const struct sockaddr *)sa, sizeof(*sa)) == 0)
			return 0;
		if (errno == EINPROGRESS) {
			if (poll(&p, 1, wait_ms(deadline)) <= 0)
				return -ETIMEDOUT;
			if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &soerr, &len) < 0)
				return -errno;
			return -soerr;
		}
		if (errno != EAGAIN && errno != EINTR)
			return -errno;
		if (wait_ms(deadline) == 0)
			return -ETIMEDOUT;
		poll(NULL, 0, 10);
	}
}

static int open_socket(const char *path, int timeout_ms,
		       struct rt_client_error *err)
{
	struct sockaddr_un sa = { .sun_family = AF_UNIX };
	struct stat st;
	int fd, r;

	if (strlen(path) >= sizeof(sa.sun_path))
		return client_fail(err, -ENAMETOOLONG,
				"socket path too long (%zu bytes, at most %zu): %s",
				strlen(path), sizeof(sa.sun_path) - 1, path);
	memcpy(sa.sun_path, path, strlen(path) + 1);
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0)
		return client_fail(err, -errno, "socket: %s", strerror(errno));
	r = connect_until(fd, &sa, deadline_of(timeout_ms));
	/* Blocking again: callers may poll it; we use MSG_DONTWAIT. */
	if (r == 0 && fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK) < 0)
		r = -errno;
	if (r < 0) {
		close(fd);
		if (r == -ETIMEDOUT)
			return client_fail(err, r, "cannot connect to %s within %d ms (is retimed stuck?)",
					   path, timeout_ms);
		/* connect() says "refused" for a path that is no socket at
		 * all: say what it is instead of blaming the daemon. */
		if (r == -ECONNREFUSED && stat(path, &st) == 0 &&
		    !S_ISSOCK(st.st_mode))
			return client_fail(err, -ENOTSOCK, "cannot connect to %s: not a socket but a %s (see $RETIMED_SOCKET)",
					   path, S_ISDIR(st.st_mode) ? "directory" :
					   S_ISREG(st.st_mode) ? "regular file" : "FIFO or device");
		return client_fail(err, r, "cannot connect to %s: %s%s", path,
				strerror(-r), connect_hint(r));
	}
	return fd;
}

/* ---- the event queue ---- */

static int queue_event(rt_client *c, json_t *root)
{
	if (c->ev_cap == 0) {
		c->evq = calloc(c->max_events, sizeof(*c->evq));
		if (!c->evq)
			return -ENOMEM;
		c->ev_cap = c->max_events;
	}
	if (c->ev_n == c->ev_cap) {
		json_decref(c->evq[c->ev_head]);
		c->ev_head = (c->ev_head + 1) % c->ev_cap;
		c->ev_n--;
		c->dropped++;
	}
	c->evq[(c->ev_head + c->ev_n) % c->ev_cap] = json_incref(root);
	c->ev_n++;
	return 0;
}

/* The oldest queued event's root (the caller's reference now), or NULL. */
static json_t *pop_event(rt_client *c)
{
	json_t *root;

	if (c->ev_n == 0)
		return NULL;
	root = c->evq[c->ev_head];
	c->ev_head = (c->ev_head + 1) % c->ev_cap;
	c->ev_n--;
	return root;
}

/* ---- reading ---- */

/* Marks the connection unusable and says why. */
static int broken(rt_client *c, struct rt_client_error *err, int r,
		  const char *fmt, ...) __attribute__((format(printf, 4, 5)));
static int broken(rt_client *c, struct rt_client_error *err, int r,
		  const char *fmt, ...)
{
	va_list ap;

	c->broken = r;
	if (err) {
		json_decref(err->data);
		err->data = NULL;
		err->code = 0;
		va_start(ap, fmt);
		vsnprintf(err->message, sizeof(err->message), fmt, ap);
		va_end(ap);
	}
	return r;
}

/* One read into the framer: 1 (bytes, EOF seen in c->eof, or nothing
 * after a spurious wake-up: the caller loops on its deadline), <0. */
static int fill(rt_client *c, struct rt_client_error *err)
{
	char *p;
	ssize_t n;
	int r;

	r = rt_framer_space(&c->fr, READ_CHUNK, &p);
	if (r == RT_ETOOBIG)
		return broken(c, err, -EMSGSIZE,
			      "a reply from retimed is longer than the %zu-byte limit",
			      c->fr.max_line);
	if (r < 0)
		return client_fail(err, r, "out of memory");
	n = recv(c->fd, p, READ_CHUNK, MSG_DONTWAIT);
	if (n < 0) {
		if (errno == EAGAIN || errno == EINTR)
			return 1;
		if (errno == ECONNRESET) {
			c->eof = 1;
			return 1;
		}
		return broken(c, err, -errno, "reading from retimed: %s",
			      strerror(errno));
	}
	if (n == 0) {
		c->eof = 1;
		return 1;
	}
	if (rt_framer_commit(&c->fr, (size_t)n) < 0)
		return broken(c, err, -EMSGSIZE,
			      "a reply from retimed is longer than the %zu-byte limit",
			      c->fr.max_line);
	return 1;
}

/* Waits for readability until deadline, then fills: 1, 0 (timed out), <0. */
static int wait_fill(rt_client *c, int64_t deadline,
		     struct rt_client_error *err)
{
	struct pollfd p = { .fd = c->fd, .events = POLLIN };
	int r;

	r = poll(&p, 1, wait_ms(deadline));
	if (r < 0)
		return errno == EINTR ? 1 : client_fail(err, -errno, "poll: %s",
						     strerror(errno));
	if (r == 0)
		return 0;
	return fill(c, err);
}

static int is_our_reply(const struct rt_rpc_msg *m, int64_t want)
{
	if (want < 0)
		return 0;
	if (json_is_integer(m->id))
		return json_integer_value(m->id) == want;
	/* An error with a null id answers the line we sent last (parse
	 * error, over-limit): only one request is ever in flight. */
	return m->kind == RT_RPC_MSG_ERROR && json_is_null(m->id);
}

static int is_our_progress(const struct rt_rpc_msg *m, int64_t want)
{
	const json_t *p = json_object_get(m->root, "params");
	const json_t *id = json_object_get(p, "id");

	return want >= 0 &&
	       !strcmp(json_string_value(json_object_get(m->root, "method")) ?
		       json_string_value(json_object_get(m->root, "method")) : "",
		       "event.progress") &&
	       json_is_integer(id) && json_integer_value(id) == want;
}

/* Takes the complete lines: events queued, our reply (id want, -1 none)
 * moved to *ret and 1 returned, others dropped. 0 when no reply yet. */
static int take_lines(rt_client *c, int64_t want, struct rt_rpc_msg *ret,
		      struct rt_client_error *err)
{
	const char *line;
	size_t len;
	int r;

	while ((r = rt_framer_next(&c->fr, &line, &len)) == 1) {
		struct rt_fmt_err fe = { 0 };
		struct rt_rpc_msg m;

		r = rt_rpc_parse_reply(line, len, &m, &fe);
		if (r == -ENOMEM)
			return client_fail(err, r, "out of memory");
		if (r < 0)
			return broken(c, err, -EPROTO,
				      "malformed message from retimed: %s", fe.msg);
		if (m.kind == RT_RPC_MSG_EVENT && is_our_progress(&m, want)) {
			c->progress_seen = 1;
			if (c->progress_cb)
				c->progress_cb(c->progress_data,
					       json_object_get(m.root, "params"));
			rt_rpc_msg_clear(&m);
		} else if (m.kind == RT_RPC_MSG_EVENT) {
			r = queue_event(c, m.root);
			rt_rpc_msg_clear(&m);
			if (r < 0)
				return client_fail(err, r, "out of memory");
		} else if (is_our_reply(&m, want)) {
			*ret = m;
			return 1;
		} else {
			rt_rpc_msg_clear(&m);
		}
	}
	if (r < 0)
		return broken(c, err, -EMSGSIZE,
			      "a reply from retimed is longer than the %zu-byte limit",
			      c->fr.max_line);
	return 0;
}

/* ---- writing ---- */

/* Writes buf whole before deadline, reading meanwhile. 0; -EPIPE (the
 * daemon closed: its last words may be in the framer); -EAGAIN (nothing
 * written in time); -ETIMEDOUT (part of the line written: the stream is
 * then broken); <0. */
static int send_line(rt_client *c, const char *buf, size_t len,
		     int64_t deadline, struct rt_client_error *err)
{
	size_t off = 0;

	while (off < len) {
		struct pollfd p = { .fd = c->fd, .events = POLLOUT | POLLIN };
		ssize_t n;
		int r = poll(&p, 1, wait_ms(deadline));

		if (r < 0 && errno != EINTR)
			return client_fail(err, -errno, "poll: %s", strerror(errno));
		if (r == 0)
			return off ? -ETIMEDOUT : -EAGAIN;
		if (r < 0)
			continue;
		if ((p.revents & POLLIN) && (r = fill(c, err)) < 0)
			return r;
		if (c->eof)
			return -EPIPE;
		if (!(p.revents & (POLLOUT | POLLERR | POLLHUP)))
			continue;
		n = send(c->fd, buf + off, len - off,
			 MSG_NOSIGNAL | MSG_DONTWAIT);
		if (n < 0 && (errno == EAGAIN || errno == EINTR))
			continue;
		if (n < 0)
			return errno == EPIPE || errno == ECONNRESET ? -EPIPE
				: client_fail(err, -errno, "writing to retimed: %s",
					   strerror(errno));
		off += (size_t)n;
	}
	return 0;
}

/* ---- calls ---- */

static int remote_error(const struct rt_rpc_msg *m,
			struct rt_client_error *err)
{
	if (err) {
		json_decref(err->data);
		err->code = m->code;
		snprintf(err->message, sizeof(err->message), "%s", m->message);
		err->data = json_incref(m->data);
	}
	return -EREMOTEIO;
}

/* Best effort, a notification (no reply): the daemon stops call want if
 * it is a long one still running or queued. */
static void send_cancel(rt_client *c, int64_t want)
{
	json_t *p = json_pack("{s:I}", "id", (json_int_t)want);
	char *line = NULL;
	size_t len;

	/* The line takes p. */
	if (p && rt_rpc_notification_line("cancel", p, &line, &len) == 0 &&
	    send_line(c, line, len, deadline_of(100), NULL) == -ETIMEDOUT)
		c->broken = -ETIMEDOUT;	/* a part line: the stream is lost */
	free(line);
}

/* Reads until the reply with id want, the deadline or EOF. */
static int wait_reply(rt_client *c, const char *method, int64_t want,
		      int64_t deadline, int timeout_ms, struct rt_rpc_msg *ret,
		      struct rt_client_error *err)
{
	int r;

	for (;;) {
		c->progress_seen = 0;
		r = take_lines(c, want, ret, err);
		if (r != 0)
			return r;
		if (c->progress_seen)
			deadline = deadline_of(timeout_ms);
		if (c->eof)
			return broken(c, err, -ECONNRESET,
				      "retimed closed the connection (during '%s')",
				      method);
		r = wait_fill(c, deadline, err);
		if (r < 0)
			return r;
		if (r == 0) {
			send_cancel(c, want);
			return client_fail(err, -ETIMEDOUT,
					"no answer from retimed to '%s' within %d ms",
					method, timeout_ms);
		}
	}
}

int rt_client_call(rt_client *c, const char *method, json_t *params,
		   int timeout_ms, json_t **ret_result,
		   struct rt_client_error *err)
{
	struct rt_rpc_msg m;
	char *line = NULL;
	size_t len;
	json_t *id;
	int64_t want, deadline;
	int r;

	if (c->broken) {
		json_decref(params);
		return client_fail(err, -ENOTCONN,
				"the connection to retimed is broken (%s)",
				rt_client_strerror(c->broken));
	}
	if (timeout_ms == 0)
		timeout_ms = c->timeout_ms;
	want = c->next_id++;
	id = json_integer(want);
	r = id ? rt_rpc_request_line(id, method, params, &line, &len) : -ENOMEM;
	json_decref(id);
	if (!id)
		json_decref(params);
	if (r < 0)
		return client_fail(err, r, "cannot build the '%s' request: %s",
				method, rt_strerror(r));
	deadline = deadline_of(timeout_ms);
	r = send_line(c, line, len, deadline, err);
	free(line);
	if (r == -EAGAIN)
		return client_fail(err, -ETIMEDOUT,
				   "could not send '%s' to retimed within %d ms",
				   method, timeout_ms);
	if (r == -ETIMEDOUT)
		return broken(c, err, r,
			      "could not send all of '%s' to retimed within %d ms",
			      method, timeout_ms);
	if (r < 0 && r != -EPIPE) {
		c->broken = r;	/* err says why already */
		return r;
	}
	r = wait_reply(c, method, want, deadline, timeout_ms, &m, err);
	if (r < 0)
		return r;
	if (m.kind == RT_RPC_MSG_ERROR)
		r = remote_error(&m, err);
	else if (ret_result)
		*ret_result = json_incref(m.result);
	rt_rpc_msg_clear(&m);
	return r;
}

/* ---- connect, hello, free ---- */

static int hello(rt_client *c, const char *name, struct rt_client_error *err)
{
	json_t *res = NULL, *v;
	int r;

	r = rt_client_call(c, "hello",
			   json_pack("{s:s,s:i}", "client",
				     name ? name : "libretime-client",
				     "protocol", RT_CLIENT_PROTOCOL),
			   0, &res, err);
	if (r < 0)
		return r;
	v = json_object_get(res, "protocol");
	if (!json_is_object(res) || !json_is_integer(v) ||
	    json_integer_value(v) != RT_CLIENT_PROTOCOL) {
		json_decref(res);
		return broken(c, err, -EPROTO,
			      "retimed's hello does not agree on protocol %d",
			      RT_CLIENT_PROTOCOL);
	}
	c->hello = res;
	return 0;
}

int rt_client_connect(const struct rt_client_opts *o, rt_client **ret,
		      struct rt_client_error *err)
{
	struct rt_client_opts none = { 0 };
	char path[256];
	rt_client *c;
	int r;

	if (!o)
		o = &none;
	if (o->socket_path)
		r = snprintf(path, sizeof(path), "%s", o->socket_path) <
			    (int)sizeof(path) ? 0 : -ENAMETOOLONG;
	else
		r = rt_client_default_socket(path, sizeof(path));
	if (r < 0)
		return client_fail(err, r, "socket path too long");
	c = calloc(1, sizeof(*c));
	if (!c)
		return client_fail(err, -ENOMEM, "out of memory");
	c->timeout_ms = o->timeout_ms ? o->timeout_ms : RT_CLIENT_TIMEOUT_MS_DEFAULT;
	c->max_events = o->max_events ? o->max_events : RT_CLIENT_MAX_EVENTS_DEFAULT;
	c->next_id = 1;
	rt_framer_init(&c->fr, o->max_line_bytes ? o->max_line_bytes
						 : RT_CLIENT_MAX_LINE_DEFAULT);
	c->fd = open_socket(path, c->timeout_ms, err);
	if (c->fd < 0) {
		r = c->fd;
		c->fd = -1;
		rt_client_free(c);
		return r;
	}
	r = hello(c, o->client_name, err);
	if (r < 0) {
		rt_client_free(c);
		return r;
	}
	*ret = c;
	return 0;
}

void rt_client_free(rt_client *c)
{
	json_t *ev;

	if (!c)
		return;
	while ((ev = pop_event(c)))
		json_decref(ev);
	free(c->evq);
	rt_framer_clear(&c->fr);
	if (c->fd >= 0)
		close(c->fd);
	json_decref(c->hello);
	free(c);
}

const json_t *rt_client_server_info(const rt_client *c)
{
	return c->hello;
}

int rt_client_has_capability(const rt_client *c, const char *cap)
{
	json_t *caps = json_object_get(c->hello, "capabilities"), *v;
	size_t i;

	json_array_foreach(caps, i, v)
		if (json_is_string(v) && !strcmp(json_string_value(v), cap))
			return 1;
	return 0;
}

void rt_client_set_timeout(rt_client *c, int timeout_ms)
{
	c->timeout_ms = timeout_ms ? timeout_ms : RT_CLIENT_TIMEOUT_MS_DEFAULT;
}

/* ---- events ---- */

void rt_client_on_progress(rt_client *c, rt_client_progress_cb cb,
			   void *userdata)
{
	c->progress_cb = cb;
	c->progress_data = userdata;
}

void rt_client_on_event(rt_client *c, rt_client_event_cb cb, void *userdata)
{
	c->cb = cb;
	c->cb_data = userdata;
}

int rt_client_fd(const rt_client *c)
{
	return c->fd;
}

size_t rt_client_pending_events(const rt_client *c)
{
	return c->ev_n;
}

uint64_t rt_client_events_dropped(const rt_client *c)
{
	return c->dropped;
}

/* Queues what has arrived; waits up to timeout_ms when nothing is queued. */
static int pump(rt_client *c, int timeout_ms)
{
	struct rt_rpc_msg none;
	int64_t deadline = deadline_of(timeout_ms);
	int r;

	if (c->broken)
		return c->broken;
	for (;;) {
		r = take_lines(c, -1, &none, NULL);
		if (r < 0 || c->ev_n > 0)
			return r < 0 ? r : 0;
		if (c->eof) {
			c->broken = -ECONNRESET;
			return -ECONNRESET;
		}
		r = wait_fill(c, deadline, NULL);
		if (r <= 0)
			return r;
	}
}

int rt_client_dispatch(rt_client *c, int timeout_ms)
{
	json_t *ev;
	int r, n = 0;

	if (c->ev_n == 0 && (r = pump(c, timeout_ms)) < 0)
		return r;
	while ((ev = pop_event(c))) {
		json_t *m = json_object_get(ev, "method");

		if (c->cb)
			c->cb(c->cb_data, json_string_value(m),
			      json_object_get(ev, "params"));
		json_decref(ev);
		n++;
	}
	return n;
}

int rt_client_next_event(rt_client *c, int timeout_ms, char **ret_method,
			 json_t **ret_params)
{
	json_t *ev;
	char *m;
	int r;

	if (c->ev_n == 0 && (r = pump(c, timeout_ms)) < 0)
		return r;
	ev = pop_event(c);
	if (!ev)
		return 0;
	m = strdup(json_string_value(json_object_get(ev, "method")));
	if (!m) {
		json_decref(ev);
		return -ENOMEM;
	}
	*ret_method = m;
	*ret_params = json_incref(json_object_get(ev, "params"));
	json_decref(ev);
	return 1;
}
