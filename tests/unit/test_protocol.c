/* test_protocol.c: protocol/ without a socket: the line framer (split and
 * merged reads, CRLF, blank lines, the limit, a randomized reassembly
 * check), request parsing with every malformed kind mapped to its error
 * object while the parser stays usable, jansson's limits (nesting, huge
 * numbers), dispatch, the error map, params helpers, hello, and the client
 * side's reply parsing. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include <jansson.h>

#include "base/rt_err.h"
#include "protocol/framing.h"
#include "protocol/rpc.h"
#include "rt_test_data.h"

/* ---- framing ---- */

/* Takes every complete line into out (joined by '|'); returns the last
 * rt_framer_next() code (0 or RT_ETOOBIG). */
static int drain(struct rt_framer *f, char *out, size_t size)
{
	const char *line;
	size_t len;
	int r;

	while ((r = rt_framer_next(f, &line, &len)) == 1) {
		size_t used = strlen(out);

		assert_int_equal(strlen(line), len);	/* NUL-terminated */
		snprintf(out + used, size - used, "%s%s", used ? "|" : "", line);
	}
	return r;
}

static void framing_split_reads(void **state)
{
	const char *msg = "{\"jsonrpc\":\"2.0\",\"method\":\"status\"}\n";
	struct rt_framer f;
	char out[256] = "";

	(void)state;
	assert_int_equal(rt_framer_init(&f, 1024), 0);
	for (size_t i = 0; msg[i]; i++) {
		assert_int_equal(rt_framer_feed(&f, msg + i, 1), 0);
		assert_int_equal(drain(&f, out, sizeof(out)), 0);
		if (msg[i + 1])
			assert_string_equal(out, "");	/* nothing before LF */
	}
	assert_string_equal(out, "{\"jsonrpc\":\"2.0\",\"method\":\"status\"}");
	assert_int_equal(rt_framer_partial(&f), 0);
	rt_framer_clear(&f);
}

static void framing_many_lines_crlf_blank(void **state)
{
	const char *in = "a\nbb\r\n\n\r\n \t \nc\r\n  d \nlast-partial";
	struct rt_framer f;
	char out[256] = "";

	(void)state;
	assert_int_equal(rt_framer_init(&f, 64), 0);
	assert_int_equal(rt_framer_feed(&f, in, strlen(in)), 0);
	assert_int_equal(drain(&f, out, sizeof(out)), 0);
	/* CR dropped, blank lines skipped, inner spaces kept. */
	assert_string_equal(out, "a|bb|c|  d ");
	assert_int_equal(rt_framer_partial(&f), strlen("last-partial"));
	/* A CRLF split between reads is still one line end. */
	assert_int_equal(rt_framer_feed(&f, "\r", 1), 0);
	assert_int_equal(drain(&f, out, sizeof(out)), 0);
	assert_int_equal(rt_framer_feed(&f, "\n", 1), 0);
	assert_int_equal(drain(&f, out, sizeof(out)), 0);
	assert_string_equal(out, "a|bb|c|  d |last-partial");
	rt_framer_clear(&f);
}

static void framing_limit_exact_and_cr(void **state)
{
	struct rt_framer f;
	char out[256] = "";

	(void)state;
	assert_int_equal(rt_framer_init(&f, 8), 0);
	/* Exactly the limit, with and without CR, is fine. */
	assert_int_equal(rt_framer_feed(&f, "12345678\n", 9), 0);
	assert_int_equal(rt_framer_feed(&f, "abcdefgh\r", 9), 0);	/* CR may follow */
	assert_int_equal(rt_framer_feed(&f, "\n", 1), 0);
	assert_int_equal(drain(&f, out, sizeof(out)), 0);
	assert_string_equal(out, "12345678|abcdefgh");
	/* A ninth byte that is not the CR of a CRLF is over. */
	assert_int_equal(rt_framer_feed(&f, "ABCDEFGH\r", 9), 0);
	assert_int_equal(rt_framer_feed(&f, "x", 1), RT_ETOOBIG);
	assert_int_equal(drain(&f, out, sizeof(out)), RT_ETOOBIG);
	rt_framer_clear(&f);
}

static void framing_over_limit_is_sticky(void **state)
{
	struct rt_framer f;
	char out[256] = "", *p;

	(void)state;
	assert_int_equal(rt_framer_init(&f, 8), 0);
	/* Complete lines before the long one are still handed out. */
	assert_int_equal(rt_framer_feed(&f, "ok\nalso\n123456789\nafter\n", 24),
			 RT_ETOOBIG);
	assert_int_equal(drain(&f, out, sizeof(out)), RT_ETOOBIG);
	assert_string_equal(out, "ok|also");
	assert_int_equal(rt_framer_feed(&f, "x\n", 2), RT_ETOOBIG);
	assert_int_equal(rt_framer_space(&f, 16, &p), RT_ETOOBIG);
	assert_int_equal(drain(&f, out, sizeof(out)), RT_ETOOBIG);
	assert_string_equal(out, "ok|also");
	rt_framer_clear(&f);
	/* Detected while partial, before any LF. */
	assert_int_equal(rt_framer_init(&f, 8), 0);
	assert_int_equal(rt_framer_feed(&f, "12345", 5), 0);
	assert_int_equal(rt_framer_feed(&f, "6789", 4), RT_ETOOBIG);
	assert_int_equal(drain(&f, out, sizeof(out)), RT_ETOOBIG);
	rt_framer_clear(&f);
}

