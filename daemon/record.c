/* record.c: the live samples on the main loop: every raw sample from the
 * camera queue, dated by the analyser at its frame pair's midpoint
 * (analysis/analyser.h, as offline samples are), is kept in a short
 * history (so a take whose t = 0 lies a little in the past still starts
 * at t = 0), differentiated into the
 * live signal for subscribers, and, while a take records, differentiated
 * on the take's own time base (core/stream.h) into its signal table.
 * Health events update the camera state, go to subscribers, and an unplug
 * ends the recording (saved as far as it went, marked interrupted).
 *
 * Frames (keep_frames): the camera hands every frame to the take's keeper
 * (capture/keep.h) on the analysis thread; here each sample that enters
 * the take commits the frames up to its later one, and a sample whose
 * earlier frame precedes the first kept frame stays out of the take (its
 * frames were analysed before the keeper was attached: a t = 0 in the
 * past, or the pair around take.start). So frames.rtv holds exactly the
 * frames of the take's samples, and replaying it gives them again. A
 * write error ends the take (saved without frames, interrupted).
 *
 * Preview (take.start's preview_ref): each row that enters the take's
 * table is pushed to the live match preview (preview.h) right there, on
 * the loop, so its events go out as the samples arrive; the end of the
 * take finishes it. A preview that refuses a sample stops; the take goes
 * on.
 *
 * Layout: the history is RTD_HISTORY raw samples, circular (~70 s at
 * 60 Hz); the recording holds its growing table (take.h). Costs per
 * sample: O(columns) for each derivative stream, one row append, with
 * frames one commit (a lock round trip), with a preview one
 * rt_preview_push (O(band): ~30 us median, < 1 ms when a match settles,
 * docs/benchmarks.md; the loop's budget is a frame period, 16.7 ms). */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "record"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"
#include "daemon/preview.h"
#include "daemon/store.h"
#include "daemon/takes.h"

#define DRAIN_BATCH 256
#define RTD_HISTORY	4096	/* raw samples kept for a past t = 0 */
#define CAM_RETRY_US	(2 * 1000000LL)

/* A raw sample as the loop keeps it, with its interval's midpoint. */
struct rtd_raw {
	int64_t		mid_us;		/* CLOCK_MONOTONIC */
	int64_t		first_us;	/* the pair's frames' stamps */
	int64_t		ts_us;
	int		gap;
	struct rt_flow_means means[RT_FLOW_MAX_ROIS];
};

/* The recorder's own state: what the samples of the camera's current
 * ROI set built up, started afresh (reset()) whenever that set changes. */
struct rtd_recorder {
	struct rt_stream live;			/* for subscribers */
	int		live_ok;
	struct rtd_raw	history[RTD_HISTORY];	/* circular */
	size_t		hist_head;
	size_t		hist_n;
};

struct rtd_rec {
	struct rtd_take_meta meta;
	int64_t		t0_us;		/* the take's t = 0, CLOCK_MONOTONIC */
	size_t		n_rois;		/* the take's, whole frame first */
	size_t		live_idx[RT_FLOW_MAX_ROIS];	/* in the pipeline's set */
	struct rt_stream stream;
	struct rtd_signals *sig;
	uint8_t		gap_prev;	/* raw gaps of the last two inputs */
	uint8_t		gap_cur;
	uint64_t	ring0;		/* pipeline counters at the start */
	uint64_t	cap0;
	uint64_t	loop0;
	int64_t		started_us;	/* when take.start ran */
	int64_t		last_ts_us;	/* the later frame of the last pair */
	rt_keep		*keep;		/* its frames, when kept */
	struct rtd_preview *preview;	/* the live match preview, or NULL */
};

/* How long take.stop waits for the samples of frames captured before it
 * (catch_up()). */
#define STOP_WAIT_US	50000

