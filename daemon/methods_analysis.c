/* methods_analysis.c: correspond and retime (long calls, call.h).
 * prepare() on the loop resolves take ids to their (immutable, counted)
 * signal tables and frames at t = 0; the handler on the compute thread
 * reads the request and those tables only: it builds the two inputs
 * (a take's column copied out, or an inline signal), looks the result up
 * in the cache, else runs analysis.c and stores the answer.
 * Cache keys: method, each side's identity (take id, or a hash of the
 * inline values), column, every parameter (rt_params_json), and for
 * retime the frames at t = 0, channels and a hash of the curves text. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "daemon/analysis.h"
#include "daemon/call.h"
#include "daemon/takes.h"
#include "formats/fmt_common.h"
#include "formats/params_text.h"
#include "formats/signal_csv.h"

#define KEY_MAX 4096

struct side {
	struct rtd_signals *sig;	/* a take's, or NULL: inline */
	char		id[RTD_ID_MAX];
	double		frame_at_t0;	/* the take's, NAN when not given */
	/* Filled on the compute thread. */
	double		*t;
	double		*v;
	size_t		n;
	char		key[64];
};

struct corr_data {
	struct side	ref;
	struct side	new_;
	struct rtd_cache *cache;
	size_t		max_cells;	/* the server's max_correspond_cells */
};

static void corr_free(void *p)
{
	struct corr_data *cd = p;

	rtd_signals_unref(cd->ref.sig);
	rtd_signals_unref(cd->new_.sig);
	free(cd->ref.t);
	free(cd->ref.v);
	free(cd->new_.t);
	free(cd->new_.v);
	free(cd);
}

/* ---- on the loop ---- */

static int resolve(struct rtd *d, const json_t *params, const char *field,
		   struct side *s, struct rt_rpc_err *err)
{
	const json_t *v = json_object_get(params, field);
	struct rtd_take *t;
	int r;

	s->frame_at_t0 = NAN;
	if (json_is_object(v))
		return 0;
	if (!json_is_string(v))
		return rt_rpc_err_param(err, field, "a take id or an inline signal {t: [...], COLUMN: [...]} (required)");
	r = rtd_takes_lookup(d, json_string_value(v), &t, err);
	if (r < 0)
		return r;
	if (t->meta.state != RTD_TAKE_SAVED) {
		rt_rpc_err_msg(err, -ENOENT, "no such take '%.64s'", json_string_value(v));
		rt_rpc_err_data(err, "id", json_string(json_string_value(v)));
		return -ENOENT;
	}
	s->sig = rtd_signals_ref(t->sig);
	snprintf(s->id, sizeof(s->id), "%s", t->meta.id);
	s->frame_at_t0 = t->meta.frame_at_t0;
	return 0;
}

static int corr_prepare(struct rtd *d, struct rtd_call *call,
			struct rt_rpc_err *err)
{
	struct corr_data *cd = calloc(1, sizeof(*cd));
	int r;

	if (!cd)
		return -ENOMEM;
	cd->cache = d->cache;
	cd->max_cells = d->cfg.max_correspond_cells;
	call->data = cd;
	if ((r = resolve(d, call->req.params, "ref", &cd->ref, err)) < 0 ||
	    (r = resolve(d, call->req.params, "new", &cd->new_, err)) < 0)
		return r;
	return 0;
}

/* ---- on the compute thread ---- */

static int take_column(struct side *s, const char *field, const char *column,
		       struct rt_rpc_err *err)
{
	int c = rtd_signals_column(s->sig, column);

	if (c < 0) {
		char expected[RTD_MAX_COLS * RT_EXTRACT_NAME_MAX + 64];
		size_t k = (size_t)snprintf(expected, sizeof(expected),
					    "a column of take %s:", s->id);

		for (size_t i = 0; i < s->sig->n_cols && k < sizeof(expected); i++)
			k += (size_t)snprintf(expected + k, sizeof(expected) - k,
					      " %s", s->sig->names[i]);
		(void)field;
		return rt_rpc_err_param(err, "column", expected);
	}
	s->n = s->sig->n;
	s->t = malloc(s->n * sizeof(double));
	s->v = malloc(s->n * sizeof(double));
	if (!s->t || !s->v)
		return -ENOMEM;
	for (size_t i = 0; i < s->n; i++) {
		s->t[i] = s->sig->t[i];
		s->v[i] = s->sig->v[i * s->sig->n_cols + (size_t)c];
	}
	snprintf(s->key, sizeof(s->key), "%s", s->id);
	return 0;
}

static int number_array(const json_t *a, const char *field, double **ret,
			size_t *ret_n, struct rt_rpc_err *err)
{
	const json_t *v;
	size_t i, n = json_array_size(a);
	double *x;

	if (!json_is_array(a))
		return rt_rpc_err_param(err, field, "an array of numbers");
	if (n > RT_CSV_MAX_SAMPLES)
		return rt_rpc_err_limit(err, "samples", RT_CSV_MAX_SAMPLES, n);
	x = malloc((n ? n : 1) * sizeof(*x));
	if (!x)
		return -ENOMEM;
	json_array_foreach(a, i, v) {
		if (!json_is_number(v)) {
			char f[64];

			free(x);
			snprintf(f, sizeof(f), "%s[%zu]", field, i);
			return rt_rpc_err_param(err, f, "a number");
		}
		x[i] = json_number_value(v);
	}
	*ret = x;
	*ret_n = n;
	return 0;
}