static void framing_long_line_not_stored(void **state)
{
	size_t chunk = 64 << 10, total = 16u << 20;
	char *junk = malloc(chunk);
	struct rt_framer f;
	int r = 0;

	(void)state;
	assert_non_null(junk);
	memset(junk, 'x', chunk);
	assert_int_equal(rt_framer_init(&f, 100000), 0);
	for (size_t sent = 0; sent < total && r == 0; sent += chunk)
		r = rt_framer_feed(&f, junk, chunk);
	assert_int_equal(r, RT_ETOOBIG);
	/* Cut at the limit: the buffer never held the 16 MiB. */
	assert_true(f.cap <= 2 * 100000 + 2 * chunk);
	assert_int_equal(rt_framer_partial(&f), 0);
	rt_framer_clear(&f);
	free(junk);
}

static void framing_zero_copy_and_shrink(void **state)
{
	size_t big = 1u << 20;
	struct rt_framer f;
	const char *line;
	size_t len;
	char *p;

	(void)state;
	assert_int_equal(rt_framer_init(&f, 2u << 20), 0);
	assert_int_equal(rt_framer_space(&f, 0, &p), -EINVAL);
	assert_int_equal(rt_framer_space(&f, big + 1, &p), 0);
	memset(p, 'y', big);
	p[big] = '\n';
	assert_int_equal(rt_framer_commit(&f, big + 1), 0);
	assert_int_equal(rt_framer_next(&f, &line, &len), 1);
	assert_int_equal(len, big);
	assert_int_equal(rt_framer_next(&f, &line, &len), 0);
	/* Emptied after a big line: the buffer is given back. */
	assert_int_equal(rt_framer_space(&f, 10, &p), 0);
	assert_true(f.cap <= (256u << 10));
	memcpy(p, "z\n", 2);
	assert_int_equal(rt_framer_commit(&f, 2), 0);
	assert_int_equal(rt_framer_next(&f, &line, &len), 1);
	assert_string_equal(line, "z");
	rt_framer_clear(&f);
	rt_framer_clear(NULL);
	assert_int_equal(rt_framer_init(&f, 0), -EINVAL);
}

/* Random lines, random read sizes: what comes out is what went in. */
static void framing_random_reassembly(void **state)
{
	enum { N_LINES = 3000 };
	char *text = malloc(N_LINES * 80), *expect = malloc(N_LINES * 80);
	char *got = calloc(1, N_LINES * 80);
	size_t tl = 0, el = 0, gl = 0;
	struct rt_framer f;
	const char *line;
	size_t len;

	(void)state;
	assert_true(text && expect && got);
	rt_test_seed(7);
	for (int i = 0; i < N_LINES; i++) {
		size_t n = 1 + (size_t)(rt_test_urand() * 60);

		for (size_t k = 0; k < n; k++)
			expect[el++] = text[tl++] = (char)('a' + (int)(rt_test_urand() * 26));
		if (rt_test_urand() < 0.3)
			text[tl++] = '\r';
		text[tl++] = '\n';
		expect[el++] = '\n';
	}
	assert_int_equal(rt_framer_init(&f, 61), 0);
	for (size_t off = 0; off < tl;) {
		size_t n = 1 + (size_t)(rt_test_urand() * 200);

		n = n > tl - off ? tl - off : n;
		assert_int_equal(rt_framer_feed(&f, text + off, n), 0);
		off += n;
		while (rt_framer_next(&f, &line, &len) == 1) {
			memcpy(got + gl, line, len);
			gl += len;
			got[gl++] = '\n';
		}
	}
	assert_int_equal(gl, el);
	assert_memory_equal(got, expect, el);
	rt_framer_clear(&f);
	free(text);
	free(expect);
	free(got);
}

/* ---- request parsing ---- */

static int calls_echo;

static int h_echo(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		  struct rt_rpc_err *err)
{
	(void)ctx;
	(void)err;
	calls_echo++;
	*ret = json_deep_copy(req->params);
	return 0;
}

static int h_missing_take(void *ctx, const struct rt_rpc_request *req,
			  json_t **ret, struct rt_rpc_err *err)
{
	(void)ctx;
	(void)req;
	(void)ret;
	rt_rpc_err_data(err, "id", json_string("abc"));
	return rt_rpc_err_msg(err, -ENOENT, "no such take '%s'", "abc");
}

static int h_disk_full(void *ctx, const struct rt_rpc_request *req,
		       json_t **ret, struct rt_rpc_err *err)
{
	(void)ctx;
	(void)req;
	(void)ret;
	(void)err;
	return -ENOSPC;
}

static const struct rt_rpc_method methods[] = {
	{ "echo", h_echo, 0 },
	{ "take.get", h_missing_take, 0 },
	{ "take.stop", h_disk_full, 0 },
	{ "retime", h_echo, RT_RPC_F_LONG },
};
static const struct rt_rpc_table table = { methods, 4 };

/* Runs one line through prepare (and run when ready); returns the reply
 * parsed (NULL when none). */
