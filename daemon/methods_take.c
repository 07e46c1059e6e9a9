/* methods_take.c: take.start, take.stop, take.save, take.rename and
 * take.delete, the RPC side of the take list (takes.c owns the list and
 * its saves). start is quick (with preview_ref it also builds the live
 * match preview, preview.h: O(N_ref log N_ref) on the loop, a few ms for
 * minutes of reference); stop/save/rename/delete write to disk on
 * the storage thread (call.h): prepare() checks the params and snapshots
 * on the loop, the handler writes (stop and save: a save, takes.h) and
 * builds the answer, finish() settles the list and sends the event. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "take"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"
#include "daemon/analysis.h"
#include "daemon/peer.h"
#include "daemon/preview.h"
#include "daemon/store.h"
#include "daemon/takes.h"

/* A take being saved, renamed or deleted waits for that first. */
static int check_idle(struct rtd_take *t, struct rt_rpc_err *err)
{
	if ((t->meta.state == RTD_TAKE_SAVED ||
	     t->meta.state == RTD_TAKE_UNSAVED) && !t->busy)
		return 0;
	rt_rpc_err_msg(err, -EBUSY, "busy: take '%s' is being written", t->meta.id);
	return -EBUSY;
}

/* Params {id} naming a take no storage job holds: save, delete. */
static int idle_take_param(struct rtd *d, const struct rt_rpc_request *req,
			   struct rtd_take **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { "id", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rtd_takes_param(d, req, ret, err)) < 0)
		return r;
	return check_idle(*ret, err);
}

/* 1..128 bytes of UTF-8 (jansson checked it), no control characters. */
static int check_name(const char *name, struct rt_rpc_err *err)
{
	size_t n = strlen(name);

	if (n == 0 || n > 128)
		return rt_rpc_err_param(err, "name", "1..128 bytes of text");
	for (size_t i = 0; i < n; i++)
		if ((unsigned char)name[i] < 0x20 || name[i] == 0x7f)
			return rt_rpc_err_param(err, "name", "text without control characters");
	return 0;
}

/* ---- take.start ---- */

/* A named ROI: the built-in halves or one from [analysis]. */
static int named_roi(struct rtd *d, const char *name, struct rt_roi *ret)
{
	struct rt_roi def[3];

	rt_flow_default_rois(def);
	for (size_t i = 0; i < 3; i++)
		if (!strcmp(def[i].name, name)) {
			*ret = def[i];
			return 0;
		}
	for (size_t i = 0; i < d->cfg.n_rois; i++)
		if (!strcmp(d->cfg.rois[i].name, name)) {
			*ret = d->cfg.rois[i];
			return 0;
		}
	return -ENOENT;
}

static int roi_object(const json_t *o, const char *field, struct rt_roi *roi,
		      struct rt_rpc_err *err)
{
	static const char *const known[] = { "name", "x", "y", "w", "h", NULL };
	struct rt_rpc_field f = { o, field, err };
	const char *name;
	int r;

	memset(roi, 0, sizeof(*roi));
	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &name)) < 0 ||
	    (r = rt_rpc_get_number(&f, "x", RT_RPC_REQUIRED, 0, 1, &roi->x)) < 0 ||
	    (r = rt_rpc_get_number(&f, "y", RT_RPC_REQUIRED, 0, 1, &roi->y)) < 0 ||
	    (r = rt_rpc_get_number(&f, "w", RT_RPC_REQUIRED | RT_RPC_MIN_EXCLUSIVE, 0, 1, &roi->w)) < 0 ||
	    (r = rt_rpc_get_number(&f, "h", RT_RPC_REQUIRED | RT_RPC_MIN_EXCLUSIVE, 0, 1, &roi->h)) < 0)
		return r;
	snprintf(roi->name, sizeof(roi->name), "%.15s", name);
	if (strlen(name) >= sizeof(roi->name) || rt_roi_check(roi) < 0 ||
	    !strcmp(name, "full") || !strcmp(name, "s")) {
		char fld[48];

		snprintf(fld, sizeof(fld), "%sname", field);
		return rt_rpc_err_param(err, fld, "1..15 characters of [A-Za-z0-9_-], not \"full\" or \"s\", inside the frame");
	}
	return 0;
}

