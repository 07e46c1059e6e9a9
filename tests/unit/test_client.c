/* test_client.c: libretime-client against a scripted fake server in this
 * process (a thread on a Unix socket in a temporary directory): hello,
 * replies split across writes, events queued during calls and delivered
 * after, remote errors with data, timeouts with a late reply skipped,
 * EOF mid-call, replies over the line limit, malformed replies, refused
 * hello, the params each wrapper sends, a big request while the server
 * floods events (no deadlock), and the default socket path. Protocol-level
 * only: the real daemon is tests/integration/'s. */
#include <errno.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>

#include <jansson.h>

#include "client/lib/retime.h"

/* ---- the fake server ---- */

struct fake;
typedef void (*script_fn)(struct fake *f, int fd);

struct fake {
	char		dir[64];
	char		path[108];
	int		lfd;
	pthread_t	th;
	script_fn	script;
	char		failure[256];	/* what the script saw go wrong */
	json_t		*seen;		/* params of each request, in order */
	char		buf[1 << 16];	/* bytes read, not yet a line */
	size_t		n;
};

static void fake_fail(struct fake *f, const char *fmt, ...)
{
	va_list ap;

	if (f->failure[0])
		return;
	va_start(ap, fmt);
	vsnprintf(f->failure, sizeof(f->failure), fmt, ap);
	va_end(ap);
}

static void sleep_ms(int ms)
{
	struct timespec ts = { ms / 1000, (long)(ms % 1000) * 1000000 };

	nanosleep(&ts, NULL);
}

static void send_str(int fd, const char *s)
{
	size_t n = strlen(s);

	while (n > 0) {
		ssize_t w = send(fd, s, n, MSG_NOSIGNAL);

		if (w <= 0)
			return;
		s += w;
		n -= (size_t)w;
	}
}

/* The next request (lines up to 16 MiB, read through a heap buffer when
 * longer than f->buf). NULL at EOF. Records its params in f->seen. */
static json_t *next_request(struct fake *f, int fd)
{
	size_t cap = 1 << 16, len = f->n;
	char *line = malloc(cap), *lf;
	json_t *j;

	memcpy(line, f->buf, f->n);
	while (!(lf = memchr(line, '\n', len))) {
		ssize_t r;

		if (len == cap)
			line = realloc(line, cap *= 2);
		r = read(fd, line + len, cap - len);
		if (r <= 0) {
			free(line);
			return NULL;
		}
		len += (size_t)r;
	}
	f->n = len - (size_t)(lf + 1 - line);
	if (f->n > sizeof(f->buf))
		fake_fail(f, "pipelined data beyond the test's buffer");
	memcpy(f->buf, lf + 1, f->n < sizeof(f->buf) ? f->n : sizeof(f->buf));
	j = json_loadb(line, (size_t)(lf - line), 0, NULL);
	free(line);
	if (!j)
		fake_fail(f, "the client sent a line that is not JSON");
	else
		json_array_append(f->seen, json_object_get(j, "params") ?
				  json_object_get(j, "params") : json_null());
	return j;
}

/* Reads a request, checks its method, returns its id as JSON text. */
static char *expect(struct fake *f, int fd, const char *method)
{
	json_t *j = next_request(f, fd);
	const char *m = json_string_value(json_object_get(j, "method"));
	char *id;

	if (!j) {
		fake_fail(f, "EOF waiting for '%s'", method);
		return strdup("null");
	}
	if (!m || strcmp(m, method))
		fake_fail(f, "expected '%s', got '%s'", method, m ? m : "?");
	if (strcmp(json_string_value(json_object_get(j, "jsonrpc")), "2.0"))
		fake_fail(f, "jsonrpc is not 2.0");
	id = json_dumps(json_object_get(j, "id"), JSON_ENCODE_ANY);
	json_decref(j);
	return id;
}