static json_t *serve(const char *line, size_t len)
{
	struct rt_rpc_request req;
	char *reply = NULL;
	size_t rlen = 0;
	json_t *j;
	int r = rt_rpc_prepare(&table, line, len, &req, &reply, &rlen);

	assert_true(r == 0 || r == 1);
	if (r == 0)
		assert_int_equal(rt_rpc_run(&req, NULL, &reply, &rlen), 0);
	if (!reply)
		return NULL;
	/* One line: LF last and nowhere else. */
	assert_int_equal(strlen(reply), rlen);
	assert_int_equal(reply[rlen - 1], '\n');
	assert_null(memchr(reply, '\n', rlen - 1));
	j = json_loadb(reply, rlen, 0, NULL);
	assert_non_null(j);
	free(reply);
	return j;
}

static json_t *serve_str(const char *line)
{
	return serve(line, strlen(line));
}

/* Checks an error reply: its code, its id (NULL = null), and when given
 * one data member's string value. */
static void expect_error(json_t *j, int code, const char *id_json,
			 const char *data_key, const char *data_val)
{
	json_t *e = json_object_get(j, "error");
	char *id = json_dumps(json_object_get(j, "id"), JSON_ENCODE_ANY);

	assert_non_null(e);
	assert_string_equal(json_string_value(json_object_get(j, "jsonrpc")), "2.0");
	assert_int_equal(json_integer_value(json_object_get(e, "code")), code);
	assert_true(json_is_string(json_object_get(e, "message")));
	assert_string_equal(id, id_json ? id_json : "null");
	if (data_key)
		assert_string_equal(json_string_value(json_object_get(
			json_object_get(e, "data"), data_key)), data_val);
	free(id);
	json_decref(j);
}

static void parse_valid_requests(void **state)
{
	struct rt_rpc_request req;
	struct rt_rpc_err err = { 0 };
	const char *l1 = "{\"jsonrpc\":\"2.0\",\"id\":7,\"method\":\"status\"}";
	const char *l2 = "{\"method\":\"take.get\",\"params\":{\"id\":\"x\"},\"jsonrpc\":\"2.0\",\"id\":\"a\"}";
	const char *l3 = "{\"jsonrpc\":\"2.0\",\"method\":\"subscribe\",\"params\":{}}";

	(void)state;
	assert_int_equal(rt_rpc_parse(l1, strlen(l1), &req, &err), 0);
	assert_string_equal(req.method, "status");
	assert_true(json_is_object(req.params));
	assert_int_equal(json_object_size(req.params), 0);
	assert_int_equal(json_integer_value(req.id), 7);
	rt_rpc_request_clear(&req);
	assert_int_equal(rt_rpc_parse(l2, strlen(l2), &req, &err), 0);
	assert_string_equal(json_string_value(req.id), "a");
	assert_string_equal(json_string_value(json_object_get(req.params, "id")), "x");
	rt_rpc_request_clear(&req);
	assert_int_equal(rt_rpc_parse(l3, strlen(l3), &req, &err), 0);
	assert_null(req.id);	/* a notification */
	rt_rpc_request_clear(&req);
	assert_int_equal(err.code, 0);
	assert_null(err.data);
}

static void ids_echoed_verbatim(void **state)
{
	json_t *j;

	(void)state;
	j = serve_str("{\"jsonrpc\":\"2.0\",\"id\":1.5,\"method\":\"echo\",\"params\":{\"x\":0.1}}");
	assert_true(json_real_value(json_object_get(j, "id")) == 1.5);
	assert_true(json_real_value(json_object_get(json_object_get(j, "result"), "x")) == 0.1);
	json_decref(j);
	j = serve_str("{\"jsonrpc\":\"2.0\",\"id\":\"req-\\n-1\",\"method\":\"echo\",\"params\":{\"s\":\"a\\nb\"}}");
	assert_string_equal(json_string_value(json_object_get(j, "id")), "req-\n-1");
	json_decref(j);
	j = serve_str("{\"jsonrpc\":\"2.0\",\"id\":9223372036854775807,\"method\":\"echo\"}");
	assert_true(json_integer_value(json_object_get(j, "id")) == INT64_MAX);
	json_decref(j);
}

static void malformed_json_is_parse_error(void **state)
{
	static const char *const bad[] = {
		"{",
		"not json",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"echo\"} {}",	/* trailing */
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"e\xff\"}",	/* UTF-8 */
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"echo\",\"params\":{\"x\":NaN}}",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"echo\",\"params\":{\"x\":1e999}}",
		"{\"jsonrpc\":\"2.0\",\"id\":99999999999999999999,\"method\":\"echo\"}",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"echo\",\"id\":2}",	/* duplicate */
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"ec\\u0000ho\"}",
	};

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++)
		expect_error(serve_str(bad[i]), RT_RPC_PARSE_ERROR, NULL, NULL, NULL);
	/* A raw NUL byte inside the line. */
	expect_error(serve("{\"a\":\0}", 7), RT_RPC_PARSE_ERROR, NULL, NULL, NULL);
}

