/* live.c: the live pipeline (live.h): capture thread -> bounded
 * drop-oldest ring -> analysis thread -> callbacks.
 *
 * Layout: ring_slots + 2 frame slots of info.max_frame_size bytes each
 * (one being filled by the capture thread, one being analysed, the rest
 * queued), a circular queue of slot indices, a small queue of health
 * events each tagged with how many frames were pushed before it, and a
 * latency histogram; all allocated in rt_live_new. One mutex guards the
 * queues; the capture thread holds it only to take a free slot and to
 * push, the analysis thread only to pop, so neither waits on the other's
 * work. Counters are atomics, readable from any thread.
 *
 * The analysis itself is analysis/analyser.h's (one analyser, offline
 * extraction's too); this file holds the threads, the ring, the events,
 * the counters and the latency.
 *
 * Costs per frame, measured (README.md): the capture thread 0.06-0.09 ms
 * for 720p MJPEG (one copy into the ring), 0.24 ms for 720p YUYV; the
 * analysis thread what the analyser costs at its setting
 * (docs/benchmarks-vision.md: 4.2-7 ms for 720p MJPEG at the default,
 * fine 256x144; 1.2-1.7 ms at ultrafast 320x180); with on_frame, plus
 * the hook's own cost (keep.h: one copy of the frame). No allocation after
 * rt_live_new. */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#define RT_LOG_TAG "live"
#include "analysis/analyser.h"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "base/rt_time.h"
#include "capture/live.h"

#define LAT_BUCKET_US	20
#define LAT_BUCKETS	50000	/* 1 s; beyond goes in the last bucket */
#define MAX_EVENTS	32

struct slot {
	uint8_t		*data;
	struct rt_frame	f;		/* f.data points at data */
	int64_t		grab_us;	/* CLOCK_MONOTONIC when copied in */
	uint64_t	pos;		/* push index */
};

struct pending_event {
	struct rt_live_event e;
	uint64_t	pos;		/* frames pushed before it */
};

struct rt_live {
	rt_capture	*cap;
	struct rt_live_config cfg;
	struct rt_capture_info info;	/* at rt_live_new */
	int		is_file;
	size_t		slot_bytes;
	uint8_t		*slab;		/* every slot's bytes, one mapping */
	size_t		slab_bytes;

	rt_analyser	*an;		/* the analysis thread's */

	pthread_mutex_t	mu;
	pthread_cond_t	cond;		/* work for the analysis thread */
	pthread_cond_t	space_cond;	/* a slot freed (RING_WAIT only) */
	int		wait_when_full;
	pthread_cond_t	done_cond;	/* drained */
	struct slot	*slots;
	size_t		n_slots;
	size_t		*free_list;
	size_t		n_free;
	size_t		*queue;		/* ring_slots entries, circular */
	size_t		q_head;
	size_t		q_count;
	uint64_t	pushed;
	struct pending_event events[MAX_EVENTS];
	size_t		n_events;
	int		source_done;	/* capture thread finished */
	int		drained;	/* analysis saw everything */

	pthread_t	cap_thread;
	pthread_t	ana_thread;
	int		running;
	atomic_int	stop;

	/* Capture-thread state. */
	int64_t		win_start_us;
	uint64_t	win_frames;
	int		fps_low;

	/* Analysis-thread state: the analyser (analysis/analyser.h) holds
	 * each decoded frame until the next one tells whether it is a glitch,
	 * one frame period more latency; its counters, as last logged. */
	struct rt_analyser_stats an_seen;

	/* Stats. */
	atomic_uint_least64_t frames;
	atomic_uint_least64_t analysed;
	atomic_uint_least64_t samples;
	atomic_uint_least64_t ring_drops;
	atomic_uint_least64_t capture_drops;
	atomic_uint_least64_t cap_errors;
	atomic_uint_least64_t decode_errors;
	atomic_uint_least64_t oversized;
	atomic_uint_least64_t bad_timestamps;
	atomic_uint_least64_t unplugs;
	atomic_uint_least64_t reopens;
	_Atomic double	fps;
	atomic_int_least64_t cpu_capture_ns;
	atomic_int_least64_t cpu_analysis_ns;
	pthread_mutex_t	lat_mu;
	uint32_t	*lat;		/* LAT_BUCKETS counts */
	uint64_t	lat_n;
	int64_t		lat_max_us;

