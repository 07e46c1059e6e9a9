/* rpc.h: JSON-RPC 2.0 as retimed speaks it (docs/protocol.md): the request
 * envelope, the method table and dispatch, reply and notification lines,
 * the error map from return codes to protocol codes, typed params helpers,
 * the hello handshake, and, for clients, requests and reply parsing.
 *
 * Pure: no sockets, no logging, no threads; the daemon and the client
 * library bring those. Lines built here are compact JSON (reals in their
 * shortest exact form, formats/fmt_common.h) ended by one LF, with no LF
 * inside. Costs: O(line) to parse or build; method lookup O(methods).
 *
 * Ownership: json_t arguments documented as "stolen" are released by the
 * call whatever it returns (as jansson's *_new functions do); others are
 * borrowed. */
#ifndef RT_PROTOCOL_RPC_H
#define RT_PROTOCOL_RPC_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "formats/fmt_common.h"

/* Bumped only on a breaking change (docs/protocol.md, "versioning"). */
#define RT_PROTOCOL_VERSION	1
#define RT_PROTOCOL_MIN		1

/* Default limits; the daemon's config may change them, hello announces
 * them. */
#define RT_RPC_MAX_LINE_DEFAULT		((size_t)64 << 20)
#define RT_RPC_MAX_CLIENTS_DEFAULT	64
#define RT_RPC_CLIENT_OUT_DEFAULT	((size_t)16 << 20)
#define RT_RPC_CLIENT_STALL_DEFAULT	30.0	/* s: output untaken, cut */
#define RT_RPC_CLIENT_INFLIGHT_DEFAULT	4
#define RT_RPC_SIGNAL_RATE_MAX_HZ	60.0
#define RT_RPC_SIGNAL_RATE_DEFAULT_HZ	20.0

/* Protocol error codes (docs/protocol.md, "Errors"). */
enum rt_rpc_code {
	RT_RPC_PARSE_ERROR		= -32700,
	RT_RPC_INVALID_REQUEST		= -32600,
	RT_RPC_METHOD_NOT_FOUND		= -32601,
	RT_RPC_INVALID_PARAMS		= -32602,
	RT_RPC_INTERNAL_ERROR		= -32603,
	RT_RPC_BUSY			= -32000,
	RT_RPC_NO_SUCH_TAKE		= -32001,
	RT_RPC_CAMERA_UNAVAILABLE	= -32002,
	RT_RPC_TOO_SHORT		= -32003,
	RT_RPC_NO_IMPULSES		= -32004,
	RT_RPC_STORAGE_ERROR		= -32005,
	RT_RPC_INVALID_DATA		= -32006,
	RT_RPC_LIMIT_EXCEEDED		= -32007,
	RT_RPC_NOT_RECORDING		= -32008,
	RT_RPC_INTERRUPTED		= -32009,
	RT_RPC_UNSUPPORTED_PROTOCOL	= -32010,
	RT_RPC_NOT_PERMITTED		= -32011,
};

/* ---- errors ---- */

/* What a failed call reports beyond its return code. Start zeroed; the
 * helpers below fill it; rt_rpc_error_line() consumes it. */
struct rt_rpc_err {
	int	code;		/* set only by protocol/ (envelope errors);
				 * 0 = derived from the return code */
	char	message[256];	/* "" = the code's standard message */
	json_t	*data;		/* an object or NULL; owned */
};

/* The protocol code for a return code (RT_E* or -errno), per the table in
 * docs/protocol.md. 0 maps to RT_RPC_INTERNAL_ERROR (not an error). */
int rt_rpc_code_of(int r);

/* "Parse error", "no such take", ...; "Server error" for unknown codes. */
const char *rt_rpc_code_message(int code);

void rt_rpc_err_clear(struct rt_rpc_err *e);

