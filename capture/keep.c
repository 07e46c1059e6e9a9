/* keep.c: the frame keeper (keep.h): a byte queue between the producer
 * and a writer thread that streams an .rtv file.
 *
 * Layout: one preallocated array of cap bytes holding records in arrival
 * order, each a struct rec (the frame's description) followed by its bytes,
 * padded to REC_ALIGN. Records never straddle the end: when the free space
 * at the top is too small, the producer starts again at 0 (wrapped) and
 * the top's end is remembered (wrap_at), so an MJPEG stream of small frames
 * packs densely while a large YUYV frame still fits whole. head is where
 * the next record goes, tail the oldest one; count records are published.
 * One mutex guards these offsets; neither side copies or writes under it:
 * the producer reserves, copies, then publishes; the writer peeks, writes,
 * then pops. Only the producer resets the queue (when it is empty), so a
 * record the writer is still writing (still counted) is never reused.
 *
 * Costs: push = one memcpy + two lock round trips + two clock reads;
 * the writer = CRC + memcpy into rtv.h's buffer (or one writev for frames
 * over 1 MiB) + a write(2) per MiB. No allocation after rt_keep_new. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#define RT_LOG_TAG "keep"
#include "base/rt_err.h"
#include "base/rt_time.h"
#include "base/rt_log.h"
#include "capture/keep.h"

#define REC_ALIGN	16
#define RTV_HDR_BYTES	32	/* rtv.h: file header */
#define RTV_REC_BYTES	24	/* rtv.h: per-frame record header */

struct rec {
	struct rt_frame	f;	/* f.data unused: the bytes follow */
	size_t		span;	/* bytes taken, this header included */
};

struct rt_keep {
	char		*path;
	rt_rtv_writer	*w;
	size_t		max_frame;
	int64_t		from_us;

	uint8_t		*q;
	size_t		cap;
	size_t		head;
	size_t		tail;
	size_t		wrap_at;	/* end of the records at the top */
	int		wrapped;	/* head is below tail */
	size_t		count;		/* published records */
	size_t		used;		/* bytes of published + reserved */
	size_t		peak;

	pthread_mutex_t	mu;
	pthread_cond_t	cond;		/* work, commit, finish or abort */
	int64_t		committed;
	int		finishing;
	int		aborting;
	pthread_t	thread;

	atomic_int	error;
	atomic_llong	first_us;
	atomic_uint_least64_t pushed;
	atomic_uint_least64_t queued;
	atomic_uint_least64_t dropped;
	atomic_uint_least64_t written;
	atomic_uint_least64_t bytes;
	atomic_llong	push_ns_total;
	atomic_llong	push_ns_max;
	atomic_llong	writer_cpu_ns;
	atomic_int	warned_full;
	atomic_int	warned_bad;
};

static size_t span_of(size_t size)
{
	return (sizeof(struct rec) + size + REC_ALIGN - 1) &
	       ~(size_t)(REC_ALIGN - 1);
}

/* ---- the queue (mu held) ---- */

/* Room for span bytes: the offset, or SIZE_MAX when full. */
static size_t reserve(struct rt_keep *k, size_t span)
{
	size_t at;

	if (!k->count) {
		/* Empty: start at 0, for the longest run of room. */
		k->head = k->tail = 0;
		k->wrapped = 0;
	}
	if (!k->wrapped && span <= k->cap - k->head) {
		at = k->head;
	} else if (!k->wrapped && span <= k->tail) {
		k->wrap_at = k->head;
		k->wrapped = 1;
		at = 0;
	} else if (k->wrapped && span <= k->tail - k->head) {
		at = k->head;
	} else {
		return SIZE_MAX;
	}
	k->head = at + span;
	k->used += span;
	return at;
}

/* The oldest published record (count > 0). */
static struct rec *peek(struct rt_keep *k)
{
	if (k->wrapped && k->tail == k->wrap_at) {
		k->tail = 0;
		k->wrapped = 0;
	}
	return (struct rec *)(k->q + k->tail);
}

static void pop(struct rt_keep *k, const struct rec *r)
{
	k->tail += r->span;
	k->used -= r->span;
	k->count--;
}

/* ---- producer ---- */

static void account(struct rt_keep *k, int64_t t0)
{
	int64_t dt = rt_time_now_ns() - t0;

	atomic_fetch_add_explicit(&k->push_ns_total, dt, memory_order_relaxed);
	if (dt > atomic_load_explicit(&k->push_ns_max, memory_order_relaxed))
		atomic_store_explicit(&k->push_ns_max, dt, memory_order_relaxed);
}

