/* rpc_err.c: the one place return codes become protocol errors
 * (docs/protocol.md, "How daemon return codes become protocol errors"),
 * and the helpers that fill struct rt_rpc_err. The map is a switch: a few
 * dozen cases, O(1). */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "protocol/rpc.h"
#include "protocol/rpc_int.h"

int rt_rpc_code_of(int r)
{
	switch (r) {
	case -EINVAL:
		return RT_RPC_INVALID_PARAMS;
	case RT_EPROTO:
		return RT_RPC_INVALID_REQUEST;
	case -ENOSYS:
	case -EOPNOTSUPP:
		return RT_RPC_METHOD_NOT_FOUND;
	case -EBUSY:
		return RT_RPC_BUSY;
	case -ENOENT:
		return RT_RPC_NO_SUCH_TAKE;
	case -ENODEV:
	case -ENXIO:
		return RT_RPC_CAMERA_UNAVAILABLE;
	case RT_ESHORT:
		return RT_RPC_TOO_SHORT;
	case RT_ENOMATCH:
		return RT_RPC_NO_IMPULSES;
	case -ENOSPC:
	case -EDQUOT:
	case -EROFS:
	case -EIO:
	case -EFBIG:
		return RT_RPC_STORAGE_ERROR;
	case RT_EINPUT:
	case RT_ENONFINITE:
	case RT_EORDER:
	case RT_ENOKEYS:
	case RT_EFLOW:
		return RT_RPC_INVALID_DATA;
	case RT_ETOOBIG:
	case -E2BIG:
	case -EMSGSIZE:
		return RT_RPC_LIMIT_EXCEEDED;
	case -ESRCH:
		return RT_RPC_NOT_RECORDING;
	case -ENOLINK:
		return RT_RPC_INTERRUPTED;
	case -EPROTONOSUPPORT:
		return RT_RPC_UNSUPPORTED_PROTOCOL;
	case -EPERM:
		return RT_RPC_NOT_PERMITTED;
	default:
		return RT_RPC_INTERNAL_ERROR;
	}
}

const char *rt_rpc_code_message(int code)
{
	switch (code) {
	case RT_RPC_PARSE_ERROR:		return "Parse error";
	case RT_RPC_INVALID_REQUEST:		return "Invalid Request";
	case RT_RPC_METHOD_NOT_FOUND:		return "Method not found";
	case RT_RPC_INVALID_PARAMS:		return "Invalid params";
	case RT_RPC_INTERNAL_ERROR:		return "Internal error";
	case RT_RPC_BUSY:			return "busy";
	case RT_RPC_NO_SUCH_TAKE:		return "no such take";
	case RT_RPC_CAMERA_UNAVAILABLE:		return "camera unavailable";
	case RT_RPC_TOO_SHORT:			return "too short";
	case RT_RPC_NO_IMPULSES:		return "no impulses found";
	case RT_RPC_STORAGE_ERROR:		return "storage error";
	case RT_RPC_INVALID_DATA:		return "invalid data";
	case RT_RPC_LIMIT_EXCEEDED:		return "limit exceeded";
	case RT_RPC_NOT_RECORDING:		return "not recording";
	case RT_RPC_INTERRUPTED:		return "interrupted";
	case RT_RPC_UNSUPPORTED_PROTOCOL:	return "unsupported protocol";
	case RT_RPC_NOT_PERMITTED:		return "not permitted";
	default:				return "Server error";
	}
}

/* ---- text that goes into a reply ----
 * Messages and data quote what clients and files sent, and are cut to fit
 * (a "%.64s", a fixed buffer), possibly inside a character. JSON text is
 * UTF-8 and jansson refuses to build a string that is not, which would
 * lose the whole reply; so every byte of a broken sequence becomes '?'. */

/* Bytes of the valid UTF-8 sequence at s, as jansson checks it (no
 * overlong forms, surrogates or code points past U+10FFFF); 0 if none. */
