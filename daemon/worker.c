/* worker.c: the job queue of worker.h: two singly linked lists (to do,
 * done) under one mutex, a condition variable for the thread and an
 * eventfd for the main loop. Costs per job: two lock round trips and one
 * eventfd write; a fair worker also scans its queue (at most max_jobs,
 * 256) at each submit and pop, and so does a cancel.
 *
 * Fair order: each job gets a round at submit, one past the last round
 * its owner holds in the queue (or runs now), else the round being
 * served; the thread takes the oldest job of the lowest round. Owners
 * thus alternate one job each, whatever order they queued in. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "daemon/worker.h"

struct fifo {
	struct rtd_job	*head;
	struct rtd_job	*tail;
};

struct rtd_worker {
	pthread_mutex_t	mu;
	pthread_cond_t	cond;
	struct fifo	todo;
	struct fifo	done;
	size_t		n;		/* queued + running + done not completed */
	size_t		max;
	int		fair;
	uint64_t	round;		/* of the job taken last */
	uint64_t	running_owner;	/* valid while running */
	int		running;
	char		name[16];
	int		stop;
	int		efd;
	pthread_t	thread;
};

static void fifo_push(struct fifo *f, struct rtd_job *j)
{
	j->next = NULL;
	if (f->tail)
		f->tail->next = j;
	else
		f->head = j;
	f->tail = j;
}

static struct rtd_job *fifo_pop(struct fifo *f)
{
	struct rtd_job *j = f->head;

	if (j) {
		f->head = j->next;
		if (!f->head)
			f->tail = NULL;
	}
	return j;
}

/* Unlinks j (whose predecessor is prev, NULL at the head) from f. */
static void fifo_unlink(struct fifo *f, struct rtd_job *prev,
			struct rtd_job *j)
{
	if (prev)
		prev->next = j->next;
	else
		f->head = j->next;
	if (f->tail == j)
		f->tail = prev;
	j->next = NULL;
}

/* The oldest job of the lowest round. */
static struct rtd_job *fair_pop(struct rtd_worker *w)
{
	struct rtd_job *best = NULL, *best_prev = NULL, *prev = NULL;

	for (struct rtd_job *j = w->todo.head; j; prev = j, j = j->next)
		if (!best || j->round < best->round) {
			best = j;
			best_prev = prev;
		}
	if (best) {
		fifo_unlink(&w->todo, best_prev, best);
		w->round = best->round;
	}
	return best;
}

static uint64_t fair_round(const struct rtd_worker *w, uint64_t owner)
{
	uint64_t r = w->round;
	int held = w->running && w->running_owner == owner;

	for (const struct rtd_job *j = w->todo.head; j; j = j->next)
		if (j->owner == owner && (!held || j->round > r)) {
			r = j->round;
			held = 1;
		}
	return held ? r + 1 : r;
}

static void *worker_main(void *arg)
{
	struct rtd_worker *w = arg;
	uint64_t one = 1;

	pthread_setname_np(pthread_self(), w->name);
	pthread_mutex_lock(&w->mu);
	for (;;) {
		struct rtd_job *j = w->fair ? fair_pop(w) : fifo_pop(&w->todo);

		if (!j) {
			if (w->stop)
				break;
			pthread_cond_wait(&w->cond, &w->mu);
			continue;
		}
		w->running = 1;
		w->running_owner = j->owner;
		pthread_mutex_unlock(&w->mu);
		j->run(j);
		pthread_mutex_lock(&w->mu);
		w->running = 0;
		fifo_push(&w->done, j);
		/* An eventfd write cannot block short of 2^64 - 1 posts. */
		if (write(w->efd, &one, sizeof(one)) < 0)
			abort();
	}
	pthread_mutex_unlock(&w->mu);
	return NULL;
}

int rtd_worker_new(size_t max_jobs, int order, const char *name,
		   rtd_worker **ret)
{
	struct rtd_worker *w = calloc(1, sizeof(*w));
	sigset_t all, old;
	int r;

	if (!w)
		return -ENOMEM;
	w->max = max_jobs ? max_jobs : 1;
	w->fair = order == RTD_WORKER_FAIR;
	snprintf(w->name, sizeof(w->name), "%s", name);
	w->efd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
	if (w->efd < 0) {
		r = -errno;
		free(w);
		return r;
	}
	pthread_mutex_init(&w->mu, NULL);
	pthread_cond_init(&w->cond, NULL);
	/* Signals belong to the main loop's signalfd. */
	sigfillset(&all);
	pthread_sigmask(SIG_SETMASK, &all, &old);
	r = -pthread_create(&w->thread, NULL, worker_main, w);
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	if (r < 0) {
		close(w->efd);
		pthread_cond_destroy(&w->cond);
		pthread_mutex_destroy(&w->mu);
		free(w);
		return r;
	}
	*ret = w;
	return 0;
}

int rtd_worker_fd(const rtd_worker *w)
{
	return w->efd;
}

int rtd_worker_submit(rtd_worker *w, struct rtd_job *j)
{
	int r = 0;

	pthread_mutex_lock(&w->mu);
	if (w->n >= w->max || w->stop) {
		r = -EAGAIN;
	} else {
		w->n++;
		j->cancelled = 0;
		j->round = w->fair ? fair_round(w, j->owner) : 0;
		fifo_push(&w->todo, j);
		pthread_cond_signal(&w->cond);
	}
	pthread_mutex_unlock(&w->mu);
	return r;
}

size_t rtd_worker_cancel(rtd_worker *w, uint64_t owner)
{
	struct rtd_job *j, *prev = NULL, *next;
	uint64_t one = 1;
	size_t n = 0;

	pthread_mutex_lock(&w->mu);
	for (j = w->todo.head; j; j = next) {
		next = j->next;
		if (j->owner != owner) {
			prev = j;
			continue;
		}
		fifo_unlink(&w->todo, prev, j);
		j->cancelled = 1;
		fifo_push(&w->done, j);
		n++;
	}
	if (n && write(w->efd, &one, sizeof(one)) < 0)
		abort();
	pthread_mutex_unlock(&w->mu);
	return n;
}

void rtd_worker_complete(rtd_worker *w, void *ctx)
{
	uint64_t n;
	struct rtd_job *j;

	if (read(w->efd, &n, sizeof(n)) < 0 && errno != EAGAIN)
		return;
	for (;;) {
		pthread_mutex_lock(&w->mu);
		j = fifo_pop(&w->done);
		if (j)
			w->n--;
		pthread_mutex_unlock(&w->mu);
		if (!j)
			break;
		j->done(j, ctx);
	}
}

size_t rtd_worker_pending(rtd_worker *w)
{
	size_t n;

	pthread_mutex_lock(&w->mu);
	n = w->n;
	pthread_mutex_unlock(&w->mu);
	return n;
}

void rtd_worker_free(rtd_worker *w, void *ctx)
{
	if (!w)
		return;
	pthread_mutex_lock(&w->mu);
	w->stop = 1;
	pthread_cond_signal(&w->cond);
	pthread_mutex_unlock(&w->mu);
	/* The thread drains the queue before it sees stop. */
	pthread_join(w->thread, NULL);
	rtd_worker_complete(w, ctx);
	close(w->efd);
	pthread_cond_destroy(&w->cond);
	pthread_mutex_destroy(&w->mu);
	free(w);
}