static void nesting_limit_is_jansson_s(void **state)
{
	size_t depth = 3000;	/* over JSON_PARSER_MAX_DEPTH (2048) */
	char *s = malloc(2 * depth + 64), *p;
	json_t *j;

	(void)state;
	assert_non_null(s);
	p = s + sprintf(s, "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"echo\",\"params\":{\"x\":");
	memset(p, '[', depth);
	memset(p + depth, ']', depth);
	strcpy(p + 2 * depth, "}}");
	j = serve_str(s);
	assert_true(strstr(json_string_value(json_object_get(json_object_get(
		json_object_get(j, "error"), "data"), "message")),
		"maximum parsing depth reached") != NULL);
	expect_error(j, RT_RPC_PARSE_ERROR, NULL, NULL, NULL);
	/* Well under the limit is fine. */
	depth = 500;
	p = s + sprintf(s, "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"echo\",\"params\":{\"x\":");
	memset(p, '[', depth);
	memset(p + depth, ']', depth);
	strcpy(p + 2 * depth, "}}");
	j = serve_str(s);
	assert_non_null(json_object_get(j, "result"));
	json_decref(j);
	free(s);
}

static void invalid_requests(void **state)
{
	(void)state;
	expect_error(serve_str("[]"), RT_RPC_INVALID_REQUEST, NULL, "reason",
		     "batch requests are not supported");
	expect_error(serve_str("[{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"echo\"}]"),
		     RT_RPC_INVALID_REQUEST, NULL, "reason",
		     "batch requests are not supported");
	expect_error(serve_str("42"), RT_RPC_INVALID_REQUEST, NULL, NULL, NULL);
	expect_error(serve_str("\"x\""), RT_RPC_INVALID_REQUEST, NULL, NULL, NULL);
	expect_error(serve_str("null"), RT_RPC_INVALID_REQUEST, NULL, NULL, NULL);
	expect_error(serve_str("{\"id\":4,\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, "4", "member", "jsonrpc");
	expect_error(serve_str("{\"jsonrpc\":\"1.0\",\"id\":4,\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, "4", "member", "jsonrpc");
	expect_error(serve_str("{\"jsonrpc\":2.0,\"id\":\"q\",\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, "\"q\"", "member", "jsonrpc");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":5}"),
		     RT_RPC_INVALID_REQUEST, "5", "member", "method");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":5,\"method\":7}"),
		     RT_RPC_INVALID_REQUEST, "5", "member", "method");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":null,\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, NULL, "member", "id");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":true,\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, NULL, "member", "id");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":{},\"method\":\"echo\"}"),
		     RT_RPC_INVALID_REQUEST, NULL, "member", "id");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":6,\"method\":\"echo\",\"params\":3}"),
		     RT_RPC_INVALID_REQUEST, "6", "member", "params");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":6,\"method\":\"echo\",\"params\":[1]}"),
		     RT_RPC_INVALID_PARAMS, "6", "field", "params");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":6,\"method\":\"echo\",\"param\":{}}"),
		     RT_RPC_INVALID_REQUEST, "6", "member", "param");
	/* Envelope errors are answered even without an id. */
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"method\":\"echo\",\"params\":3}"),
		     RT_RPC_INVALID_REQUEST, NULL, "member", "params");
}

/* Errors leave nothing behind: a framer + parser session goes on. */
static void session_survives_bad_lines(void **state)
{
	const char *in =
		"garbage\n"
		"[1,2]\n"
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"nope\"}\n"
		"\r\n"
		"{\"jsonrpc\":\"2.0\",\"id\":2,\"method\":\"echo\",\"params\":{\"ok\":true}}\r\n";
	static const int want[] = { RT_RPC_PARSE_ERROR, RT_RPC_INVALID_REQUEST,
				    RT_RPC_METHOD_NOT_FOUND, 0 };
	struct rt_framer f;
	const char *line;
	size_t len;
	int i = 0;

	(void)state;
	assert_int_equal(rt_framer_init(&f, 4096), 0);
	assert_int_equal(rt_framer_feed(&f, in, strlen(in)), 0);
	while (rt_framer_next(&f, &line, &len) == 1) {
		json_t *j = serve(line, len);

		assert_true(i < 4);
		if (want[i]) {
			expect_error(j, want[i], i == 2 ? "1" : NULL, NULL, NULL);
		} else {
			assert_true(json_is_true(json_object_get(
				json_object_get(j, "result"), "ok")));
			json_decref(j);
		}
		i++;
	}
	assert_int_equal(i, 4);
	rt_framer_clear(&f);
}

/* ---- dispatch ---- */

