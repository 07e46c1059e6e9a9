/* import.c: take.import (a long call, call.h): a signal CSV (inline or a
 * server-side file), a recorded take (.rtv) or any video OpenCV reads
 * becomes a take. prepare() on the loop checks the params and makes the
 * id; the handler on the compute thread reads and analyses (decode +
 * optical flow for videos: about a frame's analysis time per frame) and
 * writes the take (store.c); finish() lists it and sends event.take
 * "imported".
 * CSV: every numeric column besides t/frame/gap is kept, `s` required
 * (read with formats/signal_csv.h once per column: O(columns x size)). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define RT_LOG_TAG "import"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "capture/extract.h"
#include "capture/rtv.h"
#include "daemon/call.h"
#include "daemon/peer.h"
#include "daemon/store.h"
#include "daemon/takes.h"
#include "formats/fmt_common.h"
#include "formats/signal_csv.h"

struct import_data {
	struct rtd_take_meta meta;
	struct rt_extract_opts opts;	/* ROIs for videos */
	char		state_dir[RTD_PATH_MAX];
	int		keep_frames;
	uid_t		uid;		/* the client's: a path opens with */
	gid_t		gid;		/* its rights (peer.h) */
	struct rtd_signals *sig;	/* the result, for finish */
	struct rtd_call	*call;		/* for progress and cancel */
};

static void import_free(void *p)
{
	struct import_data *id = p;

	rtd_signals_unref(id->sig);
	free(id);
}

/* ---- on the loop ---- */

static int import_rois(const json_t *a, struct import_data *id,
		       struct rt_rpc_err *err)
{
	const json_t *v;
	size_t i;

	rt_extract_opts_default(&id->opts);
	if (!a)
		return 0;
	if (json_array_size(a) > RT_FLOW_MAX_ROIS - 1)
		return rt_rpc_err_param(err, "rois", "at most 7 ROIs");
	json_array_foreach(a, i, v) {
		char field[32], text[128];
		struct rt_roi roi;
		const json_t *n = json_object_get(v, "name");

		snprintf(field, sizeof(field), "rois[%zu]", i);
		if (!json_is_object(v) || !json_is_string(n) ||
		    snprintf(text, sizeof(text), "%s=%.17g,%.17g,%.17g,%.17g",
			     json_string_value(n),
			     json_number_value(json_object_get(v, "x")),
			     json_number_value(json_object_get(v, "y")),
			     json_number_value(json_object_get(v, "w")),
			     json_number_value(json_object_get(v, "h"))) >= (int)sizeof(text) ||
		    rt_extract_parse_roi(text, &roi) < 0)
			return rt_rpc_err_param(err, field, "{name, x, y, w, h} inside the frame");
		id->opts.rois[id->opts.n_rois++] = roi;
		id->meta.rois[id->meta.n_rois++] = roi;
	}
	return 0;
}

static int import_prepare(struct rtd *d, struct rtd_call *call,
			  struct rt_rpc_err *err)
{
	static const char *const known[] = {
		"name", "role", "path", "csv", "frame_at_t0", "scene_fps", "rois",
		"progress", NULL,
	};
	static const char *const roles[] = { "reference", "new", NULL };
	struct rt_rpc_field f = { call->req.params, NULL, err };
	const char *name, *path = NULL, *csv = NULL;
	const json_t *rois = NULL;
	struct import_data *id = calloc(1, sizeof(*id));
	int role, r, np, nc;