static void column_names(const struct rt_roi *rois, size_t n_rois,
			 char names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX],
			 size_t *ret_n)
{
	static const char *const what[3] = { "s_mag", "s_vy", "s_vx" };

	snprintf(names[0], RT_EXTRACT_NAME_MAX, "s");
	for (size_t i = 0; i < n_rois; i++)
		for (size_t c = 0; c < 3; c++)
			snprintf(names[1 + 3 * i + c], RT_EXTRACT_NAME_MAX,
				 "%s%s%.15s", what[c], i ? "_" : "",
				 i ? rois[i].name : "");
	*ret_n = 1 + 3 * n_rois;
}

/* ---- the recorder's state ---- */

/* Samples of another ROI set (or camera) are no use to the new one: the
 * history and the live signal start again; live: a pipeline runs. */
static void reset(struct rtd *d, int live)
{
	struct rtd_recorder *rs = d->recorder;

	rs->hist_head = rs->hist_n = 0;
	rs->live_ok = live && rt_stream_init(&rs->live, 3 * d->cam.n_rois,
		d->cam.info.fps > 0 ? 1.0 / d->cam.info.fps : 0) == 0;
}

int rtd_record_init(struct rtd *d)
{
	d->recorder = calloc(1, sizeof(*d->recorder));
	if (!d->recorder)
		return -ENOMEM;
	return 0;
}

void rtd_record_fini(struct rtd *d)
{
	free(d->recorder);
	d->recorder = NULL;
}

int rtd_record_open_camera(struct rtd *d)
{
	int r = rtd_camera_open_default(&d->cam);

	reset(d, r == 0);
	d->cam_retry_us = rtd_now_us() + CAM_RETRY_US;
	return r;
}

void rtd_record_camera_tick(struct rtd *d, int64_t now_us)
{
	if (!d->cam.live && (d->cam.state == RTD_CAM_ABSENT ||
			     d->cam.state == RTD_CAM_ERROR) &&
	    now_us >= d->cam_retry_us && rtd_record_open_camera(d) == 0)
		rtd_event_health(d, "replugged");
}

/* ---- feeding ---- */

static void feed_rec(struct rtd *d, struct rtd_rec *rec,
		     const struct rtd_raw *raw)
{
	double v[RT_STREAM_MAX_CHANNELS], row[RTD_MAX_COLS];
	struct rt_stream_sample out;
	double t;
	int r;

	rec->last_ts_us = raw->ts_us;
	if (raw->mid_us < rec->t0_us)
		return;
	if (rec->keep && raw->first_us < rt_keep_first_us(rec->keep))
		return;	/* its first frame is not in frames.rtv */
	if (rec->keep)
		rt_keep_commit(rec->keep, raw->ts_us);
	t = (double)(raw->mid_us - rec->t0_us) * 1e-6;
	for (size_t i = 0; i < rec->n_rois; i++) {
		const struct rt_flow_means *m = &raw->means[rec->live_idx[i]];

		v[3 * i] = m->m;
		v[3 * i + 1] = m->vy;
		v[3 * i + 2] = m->vx;
	}
	rec->gap_prev = rec->gap_cur;
	rec->gap_cur = (uint8_t)(raw->gap != 0);
	r = rt_stream_push(&rec->stream, t, v, &out);
	if (r != 1)
		return;	/* the first sample, or a time not after the last */
	row[0] = out.d[0];
	memcpy(&row[1], out.d, 3 * rec->n_rois * sizeof(double));
	if (rtd_signals_append(rec->sig, out.t_s, row,
			       out.gap || rec->gap_prev || rec->gap_cur) < 0) {
		rt_log(LOG_ERR, "take %s: out of memory, a sample lost",
		       rec->meta.id);
		return;
	}
	if (rec->preview)
		rtd_preview_feed(d, rec->preview, rec->meta.id, out.t_s, row);
}

