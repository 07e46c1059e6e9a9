/* rpc_params.c: typed access to a method's params with -32602 reports that
 * name the field and the expected type (docs/protocol.md: JSON null counts
 * as absent, unknown members are refused), and the hello handshake's
 * check and result. O(1) per field; rt_rpc_check_keys O(members x known). */
#include <errno.h>
#include <float.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "protocol/rpc.h"

/* prefix + key, for messages. */
static const char *field_name(const struct rt_rpc_field *f, const char *key,
			      char *buf, size_t size)
{
	if (!f->prefix || !f->prefix[0])
		return key;
	snprintf(buf, size, "%s%s", f->prefix, key);
	return buf;
}

static int wrong(const struct rt_rpc_field *f, const char *key,
		 const char *expected)
{
	char buf[256];

	return rt_rpc_err_param(f->err, field_name(f, key, buf, sizeof(buf)),
				expected);
}

/* The member, NULL when absent or null; -EINVAL when required and so. */
static int fetch(const struct rt_rpc_field *f, const char *key,
		 unsigned flags, const char *expected, json_t **ret)
{
	json_t *v = json_object_get(f->obj, key);
	char what[192];

	if (!v || json_is_null(v)) {
		if (!(flags & RT_RPC_REQUIRED))
			return 0;
		snprintf(what, sizeof(what), "%s (required)", expected);
		return wrong(f, key, what);
	}
	*ret = v;
	return 1;
}

int rt_rpc_get_string(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, const char **ret)
{
	json_t *v = NULL;
	int r = fetch(f, key, flags, "a string", &v);

	if (r <= 0)
		return r;
	if (!json_is_string(v))
		return wrong(f, key, "a string");
	*ret = json_string_value(v);
	return 1;
}

int rt_rpc_get_int(const struct rt_rpc_field *f, const char *key,
		   unsigned flags, int64_t min, int64_t max, int64_t *ret)
{
	char what[128];
	json_t *v = NULL;
	json_int_t x;
	int r;

	if (min == INT64_MIN && max == INT64_MAX)
		snprintf(what, sizeof(what), "an integer");
	else
		snprintf(what, sizeof(what), "an integer in [%" PRId64 ", %" PRId64 "]",
			 min, max);
	r = fetch(f, key, flags, what, &v);
	if (r <= 0)
		return r;
	if (!json_is_integer(v))
		return wrong(f, key, what);
	x = json_integer_value(v);
	if (x < min || x > max)
		return wrong(f, key, what);
	*ret = x;
	return 1;
}

static void number_range_text(double min, double max, unsigned flags,
			      char *buf, size_t size)
{
	int lo = min > -DBL_MAX, hi = max < DBL_MAX;
	const char *open = flags & RT_RPC_MIN_EXCLUSIVE ? "(" : "[";

	if (lo && hi)
		snprintf(buf, size, "a number in %s%g, %g]", open, min, max);
	else if (lo)
		snprintf(buf, size, "a number %s %g",
			 flags & RT_RPC_MIN_EXCLUSIVE ? ">" : ">=", min);
	else if (hi)
		snprintf(buf, size, "a number <= %g", max);
	else
		snprintf(buf, size, "a finite number");
}

int rt_rpc_get_number(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, double min, double max, double *ret)
{
	char what[128];
	json_t *v = NULL;
	double x;
	int r;

	number_range_text(min, max, flags, what, sizeof(what));
	r = fetch(f, key, flags, what, &v);
	if (r <= 0)
		return r;
	if (!json_is_number(v))
		return wrong(f, key, what);
	x = json_number_value(v);
	if (!isfinite(x) || x < min || x > max ||
	    ((flags & RT_RPC_MIN_EXCLUSIVE) && x == min))
		return wrong(f, key, what);
	*ret = x;
	return 1;
}

int rt_rpc_get_bool(const struct rt_rpc_field *f, const char *key,
		    unsigned flags, int *ret)
{
	json_t *v = NULL;
	int r = fetch(f, key, flags, "true or false", &v);

	if (r <= 0)
		return r;
	if (!json_is_boolean(v))
		return wrong(f, key, "true or false");
	*ret = json_is_true(v);
	return 1;
}

/* "one of: a, b, c" into buf. */
static void list_text(const char *const *names, char *buf, size_t size)
{
	size_t used = (size_t)snprintf(buf, size, "one of:");

	for (size_t i = 0; names[i] && used < size; i++)
		used += (size_t)snprintf(buf + used, size - used, "%s %s",
					 i ? "," : "", names[i]);
}