static void reply(int fd, const char *id, const char *result)
{
	char line[4096];

	snprintf(line, sizeof(line), "{\"jsonrpc\":\"2.0\",\"id\":%s,\"result\":%s}\n",
		 id, result);
	send_str(fd, line);
}

static void reply_error(int fd, const char *id, int code, const char *msg,
			const char *data)
{
	char line[4096];

	snprintf(line, sizeof(line),
		 "{\"jsonrpc\":\"2.0\",\"id\":%s,\"error\":{\"code\":%d,\"message\":\"%s\"%s%s}}\n",
		 id, code, msg, data ? ",\"data\":" : "", data ? data : "");
	send_str(fd, line);
}

#define HELLO_RESULT "{\"protocol\":1,\"server\":\"fake 0\",\"capabilities\":[\"takes\",\"events.signal\"],\"limits\":{}}"

static void do_hello(struct fake *f, int fd)
{
	char *id = expect(f, fd, "hello");

	reply(fd, id, HELLO_RESULT);
	free(id);
}

static void *fake_main(void *arg)
{
	struct fake *f = arg;
	int fd = accept(f->lfd, NULL, NULL);

	if (fd < 0) {
		fake_fail(f, "accept: %s", strerror(errno));
		return NULL;
	}
	f->script(f, fd);
	close(fd);
	return NULL;
}

static void fake_start(struct fake *f, script_fn script)
{
	struct sockaddr_un sa = { .sun_family = AF_UNIX };

	memset(f, 0, sizeof(*f));
	snprintf(f->dir, sizeof(f->dir), "/tmp/rt-test-client.XXXXXX");
	assert_non_null(mkdtemp(f->dir));
	snprintf(f->path, sizeof(f->path), "%s/s.sock", f->dir);
	snprintf(sa.sun_path, sizeof(sa.sun_path), "%s", f->path);
	f->lfd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	assert_true(f->lfd >= 0);
	assert_int_equal(bind(f->lfd, (struct sockaddr *)&sa, sizeof(sa)), 0);
	assert_int_equal(listen(f->lfd, 4), 0);
	f->script = script;
	f->seen = json_array();
	assert_int_equal(pthread_create(&f->th, NULL, fake_main, f), 0);
}

/* Waits for the script to end (the client has gone). */
static void fake_join(struct fake *f)
{
	pthread_join(f->th, NULL);
}

/* Removes the socket and fails the test with what the script saw go
 * wrong. After fake_join(). */
static void fake_cleanup(struct fake *f)
{
	close(f->lfd);
	unlink(f->path);
	rmdir(f->dir);
	json_decref(f->seen);
	if (f->failure[0])
		fail_msg("fake server: %s", f->failure);
}

static void fake_stop(struct fake *f)
{
	fake_join(f);
	fake_cleanup(f);
}

static rt_client *connect_to(struct fake *f, size_t max_line, size_t max_events)
{
	struct rt_client_opts o = { .socket_path = f->path, .client_name = "test",
				    .timeout_ms = 5000, .max_line_bytes = max_line,
				    .max_events = max_events };
	struct rt_client_error err = { 0 };
	rt_client *c = NULL;
	int r = rt_client_connect(&o, &c, &err);

	if (r < 0)
		fail_msg("connect: %s (%d)", err.message, r);
	rt_client_error_clear(&err);
	return c;
}

/* ---- scripts and tests ---- */

static void s_split_reply(struct fake *f, int fd)
{
	char *id;

	do_hello(f, fd);
	id = expect(f, fd, "status");
	send_str(fd, "{\"jsonrpc\":\"2.0\",\"method\":\"event.health\",\"params\":{\"reason\":\"fps_low\"}}\r\n{\"jsonrpc\":\"2.0\",\"id\":");
	sleep_ms(30);
	send_str(fd, id);
	sleep_ms(30);
	send_str(fd, ",\"result\":{\"uptime_s\":1.5,\"clients\":1}}\n");
	free(id);
	next_request(f, fd);	/* EOF when the client goes */
}