static void feed_live(struct rtd *d, const struct rtd_raw *raw)
{
	double v[RT_STREAM_MAX_CHANNELS];
	struct rt_stream_sample out;
	size_t n = d->cam.n_rois;

	if (!d->recorder->live_ok)
		return;
	for (size_t i = 0; i < n; i++) {
		v[3 * i] = raw->means[i].m;
		v[3 * i + 1] = raw->means[i].vy;
		v[3 * i + 2] = raw->means[i].vx;
	}
	if (rt_stream_push(&d->recorder->live, (double)raw->mid_us * 1e-6, v,
			   &out) == 1)
		rtd_event_signal(d, &out);
}

static void on_sample(struct rtd *d, const struct rt_live_sample *s)
{
	struct rtd_recorder *rs = d->recorder;
	struct rtd_raw *raw = &rs->history[(rs->hist_head + rs->hist_n) % RTD_HISTORY];

	/* The first pair's first frame came one nominal interval earlier. */
	if (d->cam.stream_start_us < 0 && d->cam.info.fps > 0)
		d->cam.stream_start_us = s->ts_us - (int64_t)(1e6 / d->cam.info.fps + 0.5);

	raw->mid_us = s->mid_us;	/* dated by the analyser */
	raw->first_us = s->first_ts_us;
	raw->ts_us = s->ts_us;
	raw->gap = s->gap;
	memcpy(raw->means, s->means, sizeof(raw->means));
	if (rs->hist_n < RTD_HISTORY)
		rs->hist_n++;
	else
		rs->hist_head = (rs->hist_head + 1) % RTD_HISTORY;
	feed_live(d, raw);
	if (d->rec)
		feed_rec(d, d->rec, raw);
}

/* A frame write error (a full disk) ends the take here: what it has is
 * saved, without frames, and take.stop says so (-32005). */
static void check_keep(struct rtd *d)
{
	int e;

	if (!d->rec || !d->rec->keep || !(e = rt_keep_error(d->rec->keep)))
		return;
	rt_log(LOG_ERR, "take %s '%s': its frames cannot be written (%s): the take stops here and is saved without them",
	       d->rec->meta.id, d->rec->meta.name, rt_strerror(e));
	rtd_record_end(d, 1);
}

static void on_health(struct rtd *d, const struct rt_live_event *e)
{
	static const char *const reasons[] = {
		[RT_LIVE_UNPLUG] = "unplugged", [RT_LIVE_REPLUG] = "replugged",
		[RT_LIVE_FPS_LOW] = "fps_low", [RT_LIVE_FPS_OK] = "fps_ok",
		[RT_LIVE_END] = "ended", [RT_LIVE_ERROR] = "error",
	};

	rtd_camera_on_event(&d->cam, e);
	if (e->kind == RT_LIVE_UNPLUG || e->kind == RT_LIVE_REPLUG) {
		rt_log(LOG_WARNING, "camera %s", reasons[e->kind]);
		d->cam.stream_start_us = -1;
	}
	if (e->kind == RT_LIVE_ERROR)
		rt_log(LOG_ERR, "camera failed: %s", rt_strerror(e->error));
	rtd_event_health(d, reasons[e->kind]);
	if (d->rec && (e->kind == RT_LIVE_UNPLUG || e->kind == RT_LIVE_ERROR ||
		       e->kind == RT_LIVE_END))
		rtd_record_end(d, 1);
}

void rtd_record_items(struct rtd *d)
{
	static struct rtd_cam_item items[DRAIN_BATCH];
	size_t n;

	do {
		n = rtd_camera_drain(&d->cam, items, DRAIN_BATCH);
		for (size_t i = 0; i < n; i++) {
			if (items[i].generation != d->cam.generation)
				continue;	/* from a pipeline since replaced */
			if (items[i].kind == RTD_CAM_SAMPLE)
				on_sample(d, &items[i].sample);
			else
				on_health(d, &items[i].event);
		}
	} while (n == DRAIN_BATCH);
	check_keep(d);
}

/* ---- start / stop ---- */

