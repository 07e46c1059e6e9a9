/* rpc.c: the JSON-RPC envelope both ways (requests in, replies and events
 * out for the server; requests out, replies and events in for clients),
 * the method table and dispatch. Each line is parsed once by jansson
 * (json_loadb, duplicates refused, nesting bounded at JSON_PARSER_MAX_DEPTH)
 * and checked member by member; replies are built as json_t and dumped to
 * one compact line. Costs O(line); lookup O(methods) by strcmp, which at a
 * few dozen methods is cheaper than anything cleverer. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "formats/fmt_common.h"
#include "protocol/rpc.h"
#include "protocol/rpc_int.h"

int rt_rpc_dump_line(const json_t *j, char **ret, size_t *ret_len)
{
	char *text = rt_json_dumps(j, 0), *p;
	size_t n;

	if (!text)
		return -ENOMEM;
	n = strlen(text);
	p = realloc(text, n + 2);
	if (!p) {
		free(text);
		return -ENOMEM;
	}
	p[n] = '\n';
	p[n + 1] = '\0';
	*ret = p;
	*ret_len = n + 1;
	return 0;
}

/* ---- building lines ---- */

int rt_rpc_result_line(const json_t *id, json_t *result, char **ret,
		       size_t *ret_len)
{
	json_t *msg = json_pack("{s:s,s:O?,s:o?}", "jsonrpc", "2.0", "id", id,
				"result", result);
	int r;

	if (!msg)
		return -ENOMEM;
	r = rt_rpc_dump_line(msg, ret, ret_len);
	json_decref(msg);
	return r;
}

/* {"jsonrpc":"2.0"[,"id":id],"method":method[,"params":params]}. */
static int message_line(const json_t *id, const char *method, json_t *params,
			char **ret, size_t *ret_len)
{
	json_t *msg = json_pack("{s:s,s:s}", "jsonrpc", "2.0", "method",
				method ? method : "");
	int r = -ENOMEM;

	if (!msg || !method)
		goto out;
	if (id && json_object_set(msg, "id", (json_t *)id) < 0)
		goto out;
	if (params && json_object_set(msg, "params", params) < 0)
		goto out;
	r = rt_rpc_dump_line(msg, ret, ret_len);
out:
	json_decref(params);
	json_decref(msg);
	return method ? r : -EINVAL;
}

int rt_rpc_notification_line(const char *method, json_t *params, char **ret,
			     size_t *ret_len)
{
	return message_line(NULL, method, params, ret, ret_len);
}

int rt_rpc_request_line(const json_t *id, const char *method, json_t *params,
			char **ret, size_t *ret_len)
{
	return message_line(id, method, params, ret, ret_len);
}

/* ---- parsing requests ---- */

void rt_rpc_request_clear(struct rt_rpc_request *req)
{
	if (!req)
		return;
	json_decref(req->params);
	json_decref(req->id);
	json_decref(req->root);
	memset(req, 0, sizeof(*req));
}

static int invalid(struct rt_rpc_err *err, const char *reason,
		   const char *member)
{
	err->code = RT_RPC_INVALID_REQUEST;
	rt_rpc_err_msg(err, 0, "Invalid Request: %s", reason);
	rt_rpc_err_data(err, "reason", json_string(reason));
	if (member)
		rt_rpc_err_data(err, "member", json_string(member));
	return RT_EPROTO;
}

static int parse_error(const json_error_t *je, struct rt_rpc_err *err)
{
	if (json_error_code(je) == json_error_out_of_memory)
		return -ENOMEM;
	err->code = RT_RPC_PARSE_ERROR;
	rt_rpc_err_msg(err, 0, "Parse error: %s", je->text);
	rt_rpc_err_data(err, "message",
			rt_rpc_text_json(je->text, strlen(je->text)));
	rt_rpc_err_data(err, "column", json_integer(je->column));
	rt_rpc_err_data(err, "position", json_integer(je->position));
	return RT_EPROTO;
}

/* The id first, so that every later refusal can echo it. */
static int take_id(struct rt_rpc_request *req, struct rt_rpc_err *err)
{
	json_t *id = json_object_get(req->root, "id");

	if (!id)
		return 0;
	if (!json_is_string(id) && !json_is_number(id))
		return invalid(err, "id must be a string or a number", "id");
	req->id = json_incref(id);
	return 0;
}

