/* methods.c: one wrapper per method of docs/protocol.md over
 * rt_client_call(): the argument struct becomes the params object (only
 * the fields given), the reply's member of interest is handed back.
 * Costs: building params is O(their size); inline JSON (curves, signals)
 * is shared by reference, not copied. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "client/lib/client_int.h"

/* ---- building params ---- */

/* Accumulates the first failure so the builders chain without checks. */
struct build {
	json_t	*o;
	int	r;
	struct rt_client_error *err;
};

static void put_new(struct build *b, const char *k, json_t *v,
		    const char *what)
{
	if (b->r < 0)
		goto out;
	if (!v) {
		b->r = client_fail(b->err, -EINVAL, "%s: %s", k, what);
		return;
	}
	if (json_object_set_new(b->o, k, v) < 0)
		b->r = client_fail(b->err, -ENOMEM, "out of memory");
	return;
out:
	json_decref(v);
}

static void put_str(struct build *b, const char *k, const char *v)
{
	if (v)
		put_new(b, k, json_string(v), "not valid UTF-8");
}

static void put_real(struct build *b, const char *k, const double *v)
{
	if (v)
		put_new(b, k, json_real(*v), "not a finite number");
}

static void put_int(struct build *b, const char *k, const int64_t *v)
{
	if (v)
		put_new(b, k, json_integer(*v), "out of memory");
}

static void put_bool(struct build *b, const char *k, const int *v)
{
	if (v)
		put_new(b, k, json_boolean(*v), "out of memory");
}

static void put_json(struct build *b, const char *k, const json_t *v)
{
	if (v)
		put_new(b, k, json_incref((json_t *)v), "out of memory");
}

static void put_take(struct build *b, const char *k,
		     const struct rt_client_take_ref *t)
{
	if (b->r < 0)
		return;
	if (!t->id == !t->signal)
		b->r = client_fail(b->err, -EINVAL,
				   "%s: give a take id or an inline signal, not %s",
				   k, t->id ? "both" : "neither");
	else if (t->id)
		put_str(b, k, t->id);
	else
		put_json(b, k, t->signal);
}

static struct build build_start(struct rt_client_error *err)
{
	struct build b = { .o = json_object(), .err = err };

	if (!b.o)
		b.r = client_fail(err, -ENOMEM, "out of memory");
	return b;
}

/* Calls method with b's params (consumed) and keeps result[member] (or
 * the whole result for member NULL) in *ret (may be NULL). */
static int call_build(rt_client *c, const char *method, struct build *b,
		      const char *member, json_t **ret,
		      struct rt_client_error *err)
{
	json_t *res = NULL, *v;
	int r;

	if (b->r < 0) {
		json_decref(b->o);
		return b->r;
	}
	r = rt_client_call(c, method, b->o, 0, &res, err);
	if (r < 0)
		return r;
	v = member ? json_object_get(res, member) : res;
	if (!v) {
		json_decref(res);
		return client_fail(err, -EPROTO,
				   "retimed's reply to '%s' lacks '%s'", method,
				   member);
	}
	if (ret)
		*ret = json_incref(v);
	json_decref(res);
	return 0;
}

static int call_plain(rt_client *c, const char *method, const char *member,
		      json_t **ret, struct rt_client_error *err)
{
	struct build b = build_start(err);

	return call_build(c, method, &b, member, ret, err);
}

/* ---- status, camera ---- */

int rt_client_status(rt_client *c, json_t **ret, struct rt_client_error *err)
{
	return call_plain(c, "status", NULL, ret, err);
}

int rt_client_camera_get(rt_client *c, json_t **ret,
			 struct rt_client_error *err)
{
	return call_plain(c, "camera.get", NULL, ret, err);
}

int rt_client_camera_set(rt_client *c, const struct rt_client_camera_set *a,
			 json_t **ret, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_bool(&b, "auto_exposure_off", a->auto_exposure_off);
	put_int(&b, "exposure_max_100us", a->exposure_max_100us);
	put_bool(&b, "focus_lock", a->focus_lock);
	return call_build(c, "camera.set", &b, NULL, ret, err);
}

/* ---- takes ---- */

static struct build take_start_params(const struct rt_client_take_start *a,
				      const struct rt_client_preview *pv,
				      struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "role", a->role);
	put_str(&b, "name", a->name);
	put_json(&b, "rois", a->rois);
	put_int(&b, "playback_start_us", a->playback_start_us);
	put_real(&b, "scene_fps", a->scene_fps);
	put_real(&b, "frame_at_t0", a->frame_at_t0);
	put_bool(&b, "keep_frames", a->keep_frames);
	if (pv) {
		put_str(&b, "preview_ref", pv->ref);
		put_str(&b, "preview_column", pv->column);
		put_json(&b, "preview_params", pv->params);
	}
	return b;
}