static void drop(struct rt_keep *k, const struct rt_frame *f)
{
	atomic_fetch_add(&k->dropped, 1);
	rt_log_once(&k->warned_full, LOG_WARNING,
		    "%s: the frame queue is full (the disk is slower than the camera): frame #%u and others like it not kept (counted)",
		    k->path, f->sequence);
}

void rt_keep_push(rt_keep *k, const struct rt_frame *f)
{
	int64_t t0 = rt_time_now_ns();
	size_t span = span_of(f->size), at = SIZE_MAX;
	struct rec *r;

	if (f->ts_us < k->from_us || atomic_load(&k->error))
		return;
	atomic_fetch_add(&k->pushed, 1);
	pthread_mutex_lock(&k->mu);
	if (f->size <= k->max_frame)
		at = reserve(k, span);
	pthread_mutex_unlock(&k->mu);
	if (at == SIZE_MAX) {
		drop(k, f);
		account(k, t0);
		return;
	}
	r = (struct rec *)(k->q + at);
	r->f = *f;
	r->f.data = NULL;
	r->span = span;
	memcpy(r + 1, f->data, f->size);
	pthread_mutex_lock(&k->mu);
	k->count++;
	if (k->used > k->peak)
		k->peak = k->used;
	pthread_cond_signal(&k->cond);
	pthread_mutex_unlock(&k->mu);
	/* Only this thread sets it: a plain check, then the store. */
	if (atomic_load(&k->first_us) == INT64_MAX)
		atomic_store(&k->first_us, f->ts_us);
	atomic_fetch_add(&k->queued, 1);
	account(k, t0);
}

/* ---- writer thread ---- */

static void set_error(struct rt_keep *k, int e)
{
	int zero = 0;

	atomic_compare_exchange_strong(&k->error, &zero, e);
}

static void write_rec(struct rt_keep *k, const struct rec *r)
{
	struct rt_frame f = r->f;
	int e;

	f.data = (const uint8_t *)(r + 1);
	e = rt_rtv_append(k->w, &f);
	if (e == -EINVAL) {
		/* Not the header's format or size: never a valid record. */
		atomic_fetch_add(&k->dropped, 1);
		rt_log_once(&k->warned_bad, LOG_WARNING,
			    "%s: frame #%u (%zu bytes) does not fit the take's %s format, not kept (counted)",
			    k->path, f.sequence, f.size, rt_pixfmt_name(f.fmt));
	} else if (e < 0) {
		set_error(k, e);
	} else {
		atomic_fetch_add(&k->written, 1);
		atomic_fetch_add(&k->bytes, RTV_REC_BYTES + f.size);
	}
}

/* The oldest record may go to the file: committed, or the writing has
 * stopped (then it is only discarded). 0: wait, 1: take it, -1: done. */
static int next_step(struct rt_keep *k, struct rec **ret)
{
	if (k->aborting)
		return -1;
	if (k->count) {
		*ret = peek(k);
		if (atomic_load(&k->error) || (*ret)->f.ts_us <= k->committed)
			return 1;
	}
	/* At finish, what is left is after the take's last sample. */
	return k->finishing ? -1 : 0;
}

static void *writer_main(void *arg)
{
	struct rt_keep *k = arg;
	struct rec *r = NULL;
	int step;

	pthread_setname_np(pthread_self(), "rt-keep");
	pthread_mutex_lock(&k->mu);
	while ((step = next_step(k, &r)) >= 0) {
		if (step == 0) {
			pthread_cond_wait(&k->cond, &k->mu);
			continue;
		}
		pthread_mutex_unlock(&k->mu);
		if (!atomic_load(&k->error))
			write_rec(k, r);
		atomic_store(&k->writer_cpu_ns, rt_time_thread_cpu_ns());
		pthread_mutex_lock(&k->mu);
		pop(k, r);
	}
	pthread_mutex_unlock(&k->mu);
	return NULL;
}

/* ---- owner ---- */

void rt_keep_commit(rt_keep *k, int64_t ts_us)
{
	pthread_mutex_lock(&k->mu);
	if (ts_us > k->committed) {
		k->committed = ts_us;
		pthread_cond_signal(&k->cond);
	}
	pthread_mutex_unlock(&k->mu);
}

int64_t rt_keep_first_us(rt_keep *k)
{
	return atomic_load(&k->first_us);
}