/* Index of roi in the pipeline's set (same name and rectangle), or -1. */
static int live_index(const struct rtd_camera *cam, const struct rt_roi *roi)
{
	for (size_t i = 0; i < cam->n_rois; i++) {
		const struct rt_roi *l = &cam->rois[i];

		if (!strcmp(l->name, roi->name) && l->x == roi->x &&
		    l->y == roi->y && l->w == roi->w && l->h == roi->h)
			return (int)i;
	}
	return -1;
}

/* 1 when the pipeline analyses every one of rois. */
static int all_live(const struct rtd_camera *cam, const struct rt_roi *rois,
		    size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (live_index(cam, &rois[i]) < 0)
			return 0;
	return 1;
}

/* The pipeline must analyse every ROI of the take: when one is missing,
 * it restarts with the take's set (the others kept while room remains). */
static int ensure_rois(struct rtd *d, const struct rt_roi *rois, size_t n)
{
	struct rt_roi want[RT_FLOW_MAX_ROIS];
	size_t k = n;
	int r;

	if (all_live(&d->cam, rois, n))
		return 0;
	memcpy(want, rois, n * sizeof(*rois));
	for (size_t i = 0; i < d->cam.n_rois && k < RT_FLOW_MAX_ROIS; i++) {
		int have = 0;

		for (size_t j = 0; j < n; j++)
			have |= !strcmp(d->cam.rois[i].name, want[j].name);
		if (!have)
			want[k++] = d->cam.rois[i];
	}
	r = rtd_camera_set_rois(&d->cam, want, k);
	reset(d, 1);
	return r;
}

static void replay_history(struct rtd *d, struct rtd_rec *rec)
{
	const struct rtd_recorder *rs = d->recorder;

	for (size_t i = 0; i < rs->hist_n; i++) {
		const struct rtd_raw *raw = &rs->history[(rs->hist_head + i) % RTD_HISTORY];

		if (raw->mid_us >= rec->t0_us)
			feed_rec(d, rec, raw);
	}
}

static void camera_meta(struct rtd *d, struct rtd_take_meta *m)
{
	const struct rt_capture_info *in = &d->cam.info;

	m->has_camera = 1;
	snprintf(m->camera.device, sizeof(m->camera.device), "%s", in->device);
	m->camera.width = in->width;
	m->camera.height = in->height;
	snprintf(m->camera.format, sizeof(m->camera.format), "%s",
		 rtd_pixfmt_fourcc(in->fmt));
	m->camera.fps = in->fps;
}

static void free_rec(struct rtd_rec *rec)
{
	rtd_preview_free(rec->preview);
	rtd_signals_unref(rec->sig);
	free(rec);
}

/* -32005 with the path for what the disk refused, as a save would. */
static int keep_error(struct rtd *d, const char *id, int r,
		      struct rt_rpc_err *err)
{
	char p[RTD_PATH_BUF];

	if (r == -ENOMEM)
		return rt_rpc_err_msg(err, r, "cannot keep the frames: %s",
				      rt_strerror(r));
	if (r == -EINVAL)	/* a format or size .rtv cannot hold */
		return rt_rpc_err_msg(err, RT_EINPUT, "cannot keep the frames: the camera's %ux%u %s frames do not fit an .rtv",
				      d->cam.info.width, d->cam.info.height,
				      rtd_pixfmt_fourcc(d->cam.info.fmt));
	snprintf(p, sizeof(p), "%s/tmp/%s/frames.rtv", d->cfg.state_dir, id);
	rt_rpc_err_msg(err, r, "storage error: cannot keep the frames: %s",
		       rt_strerror(r));
	rt_rpc_err_data(err, "path", json_string(p));
	if (r != -ENOSPC && r != -EDQUOT && r != -EROFS && r != -EIO &&
	    r != -EFBIG)
		return -EIO;
	return r;
}

/* The take's frames stream into its staging directory from now on. The
 * frames of the pair that reaches back to t = 0 (up to two periods
 * before it) are wanted too; earlier ones are not. */
