/* takes.c: the take list (oldest first, a singly linked list: tens to
 * hundreds of takes, O(n) lookups) and its saves, the one place that
 * decides what a take's state is (takes.h).
 *
 * A save of a take with frames first finishes its frames file (the rest
 * of its queue, the count, fsync) on the storage thread, then stages the
 * signals and meta.json beside it and renames the whole directory. A save
 * that fails (a full disk, or no room on the storage queue) loses
 * nothing: the take stays listed, "unsaved", its signals in memory (its
 * frames are not kept), and is saved again every save_retry_s, on
 * take.save, and at exit. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "take"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/takes.h"

/* ---- the list ---- */

struct rtd_take *rtd_takes_find(struct rtd *d, const char *id)
{
	for (struct rtd_take *t = d->takes; t; t = t->next)
		if (!strcmp(t->meta.id, id))
			return t;
	return NULL;
}

int rtd_takes_lookup(struct rtd *d, const char *id, struct rtd_take **ret,
		     struct rt_rpc_err *err)
{
	const struct rtd_take_meta *rec = rtd_record_meta(d);

	*ret = rtd_takes_find(d, id);
	if (*ret)
		return 0;
	/* take.list shows the take recording now: name it, not "no such". */
	if (rec && !strcmp(rec->id, id)) {
		rt_rpc_err_msg(err, -EBUSY, "busy: take '%s' is recording (take.stop ends it)",
			       id);
		rt_rpc_err_data(err, "recording", rtd_take_meta_json(rec));
		return -EBUSY;
	}
	rt_rpc_err_msg(err, -ENOENT, "no such take '%.64s'", id);
	rt_rpc_err_data(err, "id", json_string(id));
	return -ENOENT;
}

int rtd_takes_param(struct rtd *d, const struct rt_rpc_request *req,
		    struct rtd_take **ret, struct rt_rpc_err *err)
{
	struct rt_rpc_field f = { req->params, NULL, err };
	const char *id;
	int r = rt_rpc_get_string(&f, "id", RT_RPC_REQUIRED, &id);

	if (r < 0)
		return r;
	return rtd_takes_lookup(d, id, ret, err);
}

int rtd_takes_id_taken(struct rtd *d, const char *id)
{
	const struct rtd_take_meta *rec = rtd_record_meta(d);

	return rtd_takes_find(d, id) || (rec && !strcmp(rec->id, id));
}

void rtd_takes_add(struct rtd *d, const struct rtd_take_meta *m,
		   struct rtd_signals *s)
{
	struct rtd_take *t = calloc(1, sizeof(*t)), **p;

	if (!t) {
		rtd_signals_unref(s);
		rt_log(LOG_ERR, "take %s: out of memory, not listed", m->id);
		return;
	}
	t->meta = *m;
	t->sig = s;
	/* Oldest first: ids start with the creation time, but a take saved
	 * late (a long one) still goes after those saved before it. */
	for (p = &d->takes; *p; p = &(*p)->next)
		;
	*p = t;
	d->n_takes++;
}

void rtd_takes_remove(struct rtd *d, struct rtd_take *t)
{
	for (struct rtd_take **p = &d->takes; *p; p = &(*p)->next)
		if (*p == t) {
			*p = t->next;
			d->n_takes--;
			rtd_signals_unref(t->sig);
			free(t);
			return;
		}
}

json_t *rtd_takes_result(const struct rtd_take_meta *m)
{
	return json_pack("{s:o}", "take", rtd_take_meta_json(m));
}

static void found_take(void *user, const struct rtd_take_meta *m,
		       struct rtd_signals *s)
{
	rtd_takes_add(user, m, s);
}

static int older(const struct rtd_take *a, const struct rtd_take *b)
{
	int c = strcmp(a->meta.created_utc, b->meta.created_utc);

	return c ? c < 0 : strcmp(a->meta.id, b->meta.id) < 0;
}

/* Directory order is arbitrary: the list is oldest first (insertion sort,
 * done once at start). */