	atomic_int	warned_big;
	atomic_int	warned_decode;
	atomic_int	warned_glitch;
	atomic_int	warned_drop;
	atomic_int	warned_prio;
};

void rt_live_config_default(struct rt_live_config *c)
{
	memset(c, 0, sizeof(*c));
	c->preset = RT_ANALYSIS_DEFAULT_PRESET;
	c->n_rois = rt_flow_default_rois(c->rois);
	c->ring_slots = 16;
	c->fps_window_s = 2;
	c->fps_low_ratio = 0.9;
	c->reopen_interval_ms = 200;
	c->max_gap_s = RT_ANALYSIS_MAX_GAP_S;
}

static void fill_defaults(struct rt_live_config *c)
{
	if (!c->n_rois)
		c->n_rois = rt_flow_default_rois(c->rois);
	if (!c->ring_slots)
		c->ring_slots = 16;
	if (!(c->fps_window_s > 0))
		c->fps_window_s = 2;
	if (!(c->fps_low_ratio > 0))
		c->fps_low_ratio = 0.9;
	if (c->rt_priority > 99)
		c->rt_priority = 99;
	if (c->reopen_interval_ms <= 0)
		c->reopen_interval_ms = 200;
	if (!(c->max_gap_s > 0))
		c->max_gap_s = RT_ANALYSIS_MAX_GAP_S;
}

/* ---- allocation ---- */