int rt_client_take_start(rt_client *c, const struct rt_client_take_start *a,
			 json_t **ret_take, struct rt_client_error *err)
{
	struct build b = take_start_params(a, NULL, err);

	return call_build(c, "take.start", &b, "take", ret_take, err);
}

int rt_client_take_start_ex(rt_client *c,
			    const struct rt_client_take_start *a,
			    const struct rt_client_preview *pv,
			    json_t **ret_result, struct rt_client_error *err)
{
	struct build b = take_start_params(a, pv, err);

	return call_build(c, "take.start", &b, NULL, ret_result, err);
}

int rt_client_take_stop(rt_client *c, json_t **ret_take,
			struct rt_client_error *err)
{
	return call_plain(c, "take.stop", "take", ret_take, err);
}

int rt_client_take_list(rt_client *c, json_t **ret_takes,
			struct rt_client_error *err)
{
	return call_plain(c, "take.list", "takes", ret_takes, err);
}

int rt_client_take_get(rt_client *c, const char *id, int signals,
		       json_t **ret, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "id", id);
	if (signals)
		put_bool(&b, "signals", &signals);
	return call_build(c, "take.get", &b, NULL, ret, err);
}

int rt_client_take_save(rt_client *c, const char *id, json_t **ret_take,
			struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "id", id);
	return call_build(c, "take.save", &b, "take", ret_take, err);
}

int rt_client_take_rename(rt_client *c, const char *id, const char *name,
			  json_t **ret_take, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "id", id);
	put_str(&b, "name", name);
	return call_build(c, "take.rename", &b, "take", ret_take, err);
}

int rt_client_take_delete(rt_client *c, const char *id,
			  struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "id", id);
	return call_build(c, "take.delete", &b, "deleted", NULL, err);
}

int rt_client_cancel(rt_client *c, int64_t request_id, int *ret_cancelled,
		     struct rt_client_error *err)
{
	struct build b = build_start(err);
	json_t *v = NULL;
	int r;

	put_int(&b, "id", &request_id);
	r = call_build(c, "cancel", &b, "cancelled", &v, err);
	if (r == 0 && ret_cancelled)
		*ret_cancelled = json_is_true(v);
	json_decref(v);
	return r;
}

int rt_client_take_export(rt_client *c, const char *id, char **ret_csv,
			  json_t **ret_meta, struct rt_client_error *err)
{
	struct build b = build_start(err);
	json_t *res = NULL, *csv;
	char *copy;
	int r;

	put_str(&b, "id", id);
	r = call_build(c, "take.export", &b, NULL, &res, err);
	if (r < 0)
		return r;
	csv = json_object_get(res, "csv");
	if (!json_is_string(csv)) {
		json_decref(res);
		return client_fail(err, -EPROTO,
				   "retimed's reply to 'take.export' lacks 'csv'");
	}
	copy = strdup(json_string_value(csv));
	if (!copy) {
		json_decref(res);
		return client_fail(err, -ENOMEM, "out of memory");
	}
	*ret_csv = copy;
	if (ret_meta)
		*ret_meta = json_incref(json_object_get(res, "meta"));
	json_decref(res);
	return 0;
}

int rt_client_take_import(rt_client *c, const struct rt_client_take_import *a,
			  json_t **ret_take, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_str(&b, "name", a->name);
	put_str(&b, "role", a->role);
	put_str(&b, "path", a->path);
	put_str(&b, "csv", a->csv);
	put_real(&b, "frame_at_t0", a->frame_at_t0);
	put_real(&b, "scene_fps", a->scene_fps);
	put_json(&b, "rois", a->rois);
	/* Asked for only where the daemon knows the param: unknown params
	 * are refused. */
	if (rt_client_has_capability(c, "progress"))
		put_bool(&b, "progress", &(const int){ 1 });
	return call_build(c, "take.import", &b, "take", ret_take, err);
}

/* ---- correspond, retime ---- */