static void hello_split_reply_and_events(void **state)
{
	struct fake f;
	rt_client *c;
	json_t *st = NULL, *params = NULL;
	char *method = NULL;

	(void)state;
	fake_start(&f, s_split_reply);
	c = connect_to(&f, 0, 0);
	assert_string_equal(json_string_value(json_object_get(rt_client_server_info(c),
							      "server")), "fake 0");
	assert_int_equal(rt_client_has_capability(c, "events.signal"), 1);
	assert_int_equal(rt_client_has_capability(c, "retime"), 0);
	assert_int_equal(rt_client_status(c, &st, NULL), 0);
	assert_true(json_real_value(json_object_get(st, "uptime_s")) == 1.5);
	json_decref(st);
	/* The event that came before the reply waits in the queue. */
	assert_int_equal(rt_client_pending_events(c), 1);
	assert_int_equal(rt_client_next_event(c, 0, &method, &params), 1);
	assert_string_equal(method, "event.health");
	assert_string_equal(json_string_value(json_object_get(params, "reason")), "fps_low");
	free(method);
	json_decref(params);
	assert_int_equal(rt_client_next_event(c, 0, &method, &params), 0);
	/* hello said who we are and what we speak. */
	rt_client_free(c);
	assert_string_equal(json_string_value(json_object_get(json_array_get(f.seen, 0),
							      "client")), "test");
	assert_int_equal(json_integer_value(json_object_get(json_array_get(f.seen, 0),
							    "protocol")), 1);
	fake_stop(&f);
}

static void s_errors(struct fake *f, int fd)
{
	char *id;

	do_hello(f, fd);
	id = expect(f, fd, "take.get");
	reply_error(fd, id, -32001, "no such take 'zz'", "{\"id\":\"zz\"}");
	free(id);
	id = expect(f, fd, "take.stop");
	/* A null id answers the one request in flight (e.g. a parse error). */
	reply_error(fd, "null", -32700, "Parse error", NULL);
	free(id);
	next_request(f, fd);
}

static void remote_errors_carry_code_message_data(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *res = NULL;

	(void)state;
	fake_start(&f, s_errors);
	c = connect_to(&f, 0, 0);
	assert_int_equal(rt_client_take_get(c, "zz", 0, &res, &err), -EREMOTEIO);
	assert_null(res);
	assert_int_equal(err.code, -32001);
	assert_string_equal(err.message, "no such take 'zz'");
	assert_string_equal(json_string_value(json_object_get(err.data, "id")), "zz");
	assert_int_equal(rt_client_take_stop(c, &res, &err), -EREMOTEIO);
	assert_int_equal(err.code, -32700);
	assert_null(err.data);
	rt_client_error_clear(&err);
	assert_string_equal(rt_client_strerror(-EREMOTEIO), "the daemon answered with an error");
	rt_client_free(c);
	fake_stop(&f);
}

static void s_late(struct fake *f, int fd)
{
	char *id1, *id2, *idc;

	do_hello(f, fd);
	id1 = expect(f, fd, "take.list");
	sleep_ms(300);		/* the client gave up after 100 ms */
	reply(fd, id1, "{\"takes\":[]}");
	/* ... and said so: a cancel notification (no id) for it. */
	idc = expect(f, fd, "cancel");
	if (idc)
		fake_fail(f, "cancel has an id: %s", idc);
	free(idc);
	id2 = expect(f, fd, "status");
	reply(fd, id2, "{\"clients\":2}");
	free(id1);
	free(id2);
	next_request(f, fd);
}