/* rois param into meta (as given) and the analysis set (whole frame
 * first). Default: left and right. */
static int parse_rois(struct rtd *d, const json_t *a,
		      struct rtd_take_meta *m, struct rt_roi *set,
		      size_t *ret_n, struct rt_rpc_err *err)
{
	struct rt_roi def[3];
	const json_t *v;
	size_t i, n = 1;

	rt_flow_default_rois(def);
	set[0] = def[0];
	if (!a) {
		m->n_rois = 2;
		m->rois[0] = def[1];
		m->rois[1] = def[2];
		m->roi_named[0] = m->roi_named[1] = 1;
		set[1] = def[1];
		set[2] = def[2];
		*ret_n = 3;
		return 0;
	}
	if (json_array_size(a) > RT_FLOW_MAX_ROIS - 1)
		return rt_rpc_err_param(err, "rois", "at most 7 ROIs");
	json_array_foreach(a, i, v) {
		char field[32];
		struct rt_roi roi;
		int r, named = json_is_string(v);

		snprintf(field, sizeof(field), "rois[%zu]", i);
		if (named && named_roi(d, json_string_value(v), &roi) < 0)
			return rt_rpc_err_param(err, field, "\"full\", \"left\", \"right\", an [analysis] ROI name or {name,x,y,w,h}");
		if (!named && !json_is_object(v))
			return rt_rpc_err_param(err, field, "a string or {name,x,y,w,h}");
		strcat(field, ".");
		if (!named && (r = roi_object(v, field, &roi, err)) < 0)
			return r;
		m->rois[m->n_rois] = roi;
		m->roi_named[m->n_rois++] = (uint8_t)named;
		if (!strcmp(roi.name, "full"))
			continue;	/* always analysed, always first */
		for (size_t k = 1; k < n; k++)
			if (!strcmp(set[k].name, roi.name)) {
				field[strlen(field) - 1] = '\0';
				return rt_rpc_err_param(err, field, "ROI names given once");
			}
		set[n++] = roi;
	}
	*ret_n = n;
	return 0;
}

/* keep: in, the default (the config's); out, what was asked. */
static int start_params(struct rtd *d, const struct rt_rpc_request *req,
			struct rtd_take_meta *m, struct rt_roi *set,
			size_t *n_set, int64_t *t0, int *keep,
			struct rt_rpc_err *err)
{
	static const char *const known[] = {
		"role", "name", "rois", "playback_start_us", "scene_fps",
		"frame_at_t0", "keep_frames", "preview_ref", "preview_column",
		"preview_params", NULL,
	};
	static const char *const roles[] = { "reference", "new", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	const json_t *rois = NULL;
	const char *name;
	int role, r;
	int64_t now = rtd_now_us();

	*t0 = now;
	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_enum(&f, "role", RT_RPC_REQUIRED, roles, &role)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &name)) < 0 ||
	    (r = check_name(name, err)) < 0 ||
	    (r = rt_rpc_get_array(&f, "rois", 0, &rois)) < 0 ||
	    (r = rt_rpc_get_int(&f, "playback_start_us", 0, 0,
				now + RTD_FUTURE_MAX_US, t0)) < 0 ||
	    (r = rt_rpc_get_number(&f, "scene_fps", RT_RPC_MIN_EXCLUSIVE, 0, 1e6,
				   &m->scene_fps)) < 0 ||
	    (r = rt_rpc_get_number(&f, "frame_at_t0", 0, -1e12, 1e12,
				   &m->frame_at_t0)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "keep_frames", 0, keep)) < 0)
		return r;
	m->role = (enum rtd_role)role;
	snprintf(m->name, sizeof(m->name), "%s", name);
	m->playback_start_us = *t0;
	return parse_rois(d, rois, m, set, n_set, err);
}

/* preview_ref (a listed take), preview_column (default "s") and
 * preview_params (as correspond's params): the preview, or NULL when not
 * asked for. Checked after the other params, before the recording. */