static size_t utf8_len(const unsigned char *s)
{
	size_t n;
	uint32_t cp;

	if (s[0] < 0x80)
		return 1;
	if (s[0] >= 0xc2 && s[0] <= 0xdf) {
		n = 2;
		cp = s[0] & 0x1fu;
	} else if (s[0] >= 0xe0 && s[0] <= 0xef) {
		n = 3;
		cp = s[0] & 0x0fu;
	} else if (s[0] >= 0xf0 && s[0] <= 0xf4) {
		n = 4;
		cp = s[0] & 0x07u;
	} else {
		return 0;
	}
	for (size_t i = 1; i < n; i++) {
		if ((s[i] & 0xc0) != 0x80)
			return 0;	/* also a NUL: the sequence is cut */
		cp = cp << 6 | (s[i] & 0x3fu);
	}
	if ((n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) ||
	    cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
		return 0;
	return n;
}

static void utf8_repair(char *s)
{
	while (*s) {
		size_t n = utf8_len((const unsigned char *)s);

		if (n == 0)
			*s++ = '?';
		else
			s += n;
	}
}

json_t *rt_rpc_text_json(const char *s, size_t n)
{
	char *copy = strndup(s, n);
	json_t *j;

	if (!copy)
		return NULL;
	utf8_repair(copy);
	j = json_string(copy);
	free(copy);
	return j;
}

void rt_rpc_err_clear(struct rt_rpc_err *e)
{
	if (!e)
		return;
	json_decref(e->data);
	memset(e, 0, sizeof(*e));
}

int rt_rpc_err_msg(struct rt_rpc_err *e, int r, const char *fmt, ...)
{
	va_list ap;

	if (!e)
		return r;
	va_start(ap, fmt);
	vsnprintf(e->message, sizeof(e->message), fmt, ap);
	va_end(ap);
	utf8_repair(e->message);
	return r;
}

int rt_rpc_err_data(struct rt_rpc_err *e, const char *key, json_t *value)
{
	if (!value)
		return -ENOMEM;
	if (!e) {
		json_decref(value);
		return 0;
	}
	if (!e->data && !(e->data = json_object())) {
		json_decref(value);
		return -ENOMEM;
	}
	return json_object_set_new(e->data, key, value) < 0 ? -ENOMEM : 0;
}

int rt_rpc_err_param(struct rt_rpc_err *e, const char *field,
		     const char *expected)
{
	rt_rpc_err_msg(e, 0, "invalid params: %s: expected %s", field,
		       expected);
	/* Allocation failures only cost the data, the message says it all. */
	rt_rpc_err_data(e, "field", rt_rpc_text_json(field, strlen(field)));
	rt_rpc_err_data(e, "expected",
			rt_rpc_text_json(expected, strlen(expected)));
	return -EINVAL;
}

/* JSON integers are 64-bit signed (jansson's json_int_t): a count past
 * that (a grid of 1e300 s) is reported as the largest one, not as the
 * negative number the conversion would give. */
static json_int_t int_of(uint64_t x)
{
	return x > (uint64_t)INT64_MAX ? INT64_MAX : (json_int_t)x;
}

int rt_rpc_err_limit(struct rt_rpc_err *e, const char *limit, uint64_t max,
		     uint64_t value)
{
	rt_rpc_err_msg(e, 0, "limit exceeded: %s is %llu, got %llu", limit,
		       (unsigned long long)max, (unsigned long long)value);
	rt_rpc_err_data(e, "limit", json_string(limit));
	rt_rpc_err_data(e, "max", json_integer(int_of(max)));
	rt_rpc_err_data(e, "value", json_integer(int_of(value)));
	return RT_ETOOBIG;
}

/* "params.curves" + "$.curves[2].t" -> "params.curves.curves[2].t";
 * "params.curves" + "$[0]" -> "params.curves[0]". */
static json_t *join_path(const char *loc, size_t loc_len, const char *path,
			 size_t path_len)
{
	char buf[512];

	snprintf(buf, sizeof(buf), "%.*s%.*s", (int)loc_len, loc,
		 (int)(path_len - 1), path + 1);
	return rt_rpc_text_json(buf, strlen(buf));
}

/* A report written without rt_fmt_err_set (msg alone): its place is read
 * back from the text, "WHERE: [$.path: ]what". */
static void where_from_text(struct rt_rpc_err *e, const char *msg)
{
	const char *sep = strstr(msg, ": ");
	const char *rest, *psep;

	if (!sep) {
		rt_rpc_err_data(e, "message", rt_rpc_text_json(msg, strlen(msg)));
		return;
	}
	rest = sep + 2;
	psep = rest[0] == '$' ? strstr(rest, ": ") : NULL;
	if (psep) {
		rt_rpc_err_data(e, "where", join_path(msg, (size_t)(sep - msg),
						      rest, (size_t)(psep - rest)));
		rest = psep + 2;
	} else {
		rt_rpc_err_data(e, "where",
				rt_rpc_text_json(msg, (size_t)(sep - msg)));
	}
	rt_rpc_err_data(e, "message", rt_rpc_text_json(rest, strlen(rest)));
}

int rt_rpc_err_fmt(struct rt_rpc_err *e, int r, const struct rt_fmt_err *fe)
{
	const char *msg = fe && fe->msg[0] ? fe->msg : rt_strerror(r);
	const char *text;

	rt_rpc_err_msg(e, r, "%s", msg);
	if (!fe || !fe->msg[0] || (!fe->where[0] && !fe->path[0])) {
		where_from_text(e, msg);
		return r;
	}
	if (fe->path[0] && fe->where[0])
		rt_rpc_err_data(e, "where", join_path(fe->where, strlen(fe->where),
						      fe->path, strlen(fe->path)));
	else if (fe->path[0])
		rt_rpc_err_data(e, "where", rt_rpc_text_json(fe->path,
							     strlen(fe->path)));
	else
		rt_rpc_err_data(e, "where", rt_rpc_text_json(fe->where,
							     strlen(fe->where)));
	text = fe->text < sizeof(fe->msg) ? fe->msg + fe->text : "";
	rt_rpc_err_data(e, "message", rt_rpc_text_json(text, strlen(text)));
	return r;
}

/* data.errno for the codes where the errno is the useful part. */
static int add_errno(int code, int r, struct rt_rpc_err *e)
{
	const char *name;

	if (code != RT_RPC_STORAGE_ERROR && code != RT_RPC_INTERNAL_ERROR)
		return 0;
	if (r >= 0 || r <= -4096 || (e->data && json_object_get(e->data, "errno")))
		return 0;
	name = strerrorname_np(-r);
	return name ? rt_rpc_err_data(e, "errno", json_string(name)) : 0;
}

static json_t *error_object(int r, struct rt_rpc_err *e)
{
	int code = e->code ? e->code : rt_rpc_code_of(r);
	json_t *o;

	if (!e->message[0] && (code == RT_RPC_STORAGE_ERROR ||
			       code == RT_RPC_INTERNAL_ERROR) && r < 0)
		rt_rpc_err_msg(e, 0, "%s: %s", rt_rpc_code_message(code),
			       rt_strerror(r));
	if (add_errno(code, r, e) < 0)
		return NULL;
	o = json_pack("{s:I,s:s}", "code", (json_int_t)code, "message",
		      e->message[0] ? e->message : rt_rpc_code_message(code));
	if (o && e->data) {
		if (json_object_set_new(o, "data", e->data) < 0) {
			json_decref(o);
			o = NULL;
		}
		e->data = NULL;
	}
	return o;
}

int rt_rpc_error_line(const json_t *id, int r, struct rt_rpc_err *err,
		      char **ret, size_t *ret_len)
{
	struct rt_rpc_err none = { 0 };
	struct rt_rpc_err *e = err ? err : &none;
	json_t *msg, *eo;
	int rr;

	eo = error_object(r, e);
	rt_rpc_err_clear(e);
	if (!eo)
		return -ENOMEM;
	msg = json_pack("{s:s,s:O?,s:o}", "jsonrpc", "2.0", "id", id,
			"error", eo);
	if (!msg)
		return -ENOMEM;
	rr = rt_rpc_dump_line(msg, ret, ret_len);
	json_decref(msg);
	return rr;
}