static int inline_signal(const json_t *o, const char *field,
			 const char *column, struct side *s,
			 struct rt_rpc_err *err)
{
	char ft[48], fv[80];
	size_t nv = 0;
	int r;

	snprintf(ft, sizeof(ft), "%s.t", field);
	snprintf(fv, sizeof(fv), "%s.%s", field, column);
	if ((r = number_array(json_object_get(o, "t"), ft, &s->t, &s->n, err)) < 0 ||
	    (r = number_array(json_object_get(o, column), fv, &s->v, &nv, err)) < 0)
		return r;
	if (nv != s->n) {
		rt_rpc_err_msg(err, RT_EINPUT, "%s: %zu times but %zu values", field, s->n, nv);
		rt_rpc_err_data(err, "where", json_sprintf("params.%s", field));
		return RT_EINPUT;
	}
	snprintf(s->key, sizeof(s->key), "inline:%016" PRIx64,
		 rtd_hash(s->v, nv * sizeof(double),
			  rtd_hash(s->t, s->n * sizeof(double), RTD_HASH_INIT)));
	return 0;
}

static int build_side(const struct rt_rpc_request *req, const char *field,
		      const char *column, struct side *s,
		      struct rt_rpc_err *err)
{
	if (s->sig)
		return take_column(s, field, column, err);
	return inline_signal(json_object_get(req->params, field), field, column,
			     s, err);
}

/* Column, params and both sides: what correspond and retime share. */
static int common_inputs(const struct rt_rpc_request *req,
			 struct corr_data *cd, const char **column,
			 struct rt_params *p, struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	const json_t *po = NULL;
	int r;

	*column = "s";
	rt_params_default(p);
	if ((r = rt_rpc_get_string(&f, "column", 0, column)) < 0 ||
	    (r = rt_rpc_get_object(&f, "params", 0, &po)) < 0 ||
	    (r = rtd_analysis_params(po, p, err)) < 0 ||
	    (r = build_side(req, "ref", *column, &cd->ref, err)) < 0 ||
	    (r = build_side(req, "new", *column, &cd->new_, err)) < 0)
		return r;
	return 0;
}

static int params_key(const struct rt_params *p, char *buf, size_t n)
{
	json_t *j = rt_params_json(p);
	char *text = j ? rt_json_dumps(j, 0) : NULL;
	int r = text && strlen(text) < n ? 0 : -ENOMEM;

	if (r == 0)
		memcpy(buf, text, strlen(text) + 1);
	free(text);
	json_decref(j);
	return r;
}

static void sig_in(const struct side *s, const char *field,
		   struct rtd_sig_in *in)
{
	*in = (struct rtd_sig_in){ .t = s->t, .v = s->v, .n = s->n,
				   .field = field };
}

static size_t result_size(const json_t *j, size_t extra)
{
	return extra + 200 * (json_array_size(json_object_get(j, "pairs")) +
			      json_array_size(json_object_get(j, "matches")) +
			      json_array_size(json_object_get(j, "unmatched")) + 1);
}

int rtd_m_correspond(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { "ref", "new", "column", "params", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd_call *call = ctx;
	struct corr_data *cd = call->data;
	char key[KEY_MAX], pk[KEY_MAX - 256];
	struct rtd_sig_in ref, new_;
	struct rt_params p;
	const char *column;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = common_inputs(req, cd, &column, &p, err)) < 0 ||
	    (r = params_key(&p, pk, sizeof(pk))) < 0)
		return r;
	snprintf(key, sizeof(key), "correspond|%s|%s|%s|%s", cd->ref.key,
		 cd->new_.key, column, pk);
	*ret = rtd_cache_get(cd->cache, key);
	if (*ret)
		return 0;
	sig_in(&cd->ref, "ref", &ref);
	sig_in(&cd->new_, "new", &new_);
	r = rtd_analysis_correspond(&ref, &new_, &p, cd->max_cells, ret, err);
	if (r == 0)
		rtd_cache_put(cd->cache, key, *ret, result_size(*ret, 0));
	return r;
}

/* ---- retime ---- */

static int channels_param(const struct rt_rpc_request *req, const char ***ret,
			  size_t *ret_n, struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	const json_t *a = NULL, *v;
	const char **names;
	size_t i;
	int r = rt_rpc_get_array(&f, "channels", 0, &a);

	*ret = NULL;
	*ret_n = 0;
	if (r <= 0)
		return r;
	names = calloc(json_array_size(a) + 1, sizeof(*names));
	if (!names)
		return -ENOMEM;
	json_array_foreach(a, i, v) {
		char field[32];

		if (!json_is_string(v)) {
			free(names);
			snprintf(field, sizeof(field), "channels[%zu]", i);
			return rt_rpc_err_param(err, field, "a channel name");
		}
		names[i] = json_string_value(v);
	}
	*ret = names;
	*ret_n = json_array_size(a);
	return 0;
}

