/* worker.h: the worker thread ("rt-worker") and its job queue, so that
 * correspondence, retiming, imports and every storage write run off the
 * main loop.
 *
 * A job is a struct the caller embeds struct rtd_job in (first member or
 * container_of). run() executes on the worker, jobs one at a time in
 * submission order (so a rename queued after a save sees the take on
 * disk); done() executes on the main loop, in rtd_worker_complete(),
 * which the loop calls when rtd_worker_fd() is readable (an eventfd).
 * done() owns the job and frees it.
 * Bounded: at most max_jobs queued or running; a full queue is -EAGAIN
 * for the caller to turn into an error, never a wait. */
#ifndef RT_DAEMON_WORKER_H
#define RT_DAEMON_WORKER_H

#include <stddef.h>

typedef struct rtd_worker rtd_worker;

struct rtd_job {
	void		(*run)(struct rtd_job *j);
	void		(*done)(struct rtd_job *j, void *ctx);
	struct rtd_job	*next;
};

/* Starts the thread, with every signal blocked. 0, -ENOMEM, -errno. */
int rtd_worker_new(size_t max_jobs, rtd_worker **ret);
int rtd_worker_fd(const rtd_worker *w);
/* Queues j. 0 or -EAGAIN (full). */
int rtd_worker_submit(rtd_worker *w, struct rtd_job *j);
/* Main loop: runs done(j, ctx) for every finished job. */
void rtd_worker_complete(rtd_worker *w, void *ctx);
/* Jobs queued or running. */
size_t rtd_worker_pending(rtd_worker *w);
/* Waits for every queued job to run (saves must not be lost at exit),
 * completes them with ctx, stops the thread and frees. NULL is fine. */
void rtd_worker_free(rtd_worker *w, void *ctx);

#endif
