/* fuzz_protocol.c: libFuzzer target for protocol/: the line framer
 * (framing.h) and the JSON-RPC envelope, dispatch, params helpers, error
 * map and line builders (rpc.h), both the server's side and the client's.
 *
 * The input is a byte stream as a client would send it. It is fed to the
 * framer in reads of varying sizes (chosen from the input's hash), through
 * both rt_framer_feed() and the zero-copy space/commit pair, with lines
 * taken between reads as the daemon does. Checks:
 *   - the lines out are exactly those of a plain split on LF (CR before LF
 *     dropped, blank lines skipped), and the over-limit state comes exactly
 *     when a line passes the limit;
 *   - every line goes through rt_rpc_prepare()/rt_rpc_run() against a table
 *     whose handlers use every params helper; a reply is one LF-ended line
 *     with no other LF or NUL, reads back with rt_rpc_parse_reply() as a
 *     result or an error carrying the request's id; nothing reports
 *     -ENOMEM (there is no real shortage here, so that would be a reply
 *     lost for another reason);
 *   - "echo" answers its params: the result line reads back equal to them
 *     (reals in their shortest exact form, fmt_common.h);
 *   - a parsed request rebuilt with rt_rpc_request_line() parses back to
 *     the same method and params (the client's builder against the
 *     server's parser);
 *   - the line also goes through rt_rpc_parse_reply(), the client's reader.
 * Cost per input: O(size) plus jansson's parse of each line. */
#include <errno.h>
#include <string.h>

#include "base/rt_err.h"
#include "formats/curves_json.h"
#include "formats/signal_csv.h"
#include "fuzz/fuzz.h"
#include "protocol/framing.h"
#include "protocol/rpc.h"

/* ---- handlers: each uses helpers the daemon's methods use ---- */

static int h_echo(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		  struct rt_rpc_err *err)
{
	(void)ctx;
	(void)err;
	*ret = json_deep_copy(req->params);
	return *ret ? 0 : -ENOMEM;
}

static int h_hello(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		   struct rt_rpc_err *err)
{
	static const char *const caps[] = { "takes", "correspond", NULL };
	struct rt_rpc_limits l;
	const char *client;
	int64_t proto;
	int r = rt_rpc_hello_check(req->params, &proto, &client, err);

	(void)ctx;
	if (r < 0)
		return r;
	rt_rpc_limits_default(&l);
	*ret = rt_rpc_hello_result(proto, "retimed fuzz", caps, &l);
	return *ret ? 0 : -ENOMEM;
}

/* One element of "rois": an object checked with a prefix, as take.start
 * does. */
static int roi_fields(const json_t *o, size_t i, struct rt_rpc_err *err)
{
	static const char *const known[] = { "name", "x", "y", "w", "h", NULL };
	char prefix[32];
	struct rt_rpc_field f = { o, prefix, err };
	const char *name;
	double x, w;
	int r;

	snprintf(prefix, sizeof(prefix), "rois[%zu].", i);
	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &name)) < 0 ||
	    (r = rt_rpc_get_number(&f, "x", RT_RPC_REQUIRED, 0, 1, &x)) < 0 ||
	    (r = rt_rpc_get_number(&f, "w", RT_RPC_REQUIRED | RT_RPC_MIN_EXCLUSIVE,
				   0, 1, &w)) < 0)
		return r;
	return 0;
}

static int h_typed(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		   struct rt_rpc_err *err)
{
	static const char *const known[] = {
		"role", "name", "n", "x", "on", "o", "rois", "id", NULL,
	};
	static const char *const roles[] = { "reference", "new", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	const json_t *o = NULL, *a = NULL, *v;
	const char *name = "", *id = "";
	int role = 0, on = 0, r;
	int64_t n = 0;
	double x = 0;
	size_t i;

	(void)ctx;
	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_enum(&f, "role", RT_RPC_REQUIRED, roles, &role)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", 0, &name)) < 0 ||
	    (r = rt_rpc_get_string(&f, "id", 0, &id)) < 0 ||
	    (r = rt_rpc_get_int(&f, "n", 0, -1000000, 1000000, &n)) < 0 ||
	    (r = rt_rpc_get_number(&f, "x", RT_RPC_MIN_EXCLUSIVE, 0, 1e6, &x)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "on", 0, &on)) < 0 ||
	    (r = rt_rpc_get_object(&f, "o", 0, &o)) < 0 ||
	    (r = rt_rpc_get_array(&f, "rois", 0, &a)) < 0)
		return r;
	json_array_foreach(a, i, v)
		if ((r = roi_fields(v, i, err)) < 0)
			return r;
	if (id[0]) {
		/* As the daemon's take lookups word it: the id cut to 64. */
		rt_rpc_err_msg(err, -ENOENT, "no such take '%.64s'", id);
		rt_rpc_err_data(err, "id", json_string(id));
		return -ENOENT;
	}
	*ret = json_pack("{s:i,s:s,s:I,s:f,s:b}", "role", role, "name", name,
			 "n", (json_int_t)n, "x", x, "on", on);
	return *ret ? 0 : -ENOMEM;
}