static void timeout_then_late_reply_is_skipped(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *res = NULL;

	(void)state;
	fake_start(&f, s_late);
	c = connect_to(&f, 0, 0);
	assert_int_equal(rt_client_call(c, "take.list", NULL, 100, &res, &err), -ETIMEDOUT);
	assert_non_null(strstr(err.message, "take.list"));
	/* Still usable: the late reply is recognised by its id and dropped. */
	assert_int_equal(rt_client_status(c, &res, &err), 0);
	assert_int_equal(json_integer_value(json_object_get(res, "clients")), 2);
	json_decref(res);
	rt_client_error_clear(&err);
	rt_client_free(c);
	fake_stop(&f);
}

static void s_close_mid_call(struct fake *f, int fd)
{
	char *id;

	do_hello(f, fd);
	id = expect(f, fd, "status");
	free(id);
	/* closes without answering */
}

static void eof_mid_call_breaks_the_connection(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *res = NULL;

	(void)state;
	fake_start(&f, s_close_mid_call);
	c = connect_to(&f, 0, 0);
	assert_int_equal(rt_client_status(c, &res, &err), -ECONNRESET);
	assert_non_null(strstr(err.message, "closed"));
	fake_stop(&f);
	/* Later calls fail at once, and writing to the closed socket does
	 * not raise SIGPIPE. */
	assert_int_equal(rt_client_status(c, &res, &err), -ENOTCONN);
	assert_int_equal(rt_client_dispatch(c, 0), -ECONNRESET);
	rt_client_error_clear(&err);
	rt_client_free(c);
}

static void s_long_reply(struct fake *f, int fd)
{
	char *id, *big = malloc(8192);

	do_hello(f, fd);
	id = expect(f, fd, "status");
	memset(big, 'x', 8191);
	big[8191] = '\0';
	send_str(fd, "{\"jsonrpc\":\"2.0\",\"id\":");
	send_str(fd, id);
	send_str(fd, ",\"result\":\"");
	send_str(fd, big);
	send_str(fd, "\"}\n");
	free(big);
	free(id);
	next_request(f, fd);
}

static void reply_over_the_line_limit(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *res = NULL;

	(void)state;
	fake_start(&f, s_long_reply);
	c = connect_to(&f, 4096, 0);
	assert_int_equal(rt_client_status(c, &res, &err), -EMSGSIZE);
	assert_non_null(strstr(err.message, "4096"));
	assert_int_equal(rt_client_status(c, &res, &err), -ENOTCONN);
	rt_client_error_clear(&err);
	rt_client_free(c);
	fake_stop(&f);
}

static void s_garbage(struct fake *f, int fd)
{
	char *id;

	do_hello(f, fd);
	id = expect(f, fd, "status");
	send_str(fd, "this is not json\n");
	free(id);
	next_request(f, fd);
}

static void malformed_reply_is_eproto(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *res = NULL;

	(void)state;
	fake_start(&f, s_garbage);
	c = connect_to(&f, 0, 0);
	assert_int_equal(rt_client_status(c, &res, &err), -EPROTO);
	assert_non_null(strstr(err.message, "malformed"));
	rt_client_error_clear(&err);
	rt_client_free(c);
	fake_stop(&f);
}

static void s_refuse_hello(struct fake *f, int fd)
{
	char *id = expect(f, fd, "hello");

	reply_error(fd, id, -32010, "unsupported protocol 1",
		    "{\"requested\":1,\"supported\":[2]}");
	free(id);
}

static void s_wrong_protocol(struct fake *f, int fd)
{
	char *id = expect(f, fd, "hello");

	reply(fd, id, "{\"protocol\":2,\"server\":\"future\"}");
	free(id);
}

