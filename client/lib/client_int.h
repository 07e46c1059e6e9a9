/* client_int.h: what the files of libretime-client share: the connection's
 * state (client.c) and the failure helper the method wrappers use too. */
#ifndef RT_CLIENT_LIB_CLIENT_INT_H
#define RT_CLIENT_LIB_CLIENT_INT_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "client/lib/retime.h"
#include "protocol/framing.h"

struct rt_client {
	int		fd;
	struct rt_framer fr;		/* lines from the daemon */
	int64_t		next_id;	/* request ids: 1, 2, ... */
	int		timeout_ms;	/* default per call, < 0 = forever */
	int		broken;		/* 0, or why the stream is unusable */
	int		eof;		/* the daemon closed its side */
	json_t		*hello;		/* hello's result */
	rt_client_event_cb cb;
	void		*cb_data;
	json_t		**evq;		/* ring of notification roots */
	size_t		ev_cap;		/* allocated slots (max_events) */
	size_t		ev_head;
	size_t		ev_n;
	size_t		max_events;
	uint64_t	dropped;	/* events lost to a full ring */
	rt_client_progress_cb progress_cb;
	void		*progress_data;
	int		progress_seen;	/* event.progress for the call waited
					 * on: its deadline starts again */
};

/* Fills err (code 0, the formatted sentence, no data) and returns r. */
int client_fail(struct rt_client_error *err, int r, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

#endif
