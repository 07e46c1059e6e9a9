/* take.c: the take data model (take.h): signal tables grown by doubling
 * (amortized O(1) per row), ids, and TakeMeta <-> JSON. No I/O here. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>

#include "base/rt_err.h"
#include "core/signal.h"
#include "daemon/take.h"
#include "formats/fmt_common.h"

struct rtd_signals *rtd_signals_new(size_t n_cols,
				    const char (*names)[RT_EXTRACT_NAME_MAX])
{
	struct rtd_signals *s;

	if (n_cols == 0 || n_cols > RTD_MAX_COLS)
		return NULL;
	s = calloc(1, sizeof(*s));
	if (!s)
		return NULL;
	atomic_init(&s->refs, 1);
	s->n_cols = n_cols;
	memcpy(s->names, names, n_cols * sizeof(*names));
	return s;
}

static int grow(struct rtd_signals *s)
{
	size_t cap = s->cap ? 2 * s->cap : 1024;
	double *t = realloc(s->t, cap * sizeof(*t));
	double *v;
	uint8_t *g;

	if (!t)
		return -ENOMEM;
	s->t = t;
	v = realloc(s->v, cap * s->n_cols * sizeof(*v));
	if (!v)
		return -ENOMEM;
	s->v = v;
	g = realloc(s->gap, cap);
	if (!g)
		return -ENOMEM;
	s->gap = g;
	s->cap = cap;
	return 0;
}

int rtd_signals_append(struct rtd_signals *s, double t, const double *v,
		       int gap)
{
	if (s->n == s->cap && grow(s) < 0)
		return -ENOMEM;
	s->t[s->n] = t;
	memcpy(&s->v[s->n * s->n_cols], v, s->n_cols * sizeof(*v));
	s->gap[s->n] = (uint8_t)(gap != 0);
	s->n++;
	return 0;
}

struct rtd_signals *rtd_signals_ref(struct rtd_signals *s)
{
	if (s)
		atomic_fetch_add(&s->refs, 1);
	return s;
}

void rtd_signals_unref(struct rtd_signals *s)
{
	if (!s || atomic_fetch_sub(&s->refs, 1) != 1)
		return;
	free(s->t);
	free(s->v);
	free(s->gap);
	free(s);
}

int rtd_signals_column(const struct rtd_signals *s, const char *name)
{
	for (size_t i = 0; i < s->n_cols; i++)
		if (!strcmp(s->names[i], name))
			return (int)i;
	return -ENOENT;
}

const char *rtd_role_name(enum rtd_role r)
{
	return r == RTD_ROLE_NEW ? "new" : "reference";
}

int rtd_role_parse(const char *s, enum rtd_role *ret)
{
	if (!strcmp(s, "reference") || !strcmp(s, "ref"))
		*ret = RTD_ROLE_REFERENCE;
	else if (!strcmp(s, "new"))
		*ret = RTD_ROLE_NEW;
	else
		return -EINVAL;
	return 0;
}

void rtd_take_make_id(char id[RTD_ID_MAX])
{
	time_t now = time(NULL);
	struct tm tm;
	uint16_t rnd = 0;

	/* getrandom never blocks for 2 bytes once the pool is up; a failure
	 * falls back to the clock, and ids are checked unique by the caller. */
	if (getrandom(&rnd, sizeof(rnd), GRND_NONBLOCK) != sizeof(rnd)) {
		struct timespec ts;

		clock_gettime(CLOCK_MONOTONIC, &ts);
		rnd = (uint16_t)(ts.tv_nsec ^ (ts.tv_nsec >> 16));
	}
	gmtime_r(&now, &tm);
	snprintf(id, RTD_ID_MAX, "%04d%02d%02d-%02d%02d%02d-%04x",
		 tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
		 tm.tm_min, tm.tm_sec, rnd);
}

int rtd_take_id_valid(const char *s)
{
	size_t n = strlen(s);

	if (n == 0 || n >= RTD_ID_MAX || s[0] == '-')
		return 0;
	for (size_t i = 0; i < n; i++)
		if (!((s[i] >= 'a' && s[i] <= 'z') ||
		      (s[i] >= '0' && s[i] <= '9') || s[i] == '-'))
			return 0;
	return 1;
}

