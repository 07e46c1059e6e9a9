/* takes.h: the take list and its saves (takes.c).
 *
 * The list (oldest first) belongs to the main loop. A save is a storage
 * job's payload: built on the loop (rtd_takes_save_alloc and _begin, or
 * _again), written on the storage thread (rtd_takes_save_write), settled
 * back on the loop (rtd_takes_save_done: the list updated, the event
 * sent, or the take kept unsaved and retried). take.stop and take.save wrap one in their
 * storage call; saves the daemon starts itself (exit, interruption,
 * max_take_s, retries) are queued as plain storage jobs
 * (rtd_takes_save_queue), with no client to answer. */
#ifndef RT_DAEMON_TAKES_H
#define RT_DAEMON_TAKES_H

#include <stdint.h>

#include "capture/keep.h"
#include "daemon/daemon.h"
#include "daemon/store.h"
#include "daemon/take.h"

struct rtd_save {
	struct rtd_take_meta meta;	/* as it is to be (or was) written */
	struct rtd_signals *sig;	/* one reference */
	rt_keep		*keep;		/* its frames, until the write takes them */
	char		state_dir[RTD_PATH_MAX];
	double		retry_s;	/* save_retry_s, for messages */
	int		again;		/* a save of a listed take */
};

/* ---- the list ---- */
struct rtd_take *rtd_takes_find(struct rtd *d, const char *id);
/* The saved (or being written) take id: 0; -EBUSY with data.recording
 * when it is the take recording now; -ENOENT with data.id otherwise. */
int rtd_takes_lookup(struct rtd *d, const char *id, struct rtd_take **ret,
		     struct rt_rpc_err *err);
/* The take named by the request's "id" param, as rtd_takes_lookup. */
int rtd_takes_param(struct rtd *d, const struct rt_rpc_request *req,
		    struct rtd_take **ret, struct rt_rpc_err *err);
/* 1 when id names a take, listed or recording. */
int rtd_takes_id_taken(struct rtd *d, const char *id);
/* Lists a take (last); takes s's reference. */
void rtd_takes_add(struct rtd *d, const struct rtd_take_meta *m,
		   struct rtd_signals *s);
void rtd_takes_remove(struct rtd *d, struct rtd_take *t);
/* The state directory's takes, listed oldest first. 0 or its code
 * (logged). */
int rtd_takes_load(struct rtd *d);
/* At exit: the list freed; unsaved takes are logged as lost. */
void rtd_takes_free(struct rtd *d);
/* {"take": TakeMeta}, a method's result. NULL on ENOMEM. */
json_t *rtd_takes_result(const struct rtd_take_meta *m);

/* ---- a take the daemon ended itself (the camera went away) ---- */
/* take.stop answers with it once, whatever came of its save; NULL: none
 * (a new take started). */
void rtd_takes_set_interrupted(struct rtd *d, const struct rtd_take_meta *m);
/* 1 and *ret (then forgotten) when there is one, else 0. */
int rtd_takes_pop_interrupted(struct rtd *d, struct rtd_take_meta *ret);

/* ---- saves ---- */
/* An empty save, allocated before the recording is stopped so that no
 * allocation can fail after it: NULL on ENOMEM. rtd_takes_save_free
 * releases one never begun. */
struct rtd_save *rtd_takes_save_alloc(struct rtd *d);
/* The save of a finished recording: listed at once (state "stopped", so
 * nobody sees it vanish); takes sig's reference and keep. */
void rtd_takes_save_begin(struct rtd *d, struct rtd_save *s,
			  const struct rtd_take_meta *m,
			  struct rtd_signals *sig, rt_keep *keep);
/* A save of the listed take t (busy until the save is done). NULL on
 * ENOMEM. */
struct rtd_save *rtd_takes_save_again(struct rtd *d, struct rtd_take *t);
/* The storage thread: the take to disk, its frames first. 0 or the
 * storage error (s->meta then says unsaved, without frames). */
int rtd_takes_save_write(struct rtd_save *s);
/* The loop, after the write (r its result): the list updated and
 * event.take "saved"/"interrupted", or the take kept unsaved (event.take
 * "unsaved" the first time) and saved again every save_retry_s. */
void rtd_takes_save_done(struct rtd *d, const struct rtd_save *s, int r);
/* NULL does nothing; frames never written are discarded. */
void rtd_takes_save_free(struct rtd_save *s);
/* Queues s as a storage job of its own, no client (it is freed in every
 * case). 0, or -EAGAIN: then it is settled as a failed save at once. */
int rtd_takes_save_queue(struct rtd *d, struct rtd_save *s);
/* Saves a recording the daemon stopped itself: _alloc, _begin, _queue. 0,
 * -EAGAIN (kept unsaved, retried), -ENOMEM. */
int rtd_takes_save(struct rtd *d, const struct rtd_take_meta *m,
		   struct rtd_signals *s, rt_keep *keep);
/* Queues a save of every unsaved take whose retry is due at now_us
 * (INT64_MAX: all of them, at exit). */
void rtd_takes_retry(struct rtd *d, int64_t now_us);
/* The frames of a take that will not be saved are removed, on the
 * storage thread (joining the writer may wait for the disk). */
void rtd_takes_discard_frames(struct rtd *d, const char *id, rt_keep *keep);

#endif