static int start_keep(struct rtd *d, struct rtd_rec *rec,
		      struct rt_rpc_err *err)
{
	const struct rt_capture_info *in = &d->cam.info;
	struct rt_rtv_header h = { .fmt = in->fmt, .width = in->width,
				   .height = in->height };
	size_t max = in->max_frame_size ? in->max_frame_size :
		     (size_t)in->width * in->height * 2;
	int64_t period = (int64_t)(1e6 / (in->fps > 0 ? in->fps : 30));
	char path[RTD_PATH_BUF];
	int r;

	rt_rtv_rate(in->fps, &h.fps_num, &h.fps_den);
	r = rtd_store_stage_frames(d->cfg.state_dir, rec->meta.id, path,
				   sizeof(path));
	if (r == 0)
		r = rt_keep_new(path, &h, d->cfg.frame_queue_bytes, max,
				rec->t0_us - 2 * period, &rec->keep);
	if (r < 0) {
		rtd_store_unstage(d->cfg.state_dir, rec->meta.id);
		rt_log(LOG_ERR, "take %s: cannot keep its frames in %s: %s",
		       rec->meta.id, path, rt_strerror(r));
		return keep_error(d, rec->meta.id, r, err);
	}
	rec->meta.has_frames = 1;
	rtd_camera_keep(&d->cam, rec->keep);
	return 0;
}

static struct rtd_rec *new_rec(struct rtd *d, const struct rtd_take_meta *m,
			       const struct rt_roi *rois, size_t n,
			       int64_t t0_us)
{
	char names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	struct rtd_rec *rec = calloc(1, sizeof(*rec));
	struct rt_live_stats st = { 0 };
	size_t n_cols;

	if (!rec)
		return NULL;
	rec->meta = *m;
	rec->t0_us = t0_us;
	rec->started_us = rtd_now_us();
	rec->n_rois = n;
	for (size_t i = 0; i < n; i++)
		rec->live_idx[i] = (size_t)live_index(&d->cam, &rois[i]);
	column_names(rois, n, names, &n_cols);
	rec->sig = rtd_signals_new(n_cols, (const char (*)[RT_EXTRACT_NAME_MAX])names);
	if (!rec->sig || rt_stream_init(&rec->stream, 3 * n,
			d->cam.info.fps > 0 ? 1.0 / d->cam.info.fps : 0) < 0) {
		rtd_signals_unref(rec->sig);
		free(rec);
		return NULL;
	}
	if (d->cam.live)
		rt_live_get_stats(d->cam.live, &st);
	rec->ring0 = st.ring_drops;
	rec->cap0 = st.capture_drops;
	rec->loop0 = rtd_camera_loop_drops(&d->cam);
	camera_meta(d, &rec->meta);
	rtd_take_meta_from_signals(&rec->meta, rec->sig);
	rec->meta.state = RTD_TAKE_RECORDING;
	snprintf(rec->meta.source, sizeof(rec->meta.source), "live");
	return rec;
}

/* Busy, the camera: what a take.start needs before anything. */
static int start_checks(struct rtd *d, struct rt_rpc_err *err)
{
	if (d->rec) {
		rt_rpc_err_msg(err, -EBUSY, "busy: a take is recording");
		rt_rpc_err_data(err, "recording", rtd_take_meta_json(&d->rec->meta));
		return -EBUSY;
	}
	if (d->cam.state != RTD_CAM_STREAMING || !d->cam.live) {
		rt_rpc_err_msg(err, -ENODEV, "camera unavailable (%s)",
			       rtd_camera_state_name(d->cam.state));
		rt_rpc_err_data(err, "device", d->cam.state == RTD_CAM_NONE ?
				json_null() : json_string(d->cfg.device));
		rt_rpc_err_data(err, "errno", json_string("ENODEV"));
		return -ENODEV;
	}
	return 0;
}

/* The preview's column among the take's (before the camera's ROIs
 * change for a take that will not start). */