/* A return code and message chosen by the request: the whole error map. */
static int h_fail(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		  struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	const char *msg = NULL;
	const json_t *data = NULL;
	int64_t code = -EIO;

	(void)ctx;
	(void)ret;
	if (rt_rpc_get_int(&f, "code", 0, INT32_MIN, -1, &code) < 0 ||
	    rt_rpc_get_string(&f, "message", 0, &msg) < 0 ||
	    rt_rpc_get_object(&f, "data", 0, &data) < 0)
		return -EINVAL;
	if (msg)
		rt_rpc_err_msg(err, 0, "%s", msg);
	if (data)
		rt_rpc_err_data(err, "detail", json_deep_copy(data));
	if (code == RT_ETOOBIG)
		rt_rpc_err_limit(err, "max_line_bytes", UINT64_MAX, 0);
	return (int)code;
}

/* Inline documents reported as the daemon reports them (rt_rpc_err_fmt). */
static int h_data(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		  struct rt_rpc_err *err)
{
	const char *csv = json_string_value(json_object_get(req->params, "csv"));
	json_t *cj = json_object_get(req->params, "curves");
	struct rt_fmt_err fe = { 0 };
	struct rt_csv_signal sig = { 0 };
	struct rt_curveset cs = { 0 };
	char *text;
	int r = 0;

	(void)ctx;
	if (csv) {
		r = rt_signal_csv_parse(csv, strlen(csv), "params.csv", NULL, &sig, &fe);
		rt_csv_signal_clear(&sig);
	} else if (cj) {
		text = json_dumps(cj, JSON_COMPACT | JSON_ENCODE_ANY);
		if (!text)
			return -ENOMEM;
		r = rt_curves_json_parse(text, strlen(text), "params.curves", &cs,
					 NULL, &fe);
		free(text);
		rt_curveset_clear(&cs);
	}
	if (r < 0)
		return rt_rpc_err_fmt(err, r, &fe);
	*ret = json_true();
	return 0;
}

static const struct rt_rpc_method methods[] = {
	{ "echo", h_echo, 0 },
	{ "hello", h_hello, 0 },
	{ "take.start", h_typed, 0 },
	{ "fail", h_fail, 0 },
	{ "retime", h_data, RT_RPC_F_LONG },
};

static const struct rt_rpc_table table = {
	methods, sizeof(methods) / sizeof(methods[0])
};

/* ---- replies ---- */

/* One LF at the end, no LF or NUL before it, reads back as a reply to id
 * (NULL: whatever id, the request's could not be read). */
static void check_reply(const char *line, size_t len, const json_t *id,
			json_t **ret_result)
{
	struct rt_rpc_msg m;
	struct rt_fmt_err fe = { 0 };

	FUZZ_CHECK(line && len >= 1 && line[len - 1] == '\n');
	FUZZ_CHECK(strlen(line) == len);
	FUZZ_CHECK(memchr(line, '\n', len - 1) == NULL);
	FUZZ_CHECK(rt_rpc_parse_reply(line, len - 1, &m, &fe) == 0);
	FUZZ_CHECK(m.kind == RT_RPC_MSG_RESULT || m.kind == RT_RPC_MSG_ERROR);
	if (id)
		FUZZ_CHECK(json_equal(m.id, id));
	if (m.kind == RT_RPC_MSG_ERROR)
		FUZZ_CHECK(m.code <= -32000 && m.code >= -32768);
	if (ret_result && m.kind == RT_RPC_MSG_RESULT)
		*ret_result = json_incref(m.result);
	rt_rpc_msg_clear(&m);
}

/* The client's builder against the server's parser. */
static void check_rebuilt(const struct rt_rpc_request *req)
{
	struct rt_rpc_request back;
	struct rt_rpc_err err = { 0 };
	char *line = NULL;
	size_t len;

	FUZZ_CHECK(rt_rpc_request_line(req->id, req->method,
				       json_incref(req->params), &line, &len) == 0);
	FUZZ_CHECK(rt_rpc_parse(line, len - 1, &back, &err) == 0);
	FUZZ_CHECK(!strcmp(back.method, req->method));
	FUZZ_CHECK(json_equal(back.params, req->params));
	rt_rpc_request_clear(&back);
	rt_rpc_err_clear(&err);
	free(line);
}