static int check_members(const json_t *root, struct rt_rpc_err *err)
{
	const char *key;
	json_t *v;

	json_object_foreach((json_t *)root, key, v) {
		if (strcmp(key, "jsonrpc") && strcmp(key, "method") &&
		    strcmp(key, "params") && strcmp(key, "id"))
			return invalid(err, "unknown member", key);
	}
	return 0;
}

static int take_params(struct rt_rpc_request *req, struct rt_rpc_err *err)
{
	json_t *p = json_object_get(req->root, "params");

	if (!p) {
		req->params = json_object();
		return req->params ? 0 : -ENOMEM;
	}
	if (json_is_array(p)) {
		err->code = RT_RPC_INVALID_PARAMS;
		rt_rpc_err_param(err, "params", "an object (by-name params)");
		return RT_EPROTO;
	}
	if (!json_is_object(p))
		return invalid(err, "params must be an object", "params");
	req->params = json_incref(p);
	return 0;
}

int rt_rpc_parse(const char *line, size_t len, struct rt_rpc_request *ret,
		 struct rt_rpc_err *err)
{
	json_error_t je;
	json_t *v;
	int r;

	memset(ret, 0, sizeof(*ret));
	ret->root = json_loadb(line, len,
			       JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
	if (!ret->root)
		return parse_error(&je, err);
	if (json_is_array(ret->root))
		return invalid(err, "batch requests are not supported", NULL);
	if (!json_is_object(ret->root))
		return invalid(err, "expected a JSON object", NULL);
	r = take_id(ret, err);
	if (r < 0)
		return r;
	v = json_object_get(ret->root, "jsonrpc");
	if (!json_is_string(v) || strcmp(json_string_value(v), "2.0") != 0)
		return invalid(err, "jsonrpc must be \"2.0\"", "jsonrpc");
	v = json_object_get(ret->root, "method");
	if (!json_is_string(v))
		return invalid(err, "method must be a string", "method");
	ret->method = json_string_value(v);
	r = check_members(ret->root, err);
	if (r < 0)
		return r;
	return take_params(ret, err);
}

/* ---- the method table ---- */

int rt_rpc_table_check(const struct rt_rpc_table *t)
{
	for (size_t i = 0; i < t->n; i++) {
		if (!t->methods[i].name || !t->methods[i].handler)
			return -EINVAL;
		for (size_t k = 0; k < i; k++)
			if (!strcmp(t->methods[k].name, t->methods[i].name))
				return -EINVAL;
	}
	return 0;
}

const struct rt_rpc_method *rt_rpc_lookup(const struct rt_rpc_table *t,
					  const char *name)
{
	for (size_t i = 0; i < t->n; i++)
		if (!strcmp(t->methods[i].name, name))
			return &t->methods[i];
	return NULL;
}

static int not_found(struct rt_rpc_request *req, char **ret_reply,
		     size_t *ret_len)
{
	struct rt_rpc_err err = { 0 };

	if (!req->id) {
		*ret_reply = NULL;
		*ret_len = 0;
		return 1;
	}
	rt_rpc_err_msg(&err, 0, "Method not found: '%s'", req->method);
	rt_rpc_err_data(&err, "method", json_string(req->method));
	return rt_rpc_error_line(req->id, -ENOSYS, &err, ret_reply, ret_len)
		< 0 ? -ENOMEM : 1;
}

int rt_rpc_prepare(const struct rt_rpc_table *t, const char *line,
		   size_t len, struct rt_rpc_request *ret_req,
		   char **ret_reply, size_t *ret_reply_len)
{
	struct rt_rpc_err err = { 0 };
	int r = rt_rpc_parse(line, len, ret_req, &err);

	if (r == 0) {
		ret_req->def = rt_rpc_lookup(t, ret_req->method);
		if (ret_req->def)
			return 0;
		r = not_found(ret_req, ret_reply, ret_reply_len);
	} else if (r != -ENOMEM) {
		r = rt_rpc_error_line(ret_req->id, r, &err, ret_reply,
				      ret_reply_len) < 0 ? -ENOMEM : 1;
	}
	rt_rpc_err_clear(&err);
	rt_rpc_request_clear(ret_req);
	return r;
}

int rt_rpc_run(struct rt_rpc_request *req, void *ctx, char **ret_reply,
	       size_t *ret_reply_len)
{
	struct rt_rpc_err err = { 0 };
	json_t *result = NULL;
	int r, rr;

	r = req->def->handler(ctx, req, &result, &err);
	if (!req->id) {
		json_decref(result);
		rt_rpc_err_clear(&err);
		*ret_reply = NULL;
		*ret_reply_len = 0;
		rt_rpc_request_clear(req);
		return 0;
	}
	if (r < 0) {
		json_decref(result);
		rr = rt_rpc_error_line(req->id, r, &err, ret_reply,
				       ret_reply_len);
	} else {
		rt_rpc_err_clear(&err);
		rr = rt_rpc_result_line(req->id, result, ret_reply,
					ret_reply_len);
		/* A result too big to print may still get a short answer. */
		if (rr < 0)
			rr = rt_rpc_error_line(req->id, -ENOMEM, NULL,
					       ret_reply, ret_reply_len);
	}
	rt_rpc_request_clear(req);
	return rr;
}

/* ---- parsing replies (client side) ---- */

void rt_rpc_msg_clear(struct rt_rpc_msg *m)
{
	if (!m)
		return;
	json_decref(m->root);
	memset(m, 0, sizeof(*m));
}

static int bad_reply(struct rt_fmt_err *e, const char *why)
{
	rt_fmt_err_set(e, "reply", 0, 0, "%s", why);
	return RT_EPROTO;
}

static int parse_event(struct rt_rpc_msg *m, struct rt_fmt_err *e)
{
	json_t *method = json_object_get(m->root, "method");
	json_t *params = json_object_get(m->root, "params");

	if (!json_is_string(method))
		return bad_reply(e, "method is not a string");
	if (json_object_get(m->root, "id"))
		return bad_reply(e, "the server sent a request (with an id)");
	if (params && !json_is_object(params))
		return bad_reply(e, "event params are not an object");
	m->kind = RT_RPC_MSG_EVENT;
	m->method = json_string_value(method);
	m->params = params;
	return 0;
}

static int parse_error_member(struct rt_rpc_msg *m, json_t *eo,
			      struct rt_fmt_err *e)
{
	json_t *code = json_object_get(eo, "code");
	json_t *message = json_object_get(eo, "message");
	json_t *data = json_object_get(eo, "data");