static int preview_params(struct rtd *d, const struct rt_rpc_request *req,
			  struct rtd_preview **ret, struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	const char *id = NULL, *column = "s";
	const json_t *po = NULL;
	struct rtd_take *ref;
	struct rt_params p;
	int r;

	*ret = NULL;
	rt_params_default(&p);
	if ((r = rt_rpc_get_string(&f, "preview_ref", 0, &id)) < 0 ||
	    (r = rt_rpc_get_string(&f, "preview_column", 0, &column)) < 0 ||
	    (r = rt_rpc_get_object(&f, "preview_params", 0, &po)) < 0 ||
	    (r = rtd_analysis_params(po, &p, err)) < 0)
		return r;
	if (!id) {
		if (json_object_get(req->params, "preview_column") || po)
			return rt_rpc_err_param(err, "preview_ref", "a take id (preview_column and preview_params go with it)");
		return 0;
	}
	if ((r = rtd_takes_lookup(d, id, &ref, err)) < 0)
		return r;
	return rtd_preview_new(ref, column, &p, ret, err);
}

int rtd_m_take_start(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_client *c = ((struct rtd_call *)ctx)->client;
	struct rtd *d = c->d;
	struct rtd_take_meta m, out;
	struct rtd_preview *pv = NULL;
	struct rt_roi set[RT_FLOW_MAX_ROIS];
	size_t n_set = 0;
	int64_t t0;
	int keep = d->cfg.keep_frames, r;

	rtd_take_meta_init(&m);
	while (rtd_takes_find(d, m.id))
		rtd_take_make_id(m.id);
	r = start_params(d, req, &m, set, &n_set, &t0, &keep, err);
	m.owner_uid = c->uid;	/* peer.h: who may stop, rename, delete it */
	if (r == 0 && !d->rec)	/* busy is said by rtd_record_start */
		r = preview_params(d, req, &pv, err);
	if (r == 0)
		r = rtd_record_start(d, &m, set, n_set, t0, keep, pv, &out,
				     err);
	if (r < 0)
		return r;
	rtd_event_take(d, "started", &out);
	*ret = rtd_takes_result(&out);
	if (*ret && pv)
		json_object_set_new(*ret, "preview", rtd_preview_json(pv));
	return *ret ? 0 : -ENOMEM;
}

/* ---- take.stop and take.save: a save (takes.h) in a storage call ---- */

static void save_free(void *p)
{
	rtd_takes_save_free(p);
}

static int storage_error(int r, const char *state_dir, const char *id,
			 struct rt_rpc_err *err)
{
	char path[RTD_PATH_BUF];

	rtd_store_path(state_dir, id, NULL, path, sizeof(path));
	rt_rpc_err_msg(err, r, "storage error: %s", rt_strerror(r));
	rt_rpc_err_data(err, "path", json_string(path));
	/* Codes the map does not treat as storage errors still are here. */
	if (r != -ENOSPC && r != -EDQUOT && r != -EROFS && r != -EIO &&
	    r != -EFBIG && r != -ENOMEM)
		return -EIO;
	return r;
}

/* A take saved, but without the frames it was to keep: -32005 (the
 * disk's code), with the take as saved. */
static int frames_lost(const struct rtd_take_meta *m, const char *state_dir,
		       struct rt_rpc_err *err)
{
	int r = m->frames_errno ? m->frames_errno : -EIO;
	int code = storage_error(r, state_dir, m->id, err);

	rt_rpc_err_msg(err, code, "storage error: the frames could not be written (%s): the take was saved without them",
		       m->frames_error);
	rt_rpc_err_data(err, "take", rtd_take_meta_json(m));
	return code;
}

/* take.stop after the daemon ended the take itself: the camera went away
 * (-32009), or its frames could not be written (-32005). */
static int interrupted_error(struct rtd *d, const struct rtd_take_meta *m,
			     struct rt_rpc_err *err)
{
	if (m->frames_errno)
		return frames_lost(m, d->cfg.state_dir, err);
	rt_rpc_err_msg(err, -ENOLINK, "interrupted: the camera went away during the take");
	rt_rpc_err_data(err, "take", rtd_take_meta_json(m));
	return -ENOLINK;
}

static int stop_prepare(struct rtd *d, struct rtd_call *call,
			struct rt_rpc_err *err)
{
	static const char *const known[] = { NULL };
	struct rt_rpc_field f = { call->req.params, NULL, err };
	struct rtd_take_meta m, im;
	struct rtd_signals *sig = NULL;
	struct rtd_save *s;
	rt_keep *keep = NULL;
	int r = rt_rpc_check_keys(&f, known);