static void sort_takes(struct rtd *d)
{
	struct rtd_take *sorted = NULL, *t, *next, **p;

	for (t = d->takes; t; t = next) {
		next = t->next;
		for (p = &sorted; *p && !older(t, *p); p = &(*p)->next)
			;
		t->next = *p;
		*p = t;
	}
	d->takes = sorted;
}

int rtd_takes_load(struct rtd *d)
{
	size_t skipped = 0;
	int r = rtd_store_init(d->cfg.state_dir);

	if (r < 0) {
		rt_log(LOG_ERR, "state directory %s: %s", d->cfg.state_dir,
		       rt_strerror(r));
		return r;
	}
	r = rtd_store_scan(d->cfg.state_dir, found_take, d, &skipped);
	if (r < 0) {
		rt_log(LOG_ERR, "%s/takes: %s", d->cfg.state_dir, rt_strerror(r));
		return r;
	}
	sort_takes(d);
	rt_log(LOG_INFO, "%zu take%s in %s%s", d->n_takes,
	       d->n_takes == 1 ? "" : "s", d->cfg.state_dir,
	       skipped ? " (broken ones skipped, see above)" : "");
	return 0;
}

void rtd_takes_free(struct rtd *d)
{
	while (d->takes) {
		struct rtd_take *t = d->takes;

		d->takes = t->next;
		if (t->meta.state == RTD_TAKE_UNSAVED)
			rt_log(LOG_ERR, "take %s '%s' was never saved (%s): lost with the daemon's exit",
			       t->meta.id, t->meta.name, rt_strerror(t->save_err));
		rtd_signals_unref(t->sig);
		free(t);
	}
	d->n_takes = 0;
}

/* ---- the interrupted take ---- */

void rtd_takes_set_interrupted(struct rtd *d, const struct rtd_take_meta *m)
{
	d->have_interrupted = m != NULL;
	if (m)
		d->interrupted = *m;
}

int rtd_takes_pop_interrupted(struct rtd *d, struct rtd_take_meta *ret)
{
	if (!d->have_interrupted)
		return 0;
	d->have_interrupted = 0;
	*ret = d->interrupted;
	return 1;
}

/* What take.stop will say of it follows its save. */
static void follow_interrupted(struct rtd *d, const struct rtd_take_meta *m)
{
	if (d->have_interrupted && !strcmp(d->interrupted.id, m->id))
		d->interrupted = *m;
}

/* ---- saves ---- */

/* A save failed with err: in memory only from now on, without frames
 * (the failed save removed its staging directory, frames included). */
static void mark_unsaved(struct rtd_take_meta *m, int err)
{
	m->state = RTD_TAKE_UNSAVED;
	if (m->has_frames)
		rtd_take_meta_frames_failed(m, err);
}

struct rtd_save *rtd_takes_save_alloc(struct rtd *d)
{
	struct rtd_save *s = calloc(1, sizeof(*s));

	if (!s)
		return NULL;
	s->retry_s = d->cfg.save_retry_s;
	snprintf(s->state_dir, sizeof(s->state_dir), "%s", d->cfg.state_dir);
	return s;
}

void rtd_takes_save_begin(struct rtd *d, struct rtd_save *s,
			  const struct rtd_take_meta *m,
			  struct rtd_signals *sig, rt_keep *keep)
{
	s->meta = *m;
	s->meta.state = RTD_TAKE_SAVED;
	s->sig = sig;
	s->keep = keep;
	rtd_takes_add(d, m, rtd_signals_ref(sig));
}

struct rtd_save *rtd_takes_save_again(struct rtd *d, struct rtd_take *t)
{
	struct rtd_save *s = rtd_takes_save_alloc(d);

	if (!s)
		return NULL;
	s->meta = t->meta;
	s->sig = rtd_signals_ref(t->sig);
	s->again = 1;
	t->busy = 1;
	return s;
}