	if (!json_is_object(eo) || !json_is_integer(code) ||
	    !json_is_string(message))
		return bad_reply(e, "error is not {code, message}");
	m->kind = RT_RPC_MSG_ERROR;
	m->code = (int)json_integer_value(code);
	m->message = json_string_value(message);
	m->data = data;
	return 0;
}

int rt_rpc_parse_reply(const char *line, size_t len, struct rt_rpc_msg *ret,
		       struct rt_fmt_err *e)
{
	json_error_t je;
	json_t *v, *result, *eo;
	int r;

	memset(ret, 0, sizeof(*ret));
	ret->root = json_loadb(line, len,
			       JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
	if (!ret->root) {
		if (json_error_code(&je) == json_error_out_of_memory)
			return -ENOMEM;
		rt_fmt_err_set(e, "reply", 0, je.column, "%s", je.text);
		return RT_EPROTO;
	}
	v = json_object_get(ret->root, "jsonrpc");
	if (!json_is_object(ret->root) || !json_is_string(v) ||
	    strcmp(json_string_value(v), "2.0"))
		r = bad_reply(e, "not a JSON-RPC 2.0 object");
	else if (json_object_get(ret->root, "method"))
		r = parse_event(ret, e);
	else if (!(ret->id = json_object_get(ret->root, "id")))
		r = bad_reply(e, "a reply without an id");
	else if ((result = json_object_get(ret->root, "result")) &&
		 !json_object_get(ret->root, "error")) {
		ret->kind = RT_RPC_MSG_RESULT;
		ret->result = result;
		r = 0;
	} else if ((eo = json_object_get(ret->root, "error")) && !result)
		r = parse_error_member(ret, eo, e);
	else
		r = bad_reply(e, "a reply needs exactly one of result and error");
	if (r < 0)
		rt_rpc_msg_clear(ret);
	return r;
}