	if (r < 0)
		return r;
	if (rtd_record_meta(d) &&
	    (r = rtd_peer_may_change(d, call->client_id, rtd_record_meta(d),
				     "stop", err)) < 0)
		return r;
	s = rtd_takes_save_alloc(d);
	if (!s)
		return -ENOMEM;
	rtd_record_catch_up(d, rtd_now_us());
	r = rtd_record_stop(d, &m, &sig, &keep);
	if (r == -ESRCH && rtd_takes_pop_interrupted(d, &im)) {
		r = interrupted_error(d, &im, err);
	} else if (r == -ESRCH) {
		rt_rpc_err_msg(err, -ESRCH, "not recording");
	} else if (r == RT_ESHORT) {
		rt_rpc_err_msg(err, r, "too short: the take has fewer than 2 samples and was dropped");
		rt_rpc_err_data(err, "take", rtd_take_meta_json(&m));
		rtd_takes_discard_frames(d, m.id, keep);
		rtd_event_take(d, "stopped", &m);
	}
	if (r < 0) {
		rtd_takes_save_free(s);
		return r;
	}
	rtd_event_take(d, "stopped", &m);
	rtd_takes_save_begin(d, s, &m, sig, keep);
	call->data = s;
	return 0;
}

/* -32005 for a save that failed: the take as it is kept, unsaved. */
static int unsaved_error(const struct rtd_save *s, int r,
			 struct rt_rpc_err *err)
{
	int code = storage_error(r, s->state_dir, s->meta.id, err);

	rt_rpc_err_msg(err, code, "storage error: %s: the take is kept in memory, unsaved (without frames), and saved again every %g s or on take.save",
		       rt_strerror(r), s->retry_s);
	rt_rpc_err_data(err, "take", rtd_take_meta_json(&s->meta));
	return code;
}

/* The storage thread: the save, and its answer. */
int rtd_m_take_stop(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	struct rtd_save *s = call->data;
	int r = rtd_takes_save_write(s);

	(void)req;
	call->status = r;
	if (r < 0)
		return unsaved_error(s, r, err);
	/* take.save: the frames were lost with the first save, already said. */
	if (s->meta.frames_errno && !s->meta.interrupted && !s->again)
		return frames_lost(&s->meta, s->state_dir, err);
	*ret = rtd_takes_result(&s->meta);
	return *ret ? 0 : -ENOMEM;
}

static void save_finish(struct rtd *d, struct rtd_call *call)
{
	rtd_takes_save_done(d, call->data, call->status);
}

const struct rtd_method_ext rtd_ext_take_stop = {
	.kind = RTD_STORE, .prepare = stop_prepare, .finish = save_finish,
	.free_data = save_free,
};

static int save_prepare(struct rtd *d, struct rtd_call *call,
			struct rt_rpc_err *err)
{
	struct rtd_take *t;
	int r = idle_take_param(d, &call->req, &t, err);

	if (r < 0)
		return r;
	call->data = rtd_takes_save_again(d, t);
	return call->data ? 0 : -ENOMEM;
}

/* The storage thread: a saved take is answered as it is (take.save is
 * idempotent), an unsaved one is written as take.stop would. */
int rtd_m_take_save(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	struct rtd_save *s = call->data;

	if (s->meta.state == RTD_TAKE_UNSAVED)
		return rtd_m_take_stop(ctx, req, ret, err);
	call->status = 0;
	*ret = rtd_takes_result(&s->meta);
	return *ret ? 0 : -ENOMEM;
}

const struct rtd_method_ext rtd_ext_take_save = {
	.kind = RTD_STORE, .prepare = save_prepare, .finish = save_finish,
	.free_data = save_free,
};

/* ---- rename, delete ---- */

struct meta_data {
	struct rtd_take_meta meta;
	char		state_dir[RTD_PATH_MAX];
};

/* Lends t to the store thread: a copy of its metadata for the call, and
 * t busy until taken back. */
static int lend(struct rtd *d, struct rtd_call *call, struct rtd_take *t,
		struct meta_data **ret)
{
	struct meta_data *md = calloc(1, sizeof(*md));