void rtd_take_meta_from_signals(struct rtd_take_meta *m,
				const struct rtd_signals *s)
{
	double rate = 0;

	m->n_samples = s->n;
	m->duration_s = s->n ? s->t[s->n - 1] - s->t[0] : 0;
	if (s->n >= 2 && rt_signal_rate(s->t, s->n, &rate) < 0)
		rate = 0;
	m->rate_hz = rate;
	m->n_cols = s->n_cols;
	memcpy(m->columns, s->names, s->n_cols * sizeof(s->names[0]));
}

void rtd_take_meta_init(struct rtd_take_meta *m)
{
	struct timespec ts;
	struct tm tm;

	memset(m, 0, sizeof(*m));
	m->owner_uid = -1;
	m->frame_at_t0 = NAN;
	m->scene_fps = NAN;
	m->playback_start_us = INT64_MIN;
	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	snprintf(m->created_utc, sizeof(m->created_utc),
		 "%04d-%02d-%02dT%02d:%02d:%02d.%03ldZ", tm.tm_year + 1900,
		 tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
		 ts.tv_nsec / 1000000);
	rtd_take_make_id(m->id);
}

void rtd_take_meta_frames_failed(struct rtd_take_meta *m, int err)
{
	const char *name = err < 0 && err > -4096 ? strerrorname_np(-err) : NULL;

	m->has_frames = 0;
	m->n_frames = 0;
	m->frames_errno = err;
	snprintf(m->frames_error, sizeof(m->frames_error), "%s%s%s",
		 name ? name : "", name ? ": " : "", rt_strerror(err));
}

/* ---- JSON ---- */

static json_t *opt_number(double x)
{
	return isfinite(x) ? rt_json_number(x) : json_null();
}

static json_t *rois_json(const struct rtd_take_meta *m)
{
	json_t *a = json_array();

	for (size_t i = 0; a && i < m->n_rois; i++) {
		const struct rt_roi *r = &m->rois[i];

		json_array_append_new(a, m->roi_named[i] ? json_string(r->name) :
			json_pack("{s:s,s:o,s:o,s:o,s:o}", "name", r->name,
				  "x", rt_json_number(r->x), "y", rt_json_number(r->y),
				  "w", rt_json_number(r->w), "h", rt_json_number(r->h)));
	}
	return a;
}

static json_t *columns_json(const struct rtd_take_meta *m)
{
	json_t *a = json_array();

	for (size_t i = 0; a && i < m->n_cols; i++)
		json_array_append_new(a, json_string(m->columns[i]));
	return a;
}

static json_t *camera_json(const struct rtd_take_meta *m)
{
	if (!m->has_camera)
		return json_null();
	return json_pack("{s:s,s:I,s:I,s:s,s:o}", "device", m->camera.device,
			 "width", (json_int_t)m->camera.width,
			 "height", (json_int_t)m->camera.height,
			 "format", m->camera.format,
			 "fps", rt_json_number(m->camera.fps));
}

static const char *state_name(const struct rtd_take_meta *m)
{
	if (m->state == RTD_TAKE_RECORDING)
		return "recording";
	if (m->state == RTD_TAKE_STOPPED)
		return "stopped";
	if (m->state == RTD_TAKE_UNSAVED)
		return "unsaved";
	return m->interrupted ? "interrupted" : "saved";
}