static int bind_preview(struct rtd_preview *pv, const struct rt_roi *rois,
			size_t n_rois, struct rt_rpc_err *err)
{
	char names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	size_t n;

	if (!pv)
		return 0;
	column_names(rois, n_rois, names, &n);
	return rtd_preview_bind(pv, (const char (*)[RT_EXTRACT_NAME_MAX])names,
				n, err);
}

int rtd_record_start(struct rtd *d, const struct rtd_take_meta *m,
		     const struct rt_roi *rois, size_t n_rois, int64_t t0_us,
		     int keep_frames, struct rtd_preview *preview,
		     struct rtd_take_meta *ret, struct rt_rpc_err *err)
{
	struct rtd_rec *rec;
	int r = start_checks(d, err);

	if (r == 0 && (r = bind_preview(preview, rois, n_rois, err)) == 0 &&
	    (r = ensure_rois(d, rois, n_rois)) < 0)
		r = rt_rpc_err_msg(err, -ENODEV, "the camera's analysis could not take these ROIs: %s",
			       rt_strerror(r));
	if (r < 0) {
		rtd_preview_free(preview);
		return r;
	}
	rec = new_rec(d, m, rois, n_rois, t0_us);
	if (!rec) {
		rtd_preview_free(preview);
		return -ENOMEM;
	}
	rec->preview = preview;
	if (keep_frames && (r = start_keep(d, rec, err)) < 0) {
		free_rec(rec);
		return r;
	}
	replay_history(d, rec);
	d->rec = rec;
	rtd_takes_set_interrupted(d, NULL);
	*ret = rec->meta;
	rt_log(LOG_INFO, "take %s '%s' (%s) recording%s%s%s, t = 0 at %+.3f s from now",
	       rec->meta.id, rec->meta.name, rtd_role_name(rec->meta.role),
	       rec->keep ? " with its frames" : "",
	       preview ? ", previewed against " : "",
	       preview ? rtd_preview_ref_id(preview) : "",
	       (double)(t0_us - rtd_now_us()) * 1e-6);
	return 0;
}

int64_t rtd_record_t0_us(const struct rtd *d)
{
	return d->rec ? d->rec->t0_us : 0;
}

/* Frames so far: queued for the file (written at the save). */
static void keep_meta(struct rtd_rec *rec)
{
	struct rt_keep_stats ks;

	if (!rec->keep)
		return;
	rt_keep_get_stats(rec->keep, &ks);
	rec->meta.n_frames = ks.queued;
	rec->meta.frame_drops = ks.dropped;
}

const struct rtd_take_meta *rtd_record_meta(struct rtd *d)
{
	struct rtd_rec *rec = d->rec;

	if (!rec)
		return NULL;
	rtd_take_meta_from_signals(&rec->meta, rec->sig);
	keep_meta(rec);
	return &rec->meta;
}

/* No more frames for the keeper; a write error already there is the
 * take's (the save then drops the frames). */
static void stop_keep(struct rtd *d, struct rtd_rec *rec)
{
	int e;

	if (!rec->keep)
		return;
	rtd_camera_keep(&d->cam, NULL);
	keep_meta(rec);
	e = rt_keep_error(rec->keep);
	if (e)
		rtd_take_meta_frames_failed(&rec->meta, e);
}

/* A sample comes a frame period or so after its frame (the analysis holds
 * each frame until the next one: capture/live.c), so before a take.stop
 * at stop_us ends the take, the samples of the frames captured before it
 * are taken in as they come, for up to STOP_WAIT_US: the take then ends
 * where take.stop came, not a frame or two before. Blocks the loop that
 * long at most, once a take. Not for the daemon's own stops (an unplug
 * arrives from inside rtd_record_items()). */