	if (!md)
		return -ENOMEM;
	md->meta = t->meta;
	snprintf(md->state_dir, sizeof(md->state_dir), "%s", d->cfg.state_dir);
	t->busy = 1;
	call->data = md;
	*ret = md;
	return 0;
}

/* The lent take back on the loop, or NULL when the call failed (logged as
 * what failed) or the take is gone. */
static struct rtd_take *take_back(struct rtd *d, struct rtd_call *call,
				  const char *what)
{
	struct meta_data *md = call->data;
	struct rtd_take *t = rtd_takes_find(d, md->meta.id);

	if (!t)
		return NULL;
	t->busy = 0;
	if (call->status < 0) {
		rt_log(LOG_ERR, "take %s: %s failed: %s", md->meta.id, what,
		       rt_strerror(call->status));
		return NULL;
	}
	return t;
}

static int rename_prepare(struct rtd *d, struct rtd_call *call,
			  struct rt_rpc_err *err)
{
	static const char *const known[] = { "id", "name", NULL };
	struct rt_rpc_field f = { call->req.params, NULL, err };
	struct rtd_take *t;
	struct meta_data *md;
	const char *name;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &name)) < 0 ||
	    (r = check_name(name, err)) < 0 ||
	    (r = rtd_takes_param(d, &call->req, &t, err)) < 0 ||
	    (r = check_idle(t, err)) < 0 ||
	    (r = rtd_peer_may_change(d, call->client_id, &t->meta, "rename",
				     err)) < 0 ||
	    (r = lend(d, call, t, &md)) < 0)
		return r;
	snprintf(md->meta.name, sizeof(md->meta.name), "%s", name);
	return 0;
}

int rtd_m_take_rename(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	struct meta_data *md = call->data;
	/* Unsaved: renamed in memory, written with the next save. */
	int r = md->meta.state == RTD_TAKE_UNSAVED ? 0 :
		rtd_store_write_meta(md->state_dir, &md->meta);

	(void)req;
	call->status = r;
	if (r < 0)
		return storage_error(r, md->state_dir, md->meta.id, err);
	*ret = rtd_takes_result(&md->meta);
	return *ret ? 0 : -ENOMEM;
}

static void rename_finish(struct rtd *d, struct rtd_call *call)
{
	struct meta_data *md = call->data;
	struct rtd_take *t = take_back(d, call, "rename");

	if (!t)
		return;
	memcpy(t->meta.name, md->meta.name, sizeof(t->meta.name));
	rtd_event_take(d, "renamed", &t->meta);
}

const struct rtd_method_ext rtd_ext_take_rename = {
	.kind = RTD_STORE, .prepare = rename_prepare, .finish = rename_finish,
	.free_data = free,
};

static int delete_prepare(struct rtd *d, struct rtd_call *call,
			  struct rt_rpc_err *err)
{
	struct rtd_take *t;
	struct meta_data *md;
	int r = idle_take_param(d, &call->req, &t, err);

	if (r == 0)
		r = rtd_peer_may_change(d, call->client_id, &t->meta, "delete",
					err);
	if (r < 0)
		return r;
	return lend(d, call, t, &md);
}

int rtd_m_take_delete(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	struct meta_data *md = call->data;
	int r = md->meta.state == RTD_TAKE_UNSAVED ? 0 :
		rtd_store_delete(md->state_dir, md->meta.id);

	(void)req;
	call->status = r;
	if (r < 0)
		return storage_error(r, md->state_dir, md->meta.id, err);
	*ret = json_pack("{s:s}", "deleted", md->meta.id);
	return *ret ? 0 : -ENOMEM;
}

static void delete_finish(struct rtd *d, struct rtd_call *call)
{
	struct meta_data *md = call->data;
	struct rtd_take *t = take_back(d, call, "delete");

	if (!t)
		return;
	rtd_cache_forget(d->cache, md->meta.id);
	rtd_takes_remove(d, t);
	rt_log(LOG_INFO, "take %s deleted", md->meta.id);
	rtd_event_take(d, "deleted", &md->meta);
}

const struct rtd_method_ext rtd_ext_take_delete = {
	.kind = RTD_STORE, .prepare = delete_prepare, .finish = delete_finish,
	.free_data = free,
};