static void hello_refused_or_disagreeing(void **state)
{
	struct rt_client_error err = { 0 };
	struct rt_client_opts o = { .timeout_ms = 2000 };
	struct fake f;
	rt_client *c = NULL;

	(void)state;
	fake_start(&f, s_refuse_hello);
	o.socket_path = f.path;
	assert_int_equal(rt_client_connect(&o, &c, &err), -EREMOTEIO);
	assert_null(c);
	assert_int_equal(err.code, -32010);
	assert_int_equal(json_array_size(json_object_get(err.data, "supported")), 1);
	fake_stop(&f);
	fake_start(&f, s_wrong_protocol);
	o.socket_path = f.path;
	assert_int_equal(rt_client_connect(&o, &c, &err), -EPROTO);
	assert_null(c);
	fake_stop(&f);
	/* Nobody listening. */
	o.socket_path = "/nonexistent/retimed.sock";
	assert_int_equal(rt_client_connect(&o, &c, &err), -ENOENT);
	assert_non_null(strstr(err.message, "is retimed running"));
	rt_client_error_clear(&err);
}

/* Answers every request with {} and records its params. */
static void s_record_params(struct fake *f, int fd)
{
	json_t *j;

	do_hello(f, fd);
	while ((j = next_request(f, fd))) {
		char *id = json_dumps(json_object_get(j, "id"), JSON_ENCODE_ANY);
		const char *m = json_string_value(json_object_get(j, "method"));

		if (!strcmp(m, "subscribe") || !strcmp(m, "unsubscribe"))
			reply(fd, id, "{\"subscribed\":[\"take\",\"signal\"]}");
		else if (!strcmp(m, "take.export"))
			reply(fd, id, "{\"csv\":\"t,s\\n0,1\\n\",\"meta\":{\"id\":\"a\"}}");
		else
			reply(fd, id, "{\"take\":{\"id\":\"a\"},\"deleted\":\"a\"}");
		free(id);
		json_decref(j);
	}
}

static void expect_seen(struct fake *f, size_t i, const char *want)
{
	json_t *w = json_loads(want, 0, NULL);
	json_t *got = json_array_get(f->seen, i);
	char *text = json_dumps(got, JSON_COMPACT | JSON_ENCODE_ANY);

	assert_non_null(w);
	if (!json_equal(w, got))
		fail_msg("request %zu: params %s, expected %s", i, text, want);
	free(text);
	json_decref(w);
}

