/* events.c: notifications to subscribed connections (docs/protocol.md,
 * "Events"): event.take, event.health, the live match preview's
 * event.match* (preview.c builds them), and event.signal rate-limited per
 * subscriber (each event carries the newest sample; a subscriber gets at
 * most signal_rate_hz of them a second). A line is built once per event
 * and queued to each subscriber (client.c): a subscriber that does not
 * read is disconnected at its output cap, nobody waits for it. Costs:
 * O(subscribers) per event, plus one JSON build (per ROI filter for the
 * signal). */
#include <stdlib.h>
#include <string.h>

#include "daemon/daemon.h"
#include "formats/fmt_common.h"

static void broadcast(struct rtd *d, unsigned sub, const char *method,
		      json_t *params)
{
	char *line = NULL;
	size_t len;
	int any = 0;

	for (struct rtd_client *c = d->clients; c && !any; c = c->next)
		any = !c->dead && (c->subs & sub);
	if (!any || !params) {
		json_decref(params);
		return;
	}
	if (rt_rpc_notification_line(method, params, &line, &len) < 0)
		return;	/* it took params */
	for (struct rtd_client *c = d->clients; c; c = c->next)
		if (!c->dead && (c->subs & sub))
			rtd_client_send(c, line, len);
	free(line);
}

void rtd_event_take(struct rtd *d, const char *state,
		    const struct rtd_take_meta *m)
{
	broadcast(d, RTD_SUB_TAKE, "event.take",
		  json_pack("{s:s,s:o}", "state", state, "take",
			    rtd_take_meta_json(m)));
}

void rtd_event_health(struct rtd *d, const char *reason)
{
	broadcast(d, RTD_SUB_HEALTH, "event.health",
		  json_pack("{s:s,s:o}", "reason", reason, "camera",
			    rtd_camera_json(&d->cam)));
}

void rtd_event_match(struct rtd *d, const char *method, json_t *params)
{
	broadcast(d, RTD_SUB_MATCH, method, params);
}

/* Column name of live channel k (3 per ROI: s_mag, s_vy, s_vx). */
static void live_name(const struct rtd *d, size_t k, char *buf, size_t n)
{
	static const char *const what[3] = { "s_mag", "s_vy", "s_vx" };
	size_t roi = k / 3;

	snprintf(buf, n, "%s%s%.15s", what[k % 3], roi ? "_" : "",
		 roi ? d->cam.rois[roi].name : "");
}

static json_t *signal_params(struct rtd *d, const struct rt_stream_sample *s,
			     const char *roi)
{
	json_t *values = json_object(), *p;
	char name[RT_EXTRACT_NAME_MAX];

	if (!values)
		return NULL;
	json_object_set_new(values, "s", rt_json_number(s->d[0]));
	for (size_t k = 0; k < s->n; k++) {
		size_t r = k / 3;

		if (roi[0] && strcmp(roi, r ? d->cam.rois[r].name : "full"))
			continue;
		live_name(d, k, name, sizeof(name));
		json_object_set_new(values, name, rt_json_number(s->d[k]));
	}
	p = json_pack("{s:o,s:o}", "t_s", rt_json_number(s->t_s),
		      "values", values);
	if (p && d->rec)
		json_object_set_new(p, "take_t_s",
				    rt_json_number(s->t_s - (double)rtd_record_t0_us(d) * 1e-6));
	return p;
}

void rtd_event_signal(struct rtd *d, const struct rt_stream_sample *s)
{
	int64_t now = rtd_now_us();

	for (struct rtd_client *c = d->clients; c; c = c->next) {
		char *line = NULL;
		size_t len;
		json_t *p;

		if (c->dead || !(c->subs & RTD_SUB_SIGNAL) ||
		    (double)(now - c->last_signal_us) < 1e6 / c->signal_rate_hz)
			continue;
		c->last_signal_us = now;
		p = signal_params(d, s, c->signal_roi);
		if (p && rt_rpc_notification_line("event.signal", p, &line, &len) == 0) {
			rtd_client_send(c, line, len);
			free(line);
		}
	}
}
