/* worker.c: the job queue of worker.h: two singly linked FIFOs (to do,
 * done) under one mutex, a condition variable for the thread and an
 * eventfd for the main loop. Costs per job: two lock round trips and one
 * eventfd write. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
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

static void *worker_main(void *arg)
{
	struct rtd_worker *w = arg;
	uint64_t one = 1;

	pthread_setname_np(pthread_self(), "rt-worker");
	pthread_mutex_lock(&w->mu);
	for (;;) {
		struct rtd_job *j = fifo_pop(&w->todo);

		if (!j) {
			if (w->stop)
				break;
			pthread_cond_wait(&w->cond, &w->mu);
			continue;
		}
		pthread_mutex_unlock(&w->mu);
		j->run(j);
		pthread_mutex_lock(&w->mu);
		fifo_push(&w->done, j);
		/* An eventfd write cannot block short of 2^64 - 1 posts. */
		if (write(w->efd, &one, sizeof(one)) < 0)
			abort();
	}
	pthread_mutex_unlock(&w->mu);
	return NULL;
}

int rtd_worker_new(size_t max_jobs, rtd_worker **ret)
{
	struct rtd_worker *w = calloc(1, sizeof(*w));
	sigset_t all, old;
	int r;

	if (!w)
		return -ENOMEM;
	w->max = max_jobs ? max_jobs : 1;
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
		fifo_push(&w->todo, j);
		pthread_cond_signal(&w->cond);
	}
	pthread_mutex_unlock(&w->mu);
	return r;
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