	if (!id)
		return -ENOMEM;
	call->data = id;
	rtd_take_meta_init(&id->meta);
	/* Not the recording's either: its frames stage under its id. */
	while (rtd_takes_id_taken(d, id->meta.id))
		rtd_take_make_id(id->meta.id);
	if ((r = rt_rpc_check_keys(&f, known)) < 0 ||
	    (r = rt_rpc_get_string(&f, "name", RT_RPC_REQUIRED, &name)) < 0 ||
	    (r = rt_rpc_get_enum(&f, "role", RT_RPC_REQUIRED, roles, &role)) < 0 ||
	    (np = r = rt_rpc_get_string(&f, "path", 0, &path)) < 0 ||
	    (nc = r = rt_rpc_get_string(&f, "csv", 0, &csv)) < 0 ||
	    (r = rt_rpc_get_number(&f, "frame_at_t0", 0, -1e12, 1e12, &id->meta.frame_at_t0)) < 0 ||
	    (r = rt_rpc_get_number(&f, "scene_fps", RT_RPC_MIN_EXCLUSIVE, 0, 1e6, &id->meta.scene_fps)) < 0 ||
	    (r = rt_rpc_get_array(&f, "rois", 0, &rois)) < 0 ||
	    (r = rt_rpc_get_bool(&f, "progress", 0, &call->want_progress)) < 0 ||
	    (r = import_rois(rois, id, err)) < 0)
		return r;
	/* A video is analysed as the camera is ([analysis]), so a live take
	 * and the import of its recording agree. */
	id->opts.preset = d->cfg.preset;
	id->opts.width = d->cfg.analysis_width;
	id->opts.height = d->cfg.analysis_height;
	if (np + nc != 1)
		return rt_rpc_err_param(err, "path", "exactly one of path (a file on the server) and csv (inline text)");
	if (path && path[0] != '/')
		return rt_rpc_err_param(err, "path", "an absolute path");
	if (!name[0] || strlen(name) > 128)
		return rt_rpc_err_param(err, "name", "1..128 bytes of text");
	snprintf(id->meta.name, sizeof(id->meta.name), "%s", name);
	for (size_t i = 0; id->meta.name[i]; i++)
		if ((unsigned char)id->meta.name[i] < 0x20)
			return rt_rpc_err_param(err, "name", "text without control characters");
	id->meta.role = (enum rtd_role)role;
	snprintf(id->meta.source, sizeof(id->meta.source), "import");
	snprintf(id->state_dir, sizeof(id->state_dir), "%s", d->cfg.state_dir);
	id->keep_frames = d->cfg.keep_frames;
	rtd_peer_creds(d, call->client_id, &id->uid, &id->gid);
	id->meta.owner_uid = id->uid;
	return 0;
}

/* ---- on the compute thread ---- */

/* One header cell, without the blanks and quotes around it. */
static void cell_name(const char *c, const char *e, char *out)
{
	while (c < e && (*c == ' ' || *c == '\t' || *c == '"'))
		c++;
	while (e > c && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' ||
			 e[-1] == '"'))
		e--;
	snprintf(out, RT_EXTRACT_NAME_MAX, "%.*s", (int)(e - c), c);
}

/* Header names of a CSV text (the first line not blank or a comment). */
static size_t csv_header(const char *text, size_t len,
			 char names[RT_CSV_MAX_COLUMNS][RT_EXTRACT_NAME_MAX])
{
	const char *p = text, *end = text + len;
	size_t n = 0;

	if (len >= 3 && !memcmp(p, "\xef\xbb\xbf", 3))
		p += 3;
	while (p < end) {
		const char *e = memchr(p, '\n', (size_t)(end - p)), *q = p;

		if (!e)
			e = end;
		while (q < e && (*q == ' ' || *q == '\t' || *q == '\r'))
			q++;
		if (q < e && *q != '#') {
			while (q <= e && n < RT_CSV_MAX_COLUMNS) {
				const char *c = q;

				while (q < e && *q != ',')
					q++;
				cell_name(c, q, names[n++]);
				q++;
			}
			return n;
		}
		p = e + 1;
	}
	return 0;
}

static int csv_column(const char *text, size_t len, const char *where,
		      const char *col, struct rt_csv_signal *ret,
		      struct rt_fmt_err *fe)
{
	struct rt_csv_opts o = { .column = col };

	return rt_signal_csv_parse(text, len, where, &o, ret, fe);
}

/* What the CSV says of itself (an exported take's "# frame_at_t0 = ..."):
 * the take's frame at t = 0 and scene rate when the params gave none. */
static void csv_defaults(const struct rt_csv_meta *cm, struct rtd_take_meta *m)
{
	if (!isfinite(m->frame_at_t0) && isfinite(cm->frame_at_t0))
		m->frame_at_t0 = cm->frame_at_t0;
	if (!isfinite(m->scene_fps) && isfinite(cm->scene_fps))
		m->scene_fps = cm->scene_fps;
}

/* The columns of a CSV into a table: s first, then the other numeric ones;
 * its metadata into m's unset fields. */