static void dispatch_and_notifications(void **state)
{
	struct rt_rpc_request req;
	char *reply = (char *)"untouched";
	size_t rlen;
	const char *l;
	json_t *j;
	int before;

	(void)state;
	assert_int_equal(rt_rpc_table_check(&table), 0);
	/* Unknown method: -32601 naming it; as a notification, silence. */
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"take.strat\"}"),
		     RT_RPC_METHOD_NOT_FOUND, "1", "method", "take.strat");
	l = "{\"jsonrpc\":\"2.0\",\"method\":\"take.strat\"}";
	assert_int_equal(rt_rpc_prepare(&table, l, strlen(l), &req, &reply, &rlen), 1);
	assert_null(reply);
	/* A notification runs, without a reply, even when it fails. */
	before = calls_echo;
	assert_null(serve_str("{\"jsonrpc\":\"2.0\",\"method\":\"echo\"}"));
	assert_int_equal(calls_echo, before + 1);
	assert_null(serve_str("{\"jsonrpc\":\"2.0\",\"method\":\"take.get\"}"));
	/* Long methods are flagged for the worker. */
	l = "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"retime\",\"params\":{\"a\":[1,2]}}";
	assert_int_equal(rt_rpc_prepare(&table, l, strlen(l), &req, &reply, &rlen), 0);
	assert_true(req.def->flags & RT_RPC_F_LONG);
	assert_int_equal(rt_rpc_run(&req, NULL, &reply, &rlen), 0);
	assert_null(req.root);	/* cleared by run */
	j = json_loadb(reply, rlen, 0, NULL);
	assert_int_equal(json_array_size(json_object_get(json_object_get(j, "result"), "a")), 2);
	json_decref(j);
	free(reply);
	/* Handler errors become their codes, with the handler's words. */
	j = serve_str("{\"jsonrpc\":\"2.0\",\"id\":4,\"method\":\"take.get\"}");
	assert_string_equal(json_string_value(json_object_get(json_object_get(j, "error"),
							      "message")), "no such take 'abc'");
	expect_error(j, RT_RPC_NO_SUCH_TAKE, "4", "id", "abc");
	expect_error(serve_str("{\"jsonrpc\":\"2.0\",\"id\":5,\"method\":\"take.stop\"}"),
		     RT_RPC_STORAGE_ERROR, "5", "errno", "ENOSPC");
}

static void table_check_refuses_duplicates(void **state)
{
	static const struct rt_rpc_method dup[] = {
		{ "a", h_echo, 0 }, { "b", h_echo, 0 }, { "a", h_echo, 0 },
	};
	static const struct rt_rpc_method nul[] = { { "a", NULL, 0 } };
	struct rt_rpc_table t = { dup, 3 };

	(void)state;
	assert_int_equal(rt_rpc_table_check(&t), -EINVAL);
	t.n = 2;
	assert_int_equal(rt_rpc_table_check(&t), 0);
	assert_ptr_equal(rt_rpc_lookup(&t, "b"), &dup[1]);
	assert_null(rt_rpc_lookup(&t, "c"));
	t.methods = nul;
	t.n = 1;
	assert_int_equal(rt_rpc_table_check(&t), -EINVAL);
}

/* ---- the error map ---- */

static void error_map(void **state)
{
	static const struct { int r, code; } map[] = {
		{ -EINVAL, RT_RPC_INVALID_PARAMS },
		{ RT_EPROTO, RT_RPC_INVALID_REQUEST },
		{ -ENOSYS, RT_RPC_METHOD_NOT_FOUND },
		{ -EBUSY, RT_RPC_BUSY },
		{ -ENOENT, RT_RPC_NO_SUCH_TAKE },
		{ -ENODEV, RT_RPC_CAMERA_UNAVAILABLE },
		{ -ENXIO, RT_RPC_CAMERA_UNAVAILABLE },
		{ RT_ESHORT, RT_RPC_TOO_SHORT },
		{ RT_ENOMATCH, RT_RPC_NO_IMPULSES },
		{ -ENOSPC, RT_RPC_STORAGE_ERROR },
		{ -EDQUOT, RT_RPC_STORAGE_ERROR },
		{ -EROFS, RT_RPC_STORAGE_ERROR },
		{ -EIO, RT_RPC_STORAGE_ERROR },
		{ RT_EINPUT, RT_RPC_INVALID_DATA },
		{ RT_ENONFINITE, RT_RPC_INVALID_DATA },
		{ RT_EORDER, RT_RPC_INVALID_DATA },
		{ RT_ENOKEYS, RT_RPC_INVALID_DATA },
		{ RT_ETOOBIG, RT_RPC_LIMIT_EXCEEDED },
		{ -E2BIG, RT_RPC_LIMIT_EXCEEDED },
		{ -ESRCH, RT_RPC_NOT_RECORDING },
		{ -ENOLINK, RT_RPC_INTERRUPTED },
		{ -EPROTONOSUPPORT, RT_RPC_UNSUPPORTED_PROTOCOL },
		{ -EPERM, RT_RPC_NOT_PERMITTED },
		{ -ENOMEM, RT_RPC_INTERNAL_ERROR },
		{ -EBADF, RT_RPC_INTERNAL_ERROR },
	};
	struct rt_rpc_err e = { 0 };
	char *line;
	size_t len;
	json_t *j, *id = json_integer(1);

	(void)state;
	for (size_t i = 0; i < sizeof(map) / sizeof(map[0]); i++)
		assert_int_equal(rt_rpc_code_of(map[i].r), map[i].code);
	assert_string_equal(rt_rpc_code_message(RT_RPC_NOT_RECORDING), "not recording");
	assert_string_equal(rt_rpc_code_message(-31999), "Server error");
	/* Internal errors carry the errno's name; no err is fine. */
	assert_int_equal(rt_rpc_error_line(id, -ENOMEM, NULL, &line, &len), 0);
	j = json_loadb(line, len, 0, NULL);
	free(line);
	expect_error(j, RT_RPC_INTERNAL_ERROR, "1", "errno", "ENOMEM");
	/* Limits. */
	assert_int_equal(rt_rpc_err_limit(&e, "max_line_bytes", 64, 65), RT_ETOOBIG);
	assert_int_equal(rt_rpc_error_line(NULL, RT_ETOOBIG, &e, &line, &len), 0);
	assert_null(e.data);	/* moved into the line */
	j = json_loadb(line, len, 0, NULL);
	free(line);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(
		json_object_get(j, "error"), "data"), "max")), 64);
	expect_error(j, RT_RPC_LIMIT_EXCEEDED, NULL, "limit", "max_line_bytes");
	json_decref(id);
}