int rt_keep_error(rt_keep *k)
{
	return atomic_load(&k->error);
}

void rt_keep_get_stats(rt_keep *k, struct rt_keep_stats *s)
{
	memset(s, 0, sizeof(*s));
	s->pushed = atomic_load(&k->pushed);
	s->queued = atomic_load(&k->queued);
	s->dropped = atomic_load(&k->dropped);
	s->written = atomic_load(&k->written);
	s->bytes = RTV_HDR_BYTES + atomic_load(&k->bytes);
	s->first_us = atomic_load(&k->first_us);
	s->push_ns_total = atomic_load(&k->push_ns_total);
	s->push_ns_max = atomic_load(&k->push_ns_max);
	s->writer_cpu_ns = atomic_load(&k->writer_cpu_ns);
	s->queue_bytes = k->cap;
	s->error = atomic_load(&k->error);
	pthread_mutex_lock(&k->mu);
	s->queue_peak = k->peak;
	pthread_mutex_unlock(&k->mu);
}

static void free_keep(struct rt_keep *k)
{
	pthread_cond_destroy(&k->cond);
	pthread_mutex_destroy(&k->mu);
	if (k->q)
		munmap(k->q, k->cap);
	free(k->path);
	free(k);
}

/* Stops the writer once it has done what the flag asks. */
static void stop_writer(struct rt_keep *k, int abort_it)
{
	pthread_mutex_lock(&k->mu);
	if (abort_it)
		k->aborting = 1;
	else
		k->finishing = 1;
	pthread_cond_signal(&k->cond);
	pthread_mutex_unlock(&k->mu);
	pthread_join(k->thread, NULL);
}

int rt_keep_finish(rt_keep *k, struct rt_keep_stats *ret)
{
	int e;

	stop_writer(k, 0);
	e = atomic_load(&k->error);
	if (e == 0 && atomic_load(&k->written) == 0)
		e = -ENODATA;
	if (e == 0) {
		e = rt_rtv_finish(k->w);
		if (e < 0) {
			set_error(k, e);
			unlink(k->path);
		}
	} else {
		rt_rtv_abort(k->w);
	}
	if (ret)
		rt_keep_get_stats(k, ret);
	free_keep(k);
	return e;
}

void rt_keep_abort(rt_keep *k)
{
	if (!k)
		return;
	stop_writer(k, 1);
	rt_rtv_abort(k->w);
	free_keep(k);
}

static int spawn(struct rt_keep *k)
{
	sigset_t all, old;
	int r;

	/* Signals belong to the main loop's signalfd: blocked here. */
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	r = -pthread_create(&k->thread, NULL, writer_main, k);
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	return r;
}

static int alloc_queue(struct rt_keep *k, size_t queue_bytes)
{
	size_t min = 4 * span_of(k->max_frame);

	k->cap = queue_bytes > min ? queue_bytes : min;
	/* Every page populated now, not faulted in on the producer's thread
	 * when a stalled disk makes the queue grow (a malloc + memset(0)
	 * would not do it: compilers turn that into calloc). */
	k->q = mmap(NULL, k->cap, PROT_READ | PROT_WRITE,
		    MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
	if (k->q == MAP_FAILED) {
		k->q = NULL;
		return -ENOMEM;
	}
	return 0;
}

int rt_keep_new(const char *path, const struct rt_rtv_header *h,
		size_t queue_bytes, size_t max_frame, int64_t from_us,
		rt_keep **ret)
{
	struct rt_keep *k;
	int r;

	if (!path || !h || !max_frame || max_frame > RT_RTV_MAX_FRAME)
		return -EINVAL;
	k = calloc(1, sizeof(*k));
	if (!k)
		return -ENOMEM;
	k->max_frame = max_frame;
	k->from_us = from_us;
	k->committed = INT64_MIN;
	atomic_init(&k->first_us, INT64_MAX);
	pthread_mutex_init(&k->mu, NULL);
	pthread_cond_init(&k->cond, NULL);
	k->path = strdup(path);
	r = k->path ? alloc_queue(k, queue_bytes) : -ENOMEM;
	if (r == 0)
		r = rt_rtv_create(path, h, &k->w);
	if (r == 0) {
		r = spawn(k);
		if (r < 0)
			rt_rtv_abort(k->w);
	}
	if (r < 0) {
		free_keep(k);
		return r;
	}
	*ret = k;
	return 0;
}