static int csv_table(const char *text, size_t len, const char *where,
		     struct rtd_signals **ret, struct rtd_take_meta *m,
		     struct rt_rpc_err *err)
{
	char names[RT_CSV_MAX_COLUMNS][RT_EXTRACT_NAME_MAX];
	char cols[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	struct rt_csv_signal base = { 0 }, other[RTD_MAX_COLS];
	size_t nh = csv_header(text, len, names), nc = 1;
	struct rt_fmt_err fe = { 0 };
	struct rtd_signals *s;
	double row[RTD_MAX_COLS];
	int r = csv_column(text, len, where, "s", &base, &fe);

	if (r < 0)
		return rt_rpc_err_fmt(err, r, &fe);
	csv_defaults(&base.meta, m);
	snprintf(cols[0], RT_EXTRACT_NAME_MAX, "s");
	memset(other, 0, sizeof(other));
	for (size_t i = 0; i < nh && nc < RTD_MAX_COLS; i++) {
		if (!strcmp(names[i], "t") || !strcmp(names[i], "frame") ||
		    !strcmp(names[i], "gap") || !strcmp(names[i], "s") || !names[i][0])
			continue;
		/* A column that is not numbers throughout is not a signal. */
		if (csv_column(text, len, where, names[i], &other[nc], NULL) < 0 ||
		    other[nc].n != base.n) {
			rt_csv_signal_clear(&other[nc]);
			continue;
		}
		memcpy(cols[nc++], names[i], RT_EXTRACT_NAME_MAX);
	}
	s = rtd_signals_new(nc, (const char (*)[RT_EXTRACT_NAME_MAX])cols);
	r = s ? 0 : -ENOMEM;
	for (size_t i = 0; r == 0 && i < base.n; i++) {
		row[0] = base.v[i];
		for (size_t c = 1; c < nc; c++)
			row[c] = other[c].v[i];
		r = rtd_signals_append(s, base.t_s[i], row, 0);
	}
	for (size_t c = 1; c < nc; c++)
		rt_csv_signal_clear(&other[c]);
	rt_csv_signal_clear(&base);
	if (r < 0) {
		rtd_signals_unref(s);
		return r;
	}
	*ret = s;
	return 0;
}

static int table_signals(const struct rt_extract_table *t,
			 struct rtd_signals **ret)
{
	struct rtd_signals *s = rtd_signals_new(t->n_cols, t->names);
	int r = s ? 0 : -ENOMEM;

	for (size_t i = 0; r == 0 && i < t->n; i++)
		r = rtd_signals_append(s, t->t_s[i], &t->v[i * t->n_cols], t->gap[i]);
	if (r < 0) {
		rtd_signals_unref(s);
		return r;
	}
	*ret = s;
	return 0;
}

struct rtv_src {
	rt_rtv_reader	*rd;
	uint64_t	n;		/* frames read */
};

static int rtv_next(void *ctx, struct rt_frame *ret)
{
	struct rtv_src *s = ctx;
	int r = rt_rtv_next(s->rd, ret);

	s->n += r == 0;
	return r;
}

static int extract_rtv(const char *path, struct import_data *id,
		       struct rt_extract_table *t)
{
	const struct rt_rtv_header *h;
	struct rt_extract_source src;
	struct rtv_src rs = { 0 };
	int r = rt_rtv_open(path, &rs.rd);

	if (r < 0)
		return r;
	h = rt_rtv_header(rs.rd);
	src = (struct rt_extract_source){ .fmt = h->fmt, .width = h->width,
		.height = h->height,
		.fps = h->fps_den ? (double)h->fps_num / h->fps_den : 0,
		.n_frames = h->n_frames };
	r = rt_extract_frames(rtv_next, &rs, &src, &id->opts, t);
	rt_rtv_close(rs.rd);
	/* What frames.rtv will hold when kept (the copy is the file). */
	id->meta.n_frames = rs.n;
	return r;
}

/* The extraction's progress hook (capture/extract.h): published for the
 * loop's event.progress; a client that left stops the import. */
static int import_progress(void *ctx, uint64_t done, uint64_t total)
{
	struct import_data *id = ctx;

	rtd_progress_set(id->call, done, total);
	return rtd_progress_cancelled(id->call) ? -ECANCELED : 0;
}

static int ends_with(const char *s, const char *suffix)
{
	size_t n = strlen(s), k = strlen(suffix);

	return n >= k && !strcasecmp(s + n - k, suffix);
}

static void video_meta(struct import_data *id, const char *path,
		       const struct rt_extract_table *t)
{
	struct rtd_take_meta *m = &id->meta;

	m->has_camera = 1;
	snprintf(m->camera.device, sizeof(m->camera.device), "%s", path);
	m->camera.width = t->info.src.width;
	m->camera.height = t->info.src.height;
	snprintf(m->camera.format, sizeof(m->camera.format), "%s",
		 rtd_pixfmt_fourcc(t->info.src.fmt));
	m->camera.fps = t->info.src.fps;
	for (size_t i = 0; i < m->n_rois; i++)
		m->roi_named[i] = 0;
}

static int path_error(int r, const char *path, struct rt_rpc_err *err)
{
	if (r == RT_ESHORT || r == RT_ETOOBIG)
		rt_rpc_err_msg(err, r, "%s: %s", path, rt_strerror(r));
	else
		rt_rpc_err_msg(err, RT_EINPUT, "%s: %s", path, rt_strerror(r));
	rt_rpc_err_data(err, "where", json_string("params.path"));
	return r == RT_ESHORT || r == RT_ETOOBIG ? r : RT_EINPUT;
}

/* path as the client may open it, never with the daemon's own rights
 * (peer.h): the readers then read that open file through its
 * /proc/self/fd name, so nothing is read that the client could not. */
static int open_as_client(const char *path, const struct import_data *id,
			  int *ret_fd, char *proc, size_t size,
			  struct rt_rpc_err *err)
{
	char why[160];
	int r = rtd_peer_open(path, id->uid, id->gid, ret_fd, why, sizeof(why));