static void run_line(const char *line, size_t len)
{
	struct rt_rpc_request req;
	struct rt_rpc_msg m;
	json_t *id, *params, *result = NULL;
	char *reply = NULL;
	size_t rlen = 0;
	int echo, r;

	/* The client's reader on the same bytes: any answer but a crash. */
	if (rt_rpc_parse_reply(line, len, &m, NULL) == 0)
		rt_rpc_msg_clear(&m);
	r = rt_rpc_prepare(&table, line, len, &req, &reply, &rlen);
	FUZZ_CHECK(r == 0 || r == 1);
	if (r == 1) {
		if (reply)
			check_reply(reply, rlen, NULL, NULL);
		free(reply);
		return;
	}
	check_rebuilt(&req);
	id = json_incref(req.id);
	params = json_incref(req.params);
	echo = !strcmp(req.method, "echo");
	FUZZ_CHECK(rt_rpc_run(&req, NULL, &reply, &rlen) == 0);
	FUZZ_CHECK(!id == !reply);
	if (reply)
		check_reply(reply, rlen, id, echo ? &result : NULL);
	if (result)
		FUZZ_CHECK(json_equal(result, params));
	json_decref(result);
	json_decref(params);
	json_decref(id);
	free(reply);
}

/* ---- the framer against a plain split ---- */

struct expect {
	const uint8_t	*data;
	size_t		size;
	size_t		pos;		/* where the next expected line starts */
	size_t		max_line;
	int		over;		/* the stream goes over the limit */
};

static int blank(const uint8_t *s, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
			return 0;
	return 1;
}

/* The next line a plain split gives: 1 (line), 0 (none: end or over). */
static int expect_next(struct expect *e, const uint8_t **ret, size_t *ret_len)
{
	while (e->pos < e->size) {
		const uint8_t *s = e->data + e->pos;
		const uint8_t *lf = memchr(s, '\n', e->size - e->pos);
		size_t n;

		if (!lf)
			return 0;
		n = (size_t)(lf - s);
		if (n && s[n - 1] == '\r')
			n--;
		if (n > e->max_line)
			return 0;
		e->pos = (size_t)(lf - e->data) + 1;
		if (blank(s, n))
			continue;
		*ret = s;
		*ret_len = n;
		return 1;
	}
	return 0;
}

/* Whether the whole stream goes over: a complete line past the limit, or
 * a partial last line that can no longer fit (framing.h). */
static int stream_over(const uint8_t *d, size_t size, size_t max_line)
{
	size_t pos = 0;

	for (;;) {
		const uint8_t *lf = memchr(d + pos, '\n', size - pos);
		size_t n = lf ? (size_t)(lf - d) - pos : size - pos;

		if (!lf)
			return n > max_line && (n > max_line + 1 || d[size - 1] != '\r');
		if (n && d[pos + n - 1] == '\r')
			n--;
		if (n > max_line)
			return 1;
		pos = (size_t)(lf - d) + 1;
	}
}

static void take_lines(struct rt_framer *f, struct expect *e)
{
	const char *line;
	const uint8_t *want;
	size_t len, want_len;
	int r;

	while ((r = rt_framer_next(f, &line, &len)) == 1) {
		FUZZ_CHECK(expect_next(e, &want, &want_len) == 1);
		FUZZ_CHECK(len == want_len && !memcmp(line, want, len));
		FUZZ_CHECK(line[len] == '\0');
		run_line(line, len);
	}
	FUZZ_CHECK(r == 0 || (r == RT_ETOOBIG && e->over));
}

/* One read: through feed() or space()/commit(). 0 or RT_ETOOBIG. */
static int one_read(struct rt_framer *f, const uint8_t *d, size_t n, int copy)
{
	char *p;
	int r;

	if (copy)
		return rt_framer_feed(f, d, n);
	r = rt_framer_space(f, n, &p);
	if (r < 0)
		return r;
	memcpy(p, d, n);
	return rt_framer_commit(f, n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	uint64_t h = fuzz_hash(data, size), s = h | 1;
	/* Mostly a limit no line reaches, so lines get parsed; one input in
	 * eight gets a small one, for the over-limit path. */
	size_t max_line = h % 8 ? (size_t)1 << 20 : 1 + (size_t)(h >> 8) % 200;
	struct expect e = { data, size, 0, max_line,
			    stream_over(data, size, max_line) };
	struct rt_framer f;
	size_t pos = 0;
	int r = 0;

	FUZZ_CHECK(rt_framer_init(&f, max_line) == 0);
	while (pos < size && r == 0) {
		size_t n = 1 + (size_t)(fuzz_next(&s) % 512);

		if (n > size - pos)
			n = size - pos;
		r = one_read(&f, data + pos, n, (int)(fuzz_next(&s) & 1));
		FUZZ_CHECK(r == 0 || r == RT_ETOOBIG);
		/* framing.h: the partial line is never held past the limit. */
		FUZZ_CHECK(r != 0 || rt_framer_partial(&f) <= max_line + 1);
		pos += n;
		take_lines(&f, &e);
	}
	take_lines(&f, &e);
	FUZZ_CHECK(e.over == (r == RT_ETOOBIG));
	FUZZ_CHECK(expect_next(&e, &(const uint8_t *){ NULL }, &(size_t){ 0 }) == 0);
	if (!e.over)
		FUZZ_CHECK(rt_framer_partial(&f) == size - e.pos);
	rt_framer_clear(&f);
	return 0;
}