void rtd_record_catch_up(struct rtd *d, int64_t stop_us)
{
	double fps = d->cam.info.fps > 0 ? d->cam.info.fps : 30;
	int64_t period = (int64_t)(1e6 / fps), now;

	while (d->rec && d->cam.live &&
	       d->rec->last_ts_us + period <= stop_us &&
	       (now = rtd_now_us()) < stop_us + STOP_WAIT_US) {
		struct pollfd p = { .fd = d->cam.efd, .events = POLLIN };

		if (poll(&p, 1, (int)((stop_us + STOP_WAIT_US - now) / 1000) + 1) < 0)
			break;
		rtd_record_items(d);
	}
}

int rtd_record_stop(struct rtd *d, struct rtd_take_meta *ret_meta,
		    struct rtd_signals **ret_sig, rt_keep **ret_keep)
{
	struct rtd_rec *rec = d->rec;
	struct rt_stream_sample out;
	struct rt_live_stats st = { 0 };
	double row[RTD_MAX_COLS];
	int r = 0;

	if (!rec)
		return -ESRCH;
	d->rec = NULL;
	stop_keep(d, rec);
	*ret_keep = rec->keep;
	if (rt_stream_flush(&rec->stream, &out) == 1) {
		row[0] = out.d[0];
		memcpy(&row[1], out.d, 3 * rec->n_rois * sizeof(double));
		if (rtd_signals_append(rec->sig, out.t_s, row,
				       out.gap || rec->gap_cur) == 0 &&
		    rec->preview)
			rtd_preview_feed(d, rec->preview, rec->meta.id, out.t_s, row);
	}
	/* Its last matches go out before event.take "stopped". */
	if (rec->preview)
		rtd_preview_end(d, rec->preview, rec->meta.id);
	rtd_preview_free(rec->preview);
	rec->preview = NULL;
	rtd_take_meta_from_signals(&rec->meta, rec->sig);
	if (d->cam.live)
		rt_live_get_stats(d->cam.live, &st);
	rec->meta.ring_drops = st.ring_drops - rec->ring0;
	rec->meta.capture_drops = st.capture_drops - rec->cap0;
	rec->meta.loop_drops = rtd_camera_loop_drops(&d->cam) - rec->loop0;
	rec->meta.state = RTD_TAKE_STOPPED;
	if (rec->sig->n < 2) {
		rt_log(LOG_NOTICE, "take %s '%s': %zu sample%s, too short to keep",
		       rec->meta.id, rec->meta.name, rec->sig->n,
		       rec->sig->n == 1 ? "" : "s");
		*ret_meta = rec->meta;
		rtd_signals_unref(rec->sig);
		r = RT_ESHORT;
	} else {
		*ret_meta = rec->meta;
		*ret_sig = rec->sig;
	}
	free(rec);
	return r;
}

void rtd_record_end(struct rtd *d, int interrupted)
{
	struct rtd_take_meta m;
	struct rtd_signals *s = NULL;
	rt_keep *keep = NULL;
	int r = rtd_record_stop(d, &m, &s, &keep);

	if (r == -ESRCH)
		return;
	m.interrupted = interrupted;
	if (interrupted) {
		/* take.stop answers -32009 with it, once. */
		rtd_takes_set_interrupted(d, &m);
	}
	if (r < 0) {
		rtd_takes_discard_frames(d, m.id, keep);
		rtd_event_take(d, interrupted ? "interrupted" : "stopped", &m);
		return;
	}
	rtd_event_take(d, "stopped", &m);
	if (rtd_takes_save(d, &m, s, keep) < 0)
		rt_log(LOG_ERR, "take %s could not be queued for saving: kept unsaved, retried",
		       m.id);
}

void rtd_record_tick(struct rtd *d, int64_t now_us)
{
	struct rtd_rec *rec = d->rec;

	check_keep(d);
	rec = d->rec;
	/* Counted from take.start: a t = 0 far in the past is no reason. */
	if (rec && (double)(now_us - rec->started_us) * 1e-6 > d->cfg.max_take_s) {
		rt_log(LOG_NOTICE, "take %s reached max_take_s (%g s): stopped",
		       rec->meta.id, d->cfg.max_take_s);
		rtd_record_end(d, 0);
	}
}