json_t *rtd_take_meta_json(const struct rtd_take_meta *m)
{
	return json_pack("{s:s,s:s,s:s,s:s,s:o,s:I,s:o,s:o,s:o,s:o,s:o,s:o,"
			 "s:{s:I,s:I,s:I,s:I},s:b,s:b,s:I,s:o,s:o,s:s,s:s,s:o}",
		"id", m->id, "name", m->name, "role", rtd_role_name(m->role),
		"created_utc", m->created_utc,
		"duration_s", rt_json_number(m->duration_s),
		"n_samples", (json_int_t)m->n_samples,
		"rate_hz", rt_json_number(m->rate_hz),
		"frame_at_t0", opt_number(m->frame_at_t0),
		"scene_fps", opt_number(m->scene_fps),
		"playback_start_us", m->playback_start_us == INT64_MIN ?
			json_null() : json_integer(m->playback_start_us),
		"rois", rois_json(m), "camera", camera_json(m),
		"drops", "ring", (json_int_t)m->ring_drops,
		"capture", (json_int_t)m->capture_drops,
		"frames", (json_int_t)m->frame_drops,
		"loop", (json_int_t)m->loop_drops,
		"interrupted", m->interrupted, "has_frames", m->has_frames,
		"n_frames", (json_int_t)m->n_frames,
		"frames_error", m->frames_error[0] ?
			json_string(m->frames_error) : json_null(),
		"columns", columns_json(m), "state", state_name(m),
		"source", m->source,
		"owner_uid", m->owner_uid < 0 ? json_null() :
			json_integer(m->owner_uid));
}

#define BAD(field) do { \
	snprintf(err, err_size, "%s: missing or of the wrong type", field); \
	return -EINVAL; \
} while (0)

static int copy_str(const json_t *j, const char *key, char *dst, size_t n)
{
	const char *s = json_string_value(json_object_get(j, key));

	if (!s || strlen(s) >= n)
		return -EINVAL;
	memcpy(dst, s, strlen(s) + 1);
	return 0;
}

/* A number, or null for "not given" (NAN). */
static int get_opt(const json_t *j, const char *key, double *ret)
{
	const json_t *v = json_object_get(j, key);

	if (json_is_null(v)) {
		*ret = NAN;
		return 0;
	}
	if (!json_is_number(v))
		return -EINVAL;
	*ret = json_number_value(v);
	return 0;
}

static int get_num(const json_t *j, const char *key, double *ret)
{
	const json_t *v = json_object_get(j, key);

	if (!json_is_number(v))
		return -EINVAL;
	*ret = json_number_value(v);
	return 0;
}

static int parse_rois(const json_t *a, struct rtd_take_meta *m)
{
	size_t i;
	const json_t *r;

	if (!json_is_array(a) || json_array_size(a) > RT_FLOW_MAX_ROIS - 1)
		return -EINVAL;
	json_array_foreach(a, i, r) {
		struct rt_roi *roi = &m->rois[i];
		const char *name = json_string_value(r);

		if (name && strlen(name) < sizeof(roi->name)) {
			memcpy(roi->name, name, strlen(name) + 1);
			m->roi_named[i] = 1;
			continue;
		}
		if (copy_str(r, "name", roi->name, sizeof(roi->name)) < 0 ||
		    get_num(r, "x", &roi->x) < 0 || get_num(r, "y", &roi->y) < 0 ||
		    get_num(r, "w", &roi->w) < 0 || get_num(r, "h", &roi->h) < 0)
			return -EINVAL;
	}
	m->n_rois = json_array_size(a);
	return 0;
}

static int parse_columns(const json_t *a, struct rtd_take_meta *m)
{
	size_t i;
	const json_t *c;

	if (!json_is_array(a) || json_array_size(a) == 0 ||
	    json_array_size(a) > RTD_MAX_COLS)
		return -EINVAL;
	json_array_foreach(a, i, c) {
		const char *s = json_string_value(c);

		if (!s || strlen(s) >= RT_EXTRACT_NAME_MAX)
			return -EINVAL;
		memcpy(m->columns[i], s, strlen(s) + 1);
	}
	m->n_cols = json_array_size(a);
	return 0;
}