static void wrappers_send_only_what_is_given(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *take = NULL, *sig, *curves, *meta = NULL;
	double at0 = 1, t[] = { 0, 0.5 }, v[] = { 1, 2 };
	int64_t us = 123456;
	int yes = 1;
	unsigned mask = 0;
	char *csv = NULL;
	const char *chans[] = { "location Z" };

	(void)state;
	fake_start(&f, s_record_params);
	c = connect_to(&f, 0, 0);
	/* 1 */ assert_int_equal(rt_client_take_start(c, &(struct rt_client_take_start){
		.role = "new", .name = "x", .frame_at_t0 = &at0 }, &take, &err), 0);
	assert_string_equal(json_string_value(json_object_get(take, "id")), "a");
	json_decref(take);
	/* 2 */ assert_int_equal(rt_client_take_start(c, &(struct rt_client_take_start){
		.role = "reference", .name = "y", .playback_start_us = &us,
		.keep_frames = &yes }, NULL, &err), 0);
	sig = rt_client_signal_json(t, v, 2, NULL);
	/* 3 */ assert_int_equal(rt_client_correspond(c, &(struct rt_client_correspond){
		.ref = { .id = "r1" }, .new_ = { .signal = sig } }, NULL, &err), 0);
	/* Neither or both of id and signal: refused before sending. */
	assert_int_equal(rt_client_correspond(c, &(struct rt_client_correspond){
		.ref = { .id = "r1", .signal = sig }, .new_ = { .id = "n" } }, NULL, &err),
		-EINVAL);
	assert_non_null(strstr(err.message, "ref"));
	curves = json_pack("{s:i,s:[]}", "fps", 24, "curves");
	/* 4 */ assert_int_equal(rt_client_retime(c, &(struct rt_client_retime){
		.ref = { .id = "r1" }, .new_ = { .id = "n1" }, .curves = curves,
		.ref_frame_at_t0 = &at0, .channels = chans, .n_channels = 1,
		.amplitude = &yes },
		NULL, &err), 0);
	/* 5 */ assert_int_equal(rt_client_subscribe(c, RT_CLIENT_EV_TAKE | RT_CLIENT_EV_SIGNAL,
						     30, "left", &mask, &err), 0);
	assert_int_equal(mask, RT_CLIENT_EV_TAKE | RT_CLIENT_EV_SIGNAL);
	/* 6 */ assert_int_equal(rt_client_unsubscribe(c, 0, &mask, &err), 0);
	/* 7 */ assert_int_equal(rt_client_take_export(c, "a", &csv, &meta, &err), 0);
	assert_string_equal(csv, "t,s\n0,1\n");
	assert_string_equal(json_string_value(json_object_get(meta, "id")), "a");
	/* 8 */ assert_int_equal(rt_client_take_delete(c, "a", &err), 0);
	/* 9 */ assert_int_equal(rt_client_take_import(c, &(struct rt_client_take_import){
		.name = "i", .role = "new", .csv = "t,s\n" }, NULL, &err), 0);
	/* 10 */ assert_int_equal(rt_client_camera_set(c, &(struct rt_client_camera_set){
		.focus_lock = &yes }, NULL, &err), 0);
	/* 11: the live match preview's params; _ex gives the whole result */
	/* 11 */ assert_int_equal(rt_client_take_start_ex(c, &(struct rt_client_take_start){
		.role = "new", .name = "p" }, &(struct rt_client_preview){
		.ref = "r1", .column = "s_vy" }, &take, &err), 0);
	assert_string_equal(json_string_value(json_object_get(
		json_object_get(take, "take"), "id")), "a");
	json_decref(take);
	/* 12 */ assert_int_equal(rt_client_subscribe(c, RT_CLIENT_EV_MATCH, 0, NULL,
						      NULL, &err), 0);
	free(csv);
	json_decref(meta);
	json_decref(sig);
	json_decref(curves);
	rt_client_error_clear(&err);
	rt_client_free(c);
	fake_join(&f);
	expect_seen(&f, 1, "{\"role\":\"new\",\"name\":\"x\",\"frame_at_t0\":1.0}");
	expect_seen(&f, 2, "{\"role\":\"reference\",\"name\":\"y\",\"playback_start_us\":123456,\"keep_frames\":true}");
	expect_seen(&f, 3, "{\"ref\":\"r1\",\"new\":{\"t\":[0.0,0.5],\"s\":[1.0,2.0]}}");
	expect_seen(&f, 4, "{\"ref\":\"r1\",\"new\":\"n1\",\"curves\":{\"fps\":24,\"curves\":[]},"
		    "\"ref_frame_at_t0\":1.0,\"channels\":[\"location Z\"],\"amplitude\":true}");
	expect_seen(&f, 5, "{\"events\":[\"take\",\"signal\"],\"signal_rate_hz\":30.0,\"roi\":\"left\"}");
	expect_seen(&f, 6, "{}");
	expect_seen(&f, 7, "{\"id\":\"a\"}");
	expect_seen(&f, 8, "{\"id\":\"a\"}");
	expect_seen(&f, 9, "{\"name\":\"i\",\"role\":\"new\",\"csv\":\"t,s\\n\"}");
	expect_seen(&f, 10, "{\"focus_lock\":true}");
	expect_seen(&f, 11, "{\"role\":\"new\",\"name\":\"p\",\"preview_ref\":\"r1\",\"preview_column\":\"s_vy\"}");
	expect_seen(&f, 12, "{\"events\":[\"match\"]}");
	assert_int_equal(json_array_size(f.seen), 13);
	fake_cleanup(&f);
}

/* Floods events before reading a big request: a client that only wrote
 * would deadlock with a server that only writes. */
