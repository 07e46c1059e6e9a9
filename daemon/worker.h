/* worker.h: a worker thread (rt-compute, rt-store, rt-parse) and its job
 * queue, so that correspondence, retiming, imports, every storage write
 * and the parse of huge request lines run off the main loop.
 *
 * A job is a struct the caller embeds struct rtd_job in (first member or
 * container_of). run() executes on the worker, jobs one at a time in
 * submission order (so a rename queued after a save sees the take on
 * disk); done() executes on the main loop, in rtd_worker_complete(),
 * which the loop calls when rtd_worker_fd() is readable (an eventfd).
 * done() owns the job and frees it.
 * Bounded: at most max_jobs queued or running; a full queue is -EAGAIN
 * for the caller to turn into an error, never a wait.
 *
 * Jobs carry an owner (a client id, 0 = the daemon itself). A fair
 * worker (RTD_WORKER_FAIR: the compute thread) runs its queue round-robin
 * between owners instead of in submission order, so one client's queue
 * of long jobs cannot starve another's; a plain worker (storage, parse)
 * keeps strict FIFO order. rtd_worker_cancel() drops an owner's queued
 * jobs (a client that left): they complete with cancelled set, never
 * having run; a job already running finishes (the core has no
 * cancellation point). */
#ifndef RT_DAEMON_WORKER_H
#define RT_DAEMON_WORKER_H

#include <stddef.h>

typedef struct rtd_worker rtd_worker;

struct rtd_job {
	void		(*run)(struct rtd_job *j);
	void		(*done)(struct rtd_job *j, void *ctx);
	struct rtd_job	*next;
	uint64_t	owner;		/* set before submit; 0 = the daemon */
	int		cancelled;	/* done() only: run() never ran */
	uint64_t	round;		/* the worker's, for fair order */
};

enum { RTD_WORKER_FIFO, RTD_WORKER_FAIR };

/* Starts the thread ("rt-" name, at most 15 bytes), with every signal
 * blocked; order RTD_WORKER_FIFO or _FAIR. 0, -ENOMEM, -errno. */
int rtd_worker_new(size_t max_jobs, int order, const char *name,
		   rtd_worker **ret);
int rtd_worker_fd(const rtd_worker *w);
/* Queues j. 0 or -EAGAIN (full). */
int rtd_worker_submit(rtd_worker *w, struct rtd_job *j);
/* Drops the queued jobs of owner (not a running one): each completes
 * with cancelled = 1. Returns how many. */
size_t rtd_worker_cancel(rtd_worker *w, uint64_t owner);
/* Main loop: runs done(j, ctx) for every finished job. */
void rtd_worker_complete(rtd_worker *w, void *ctx);
/* Jobs queued or running. */
size_t rtd_worker_pending(rtd_worker *w);
/* Waits for every queued job to run (saves must not be lost at exit),
 * completes them with ctx, stops the thread and frees. NULL is fine. */
void rtd_worker_free(rtd_worker *w, void *ctx);

#endif