	if (r < 0) {
		rt_rpc_err_msg(err, RT_EINPUT, "%s: %s", path, why);
		rt_rpc_err_data(err, "where", json_string("params.path"));
		return RT_EINPUT;
	}
	snprintf(proc, size, "/proc/self/fd/%d", *ret_fd);
	return 0;
}

static int from_path(const char *path, const char *file,
		     struct import_data *id, const char **frames_from,
		     struct rt_rpc_err *err)
{
	struct rt_extract_table t = { 0 };
	int r;

	if (ends_with(path, ".csv")) {
		struct rt_fmt_err fe = { 0 };
		size_t len;
		char *text;

		r = rt_fmt_slurp_path(file, RT_CSV_MAX_BYTES, &text, &len, &fe);
		if (r < 0)
			return path_error(r, path, err);
		r = csv_table(text, len, "params.path", &id->sig, &id->meta, err);
		free(text);
		return r;
	}
	r = ends_with(path, ".rtv") ? extract_rtv(file, id, &t) :
				      rt_extract_file(file, &id->opts, &t);
	if (r == 0)
		r = table_signals(&t, &id->sig);
	if (r == 0) {
		video_meta(id, path, &t);
		if (ends_with(path, ".rtv") && id->keep_frames) {
			*frames_from = file;
			id->meta.has_frames = 1;
		} else {
			id->meta.n_frames = 0;
		}
	}
	rt_extract_table_clear(&t);
	return r < 0 && r != -ENOMEM && r != -ECANCELED ?
	       path_error(r, path, err) : r;
}

int rtd_m_take_import(void *ctx, const struct rt_rpc_request *req,
		      json_t **ret, struct rt_rpc_err *err)
{
	struct rtd_call *call = ctx;
	struct import_data *id = call->data;
	const char *path = json_string_value(json_object_get(req->params, "path"));
	const char *csv = json_string_value(json_object_get(req->params, "csv"));
	const char *frames_from = NULL;
	char file[64];
	int fd = -1, r;

	id->call = call;
	id->opts.progress = import_progress;
	id->opts.progress_ctx = id;
	r = csv ? csv_table(csv, strlen(csv), "params.csv", &id->sig, &id->meta, err) :
		  open_as_client(path, id, &fd, file, sizeof(file), err);
	if (r == 0 && !csv)
		r = from_path(path, file, id, &frames_from, err);
	if (r == 0 && id->sig->n < 2) {
		rt_rpc_err_msg(err, RT_ESHORT, "fewer than 2 samples");
		r = RT_ESHORT;
	}
	/* Its client left (a timeout): no take it would never hear of. */
	if (r == 0 && rtd_progress_cancelled(call))
		r = -ECANCELED;
	if (r == -ECANCELED && !err->message[0])
		rt_rpc_err_msg(err, r, "cancelled: the client left");
	if (r == 0) {
		rtd_take_meta_from_signals(&id->meta, id->sig);
		id->meta.state = RTD_TAKE_SAVED;
		r = rtd_store_save(id->state_dir, &id->meta, id->sig, frames_from);
		if (r < 0) {
			char p[RTD_PATH_BUF];

			rtd_store_path(id->state_dir, id->meta.id, NULL, p, sizeof(p));
			rt_rpc_err_msg(err, r, "storage error: %s", rt_strerror(r));
			rt_rpc_err_data(err, "path", json_string(p));
		}
	}
	if (fd >= 0)
		close(fd);	/* after the save: it copies the frames from it */
	call->status = r;
	if (r < 0)
		return r;
	*ret = json_pack("{s:o}", "take", rtd_take_meta_json(&id->meta));
	return *ret ? 0 : -ENOMEM;
}

static void import_finish(struct rtd *d, struct rtd_call *call)
{
	struct import_data *id = call->data;

	if (call->status < 0)
		return;
	rt_log(LOG_INFO, "take %s '%s' imported: %zu samples", id->meta.id,
	       id->meta.name, id->meta.n_samples);
	rtd_takes_add(d, &id->meta, rtd_signals_ref(id->sig));
	rtd_event_take(d, "imported", &id->meta);
}

const struct rtd_method_ext rtd_ext_take_import = {
	.kind = RTD_LONG, .prepare = import_prepare, .finish = import_finish,
	.free_data = import_free,
};