void rtd_takes_save_free(struct rtd_save *s)
{
	if (!s)
		return;
	if (s->keep) {
		/* Never written (a full job queue, or a failed prepare). */
		rt_keep_abort(s->keep);
		rtd_store_unstage(s->state_dir, s->meta.id);
	}
	rtd_signals_unref(s->sig);
	free(s);
}

/* The frames file, finished in the staging directory (path), or dropped
 * when it failed: then the take is saved without it. */
static void save_frames(struct rtd_save *s, char *path, size_t size)
{
	struct rt_keep_stats ks;
	rt_keep *k = s->keep;
	int r;

	path[0] = '\0';
	if (!k)
		return;
	s->keep = NULL;
	if (s->meta.frames_errno) {
		rt_keep_abort(k);
		return;
	}
	r = rt_keep_finish(k, &ks);
	if (r == 0)
		r = rtd_store_staged_frames(s->state_dir, s->meta.id, path, size);
	if (r < 0) {
		rtd_take_meta_frames_failed(&s->meta, r);
		path[0] = '\0';
		rt_log(LOG_ERR, "take %s: its frames could not be written (%s): saving it without them",
		       s->meta.id, rt_strerror(r));
		return;
	}
	s->meta.has_frames = 1;
	s->meta.n_frames = ks.written;
	s->meta.frame_drops = ks.dropped;
	rt_log(LOG_INFO, "take %s: %llu frames kept (%.1f MB), %llu not kept (queue full), copy %.3f ms a frame (max %.3f), queue peak %.1f of %.1f MB",
	       s->meta.id, (unsigned long long)ks.written, (double)ks.bytes / 1e6,
	       (unsigned long long)ks.dropped,
	       ks.pushed ? (double)ks.push_ns_total / (double)ks.pushed / 1e6 : 0,
	       (double)ks.push_ns_max / 1e6, (double)ks.queue_peak / 1e6,
	       (double)ks.queue_bytes / 1e6);
}

int rtd_takes_save_write(struct rtd_save *s)
{
	char frames[RTD_PATH_BUF];
	int r;

	s->meta.state = RTD_TAKE_SAVED;
	save_frames(s, frames, sizeof(frames));
	r = rtd_store_save(s->state_dir, &s->meta, s->sig,
			   frames[0] ? frames : NULL);
	if (r < 0)
		mark_unsaved(&s->meta, r);
	return r;
}

/* The take stays listed, in memory, and is saved again later. */
static void keep_unsaved(struct rtd *d, struct rtd_take *t,
			 const struct rtd_take_meta *m, int r)
{
	int first = t->meta.state != RTD_TAKE_UNSAVED;

	t->meta = *m;
	t->save_err = r;
	t->retry_us = rtd_now_us() + (int64_t)(d->cfg.save_retry_s * 1e6);
	follow_interrupted(d, &t->meta);
	if (!first) {
		rt_log(LOG_WARNING, "take %s '%s' still cannot be saved: %s (next try in %g s)",
		       t->meta.id, t->meta.name, rt_strerror(r), d->cfg.save_retry_s);
		return;
	}
	rt_log(LOG_ERR, "take %s '%s' could not be saved: %s: kept in memory, unsaved, without frames; saved again every %g s, on take.save and at exit",
	       t->meta.id, t->meta.name, rt_strerror(r), d->cfg.save_retry_s);
	rtd_event_take(d, "unsaved", &t->meta);
}

void rtd_takes_save_done(struct rtd *d, const struct rtd_save *s, int r)
{
	struct rtd_take *t = rtd_takes_find(d, s->meta.id);

	if (t)
		t->busy = 0;
	if (r < 0) {
		if (t)
			keep_unsaved(d, t, &s->meta, r);
		return;
	}
	/* The save settled the frames (kept, how many, or why not). */
	if (t)
		t->meta = s->meta;
	rt_log(LOG_INFO, "take %s '%s' saved: %zu samples, %.3f s%s%s", s->meta.id,
	       s->meta.name, s->meta.n_samples, s->meta.duration_s,
	       s->meta.has_frames ? ", with its frames" : "",
	       s->meta.interrupted ? " (interrupted)" : "");
	if (s->meta.interrupted)
		follow_interrupted(d, &s->meta);
	rtd_event_take(d, s->meta.interrupted ? "interrupted" : "saved", &s->meta);
}