int rt_rpc_get_enum(const struct rt_rpc_field *f, const char *key,
		    unsigned flags, const char *const *names, int *ret)
{
	char what[256];
	const char *s;
	json_t *v = NULL;
	int r;

	list_text(names, what, sizeof(what));
	r = fetch(f, key, flags, what, &v);
	if (r <= 0)
		return r;
	if (!json_is_string(v))
		return wrong(f, key, what);
	s = json_string_value(v);
	for (int i = 0; names[i]; i++) {
		if (!strcmp(names[i], s)) {
			*ret = i;
			return 1;
		}
	}
	return wrong(f, key, what);
}

int rt_rpc_get_object(const struct rt_rpc_field *f, const char *key,
		      unsigned flags, const json_t **ret)
{
	json_t *v = NULL;
	int r = fetch(f, key, flags, "an object", &v);

	if (r <= 0)
		return r;
	if (!json_is_object(v))
		return wrong(f, key, "an object");
	*ret = v;
	return 1;
}

int rt_rpc_get_array(const struct rt_rpc_field *f, const char *key,
		     unsigned flags, const json_t **ret)
{
	json_t *v = NULL;
	int r = fetch(f, key, flags, "an array", &v);

	if (r <= 0)
		return r;
	if (!json_is_array(v))
		return wrong(f, key, "an array");
	*ret = v;
	return 1;
}

int rt_rpc_check_keys(const struct rt_rpc_field *f, const char *const *known)
{
	const char *key;
	json_t *v;

	json_object_foreach((json_t *)f->obj, key, v) {
		size_t i = 0;

		while (known[i] && strcmp(known[i], key))
			i++;
		if (!known[i]) {
			char what[256];

			if (!known[0])
				snprintf(what, sizeof(what), "no params");
			else
				list_text(known, what, sizeof(what));
			return wrong(f, key, what);
		}
	}
	return 0;
}

/* ---- hello ---- */

void rt_rpc_limits_default(struct rt_rpc_limits *l)
{
	l->max_line_bytes = RT_RPC_MAX_LINE_DEFAULT;
	l->max_clients = RT_RPC_MAX_CLIENTS_DEFAULT;
	l->client_out_bytes = RT_RPC_CLIENT_OUT_DEFAULT;
	l->client_stall_s = RT_RPC_CLIENT_STALL_DEFAULT;
	l->client_inflight = RT_RPC_CLIENT_INFLIGHT_DEFAULT;
	l->signal_rate_hz_max = RT_RPC_SIGNAL_RATE_MAX_HZ;
}

static int unsupported(int64_t asked, struct rt_rpc_err *err)
{
	json_t *sup = json_array();

	for (int v = RT_PROTOCOL_MIN; sup && v <= RT_PROTOCOL_VERSION; v++)
		json_array_append_new(sup, json_integer(v));
	rt_rpc_err_msg(err, 0,
		       "unsupported protocol %" PRId64 ": this server speaks %d to %d",
		       asked, RT_PROTOCOL_MIN, RT_PROTOCOL_VERSION);
	rt_rpc_err_data(err, "requested", json_integer(asked));
	rt_rpc_err_data(err, "supported", sup);
	return -EPROTONOSUPPORT;
}

int rt_rpc_hello_check(const json_t *params, int64_t *ret_protocol,
		       const char **ret_client, struct rt_rpc_err *err)
{
	static const char *const known[] = { "client", "protocol", NULL };
	struct rt_rpc_field f = { .obj = params, .err = err };
	const char *client = "";
	int64_t v = 1;
	int r;

	r = rt_rpc_check_keys(&f, known);
	if (r >= 0)
		r = rt_rpc_get_string(&f, "client", 0, &client);
	if (r >= 0)
		r = rt_rpc_get_int(&f, "protocol", 0, INT64_MIN, INT64_MAX, &v);
	if (r < 0)
		return r;
	if (v < RT_PROTOCOL_MIN || v > RT_PROTOCOL_VERSION)
		return unsupported(v, err);
	*ret_protocol = v;
	*ret_client = client;
	return 0;
}

json_t *rt_rpc_hello_result(int64_t protocol, const char *server,
			    const char *const *caps,
			    const struct rt_rpc_limits *l)
{
	json_t *c = json_array();

	for (size_t i = 0; c && caps && caps[i]; i++)
		if (json_array_append_new(c, json_string(caps[i])) < 0) {
			json_decref(c);
			return NULL;
		}
	if (!c)
		return NULL;
	return json_pack("{s:I,s:s,s:o,s:{s:I,s:I,s:I,s:f,s:I,s:f}}",
			 "protocol", (json_int_t)protocol, "server", server,
			 "capabilities", c, "limits",
			 "max_line_bytes", (json_int_t)l->max_line_bytes,
			 "max_clients", (json_int_t)l->max_clients,
			 "client_out_bytes", (json_int_t)l->client_out_bytes,
			 "client_stall_s", l->client_stall_s,
			 "client_inflight", (json_int_t)l->client_inflight,
			 "signal_rate_hz_max", l->signal_rate_hz_max);
}