/* Sets the message (printf format; truncated to fit) and returns r. */
int rt_rpc_err_msg(struct rt_rpc_err *e, int r, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* data[key] = value (stolen; NULL is -ENOMEM). 0 or -ENOMEM. */
int rt_rpc_err_data(struct rt_rpc_err *e, const char *key, json_t *value);

/* An invalid-params report: message "invalid params: FIELD: expected
 * EXPECTED", data {field, expected}. Returns -EINVAL. */
int rt_rpc_err_param(struct rt_rpc_err *e, const char *field,
		     const char *expected);

/* A limit report: data {limit, max, value}. Returns RT_ETOOBIG. */
int rt_rpc_err_limit(struct rt_rpc_err *e, const char *limit, uint64_t max,
		     uint64_t value);

/* A formats/ failure (r its code, fe its report, parsed with the name
 * "params.FIELD"): message = fe's text, data {where, message} with where
 * "params.curves.curves[2].keys[5].t" (JSON path joined on) or
 * "params.csv:3". Returns r. */
int rt_rpc_err_fmt(struct rt_rpc_err *e, int r, const struct rt_fmt_err *fe);

/* ---- lines ---- */

/* Each builds one LF-ended, NUL-terminated line in *ret (malloc'd);
 * *ret_len counts the LF, not the NUL. 0 or -ENOMEM (*ret untouched). */

/* {"jsonrpc":"2.0","id":ID,"result":RESULT}; result stolen (NULL = null). */
int rt_rpc_result_line(const json_t *id, json_t *result, char **ret,
		       size_t *ret_len);

/* {"jsonrpc":"2.0","id":ID,"error":{code,message,data}}; id NULL = null.
 * The code is err->code when set, else rt_rpc_code_of(r); storage and
 * internal errors from -errno get data.errno ("ENOSPC"). err may be NULL;
 * it is cleared (its data moved into the line). */
int rt_rpc_error_line(const json_t *id, int r, struct rt_rpc_err *err,
		      char **ret, size_t *ret_len);

/* {"jsonrpc":"2.0","method":METHOD,"params":PARAMS}; params stolen
 * (NULL = absent). */
int rt_rpc_notification_line(const char *method, json_t *params, char **ret,
			     size_t *ret_len);

/* A request, for clients: id NULL = a notification; params stolen
 * (NULL = absent). */
int rt_rpc_request_line(const json_t *id, const char *method, json_t *params,
			char **ret, size_t *ret_len);

/* ---- requests, method table, dispatch (server side) ---- */

struct rt_rpc_request;
struct rt_rpc_method;

/* A method's implementation. ctx is the daemon's (per connection); req is
 * valid for the call. On success returns 0 and *ret_result (a new
 * reference; NULL = null); on failure returns RT_E* or -errno, optionally
 * with err filled through the helpers above. */
typedef int (*rt_rpc_handler)(void *ctx, const struct rt_rpc_request *req,
			      json_t **ret_result, struct rt_rpc_err *err);

/* Run off the main loop (on a worker): correspondence, retime, import. */
#define RT_RPC_F_LONG	(1u << 0)

struct rt_rpc_method {
	const char	*name;
	rt_rpc_handler	handler;
	unsigned	flags;		/* RT_RPC_F_* */
};

struct rt_rpc_table {
	const struct rt_rpc_method *methods;
	size_t		n;
};

struct rt_rpc_request {
	json_t		*root;		/* the parsed line, owned */
	const char	*method;	/* borrowed from root */
	json_t		*params;	/* always an object; owned reference */
	json_t		*id;		/* owned reference; NULL = notification */
	const struct rt_rpc_method *def;	/* from the table */
};

/* -EINVAL when a name is NULL, repeated or has no handler: for a startup
 * assert. */
int rt_rpc_table_check(const struct rt_rpc_table *t);

/* The method called name, or NULL. */
const struct rt_rpc_method *rt_rpc_lookup(const struct rt_rpc_table *t,
					  const char *name);

/* Parses one line into *ret: 0, or RT_EPROTO with err->code set to
 * RT_RPC_PARSE_ERROR, RT_RPC_INVALID_REQUEST or RT_RPC_INVALID_PARAMS and
 * *ret holding the id when it could be read (else ret->id NULL: answer
 * with a null id), or -ENOMEM. Clear *ret afterwards in every case.
 * Never looks at the method table. Nesting is bounded by jansson
 * (JSON_PARSER_MAX_DEPTH, 2048); duplicate keys are refused. */
int rt_rpc_parse(const char *line, size_t len, struct rt_rpc_request *ret,
		 struct rt_rpc_err *err);

void rt_rpc_request_clear(struct rt_rpc_request *req);

/* rt_rpc_parse() then the table lookup, for one line from the framer.
 * Returns
 *   0: *ret_req is ready: hand it to rt_rpc_run(), on a worker when
 *      ret_req->def->flags & RT_RPC_F_LONG;
 *   1: nothing to run; *ret_reply is the error line to send, or NULL
 *      (an unknown method called as a notification); *ret_req cleared;
 *   -ENOMEM.
 * Envelope errors are always answered (id null when unknown). */
int rt_rpc_prepare(const struct rt_rpc_table *t, const char *line,
		   size_t len, struct rt_rpc_request *ret_req,
		   char **ret_reply, size_t *ret_reply_len);

/* Runs req's handler and builds its reply: the result or error line, or
 * *ret_reply NULL for a notification. Then clears req. 0 or -ENOMEM. */
int rt_rpc_run(struct rt_rpc_request *req, void *ctx, char **ret_reply,
	       size_t *ret_reply_len);

/* ---- params helpers ----
 * Each fetches obj[key] and checks its type. Returns 1 (present, *ret
 * set), 0 (absent or JSON null, and not RT_RPC_REQUIRED: *ret untouched)
 * or -EINVAL with err saying which field and what was expected. The field
 * named in errors is prefix + key ("rois[1]." + "x"); prefix may be NULL. */
#define RT_RPC_REQUIRED		(1u << 0)
#define RT_RPC_MIN_EXCLUSIVE	(1u << 1)	/* numbers: > min, not >= */

struct rt_rpc_field {
	const json_t	*obj;		/* an object */
	const char	*prefix;	/* for messages; NULL = none */
	struct rt_rpc_err *err;
};

int rt_rpc_get_string(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, const char **ret);
int rt_rpc_get_int(const struct rt_rpc_field *f, const char *key,
		   unsigned flags, int64_t min, int64_t max, int64_t *ret);
/* Integers are accepted as numbers; finite, in [min, max]. */
int rt_rpc_get_number(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, double min, double max, double *ret);
int rt_rpc_get_bool(const struct rt_rpc_field *f, const char *key,
		    unsigned flags, int *ret);
/* names: NULL-terminated; *ret = the index of the match. */
int rt_rpc_get_enum(const struct rt_rpc_field *f, const char *key,
		    unsigned flags, const char *const *names, int *ret);
int rt_rpc_get_object(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, const json_t **ret);
int rt_rpc_get_array(const struct rt_rpc_field *f, const char *key,
		     unsigned flags, const json_t **ret);

/* -EINVAL naming the first member of f->obj not in known (NULL-terminated),
 * expected "one of: a, b, c"; 0 when all are known. */
int rt_rpc_check_keys(const struct rt_rpc_field *f, const char *const *known);

/* ---- hello ---- */

struct rt_rpc_limits {
	size_t	max_line_bytes;
	size_t	max_clients;
	size_t	client_out_bytes;
	double	client_stall_s;
	size_t	client_inflight;
	double	signal_rate_hz_max;
};

/* The defaults above. */
void rt_rpc_limits_default(struct rt_rpc_limits *l);

/* Checks hello's params: *ret_protocol the version asked (default 1),
 * *ret_client its "client" text (default "", borrowed from params).
 * 0, -EINVAL (types, unknown params) or -EPROTONOSUPPORT (a version out
 * of RT_PROTOCOL_MIN..RT_PROTOCOL_VERSION; data {requested, supported}). */
int rt_rpc_hello_check(const json_t *params, int64_t *ret_protocol,
		       const char **ret_client, struct rt_rpc_err *err);

/* hello's result: {protocol, server, capabilities, limits}. caps is
 * NULL-terminated. New reference; NULL on allocation failure. */
json_t *rt_rpc_hello_result(int64_t protocol, const char *server,
			    const char *const *caps,
			    const struct rt_rpc_limits *l);

/* ---- replies (client side) ---- */

enum rt_rpc_msg_kind {
	RT_RPC_MSG_RESULT,
	RT_RPC_MSG_ERROR,
	RT_RPC_MSG_EVENT,		/* a notification from the server */
};

struct rt_rpc_msg {
	json_t		*root;		/* owned */
	enum rt_rpc_msg_kind kind;
	json_t		*id;		/* result and error; json null possible */
	json_t		*result;	/* RESULT: borrowed from root */
	int		code;		/* ERROR */
	const char	*message;	/* ERROR: borrowed from root */
	json_t		*data;		/* ERROR: borrowed, may be NULL */
	const char	*method;	/* EVENT */
	json_t		*params;	/* EVENT: borrowed, may be NULL */
};

/* Parses one line the server sent. 0, RT_EPROTO (not a JSON-RPC 2.0
 * response or notification; e names why, may be NULL) or -ENOMEM. */
int rt_rpc_parse_reply(const char *line, size_t len, struct rt_rpc_msg *ret,
		       struct rt_fmt_err *e);
void rt_rpc_msg_clear(struct rt_rpc_msg *m);

#endif