static int parse_camera(const json_t *c, struct rtd_take_meta *m)
{
	json_int_t w, h;

	if (json_is_null(c))
		return 0;
	if (!json_is_object(c) ||
	    copy_str(c, "device", m->camera.device, sizeof(m->camera.device)) < 0 ||
	    copy_str(c, "format", m->camera.format, sizeof(m->camera.format)) < 0 ||
	    get_num(c, "fps", &m->camera.fps) < 0)
		return -EINVAL;
	w = json_integer_value(json_object_get(c, "width"));
	h = json_integer_value(json_object_get(c, "height"));
	if (w < 0 || h < 0 || w > UINT32_MAX || h > UINT32_MAX)
		return -EINVAL;
	m->camera.width = (uint32_t)w;
	m->camera.height = (uint32_t)h;
	m->has_camera = 1;
	return 0;
}

static uint64_t get_count(const json_t *j, const char *key)
{
	json_int_t v = json_integer_value(json_object_get(j, key));

	return v > 0 ? (uint64_t)v : 0;
}

int rtd_take_meta_parse(const json_t *j, struct rtd_take_meta *m,
			char *err, size_t err_size)
{
	const char *role = json_string_value(json_object_get(j, "role"));
	const json_t *n = json_object_get(j, "n_samples");
	const json_t *ps = json_object_get(j, "playback_start_us");
	const json_t *drops = json_object_get(j, "drops");

	memset(m, 0, sizeof(*m));
	if (copy_str(j, "id", m->id, sizeof(m->id)) < 0 ||
	    !rtd_take_id_valid(m->id))
		BAD("id");
	if (copy_str(j, "name", m->name, sizeof(m->name)) < 0)
		BAD("name");
	if (!role || rtd_role_parse(role, &m->role) < 0)
		BAD("role");
	if (copy_str(j, "created_utc", m->created_utc, sizeof(m->created_utc)) < 0)
		BAD("created_utc");
	if (get_num(j, "duration_s", &m->duration_s) < 0)
		BAD("duration_s");
	if (!json_is_integer(n) || json_integer_value(n) < 2)
		BAD("n_samples");
	m->n_samples = (size_t)json_integer_value(n);
	if (get_num(j, "rate_hz", &m->rate_hz) < 0)
		BAD("rate_hz");
	if (get_opt(j, "frame_at_t0", &m->frame_at_t0) < 0)
		BAD("frame_at_t0");
	if (get_opt(j, "scene_fps", &m->scene_fps) < 0)
		BAD("scene_fps");
	if (json_is_integer(ps))
		m->playback_start_us = json_integer_value(ps);
	else if (json_is_null(ps))
		m->playback_start_us = INT64_MIN;
	else
		BAD("playback_start_us");
	if (parse_rois(json_object_get(j, "rois"), m) < 0)
		BAD("rois");
	if (parse_columns(json_object_get(j, "columns"), m) < 0)
		BAD("columns");
	if (parse_camera(json_object_get(j, "camera"), m) < 0)
		BAD("camera");
	if (!json_is_object(drops))
		BAD("drops");
	m->ring_drops = get_count(drops, "ring");
	m->capture_drops = get_count(drops, "capture");
	m->frame_drops = get_count(drops, "frames");
	m->loop_drops = get_count(drops, "loop");	/* 0 in older takes */
	m->interrupted = json_is_true(json_object_get(j, "interrupted"));
	m->has_frames = json_is_true(json_object_get(j, "has_frames"));
	/* Both absent from takes saved before frames were counted. */
	m->n_frames = get_count(j, "n_frames");
	if (json_is_string(json_object_get(j, "frames_error")))
		snprintf(m->frames_error, sizeof(m->frames_error), "%s",
			 json_string_value(json_object_get(j, "frames_error")));
	if (copy_str(j, "source", m->source, sizeof(m->source)) < 0)
		BAD("source");
	/* Absent (null) from takes saved before takes had owners. */
	m->owner_uid = -1;
	if (json_is_integer(json_object_get(j, "owner_uid"))) {
		json_int_t u = json_integer_value(json_object_get(j, "owner_uid"));

		if (u < 0 || u > UINT32_MAX)
			BAD("owner_uid");
		m->owner_uid = u;
	} else if (json_object_get(j, "owner_uid") &&
		   !json_is_null(json_object_get(j, "owner_uid"))) {
		BAD("owner_uid");
	}
	m->state = RTD_TAKE_SAVED;
	return 0;
}