static void fmt_errors_name_where(void **state)
{
	struct rt_fmt_err fe = { 0 };
	struct rt_rpc_err e = { 0 };

	(void)state;
	snprintf(fe.msg, sizeof(fe.msg), "params.curves: $.curves[2].keys[5].t: expected a number, found a string");
	assert_int_equal(rt_rpc_err_fmt(&e, RT_EINPUT, &fe), RT_EINPUT);
	assert_string_equal(json_string_value(json_object_get(e.data, "where")),
			    "params.curves.curves[2].keys[5].t");
	assert_string_equal(json_string_value(json_object_get(e.data, "message")),
			    "expected a number, found a string");
	assert_string_equal(e.message, fe.msg);
	rt_rpc_err_clear(&e);
	snprintf(fe.msg, sizeof(fe.msg), "params.csv:3: column 's': expected a number, found 'abc'");
	rt_rpc_err_fmt(&e, RT_EINPUT, &fe);
	assert_string_equal(json_string_value(json_object_get(e.data, "where")), "params.csv:3");
	assert_string_equal(json_string_value(json_object_get(e.data, "message")),
			    "column 's': expected a number, found 'abc'");
	rt_rpc_err_clear(&e);
	rt_rpc_err_fmt(&e, RT_ENOKEYS, NULL);
	assert_null(json_object_get(e.data, "where"));
	assert_string_equal(e.message, "curve has no keys");
	rt_rpc_err_clear(&e);
}

/* Text cut to fit (a "%.64s", the 256-byte message, formats/' 512-byte
 * report) may end inside a UTF-8 character; jansson then refused the whole
 * reply and the daemon closed the connection (found by fuzz_protocol and
 * fuzz_daemon). The broken bytes become '?', the rest is kept. */
static void cut_text_stays_utf8(void **state)
{
	char name[512], line[1024], *reply = NULL;
	struct rt_rpc_err e = { 0 };
	struct rt_fmt_err fe = { 0 };
	const char *msg;
	size_t rlen, n = 0;
	json_t *j;

	(void)state;
	/* "x" and 200 two-byte characters: both cuts below land inside one. */
	name[n++] = 'x';
	while (n < 401)
		n += (size_t)snprintf(name + n, sizeof(name) - n, "\xc3\xa9");
	/* Method not found: the message quotes the whole name, cut at 255. */
	snprintf(line, sizeof(line), "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"%s\"}", name);
	j = serve_str(line);
	msg = json_string_value(json_object_get(json_object_get(j, "error"), "message"));
	assert_non_null(msg);
	assert_int_equal(msg[strlen(msg) - 1], '?');
	expect_error(j, RT_RPC_METHOD_NOT_FOUND, "1", "method", name);
	/* A handler's "%.64s" of a take id cuts a character in two. */
	rt_rpc_err_msg(&e, -ENOENT, "no such take '%.64s'", name);
	assert_int_equal(rt_rpc_error_line(NULL, -ENOENT, &e, &reply, &rlen), 0);
	j = json_loadb(reply, rlen, 0, NULL);
	msg = json_string_value(json_object_get(json_object_get(j, "error"), "message"));
	assert_non_null(msg);
	/* 'x', 31 whole characters, then the first byte of one. */
	assert_int_equal(strlen(msg), strlen("no such take ''") + 64);
	assert_string_equal(msg + strlen(msg) - 2, "?'");
	json_decref(j);
	free(reply);
	/* formats/' report cut at 1023 bytes, here inside a character: where
	 * and message kept. */
	rt_fmt_err_set(&fe, "params.csv", 3, 0, "column 's': expected a number, found 'y%s%s%s'",
		       name, name, name);
	assert_int_equal((unsigned char)fe.msg[sizeof(fe.msg) - 2], 0xc3);
	rt_rpc_err_fmt(&e, RT_EINPUT, &fe);
	assert_string_equal(json_string_value(json_object_get(e.data, "where")), "params.csv:3");
	msg = json_string_value(json_object_get(e.data, "message"));
	assert_non_null(msg);
	assert_int_equal(msg[strlen(msg) - 1], '?');
	rt_rpc_err_clear(&e);
}

/* A count past json_int_t (correspond's grid for a 1e300 s span) is
 * reported as the largest integer; the cast made it -1 (found by
 * fuzz_daemon). */
static void limit_counts_fit_json(void **state)
{
	struct rt_rpc_err e = { 0 };

	(void)state;
	assert_int_equal(rt_rpc_err_limit(&e, "samples", 4194304, UINT64_MAX),
			 RT_ETOOBIG);
	assert_true(json_integer_value(json_object_get(e.data, "value")) == INT64_MAX);
	assert_int_equal(json_integer_value(json_object_get(e.data, "max")), 4194304);
	rt_rpc_err_clear(&e);
}

