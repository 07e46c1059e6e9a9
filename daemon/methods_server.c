/* methods_server.c: the quick methods about the server itself: hello,
 * status, camera.get/set, subscribe/unsubscribe (docs/protocol.md). Each
 * runs on the main loop in O(clients) at most; camera.set reopens the
 * camera (tens of ms). */
#include <errno.h>
#include <string.h>

#define RT_LOG_TAG "methods"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"
#include "formats/fmt_common.h"

static struct rtd_client *client_of(void *ctx)
{
	return ((struct rtd_call *)ctx)->client;
}

/* -ENODEV with {device, errno} for camera failures; never -ENOENT (that
 * code means "no such take" on the wire). */
static int camera_error(struct rtd *d, int r, struct rt_rpc_err *err)
{
	const char *name = strerrorname_np(r < 0 && r > -4096 ? -r : ENODEV);

	rt_rpc_err_msg(err, -ENODEV, "camera unavailable: %s", rt_strerror(r));
	rt_rpc_err_data(err, "device", d->cam.state == RTD_CAM_NONE ?
			json_null() : json_string(d->cfg.device));
	rt_rpc_err_data(err, "errno", json_string(name ? name : "ENODEV"));
	return -ENODEV;
}

/* The limits protocol/ does not know of (they are the daemon's): added
 * to hello's "limits" beside its own. */
static int hello_limits(const struct rtd_config *cfg, json_t *result)
{
	json_t *l = json_object_get(result, "limits");

	if (!l || json_object_set_new(l, "max_clients_per_uid",
				      json_integer(cfg->max_clients_per_uid)) ||
	    json_object_set_new(l, "first_request_s",
				json_real(cfg->first_request_s)) ||
	    json_object_set_new(l, "partial_line_s",
				json_real(cfg->partial_line_s)) ||
	    json_object_set_new(l, "max_correspond_cells",
				json_integer((json_int_t)cfg->max_correspond_cells)) ||
	    json_object_set_new(l, "max_input_bytes",
				json_integer((json_int_t)cfg->max_input_bytes))) {
		json_decref(result);
		return -ENOMEM;
	}
	return 0;
}

int rtd_m_hello(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		struct rt_rpc_err *err)
{
	static const char *const caps_cam[] = {
		"camera", "takes", "takes.frames", "takes.save", "import.video",
		"import.csv", "correspond",
		"retime", "events.take", "events.health", "events.signal",
		"progress", "events.match", "take.preview", NULL,
	};
	struct rtd_client *c = client_of(ctx);
	const char *client = "";
	int64_t proto = 1;
	int r = rt_rpc_hello_check(req->params, &proto, &client, err);

	if (r < 0)
		return r;
	rt_log(LOG_INFO, "client %llu (pid %d) is '%s', protocol %lld",
	       (unsigned long long)c->id, (int)c->pid, client, (long long)proto);
	/* Without a camera the first capability goes. */
	*ret = rt_rpc_hello_result(proto, RTD_SERVER_NAME,
				   c->d->cam.state == RTD_CAM_NONE ? caps_cam + 1 :
				   caps_cam, &c->d->limits);
	if (!*ret || (r = hello_limits(&c->d->cfg, *ret)) < 0) {
		*ret = NULL;
		return -ENOMEM;
	}
	return 0;
}

static json_int_t n_unsaved(const struct rtd *d)
{
	json_int_t n = 0;

	for (const struct rtd_take *t = d->takes; t; t = t->next)
		n += t->meta.state == RTD_TAKE_UNSAVED;
	return n;
}

static json_t *recording_json(struct rtd *d)
{
	const struct rtd_take_meta *m = rtd_record_meta(d);

	if (!m)
		return json_null();
	return json_pack("{s:s,s:s,s:s,s:o}", "id", m->id, "role",
			 rtd_role_name(m->role), "name", m->name, "elapsed_s",
			 rt_json_number((double)(rtd_now_us() - rtd_record_t0_us(d)) * 1e-6));
}

int rtd_m_status(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err)
{
	static const char *const known[] = { NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd *d = client_of(ctx)->d;
	int r = rt_rpc_check_keys(&f, known);

	if (r < 0)
		return r;
	*ret = json_pack("{s:o,s:o,s:o,s:I,s:I,s:I,s:s}",
			 "camera", rtd_camera_json(&d->cam),
			 "recording", recording_json(d),
			 "uptime_s", rt_json_number((double)(rtd_now_us() - d->start_us) * 1e-6),
			 "clients", (json_int_t)d->n_clients,
			 "takes", (json_int_t)d->n_takes,
			 "takes_unsaved", n_unsaved(d),
			 "version", RTD_SERVER_NAME);
	return *ret ? 0 : -ENOMEM;
}

int rtd_m_camera_get(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd *d = client_of(ctx)->d;
	int r = rt_rpc_check_keys(&f, known);

	if (r < 0)
		return r;
	if (d->cam.state == RTD_CAM_NONE)
		return camera_error(d, -ENODEV, err);
	*ret = rtd_camera_controls_json(&d->cam);
	return *ret ? 0 : -ENOMEM;
}

int rtd_m_camera_set(void *ctx, const struct rt_rpc_request *req,
		     json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = {
		"auto_exposure_off", "exposure_max_100us", "focus_lock", NULL,
	};
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd *d = client_of(ctx)->d;
	struct rt_capture_controls k = d->cam.controls;
	int64_t exp;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "auto_exposure_off", 0, &k.auto_exposure_off)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "focus_lock", 0, &k.focus_lock)) < 0 ||
	    (r = rt_rpc_get_int(&f, "exposure_max_100us", 0, 1, 100000, &exp)) < 0)
		return r;
	if (r == 1)
		k.exposure_max_100us = (int32_t)exp;
	if (d->cam.state == RTD_CAM_NONE)
		return camera_error(d, -ENODEV, err);
	if (d->rec) {
		rt_rpc_err_msg(err, -EBUSY, "busy: the camera cannot change while a take records");
		rt_rpc_err_data(err, "recording", rtd_take_meta_json(rtd_record_meta(d)));
		return -EBUSY;
	}
	r = rtd_camera_set_controls(&d->cam, &k);
	if (r < 0)
		return camera_error(d, r, err);
	rtd_event_health(d, "reconfigured");
	*ret = rtd_camera_controls_json(&d->cam);
	return *ret ? 0 : -ENOMEM;
}