struct retime_opts {
	const json_t	*curves;
	double		ref_at0;
	double		new_at0;
	double		reg;
	int		time_only;
	int		amplitude;
	const char	**channels;
	size_t		n_channels;
};

static int retime_params(const struct rt_rpc_request *req,
			 const struct corr_data *cd, struct retime_opts *o,
			 struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	int r;

	o->ref_at0 = isfinite(cd->ref.frame_at_t0) ? cd->ref.frame_at_t0 : 0;
	o->new_at0 = isfinite(cd->new_.frame_at_t0) ? cd->new_.frame_at_t0 : 0;
	o->reg = NAN;
	o->time_only = 0;
	if ((r = rt_rpc_get_object(&f, "curves", RT_RPC_REQUIRED, &o->curves)) < 0 ||
	    (r = rt_rpc_get_number(&f, "ref_frame_at_t0", 0, -1e12, 1e12, &o->ref_at0)) < 0 ||
	    (r = rt_rpc_get_number(&f, "new_frame_at_t0", 0, -1e12, 1e12, &o->new_at0)) < 0 ||
	    (r = rt_rpc_get_number(&f, "regularization", 0, 0, 1e12, &o->reg)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "time_only_handles", 0, &o->time_only)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "amplitude", 0, &o->amplitude)) < 0)
		return r;
	return channels_param(req, &o->channels, &o->n_channels, err);
}

static void retime_key(const struct corr_data *cd, const char *column,
		       const char *pk, const struct retime_opts *o,
		       uint64_t curves_hash, char *key, size_t n)
{
	uint64_t ch = RTD_HASH_INIT;

	for (size_t i = 0; i < o->n_channels; i++)
		ch = rtd_hash(o->channels[i], strlen(o->channels[i]) + 1, ch);
	snprintf(key, n, "retime|%s|%s|%s|%.17g|%.17g|%016" PRIx64 "|%zu|%016" PRIx64 "|%s",
		 cd->ref.key, cd->new_.key, column, o->ref_at0, o->new_at0,
		 ch, o->n_channels, curves_hash, pk);
}

static int retime_run(struct corr_data *cd, const struct retime_opts *o,
		      const char *key, const char *text, struct rt_params *p,
		      json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_retime_in in = {
		.curves = text, .curves_len = strlen(text),
		.ref_frame_at_t0 = o->ref_at0, .new_frame_at_t0 = o->new_at0,
		.channels = o->channels, .n_channels = o->n_channels,
	};
	struct rtd_sig_in ref, new_;
	int r;

	sig_in(&cd->ref, "ref", &ref);
	sig_in(&cd->new_, "new", &new_);
	r = rtd_analysis_retime(&ref, &new_, p, cd->max_cells, &in, ret, err);
	if (r == 0)
		rtd_cache_put(cd->cache, key, *ret, result_size(*ret, in.curves_len));
	return r;
}

int rtd_m_retime(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err)
{
	static const char *const known[] = {
		"ref", "new", "curves", "column", "ref_frame_at_t0",
		"new_frame_at_t0", "regularization", "channels",
		"time_only_handles", "amplitude", "params", NULL,
	};
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd_call *call = ctx;
	struct corr_data *cd = call->data;
	struct retime_opts o = { 0 };
	char key[KEY_MAX], pk[KEY_MAX - 512], *text = NULL;
	const char *column;
	struct rt_params p;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = common_inputs(req, cd, &column, &p, err)) < 0 ||
	    (r = retime_params(req, cd, &o, err)) < 0)
		goto out;
	if (isfinite(o.reg))
		p.regularization = o.reg;
	if (o.time_only)
		p.handle_mode = RT_HANDLES_TIME_ONLY;
	if (o.amplitude)
		p.amplitude = 1;
	r = params_key(&p, pk, sizeof(pk));
	/* One dump: the parser's input and the cache key's hash. */
	if (r == 0 && !(text = rt_json_dumps(o.curves, 0)))
		r = -ENOMEM;
	if (r < 0)
		goto out;
	retime_key(cd, column, pk, &o, rtd_hash(text, strlen(text), RTD_HASH_INIT),
		   key, sizeof(key));
	*ret = rtd_cache_get(cd->cache, key);
	if (!*ret)
		r = retime_run(cd, &o, key, text, &p, ret, err);
out:
	free(text);
	free(o.channels);
	return r;
}

const struct rtd_method_ext rtd_ext_correspond = {
	.kind = RTD_LONG, .prepare = corr_prepare, .free_data = corr_free,
};

const struct rtd_method_ext rtd_ext_retime = {
	.kind = RTD_LONG, .prepare = corr_prepare, .free_data = corr_free,
};