static void s_flood(struct fake *f, int fd)
{
	const char *ev = "{\"jsonrpc\":\"2.0\",\"method\":\"event.signal\",\"params\":{\"t_s\":1,\"values\":{\"s\":0.5}}}\n";
	char *id;

	do_hello(f, fd);
	for (int i = 0; i < 40000; i++)
		send_str(fd, ev);
	id = expect(f, fd, "retime");
	reply(fd, id, "{\"ok\":true}");
	free(id);
	next_request(f, fd);
}

static void big_request_while_events_flood(void **state)
{
	struct rt_client_error err = { 0 };
	struct fake f;
	rt_client *c;
	json_t *curves, *keys, *res = NULL, *params;
	char *method;
	int seen = 0;

	(void)state;
	keys = json_array();
	for (int i = 0; i < 200000; i++)
		json_array_append_new(keys, json_pack("{s:i,s:f}", "t", i, "v", 0.25 * i));
	curves = json_pack("{s:i,s:[{s:s,s:o}]}", "fps", 24, "curves", "name", "x",
			   "keys", keys);
	fake_start(&f, s_flood);
	c = connect_to(&f, 0, 100);
	/* Megabytes both ways: slow under sanitizers on a loaded machine. */
	rt_client_set_timeout(c, 120000);
	assert_int_equal(rt_client_retime(c, &(struct rt_client_retime){
		.ref = { .id = "a" }, .new_ = { .id = "b" }, .curves = curves },
		&res, &err), 0);
	assert_true(json_is_true(json_object_get(res, "ok")));
	/* The queue kept the newest 100, the rest were counted. */
	assert_int_equal(rt_client_pending_events(c), 100);
	assert_int_equal(rt_client_events_dropped(c), 40000 - 100);
	while (rt_client_next_event(c, 0, &method, &params) == 1) {
		seen += !strcmp(method, "event.signal");
		free(method);
		json_decref(params);
	}
	assert_int_equal(seen, 100);
	json_decref(res);
	json_decref(curves);
	rt_client_error_clear(&err);
	rt_client_free(c);
	fake_stop(&f);
}

static void s_events_only(struct fake *f, int fd)
{
	do_hello(f, fd);
	send_str(fd, "{\"jsonrpc\":\"2.0\",\"method\":\"event.take\",\"params\":{\"state\":\"started\"}}\n"
		     "{\"jsonrpc\":\"2.0\",\"method\":\"event.take\",\"params\":{\"state\":\"saved\"}}\n");
	next_request(f, fd);
}

struct got {
	int	n;
	char	states[64];
};

static void on_ev(void *userdata, const char *method, const json_t *params)
{
	struct got *g = userdata;

	if (!strcmp(method, "event.take")) {
		strcat(g->states, json_string_value(json_object_get(params, "state")));
		strcat(g->states, ",");
	}
	g->n++;
}

static void dispatch_calls_back(void **state)
{
	struct got g = { 0 };
	struct fake f;
	rt_client *c;
	int r, total = 0;

	(void)state;
	fake_start(&f, s_events_only);
	c = connect_to(&f, 0, 0);
	rt_client_on_event(c, on_ev, &g);
	assert_true(rt_client_fd(c) >= 0);
	for (int i = 0; i < 20 && total < 2; i++) {
		r = rt_client_dispatch(c, 500);
		assert_true(r >= 0);
		total += r;
	}
	assert_int_equal(total, 2);
	assert_int_equal(g.n, 2);
	assert_string_equal(g.states, "started,saved,");
	/* Nothing more: a short wait returns 0. */
	assert_int_equal(rt_client_dispatch(c, 50), 0);
	rt_client_free(c);
	fake_stop(&f);
}