static int alloc_ring(struct rt_live *l)
{
	l->n_slots = l->cfg.ring_slots + 2;
	l->slots = calloc(l->n_slots, sizeof(*l->slots));
	l->free_list = calloc(l->n_slots, sizeof(*l->free_list));
	l->queue = calloc(l->cfg.ring_slots, sizeof(*l->queue));
	l->lat = calloc(LAT_BUCKETS, sizeof(*l->lat));
	if (!l->slots || !l->free_list || !l->queue || !l->lat)
		return -ENOMEM;
	/* Every page populated now: faults are slow on these machines, and
	 * a calloc + memset(0) would not do it (compilers drop the memset,
	 * and calloc's fresh pages are only mapped on first touch). */
	l->slab_bytes = l->n_slots * l->slot_bytes;
	l->slab = mmap(NULL, l->slab_bytes, PROT_READ | PROT_WRITE,
		       MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
	if (l->slab == MAP_FAILED) {
		l->slab = NULL;
		return -ENOMEM;
	}
	for (size_t i = 0; i < l->n_slots; i++) {
		l->slots[i].data = l->slab + i * l->slot_bytes;
		l->free_list[i] = i;
	}
	l->n_free = l->n_slots;
	return 0;
}

static void free_ring(struct rt_live *l)
{
	if (l->slab)
		munmap(l->slab, l->slab_bytes);
	free(l->slots);
	free(l->free_list);
	free(l->queue);
	free(l->lat);
}

/* The analyser for the negotiated format: the size rule, the flow and
 * the ROIs are analysis/analyser.h's, as for offline extraction, so a
 * live take and the import of its recording agree. */
static int make_analyser(struct rt_live *l)
{
	const struct rt_capture_info *in = &l->info;
	struct rt_analyser_config ac = {
		/* enum rt_decode_fmt has enum rt_pixfmt's values (decode.h). */
		.fmt = (enum rt_decode_fmt)in->fmt, .width = in->width,
		.height = in->height, .fps = in->fps,
		.analysis_width = l->cfg.analysis_width,
		.analysis_height = l->cfg.analysis_height,
		.preset = l->cfg.preset, .n_rois = l->cfg.n_rois,
		.max_gap_s = l->cfg.max_gap_s,
	};
	uint32_t aw = 0, ah = 0;
	int r;

	memcpy(ac.rois, l->cfg.rois, sizeof(ac.rois));
	rt_analyser_size(&ac, &aw, &ah);
	r = rt_analyser_new(&ac, &l->an);
	if (r < 0)
		rt_log(LOG_ERR, "no analysis of %s %ux%u at %ux%u (%s): %s",
		       rt_pixfmt_name(in->fmt), in->width, in->height, aw, ah,
		       rt_flow_preset_name(l->cfg.preset), rt_strerror(r));
	return r;
}

int rt_live_new(rt_capture *cap, const struct rt_live_config *cfg,
		rt_live **ret)
{
	struct rt_live *l;
	int r;

	if (!cap || !cfg || cfg->n_rois > RT_FLOW_MAX_ROIS)
		return -EINVAL;
	l = calloc(1, sizeof(*l));
	if (!l)
		return -ENOMEM;
	l->cap = cap;
	l->cfg = *cfg;
	fill_defaults(&l->cfg);
	rt_capture_get_info(cap, &l->info);
	l->is_file = l->info.kind == RT_CAPTURE_FILE;
	l->slot_bytes = l->info.max_frame_size ? l->info.max_frame_size :
			(size_t)l->info.width * l->info.height * 2;
	if (!l->info.width || !l->info.height || !l->slot_bytes) {
		free(l);
		return -EINVAL;
	}
	pthread_mutex_init(&l->mu, NULL);
	pthread_mutex_init(&l->lat_mu, NULL);
	pthread_cond_init(&l->cond, NULL);
	pthread_cond_init(&l->done_cond, NULL);
	pthread_cond_init(&l->space_cond, NULL);
	l->wait_when_full = l->cfg.ring_policy == RT_LIVE_RING_WAIT ||
			    (l->cfg.ring_policy == RT_LIVE_RING_AUTO &&
			     l->is_file && !l->info.realtime);
	r = alloc_ring(l);
	if (r == 0)
		r = make_analyser(l);
	if (r < 0) {
		rt_live_free(l);
		return r;
	}
	*ret = l;
	return 0;
}

/* ---- capture thread ---- */

/* Called with mu held. */
static void post_event_locked(struct rt_live *l, enum rt_live_event_kind k,
			      double fps, int error)
{
	struct pending_event *p;

	if (l->n_events == MAX_EVENTS)
		return;	/* a flapping device: the older ones tell the story */
	p = &l->events[l->n_events++];
	p->e.kind = k;
	p->e.ts_us = rt_time_now_us();
	p->e.fps = fps;
	p->e.error = error;
	p->pos = l->pushed;
	pthread_cond_signal(&l->cond);
}

static void post_event(struct rt_live *l, enum rt_live_event_kind k,
		       double fps, int error)
{
	pthread_mutex_lock(&l->mu);
	post_event_locked(l, k, fps, error);
	pthread_mutex_unlock(&l->mu);
}

/* The ring is never full for the capture thread: a full queue gives up
 * its oldest entry, counted. */
static size_t take_free_slot(struct rt_live *l)
{
	size_t s;

	pthread_mutex_lock(&l->mu);
	s = l->free_list[--l->n_free];
	pthread_mutex_unlock(&l->mu);
	return s;
}

static void push_slot(struct rt_live *l, size_t s)
{
	pthread_mutex_lock(&l->mu);
	while (l->wait_when_full && l->q_count == l->cfg.ring_slots &&
	       !atomic_load(&l->stop))
		pthread_cond_wait(&l->space_cond, &l->mu);
	if (l->q_count == l->cfg.ring_slots) {
		l->free_list[l->n_free++] = l->queue[l->q_head];
		l->q_head = (l->q_head + 1) % l->cfg.ring_slots;
		l->q_count--;
		atomic_fetch_add(&l->ring_drops, 1);
		rt_log_once(&l->warned_drop, LOG_WARNING,
			    "analysis falls behind: dropping the oldest waiting frames (counted)");
	}
	l->slots[s].pos = l->pushed++;
	l->queue[(l->q_head + l->q_count) % l->cfg.ring_slots] = s;
	l->q_count++;
	pthread_cond_signal(&l->cond);
	pthread_mutex_unlock(&l->mu);
}

static void copy_in(struct rt_live *l, const struct rt_frame *f)
{
	size_t s;

	if (f->size > l->slot_bytes) {
		atomic_fetch_add(&l->oversized, 1);
		rt_log_once(&l->warned_big, LOG_WARNING,
			    "a %zu-byte frame exceeds the %zu-byte ring slots, skipping such frames (counted)",
			    f->size, l->slot_bytes);
		return;
	}
	s = take_free_slot(l);
	memcpy(l->slots[s].data, f->data, f->size);
	l->slots[s].f = *f;
	l->slots[s].f.data = l->slots[s].data;
	l->slots[s].grab_us = rt_time_now_us();
	push_slot(l, s);
	atomic_fetch_add(&l->frames, 1);
}

/* Achieved rate over fps_window_s of frame timestamps. */
static void track_fps(struct rt_live *l, int64_t ts_us)
{
	double nominal = l->info.fps, fps, span;

	if (!l->win_frames++) {
		l->win_start_us = ts_us;
		return;
	}
	span = (double)(ts_us - l->win_start_us) / 1e6;
	if (span < l->cfg.fps_window_s)
		return;
	fps = (double)(l->win_frames - 1) / span;
	atomic_store(&l->fps, fps);
	l->win_start_us = ts_us;
	l->win_frames = 1;
	if (!(nominal > 0))
		return;
	if (!l->fps_low && fps < l->cfg.fps_low_ratio * nominal) {
		l->fps_low = 1;
		rt_log(LOG_WARNING, "achieving %.1f fps of %.1f negotiated", fps,
		       nominal);
		post_event(l, RT_LIVE_FPS_LOW, fps, 0);
	} else if (l->fps_low &&
		   fps >= (1 + l->cfg.fps_low_ratio) / 2 * nominal) {
		l->fps_low = 0;
		rt_log(LOG_NOTICE, "back to %.1f fps", fps);
		post_event(l, RT_LIVE_FPS_OK, fps, 0);
	}
}

static void sync_capture_counters(struct rt_live *l)
{
	struct rt_capture_info in;

	rt_capture_get_info(l->cap, &in);
	atomic_store(&l->capture_drops, in.dropped);
	atomic_store(&l->cap_errors, in.errors);
	atomic_store(&l->bad_timestamps, in.bad_timestamps);
	atomic_store(&l->reopens, in.reopens);
}

static void sleep_ms(int ms)
{
	struct timespec ts = { ms / 1000, (long)(ms % 1000) * 1000000 };

	nanosleep(&ts, NULL);
}

/* Until the camera is back or we are told to stop. 0 when back. */
static int wait_replug(struct rt_live *l)
{
	while (!atomic_load(&l->stop)) {
		if (rt_capture_reopen(l->cap) == 0)
			return 0;
		for (int t = 0; t < l->cfg.reopen_interval_ms &&
				!atomic_load(&l->stop); t += 10)
			sleep_ms(10);
	}
	return -ECANCELED;
}

static void on_unplug(struct rt_live *l)
{
	atomic_fetch_add(&l->unplugs, 1);
	post_event(l, RT_LIVE_UNPLUG, 0, 0);
	l->win_frames = 0;
	if (wait_replug(l) == 0) {
		sync_capture_counters(l);
		post_event(l, RT_LIVE_REPLUG, 0, 0);
	}
}

/* Real-time scheduling when asked for and allowed; each thread asks for
 * itself, and a refusal is said once. */
static void set_priority(struct rt_live *l)
{
	struct sched_param p = { .sched_priority = l->cfg.rt_priority };
	int r;

	if (l->cfg.rt_priority <= 0)
		return;
	r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
	if (r)
		rt_log_once(&l->warned_prio, LOG_WARNING,
			    "cannot use SCHED_FIFO priority %d (%s), ignoring",
			    l->cfg.rt_priority, rt_strerror(-r));
}

static void *capture_main(void *arg)
{
	struct rt_live *l = arg;
	int r = 0;

	pthread_setname_np(pthread_self(), "rt-capture");
	set_priority(l);
	while (!atomic_load(&l->stop)) {
		const struct rt_frame *f;

		r = rt_capture_grab(l->cap, &f);
		if (r == 0) {
			copy_in(l, f);
			track_fps(l, f->ts_us);
			rt_capture_release(l->cap, f);
			sync_capture_counters(l);
			atomic_store(&l->cpu_capture_ns, rt_time_thread_cpu_ns());
		} else if (r == -ENODEV) {
			on_unplug(l);
		} else if (r != -EAGAIN) {
			break;
		}
	}
	sync_capture_counters(l);
	pthread_mutex_lock(&l->mu);
	if (r == -EPIPE)
		post_event_locked(l, RT_LIVE_END, 0, 0);
	else if (r < 0 && r != -EAGAIN && r != -ENODEV)
		post_event_locked(l, RT_LIVE_ERROR, 0, r);
	l->source_done = 1;
	pthread_cond_signal(&l->cond);
	pthread_mutex_unlock(&l->mu);
	if (r < 0 && r != -EPIPE && r != -EAGAIN && r != -ENODEV)
		rt_log(LOG_ERR, "capture stopped: %s", rt_strerror(r));
	return NULL;
}

/* ---- analysis thread ---- */

static void record_latency(struct rt_live *l, int64_t us)
{
	int64_t b = us / LAT_BUCKET_US;

	if (b < 0)
		b = 0;
	if (b >= LAT_BUCKETS)
		b = LAT_BUCKETS - 1;
	pthread_mutex_lock(&l->lat_mu);
	l->lat[b]++;
	l->lat_n++;
	if (us > l->lat_max_us)
		l->lat_max_us = us;
	pthread_mutex_unlock(&l->lat_mu);
}

static void emit_sample(struct rt_live *l, const struct rt_analysis_pair *p)
{
	struct rt_live_sample out;
	int64_t now = rt_time_now_us();

	memset(&out, 0, sizeof(out));
	out.ts_us = p->ts_us;
	out.sequence = p->sequence;
	out.first_ts_us = p->first_ts_us;
	out.mid_us = p->mid_us;
	out.n_rois = p->n_rois;
	memcpy(out.means, p->means, p->n_rois * sizeof(*p->means));
	out.gap = p->gap;
	/* tag: the grab time (a file's stamps are from another clock). */
	out.latency_us = now - (l->is_file ? p->tag : p->ts_us);
	record_latency(l, out.latency_us);
	atomic_fetch_add(&l->samples, 1);
	if (l->cfg.on_sample)
		l->cfg.on_sample(l->cfg.user, &out);
}

/* What the analyser skipped since the last call goes to the counters,
 * and each kind into the log once. */
static void note_skips(struct rt_live *l, uint32_t sequence, int r)
{
	struct rt_analyser_stats st;
	struct rt_analyser_stats *seen = &l->an_seen;

	rt_analyser_get_stats(l->an, &st);
	atomic_store(&l->analysed, st.fed + st.flow_errors);
	atomic_store(&l->decode_errors,
		     st.undecodable + st.damaged + st.flow_errors +
		     st.out_of_order);
	if (st.undecodable > seen->undecodable ||
	    st.out_of_order > seen->out_of_order ||
	    st.flow_errors > seen->flow_errors)
		rt_log_once(&l->warned_decode, LOG_WARNING,
			    "frame #%u does not decode or flow (%s), skipping such frames (counted)",
			    sequence, rt_strerror(r < 0 ? r : RT_EINPUT));
	if (st.damaged > seen->damaged)
		rt_log_once(&l->warned_glitch, LOG_WARNING,
			    "a frame before #%u decodes into a picture unlike both its neighbours (damaged data): skipping such frames (counted)",
			    sequence);
	if (st.warn_habit && !seen->warn_habit)
		rt_log(LOG_NOTICE, "every frame decodes with JPEG warnings: taking them as harmless");
	*seen = st;
}

static void analyse(struct rt_live *l, const struct slot *s)
{
	struct rt_analysis_frame f = {
		.data = s->f.data, .size = s->f.size, .stride = s->f.stride,
		.ts_us = s->f.ts_us, .sequence = s->f.sequence,
		.tag = s->grab_us,
	};
	struct rt_analysis_pair p;
	int r = rt_analyser_push(l->an, &f, &p);

	if (r == 1)
		emit_sample(l, &p);
	note_skips(l, s->f.sequence, r);
}

/* No next frame to wait for: the held one goes to the flow untested. */
static void settle(struct rt_live *l)
{
	struct rt_analysis_pair p;
	int r = rt_analyser_settle(l->an, &p);

	if (r == 1)
		emit_sample(l, &p);
	note_skips(l, 0, r);
}

/* An event is due once every frame pushed before it has been analysed or
 * dropped. Called with mu held. */
static int event_due(const struct rt_live *l)
{
	if (!l->n_events)
		return 0;
	return !l->q_count || l->slots[l->queue[l->q_head]].pos >=
			      l->events[0].pos;
}

static void emit_event(struct rt_live *l, const struct rt_live_event *e)
{
	if (e->kind != RT_LIVE_FPS_LOW && e->kind != RT_LIVE_FPS_OK)
		settle(l);	/* no next frame to wait for */
	if (e->kind == RT_LIVE_UNPLUG || e->kind == RT_LIVE_REPLUG)
		rt_analyser_restart(l->an);	/* no pair across an unplug */
	if (l->cfg.on_event)
		l->cfg.on_event(l->cfg.user, e);
}

static void deadline_in(struct timespec *ts, int ms);

/* With mu held and a frame held: waits for the next frame up to three
 * frame periods (10-200 ms); when none came (the camera paused or
 * stopped sending), the held frame goes to the flow untested, so the
 * last sample of a take is not kept waiting. */
static void wait_or_settle(struct rt_live *l)
{
	double fps = l->info.fps > 0 ? l->info.fps : 30;
	int ms = (int)(3000 / fps) + 1;
	struct timespec until;

	deadline_in(&until, ms < 10 ? 10 : ms > 200 ? 200 : ms);
	if (pthread_cond_timedwait(&l->cond, &l->mu, &until) != ETIMEDOUT ||
	    l->q_count || event_due(l) || l->source_done)
		return;
	pthread_mutex_unlock(&l->mu);
	settle(l);
	pthread_mutex_lock(&l->mu);
}

static void *analysis_main(void *arg)
{
	struct rt_live *l = arg;

	pthread_setname_np(pthread_self(), "rt-analysis");
	set_priority(l);
	pthread_mutex_lock(&l->mu);
	for (;;) {
		if (event_due(l)) {
			struct rt_live_event e = l->events[0].e;

			memmove(&l->events[0], &l->events[1],
				--l->n_events * sizeof(l->events[0]));
			pthread_mutex_unlock(&l->mu);
			emit_event(l, &e);
			pthread_mutex_lock(&l->mu);
		} else if (l->q_count) {
			size_t s = l->queue[l->q_head];

			l->q_head = (l->q_head + 1) % l->cfg.ring_slots;
			l->q_count--;
			pthread_mutex_unlock(&l->mu);
			if (l->cfg.on_frame)
				l->cfg.on_frame(l->cfg.user, &l->slots[s].f);
			analyse(l, &l->slots[s]);
			atomic_store(&l->cpu_analysis_ns, rt_time_thread_cpu_ns());
			pthread_mutex_lock(&l->mu);
			l->free_list[l->n_free++] = s;
			pthread_cond_signal(&l->space_cond);
		} else if (l->source_done) {
			pthread_mutex_unlock(&l->mu);
			settle(l);	/* stopped, or the end */
			pthread_mutex_lock(&l->mu);
			break;
		} else if (rt_analyser_holding(l->an)) {
			wait_or_settle(l);
		} else {
			pthread_cond_wait(&l->cond, &l->mu);
		}
	}
	l->drained = 1;
	pthread_cond_broadcast(&l->done_cond);
	pthread_mutex_unlock(&l->mu);
	return NULL;
}

/* ---- control ---- */

static int spawn(struct rt_live *l)
{
	sigset_t all, old;
	int r;

	/* Signals belong to the main loop's signalfd: blocked in ours. */
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	r = -pthread_create(&l->cap_thread, NULL, capture_main, l);
	if (r == 0) {
		r = -pthread_create(&l->ana_thread, NULL, analysis_main, l);
		if (r < 0) {
			atomic_store(&l->stop, 1);
			pthread_join(l->cap_thread, NULL);
		}
	}
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	return r;
}

int rt_live_start(rt_live *l)
{
	int r;

	if (l->running)
		return 0;
	r = rt_capture_start(l->cap);
	if (r < 0)
		return r;
	atomic_store(&l->stop, 0);
	l->source_done = 0;
	l->drained = 0;
	l->win_frames = 0;
	rt_analyser_reset(l->an);
	r = spawn(l);
	if (r < 0) {
		rt_capture_stop(l->cap);
		return r;
	}
	l->running = 1;
	return 0;
}

void rt_live_stop(rt_live *l)
{
	if (!l->running)
		return;
	atomic_store(&l->stop, 1);
	pthread_mutex_lock(&l->mu);
	pthread_cond_broadcast(&l->space_cond);
	pthread_mutex_unlock(&l->mu);
	pthread_join(l->cap_thread, NULL);
	/* The capture thread marked the source done: the analysis thread
	 * finishes what is queued and exits. */
	pthread_join(l->ana_thread, NULL);
	rt_capture_stop(l->cap);
	l->running = 0;
}

static void deadline_in(struct timespec *ts, int ms)
{
	clock_gettime(CLOCK_REALTIME, ts);
	ts->tv_sec += ms / 1000;
	ts->tv_nsec += (long)(ms % 1000) * 1000000;
	if (ts->tv_nsec >= 1000000000) {
		ts->tv_sec++;
		ts->tv_nsec -= 1000000000;
	}
}

int rt_live_wait(rt_live *l, int timeout_ms)
{
	struct timespec until;
	int r = 0;

	deadline_in(&until, timeout_ms < 0 ? 0 : timeout_ms);
	pthread_mutex_lock(&l->mu);
	while (!l->drained && r == 0)
		r = timeout_ms < 0 ?
		    pthread_cond_wait(&l->done_cond, &l->mu) :
		    pthread_cond_timedwait(&l->done_cond, &l->mu, &until);
	r = l->drained ? 0 : -ETIMEDOUT;
	pthread_mutex_unlock(&l->mu);
	return r;
}

static int64_t lat_quantile(const struct rt_live *l, double q)
{
	uint64_t want = (uint64_t)(q * (double)(l->lat_n - 1)), seen = 0;

	for (size_t b = 0; b < LAT_BUCKETS; b++) {
		seen += l->lat[b];
		if (seen > want)
			return (int64_t)b * LAT_BUCKET_US + LAT_BUCKET_US / 2;
	}
	return l->lat_max_us;
}

void rt_live_get_stats(rt_live *l, struct rt_live_stats *s)
{
	memset(s, 0, sizeof(*s));
	s->frames = atomic_load(&l->frames);
	s->analysed = atomic_load(&l->analysed);
	s->samples = atomic_load(&l->samples);
	s->ring_drops = atomic_load(&l->ring_drops);
	s->capture_drops = atomic_load(&l->capture_drops);
	s->decode_errors = atomic_load(&l->decode_errors);
	s->oversized = atomic_load(&l->oversized);
	s->errors = atomic_load(&l->cap_errors) + s->decode_errors +
		    s->oversized;
	s->bad_timestamps = atomic_load(&l->bad_timestamps);
	s->unplugs = atomic_load(&l->unplugs);
	s->reopens = atomic_load(&l->reopens);
	s->fps = atomic_load(&l->fps);
	s->fps_negotiated = l->info.fps;
	s->cpu_capture_ns = atomic_load(&l->cpu_capture_ns);
	s->cpu_analysis_ns = atomic_load(&l->cpu_analysis_ns);
	pthread_mutex_lock(&l->lat_mu);
	if (l->lat_n) {
		s->latency_p50_us = lat_quantile(l, 0.50);
		s->latency_p99_us = lat_quantile(l, 0.99);
		s->latency_max_us = l->lat_max_us;
	}
	pthread_mutex_unlock(&l->lat_mu);
}

void rt_live_free(rt_live *l)
{
	if (!l)
		return;
	rt_live_stop(l);
	rt_analyser_free(l->an);
	free_ring(l);
	pthread_cond_destroy(&l->cond);
	pthread_cond_destroy(&l->done_cond);
	pthread_cond_destroy(&l->space_cond);
	pthread_mutex_destroy(&l->mu);
	pthread_mutex_destroy(&l->lat_mu);
	free(l);
}