/* ---- subscriptions ---- */

static const char *const event_names[] = { "take", "health", "signal", "match", NULL };

static json_t *subscribed_json(const struct rtd_client *c)
{
	json_t *a = json_array();

	for (int i = 0; a && event_names[i]; i++)
		if (c->subs & (1u << i))
			json_array_append_new(a, json_string(event_names[i]));
	return json_pack("{s:o}", "subscribed", a);
}

/* The events array: a set of RTD_SUB_* bits. */
static int events_mask(const json_t *a, int required, unsigned *ret,
		       struct rt_rpc_err *err)
{
	unsigned mask = 0;
	const json_t *v;
	size_t i;

	if (required && json_array_size(a) == 0)
		return rt_rpc_err_param(err, "events", "a non-empty array of \"take\", \"health\", \"signal\", \"match\"");
	json_array_foreach(a, i, v) {
		char field[32];
		int k;

		snprintf(field, sizeof(field), "events[%zu]", i);
		for (k = 0; event_names[k]; k++)
			if (json_is_string(v) && !strcmp(json_string_value(v), event_names[k]))
				break;
		if (!event_names[k])
			return rt_rpc_err_param(err, field, "one of: take, health, signal, match");
		mask |= 1u << k;
	}
	*ret = mask;
	return 0;
}

int rtd_m_subscribe(void *ctx, const struct rt_rpc_request *req,
		    json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { "events", "signal_rate_hz", "roi", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd_client *c = client_of(ctx);
	double rate = RT_RPC_SIGNAL_RATE_DEFAULT_HZ;
	const char *roi = "";
	const json_t *ev;
	unsigned mask;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_array(&f, "events", RT_RPC_REQUIRED, &ev)) < 0 ||
	    (r = events_mask(ev, 1, &mask, err)) < 0 ||
	    (r = rt_rpc_get_number(&f, "signal_rate_hz", RT_RPC_MIN_EXCLUSIVE, 0,
				   c->d->limits.signal_rate_hz_max, &rate)) < 0 ||
	    (r = rt_rpc_get_string(&f, "roi", 0, &roi)) < 0)
		return r;
	if (strlen(roi) >= sizeof(c->signal_roi))
		return rt_rpc_err_param(err, "roi", "an ROI name of 1..15 characters");
	c->subs |= mask;
	c->signal_rate_hz = rate;
	snprintf(c->signal_roi, sizeof(c->signal_roi), "%s", roi);
	*ret = subscribed_json(c);
	return *ret ? 0 : -ENOMEM;
}

int rtd_m_unsubscribe(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err)
{
	static const char *const known[] = { "events", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd_client *c = client_of(ctx);
	const json_t *ev = NULL;
	unsigned mask = RTD_SUB_TAKE | RTD_SUB_HEALTH | RTD_SUB_SIGNAL |
			RTD_SUB_MATCH;
	int r;

	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_array(&f, "events", 0, &ev)) < 0)
		return r;
	if (r == 1 && (r = events_mask(ev, 0, &mask, err)) < 0)
		return r;
	c->subs &= ~mask;
	*ret = subscribed_json(c);
	return *ret ? 0 : -ENOMEM;
}

/* cancel {id}: this connection's long call with that request id (queued
 * or running) gives up; its reply is then an error. A client that times
 * out sends it as a notification. */
int rtd_m_cancel(void *ctx, const struct rt_rpc_request *req, json_t **ret,
		 struct rt_rpc_err *err)
{
	static const char *const known[] = { "id", NULL };
	struct rt_rpc_field f = { req->params, NULL, err };
	struct rtd_client *c = client_of(ctx);
	const json_t *id = json_object_get(req->params, "id");
	int r = rt_rpc_check_keys(&f, known);

	if (r < 0)
		return r;
	if (!json_is_integer(id) && !json_is_string(id))
		return rt_rpc_err_param(err, "id", "the id (a number or a string) of a request of this connection");
	*ret = json_pack("{s:b}", "cancelled",
			 rtd_progress_cancel_call(c->d, c->id, id) > 0);
	return *ret ? 0 : -ENOMEM;
}