/* ---- params helpers ---- */

static void params_helpers(void **state)
{
	static const char *const roles[] = { "reference", "new", NULL };
	static const char *const known[] = { "name", "role", "n", "x", "ok", "o", NULL };
	json_t *p = json_loads("{\"name\":\"b\",\"role\":\"new\",\"n\":5,\"x\":0,"
			       "\"ok\":true,\"o\":null,\"bad\":\"?\"}", 0, NULL);
	struct rt_rpc_err e = { 0 };
	struct rt_rpc_field f = { .obj = p, .err = &e };
	const char *s = "untouched";
	int64_t n = -1;
	double x = -1;
	int b = -1, role = -1;
	const json_t *o = NULL;

	(void)state;
	assert_int_equal(rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &s), 1);
	assert_string_equal(s, "b");
	assert_int_equal(rt_rpc_get_enum(&f, "role", RT_RPC_REQUIRED, roles, &role), 1);
	assert_int_equal(role, 1);
	assert_int_equal(rt_rpc_get_int(&f, "n", 0, 1, 10, &n), 1);
	assert_int_equal(n, 5);
	assert_int_equal(rt_rpc_get_number(&f, "n", 0, 0, 60, &x), 1);	/* int as number */
	assert_true(x == 5);
	assert_int_equal(rt_rpc_get_bool(&f, "ok", 0, &b), 1);
	assert_int_equal(b, 1);
	/* Absent and null are "not given" when optional. */
	assert_int_equal(rt_rpc_get_object(&f, "o", 0, &o), 0);
	assert_int_equal(rt_rpc_get_string(&f, "nothere", 0, &s), 0);
	assert_string_equal(s, "b");
	assert_null(e.data);
	/* Required and missing. */
	assert_int_equal(rt_rpc_get_array(&f, "rois", RT_RPC_REQUIRED, &o), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "field")), "rois");
	assert_string_equal(json_string_value(json_object_get(e.data, "expected")),
			    "an array (required)");
	rt_rpc_err_clear(&e);
	/* Wrong type, with a prefix for nested fields. */
	f.prefix = "rois[1].";
	assert_int_equal(rt_rpc_get_string(&f, "n", 0, &s), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "field")), "rois[1].n");
	assert_string_equal(e.message, "invalid params: rois[1].n: expected a string");
	rt_rpc_err_clear(&e);
	f.prefix = NULL;
	/* Ranges. */
	assert_int_equal(rt_rpc_get_int(&f, "n", 0, 6, 10, &n), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "expected")),
			    "an integer in [6, 10]");
	rt_rpc_err_clear(&e);
	assert_int_equal(rt_rpc_get_number(&f, "x", RT_RPC_MIN_EXCLUSIVE, 0, 60, &x), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "expected")),
			    "a number in (0, 60]");
	rt_rpc_err_clear(&e);
	assert_int_equal(rt_rpc_get_enum(&f, "name", 0, roles, &role), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "expected")),
			    "one of: reference, new");
	rt_rpc_err_clear(&e);
	assert_int_equal(rt_rpc_get_bool(&f, "n", 0, &b), -EINVAL);
	rt_rpc_err_clear(&e);
	/* Unknown members. */
	assert_int_equal(rt_rpc_check_keys(&f, known), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "field")), "bad");
	rt_rpc_err_clear(&e);
	json_object_del(p, "bad");
	assert_int_equal(rt_rpc_check_keys(&f, known), 0);
	json_decref(p);
}

/* ---- hello ---- */

static void hello_versions(void **state)
{
	static const char *const caps[] = { "takes", "events.take", NULL };
	struct rt_rpc_err e = { 0 };
	struct rt_rpc_limits l;
	const char *client = NULL;
	int64_t v = 0;
	json_t *p, *res;

	(void)state;
	p = json_object();
	assert_int_equal(rt_rpc_hello_check(p, &v, &client, &e), 0);
	assert_int_equal(v, 1);
	assert_string_equal(client, "");
	json_decref(p);
	p = json_pack("{s:s,s:i}", "client", "test 1", "protocol", 2);
	assert_int_equal(rt_rpc_hello_check(p, &v, &client, &e), -EPROTONOSUPPORT);
	assert_int_equal(rt_rpc_code_of(-EPROTONOSUPPORT), RT_RPC_UNSUPPORTED_PROTOCOL);
	assert_int_equal(json_integer_value(json_object_get(e.data, "requested")), 2);
	assert_int_equal(json_array_size(json_object_get(e.data, "supported")), 1);
	assert_int_equal(json_integer_value(json_array_get(json_object_get(e.data, "supported"), 0)), 1);
	rt_rpc_err_clear(&e);
	json_decref(p);
	p = json_pack("{s:s}", "protocol", "1");
	assert_int_equal(rt_rpc_hello_check(p, &v, &client, &e), -EINVAL);
	rt_rpc_err_clear(&e);
	json_decref(p);
	p = json_pack("{s:i}", "version", 1);
	assert_int_equal(rt_rpc_hello_check(p, &v, &client, &e), -EINVAL);
	assert_string_equal(json_string_value(json_object_get(e.data, "field")), "version");
	rt_rpc_err_clear(&e);
	json_decref(p);
	rt_rpc_limits_default(&l);
	res = rt_rpc_hello_result(1, "retimed 0.1.0", caps, &l);
	assert_int_equal(json_integer_value(json_object_get(res, "protocol")), 1);
	assert_int_equal(json_array_size(json_object_get(res, "capabilities")), 2);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(res, "limits"),
							    "max_line_bytes")), 64 << 20);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(res, "limits"),
							    "max_clients")), 64);
	json_decref(res);
}