/* A daemon that stopped accepting: connect() must time out, not hang. */
static void connect_times_out_on_a_full_backlog(void **state)
{
	struct rt_client_opts o = { .timeout_ms = 200 };
	struct rt_client_error err = { 0 };
	struct sockaddr_un sa = { .sun_family = AF_UNIX };
	char dir[] = "/tmp/rt-test-backlog.XXXXXX";
	int lfd, fds[64], n = 0;
	rt_client *c = NULL;
	struct timespec t0, t1;

	(void)state;
	assert_non_null(mkdtemp(dir));
	snprintf(sa.sun_path, sizeof(sa.sun_path), "%s/s.sock", dir);
	lfd = socket(AF_UNIX, SOCK_STREAM, 0);
	assert_int_equal(bind(lfd, (struct sockaddr *)&sa, sizeof(sa)), 0);
	assert_int_equal(listen(lfd, 0), 0);
	/* Fill the backlog: connects that nobody accepts. */
	while (n < 64) {
		fds[n] = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0);
		if (connect(fds[n], (struct sockaddr *)&sa, sizeof(sa)) < 0) {
			assert_int_equal(errno, EAGAIN);
			close(fds[n]);
			break;
		}
		n++;
	}
	assert_true(n < 64);
	o.socket_path = sa.sun_path;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	assert_int_equal(rt_client_connect(&o, &c, &err), -ETIMEDOUT);
	clock_gettime(CLOCK_MONOTONIC, &t1);
	assert_null(c);
	assert_non_null(strstr(err.message, "within 200 ms"));
	assert_true(t1.tv_sec - t0.tv_sec < 3);
	for (int i = 0; i < n; i++)
		close(fds[i]);
	close(lfd);
	unlink(sa.sun_path);
	rmdir(dir);
	rt_client_error_clear(&err);
}

static void default_socket_resolution(void **state)
{
	char buf[256], dir[] = "/tmp/rt-test-xdg.XXXXXX", sock[300];
	FILE *fp;

	(void)state;
	assert_non_null(mkdtemp(dir));
	setenv("RETIMED_SOCKET", "/tmp/explicit.sock", 1);
	setenv("XDG_RUNTIME_DIR", dir, 1);
	assert_int_equal(rt_client_default_socket(buf, sizeof(buf)), 0);
	assert_string_equal(buf, "/tmp/explicit.sock");
	/* Empty means unset. */
	setenv("RETIMED_SOCKET", "", 1);
	assert_int_equal(rt_client_default_socket(buf, sizeof(buf)), 0);
	assert_string_equal(buf, "/run/retimed/retimed.sock");	/* no user socket yet */
	snprintf(sock, sizeof(sock), "%s/retimed.sock", dir);
	fp = fopen(sock, "w");
	assert_non_null(fp);
	fclose(fp);
	assert_int_equal(rt_client_default_socket(buf, sizeof(buf)), 0);
	assert_string_equal(buf, sock);
	unsetenv("RETIMED_SOCKET");
	unsetenv("XDG_RUNTIME_DIR");
	assert_int_equal(rt_client_default_socket(buf, sizeof(buf)), 0);
	assert_string_equal(buf, "/run/retimed/retimed.sock");
	assert_int_equal(rt_client_default_socket(buf, 8), -ENAMETOOLONG);
	unlink(sock);
	rmdir(dir);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(hello_split_reply_and_events),
		cmocka_unit_test(remote_errors_carry_code_message_data),
		cmocka_unit_test(timeout_then_late_reply_is_skipped),
		cmocka_unit_test(eof_mid_call_breaks_the_connection),
		cmocka_unit_test(reply_over_the_line_limit),
		cmocka_unit_test(malformed_reply_is_eproto),
		cmocka_unit_test(hello_refused_or_disagreeing),
		cmocka_unit_test(wrappers_send_only_what_is_given),
		cmocka_unit_test(big_request_while_events_flood),
		cmocka_unit_test(dispatch_calls_back),
		cmocka_unit_test(connect_times_out_on_a_full_backlog),
		cmocka_unit_test(default_socket_resolution),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