json_t *rt_client_signal_json(const double *t, const double *v, size_t n,
			      const char *column)
{
	json_t *o = json_object(), *jt = json_array(), *jv = json_array();
	int bad = !o || !jt || !jv;

	for (size_t i = 0; i < n && !bad; i++)
		bad = json_array_append_new(jt, json_real(t[i])) < 0 ||
		      json_array_append_new(jv, json_real(v[i])) < 0;
	if (!bad)
		bad = json_object_set_new(o, "t", jt) < 0;
	else
		json_decref(jt);
	if (!bad)
		bad = json_object_set_new(o, column ? column : "s", jv) < 0;
	else
		json_decref(jv);
	if (bad) {
		json_decref(o);
		return NULL;
	}
	return o;
}

int rt_client_correspond(rt_client *c, const struct rt_client_correspond *a,
			 json_t **ret, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_take(&b, "ref", &a->ref);
	put_take(&b, "new", &a->new_);
	put_str(&b, "column", a->column);
	put_json(&b, "params", a->params);
	return call_build(c, "correspond", &b, NULL, ret, err);
}

static void put_channels(struct build *b, const char *const *names, size_t n)
{
	json_t *arr;

	if (!names || b->r < 0)
		return;
	arr = json_array();
	for (size_t i = 0; arr && i < n; i++)
		if (json_array_append_new(arr, json_string(names[i])) < 0) {
			json_decref(arr);
			arr = NULL;
		}
	put_new(b, "channels", arr, "not valid UTF-8");
}

int rt_client_retime(rt_client *c, const struct rt_client_retime *a,
		     json_t **ret, struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_take(&b, "ref", &a->ref);
	put_take(&b, "new", &a->new_);
	if (!a->curves && b.r == 0)
		b.r = client_fail(err, -EINVAL, "curves: required");
	put_json(&b, "curves", a->curves);
	put_str(&b, "column", a->column);
	put_real(&b, "ref_frame_at_t0", a->ref_frame_at_t0);
	put_real(&b, "new_frame_at_t0", a->new_frame_at_t0);
	put_real(&b, "regularization", a->regularization);
	put_channels(&b, a->channels, a->n_channels);
	put_bool(&b, "time_only_handles", a->time_only_handles);
	put_bool(&b, "amplitude", a->amplitude);
	put_json(&b, "params", a->params);
	return call_build(c, "retime", &b, NULL, ret, err);
}

/* ---- subscriptions ---- */

static const char *const ev_names[] = { "take", "health", "signal", "match" };
#define N_EV (sizeof(ev_names) / sizeof(ev_names[0]))

static json_t *event_list(unsigned events)
{
	json_t *arr = json_array();

	for (unsigned i = 0; arr && i < N_EV; i++)
		if ((events & (1u << i)) &&
		    json_array_append_new(arr, json_string(ev_names[i])) < 0) {
			json_decref(arr);
			arr = NULL;
		}
	return arr;
}

static int subscribed_mask(json_t *res, unsigned *ret)
{
	json_t *arr = json_object_get(res, "subscribed"), *v;
	unsigned mask = 0;
	size_t i;

	if (!json_is_array(arr))
		return -EPROTO;
	json_array_foreach(arr, i, v)
		for (unsigned k = 0; k < N_EV; k++)
			if (json_is_string(v) &&
			    !strcmp(json_string_value(v), ev_names[k]))
				mask |= 1u << k;
	if (ret)
		*ret = mask;
	return 0;
}

static int sub_call(rt_client *c, const char *method, struct build *b,
		    unsigned *ret, struct rt_client_error *err)
{
	json_t *res = NULL;
	int r = call_build(c, method, b, NULL, &res, err);

	if (r < 0)
		return r;
	r = subscribed_mask(res, ret);
	json_decref(res);
	if (r < 0)
		return client_fail(err, r, "retimed's reply to '%s' lacks 'subscribed'",
				   method);
	return 0;
}

int rt_client_subscribe(rt_client *c, unsigned events, double signal_rate_hz,
			const char *roi, unsigned *ret_subscribed,
			struct rt_client_error *err)
{
	struct build b = build_start(err);

	put_new(&b, "events", event_list(events), "out of memory");
	if (signal_rate_hz > 0)
		put_real(&b, "signal_rate_hz", &signal_rate_hz);
	put_str(&b, "roi", roi);
	return sub_call(c, "subscribe", &b, ret_subscribed, err);
}

int rt_client_unsubscribe(rt_client *c, unsigned events,
			  unsigned *ret_subscribed,
			  struct rt_client_error *err)
{
	struct build b = build_start(err);

	if (events)
		put_new(&b, "events", event_list(events), "out of memory");
	return sub_call(c, "unsubscribe", &b, ret_subscribed, err);
}