/* ---- lines and the client side ---- */

static void lines_are_compact_and_exact(void **state)
{
	json_t *id = json_string("x");
	char *line;
	size_t len;

	(void)state;
	assert_int_equal(rt_rpc_result_line(id, json_pack("{s:f,s:s}", "a", 0.1, "s", "l1\nl2"),
					    &line, &len), 0);
	assert_string_equal(line, "{\"jsonrpc\":\"2.0\",\"id\":\"x\",\"result\":{\"a\":0.1,\"s\":\"l1\\nl2\"}}\n");
	free(line);
	assert_int_equal(rt_rpc_notification_line("event.take", json_pack("{s:s}", "state", "saved"),
						  &line, &len), 0);
	assert_string_equal(line, "{\"jsonrpc\":\"2.0\",\"method\":\"event.take\",\"params\":{\"state\":\"saved\"}}\n");
	free(line);
	assert_int_equal(rt_rpc_request_line(id, "status", NULL, &line, &len), 0);
	assert_string_equal(line, "{\"jsonrpc\":\"2.0\",\"method\":\"status\",\"id\":\"x\"}\n");
	free(line);
	json_decref(id);
}

static void client_reply_parsing(void **state)
{
	static const char *const bad[] = {
		"[]",
		"{\"id\":1,\"result\":1}",
		"{\"jsonrpc\":\"2.0\",\"result\":1}",
		"{\"jsonrpc\":\"2.0\",\"id\":1}",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":1,\"error\":{\"code\":1,\"message\":\"m\"}}",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"error\":{\"code\":\"x\",\"message\":\"m\"}}",
		"{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"ping\"}",
		"{\"jsonrpc\":\"2.0\",\"method\":\"event.take\",\"params\":[1]}",
		"{\"jsonrpc\":\"2.0\",",
	};
	struct rt_rpc_msg m;
	struct rt_fmt_err fe = { 0 };
	const char *l;

	(void)state;
	l = "{\"jsonrpc\":\"2.0\",\"id\":3,\"result\":{\"ok\":1}}";
	assert_int_equal(rt_rpc_parse_reply(l, strlen(l), &m, &fe), 0);
	assert_int_equal(m.kind, RT_RPC_MSG_RESULT);
	assert_int_equal(json_integer_value(m.id), 3);
	rt_rpc_msg_clear(&m);
	l = "{\"jsonrpc\":\"2.0\",\"id\":null,\"error\":{\"code\":-32700,\"message\":\"Parse error\",\"data\":{}}}";
	assert_int_equal(rt_rpc_parse_reply(l, strlen(l), &m, &fe), 0);
	assert_int_equal(m.kind, RT_RPC_MSG_ERROR);
	assert_int_equal(m.code, RT_RPC_PARSE_ERROR);
	assert_true(json_is_null(m.id));
	assert_true(json_is_object(m.data));
	rt_rpc_msg_clear(&m);
	l = "{\"jsonrpc\":\"2.0\",\"method\":\"event.signal\",\"params\":{\"t_s\":1.5}}";
	assert_int_equal(rt_rpc_parse_reply(l, strlen(l), &m, &fe), 0);
	assert_int_equal(m.kind, RT_RPC_MSG_EVENT);
	assert_string_equal(m.method, "event.signal");
	rt_rpc_msg_clear(&m);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		fe.msg[0] = '\0';
		assert_int_equal(rt_rpc_parse_reply(bad[i], strlen(bad[i]), &m, &fe),
				 RT_EPROTO);
		assert_true(fe.msg[0] != '\0');
		assert_null(m.root);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(framing_split_reads),
		cmocka_unit_test(framing_many_lines_crlf_blank),
		cmocka_unit_test(framing_limit_exact_and_cr),
		cmocka_unit_test(framing_over_limit_is_sticky),
		cmocka_unit_test(framing_long_line_not_stored),
		cmocka_unit_test(framing_zero_copy_and_shrink),
		cmocka_unit_test(framing_random_reassembly),
		cmocka_unit_test(parse_valid_requests),
		cmocka_unit_test(ids_echoed_verbatim),
		cmocka_unit_test(malformed_json_is_parse_error),
		cmocka_unit_test(nesting_limit_is_jansson_s),
		cmocka_unit_test(invalid_requests),
		cmocka_unit_test(session_survives_bad_lines),
		cmocka_unit_test(dispatch_and_notifications),
		cmocka_unit_test(table_check_refuses_duplicates),
		cmocka_unit_test(error_map),
		cmocka_unit_test(fmt_errors_name_where),
		cmocka_unit_test(cut_text_stays_utf8),
		cmocka_unit_test(limit_counts_fit_json),
		cmocka_unit_test(params_helpers),
		cmocka_unit_test(hello_versions),
		cmocka_unit_test(lines_are_compact_and_exact),
		cmocka_unit_test(client_reply_parsing),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
