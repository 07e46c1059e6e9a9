/* methods_read.c: take.list (quick), take.get and take.export. A take's
 * signals as JSON or CSV are big (a 1-hour take: 216 000 samples, ~40 MB
 * of JSON, 2.5-3.5 s to build here), so get and export are store calls
 * (call.h): prepare() on the loop checks the params and takes a reference
 * to the take's immutable signals and a copy of its metadata, the reply
 * is built on the storage thread, and the loop goes on serving the camera
 * and the other clients meanwhile. The storage thread keeps the calls of
 * one connection in order; a save queued behind a big reply waits for it
 * (nothing is lost: the recording ended before take.stop queued it). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "base/rt_err.h"
#include "daemon/call.h"
#include "daemon/store.h"
#include "daemon/takes.h"
#include "formats/fmt_common.h"

int rtd_m_take_list(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd *d = ((struct rtd_call *)ctx)->d;
	const struct rtd_take_meta *rec = rtd_record_meta(d);
	json_t *a;
	int r = rt_rpc_check_keys(&f, known);

	if (r < 0)
		return r;
	a = json_array();
	for (struct rtd_take *t = d->takes; a && t; t = t->next)
		json_array_append_new(a, rtd_take_meta_json(&t->meta));
	if (a && rec)
		json_array_append_new(a, rtd_take_meta_json(rec));
	*ret = json_pack("{s:o}", "takes", a);
	return *ret ? 0 : -ENOMEM;
}

/* What the storage thread needs of a take to answer about it. */
struct read_data {
	struct rtd_take_meta meta;
	struct rtd_signals *sig;	/* NULL: take.get without signals */
	json_t		*frames;	/* where its frames are, or NULL */
};

static void read_free(void *p)
{
	struct read_data *rd = p;

	rtd_signals_unref(rd->sig);
	json_decref(rd->frames);
	free(rd);
}

/* Where a saved take's frames are, for a replay (the file is the
 * daemon's: read or copy it, never change it); NULL without frames. */
static json_t *frames_json(struct rtd *d, const struct rtd_take *t)
{
	char p[RTD_PATH_BUF];
	struct stat st;

	if (!t->meta.has_frames || t->meta.state != RTD_TAKE_SAVED ||
	    rtd_store_path(d->cfg.state_dir, t->meta.id, "frames.rtv", p,
			   sizeof(p)) < 0 || stat(p, &st) < 0)
		return NULL;
	return json_pack("{s:s,s:I,s:I,s:s}", "path", p,
			 "n_frames", (json_int_t)t->meta.n_frames,
			 "bytes", (json_int_t)st.st_size,
			 "format", t->meta.camera.format);
}

/* The snapshot of the take named by params (known: the keys allowed),
 * into call->data; with_sig: its signals too. */
static int read_prepare(struct rtd *d, struct rtd_call *call,
			const char *const *known, int with_sig,
			struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { call->req.params, NULL, err };
	struct read_data *rd;
	struct rtd_take *t;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rtd_takes_param(d, &call->req, &t, err)) < 0)
		return r;
	rd = calloc(1, sizeof(*rd));
	if (!rd)
		return -ENOMEM;
	rd->meta = t->meta;
	rd->sig = with_sig ? rtd_signals_ref(t->sig) : NULL;
	rd->frames = frames_json(d, t);
	call->data = rd;
	return 0;
}

/* res's "frames" member, when the take has frames. */
static void add_frames(const struct read_data *rd, json_t *res)
{
	if (res && rd->frames)
		json_object_set(res, "frames", rd->frames);
}

/* ---- take.get ---- */

static int get_prepare(struct rtd *d, struct rtd_call *call,
		       struct rt_rpc_err *err)
{
	static const char *const known[] = { "id", "signals", NULL };
	struct rt_rpc_field f = { call->req.params, NULL, err };
	int sig = 0;
	int r = rt_rpc_get_bool(&f, "signals", 0, &sig);

	if (r < 0)
		return r;
	return read_prepare(d, call, known, sig, err);
}

static json_t *signals_json(const struct rtd_signals *s)
{
	json_t *t = json_array(), *cols = json_object();

	for (size_t i = 0; t && i < s->n; i++)
		json_array_append_new(t, rt_json_number(s->t[i]));
	for (size_t c = 0; cols && c < s->n_cols; c++) {
		json_t *a = json_array();

		for (size_t i = 0; a && i < s->n; i++)
			json_array_append_new(a, rt_json_number(s->v[i * s->n_cols + c]));
		json_object_set_new(cols, s->names[c], a);
	}
	return json_pack("{s:o,s:o}", "t", t, "columns", cols);
}

/* The storage thread. */
int rtd_m_take_get(void *ctx, const struct rt_rpc_request *req,
		   json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	const struct read_data *rd = call->data;

	(void)req;
	(void)err;
	*ret = rtd_takes_result(&rd->meta);
	if (*ret && rd->sig)
		json_object_set_new(*ret, "signals", signals_json(rd->sig));
	add_frames(rd, *ret);
	call->status = *ret ? 0 : -ENOMEM;
	return call->status;
}

const struct rtd_method_ext rtd_ext_take_get = {
	.kind = RTD_STORE, .prepare = get_prepare, .free_data = read_free,
};

/* ---- take.export ---- */

static int export_prepare(struct rtd *d, struct rtd_call *call,
			  struct rt_rpc_err *err)
{
	static const char *const known[] = { "id", NULL };

	return read_prepare(d, call, known, 1, err);
}

/* The storage thread. */
int rtd_m_take_export(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	const struct read_data *rd = call->data;
	char *text = NULL;
	size_t len = 0;
	FILE *mem = open_memstream(&text, &len);
	int r = mem ? 0 : -ENOMEM;

	(void)req;
	(void)err;
	if (mem) {
		r = rtd_store_write_csv(rd->sig, &rd->meta, mem);
		if (fclose(mem) != 0 && r == 0)
			r = -ENOMEM;
	}
	if (r == 0) {
		*ret = json_pack("{s:s%,s:o}", "csv", text, len, "meta",
				 rtd_take_meta_json(&rd->meta));
		r = *ret ? 0 : -ENOMEM;
	}
	if (r == 0)
		add_frames(rd, *ret);
	free(text);
	call->status = r;
	return r;
}

const struct rtd_method_ext rtd_ext_take_export = {
	.kind = RTD_STORE, .prepare = export_prepare, .free_data = read_free,
};