/* A save the daemon started: nobody to answer, only the list to settle. */
struct save_job {
	struct rtd_job	job;
	struct rtd_save	*save;
	int		status;
};

static void save_job_run(struct rtd_job *j)
{
	struct save_job *sj = (struct save_job *)j;

	sj->status = rtd_takes_save_write(sj->save);
}

static void save_job_done(struct rtd_job *j, void *ctx)
{
	struct save_job *sj = (struct save_job *)j;

	rtd_takes_save_done(ctx, sj->save, sj->status);
	rtd_takes_save_free(sj->save);
	free(sj);
}

int rtd_takes_save_queue(struct rtd *d, struct rtd_save *s)
{
	struct save_job *sj = calloc(1, sizeof(*sj));
	int r = -ENOMEM;

	if (sj) {
		sj->job.run = save_job_run;
		sj->job.done = save_job_done;
		sj->save = s;
		r = rtd_worker_submit(d->store, &sj->job);
		if (r == 0)
			return 0;
		free(sj);
	}
	/* No room on the storage thread: a failed save, retried later. */
	mark_unsaved(&s->meta, r);
	rtd_takes_save_done(d, s, r);
	rtd_takes_save_free(s);
	return r;
}

int rtd_takes_save(struct rtd *d, const struct rtd_take_meta *m,
		   struct rtd_signals *s, rt_keep *keep)
{
	struct rtd_save *sv = rtd_takes_save_alloc(d);

	if (!sv) {
		rtd_signals_unref(s);
		rtd_takes_discard_frames(d, m->id, keep);
		return -ENOMEM;
	}
	rtd_takes_save_begin(d, sv, m, s, keep);
	return rtd_takes_save_queue(d, sv);
}

void rtd_takes_retry(struct rtd *d, int64_t now_us)
{
	for (struct rtd_take *t = d->takes; t; t = t->next) {
		struct rtd_save *s;

		if (t->meta.state != RTD_TAKE_UNSAVED || t->busy ||
		    now_us < t->retry_us)
			continue;
		s = rtd_takes_save_again(d, t);
		if (!s)
			t->retry_us = now_us + (int64_t)(d->cfg.save_retry_s * 1e6);
		else
			rtd_takes_save_queue(d, s);
	}
}

/* ---- frames that will not be saved ---- */

struct discard_job {
	struct rtd_job	job;
	rt_keep		*keep;
	char		id[RTD_ID_MAX];
	char		state_dir[RTD_PATH_MAX];
};

static void discard_run(struct rtd_job *j)
{
	struct discard_job *dj = (struct discard_job *)j;

	rt_keep_abort(dj->keep);
	rtd_store_unstage(dj->state_dir, dj->id);
}

static void discard_done(struct rtd_job *j, void *ctx)
{
	(void)ctx;
	free(j);
}

void rtd_takes_discard_frames(struct rtd *d, const char *id, rt_keep *keep)
{
	struct discard_job *dj;

	if (!keep)
		return;
	dj = calloc(1, sizeof(*dj));
	if (dj) {
		dj->job.run = discard_run;
		dj->job.done = discard_done;
		dj->keep = keep;
		snprintf(dj->id, sizeof(dj->id), "%s", id);
		snprintf(dj->state_dir, sizeof(dj->state_dir), "%s", d->cfg.state_dir);
		if (rtd_worker_submit(d->store, &dj->job) == 0)
			return;
		free(dj);
	}
	/* No room on the storage thread: here, then. */
	rt_keep_abort(keep);
	rtd_store_unstage(d->cfg.state_dir, id);
}
