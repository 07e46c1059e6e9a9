/* cmd_record.c: "retimectl record": starts a take on the daemon's camera,
 * waits for --duration, Enter or Ctrl-C (SIGINT/SIGTERM), stops it and
 * prints the saved take. The wait is one ppoll() over the daemon's socket
 * and standard input with the two signals unblocked only inside it, so a
 * signal is never lost between a check and the wait. Events are watched so
 * a camera unplugged mid-take (event.take "interrupted") ends the wait at
 * once. EOF on standard input is not a stop (a script may run us with
 * </dev/null and a kill -INT). With --preview-ref the take is matched
 * live against a reference (take.start's preview_ref): each event.match /
 * event.match_unmatched / event.match_ambiguous is printed as it arrives,
 * one line each (standard output; standard error with --json, whose
 * output stays the take).
 * Costs: one wake-up per second for the elapsed-time display. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_time.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "protocol/rpc.h"

#define RECORD_MASK (CTL_DBIT(CTL_D_SOCKET) | CTL_DBIT(CTL_D_JSON) |        \
		     CTL_DBIT(CTL_D_TIMEOUT) | CTL_DBIT(CTL_D_NAME) |       \
		     CTL_DBIT(CTL_D_ROLE) | CTL_DBIT(CTL_D_DURATION) |      \
		     CTL_DBIT(CTL_D_PLAYBACK) | CTL_DBIT(CTL_D_SCENE_FPS) | \
		     CTL_DBIT(CTL_D_FRAME_AT0) | CTL_DBIT(CTL_D_KEEP_FRAMES) | \
		     CTL_DBIT(CTL_D_ROIS) | CTL_DBIT(CTL_D_PREVIEW_REF) |    \
		     CTL_DBIT(CTL_D_PREVIEW_COLUMN))

static volatile sig_atomic_t stop_signal;

static void on_signal(int sig)
{
	stop_signal = sig;
}

void ctl_help_record(void)
{
	printf("Usage: retimectl record --role reference|new --name NAME [OPTIONS]\n"
	       "Records a take with the daemon's camera until --duration seconds have\n"
	       "passed, Enter is pressed or Ctrl-C (SIGINT or SIGTERM) arrives, then\n"
	       "prints the saved take. The take's t = 0 is --playback-start-us (the\n"
	       "CLOCK_MONOTONIC microsecond your playback started) or the moment the\n"
	       "daemon starts it. Exits 1 when the camera went away during the take\n"
	       "(the take is kept, marked interrupted). With --preview-ref each\n"
	       "gesture matched to the reference take is printed as it settles:\n"
	       "  match 3/5 new 1.043 s ref 1.093 s ahead +0.050 s confidence 0.95\n"
	       "  unmatched new 1.443 s (no reference counterpart)\n"
	       "  ambiguous new 2.503 s: ref 2.253 s at pace x2.40, or an extra gesture\n"
	       "  match 4/5 new 2.503 s ref 2.253 s ahead -0.250 s confidence 0.97 (the\n"
	       "    ambiguous one: a pace change)\n"
	       "(5: the reference's impulses; the last line when a later gesture, or\n"
	       "the take's end, settles the ambiguous one as a pace change).\n"
	       "\nOptions:\n");
	ctl_dprint_options(RECORD_MASK);
}

static json_t *roi_array(const char *s)
{
	json_t *arr;
	char buf[256], *tok, *save = NULL;

	if (!s)
		return NULL;
	snprintf(buf, sizeof(buf), "%s", s);
	arr = json_array();
	for (tok = strtok_r(buf, ",", &save); tok && arr;
	     tok = strtok_r(NULL, ",", &save))
		json_array_append_new(arr, json_string(tok));
	return arr;
}

static int start(rt_client *c, const struct ctl_dopts *o, json_t **ret_take,
		 struct rt_client_error *err)
{
	struct rt_client_take_start a = { .role = o->role, .name = o->name };
	struct rt_client_preview pv = { .ref = o->preview_ref,
					.column = o->preview_column };
	json_t *rois = roi_array(o->rois), *res = NULL;
	int r;

	a.rois = rois;
	a.playback_start_us = o->has_playback ? &o->playback_start_us : NULL;
	a.scene_fps = o->has_scene_fps ? &o->scene_fps : NULL;
	a.frame_at_t0 = o->has_frame_at_t0 ? &o->frame_at_t0 : NULL;
	a.keep_frames = o->keep_frames >= 0 ? &o->keep_frames : NULL;
	r = rt_client_take_start_ex(c, &a, o->preview_ref ? &pv : NULL, &res,
				    err);
	if (r == 0 && ret_take)
		*ret_take = json_incref(json_object_get(res, "take"));
	json_decref(res);
	json_decref(rois);
	return r;
}

/* One line per preview event of take id. */
static void print_match(const struct ctl_dopts *o, const char *method,
			const json_t *p, const char *id)
{
	FILE *f = o->json ? stderr : stdout;

	if (strcmp(ctl_jstr(p, "take"), id))
		return;
	if (!strcmp(method, "event.match")) {
		fprintf(f, "match %.0f", ctl_jnum(p, "matches"));
		if (ctl_jnum(p, "ref_impulses") > 0)
			fprintf(f, "/%.0f", ctl_jnum(p, "ref_impulses"));
		fprintf(f, " new %.3f s ref %.3f s ahead %+.3f s confidence %.2f%s\n",
			ctl_jnum(p, "new_t"), ctl_jnum(p, "ref_t"),
			ctl_jnum(p, "ahead_s"), ctl_jnum(p, "confidence"),
			json_is_true(json_object_get(p, "resolved")) ?
				" (the ambiguous one: a pace change)" : "");
	} else if (!strcmp(method, "event.match_unmatched")) {
		fprintf(f, "unmatched new %.3f s (no reference counterpart)\n",
			ctl_jnum(p, "new_t"));
	} else if (!strcmp(method, "event.match_ambiguous")) {
		fprintf(f, "ambiguous new %.3f s: ref %.3f s at pace x%.2f, or an "
			"extra gesture\n",
			ctl_jnum(p, "new_t"), ctl_jnum(p, "ref_t"),
			ctl_jnum(p, "tempo_change"));
	} else if (!strcmp(method, "event.match_stopped") &&
		   strcmp(ctl_jstr(p, "reason"), "ended")) {
		fprintf(f, "preview stopped (%s), the take records on\n",
			json_is_string(json_object_get(p, "message")) ?
			ctl_jstr(p, "message") : ctl_jstr(p, "reason"));
	}
	fflush(f);
}

/* Takes the events that arrived, printing the preview's: 1 when ours was
 * interrupted, 0, or <0 (the daemon closed). */
static int interrupted(rt_client *c, const struct ctl_dopts *o,
		       const char *id)
{
	char *method;
	json_t *params;
	int r, hit = 0;

	while ((r = rt_client_next_event(c, 0, &method, &params)) == 1) {
		if (!strncmp(method, "event.match", 11))
			print_match(o, method, params, id);
		if (!strcmp(method, "event.take") &&
		    !strcmp(ctl_jstr(params, "state"), "interrupted") &&
		    !strcmp(ctl_jstr(json_object_get(params, "take"), "id"), id))
			hit = 1;
		free(method);
		json_decref(params);
	}
	return r < 0 ? r : hit;
}

/* 1 when standard input brought a newline; clears *open at EOF. */
static int enter_pressed(int *open)
{
	char buf[256];
	ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));

	if (n <= 0) {
		if (n == 0 || (errno != EINTR && errno != EAGAIN))
			*open = 0;
		return 0;
	}
	return memchr(buf, '\n', (size_t)n) != NULL;
}

/* Waits for the end of the take: 0 (stop it), 1 (interrupted), <0. */
static int wait_for_stop(rt_client *c, const struct ctl_dopts *o,
			 const char *id, const sigset_t *wait_mask)
{
	double t0 = rt_time_now_s(), end = o->duration_s > 0 ? t0 + o->duration_s : INFINITY;
	int stdin_open = 1, tty = isatty(STDERR_FILENO);

	for (;;) {
		struct pollfd p[2] = {
			{ .fd = rt_client_fd(c), .events = POLLIN },
			{ .fd = stdin_open ? STDIN_FILENO : -1, .events = POLLIN },
		};
		double left = end - rt_time_now_s();
		struct timespec ts;
		int r;

		r = interrupted(c, o, id);
		if (r != 0)
			return r;
		if (stop_signal || left <= 0)
			return 0;
		left = left < 1 ? left : 1;
		ts.tv_sec = (time_t)left;
		ts.tv_nsec = (long)((left - (double)ts.tv_sec) * 1e9);
		r = ppoll(p, 2, &ts, wait_mask);
		if (r < 0 && errno != EINTR)
			return -errno;
		if (r > 0 && (p[1].revents & (POLLIN | POLLHUP)) &&
		    enter_pressed(&stdin_open))
			return 0;
		if (tty && !o->json)
			fprintf(stderr, "\r  recording: %.0f s ", rt_time_now_s() - t0);
	}
}

static void print_saved(const json_t *take, const char *how)
{
	printf("%s %s \"%s\" (%s): %.2f s, %.0f samples at %.4g Hz\n", how,
	       ctl_jstr(take, "id"), ctl_jstr(take, "name"),
	       ctl_jstr(take, "role"), ctl_jnum(take, "duration_s"),
	       ctl_jnum(take, "n_samples"), ctl_jnum(take, "rate_hz"));
}

static int finish(rt_client *c, const struct ctl_dopts *o, const char *id,
		  struct rt_client_error *err)
{
	json_t *take = NULL;
	int r = rt_client_take_stop(c, &take, err), interrupted_take;

	/* The matches the end settled came before take.stop's answer. */
	interrupted(c, o, id);
	if (isatty(STDERR_FILENO) && !o->json)
		fputc('\n', stderr);
	interrupted_take = r == -EREMOTEIO && err->code == RT_RPC_INTERRUPTED;
	if (r < 0 && !interrupted_take)
		return ctl_fail_call(r, err, o->json);
	if (interrupted_take) {
		take = json_incref(json_object_get(err->data, "take"));
		ctl_err("the camera went away during the take; it was kept as far as it went");
	}
	if (o->json)
		r = take ? ctl_print_json(take) : 0;
	else
		print_saved(take, interrupted_take ? "kept" : "saved");
	json_decref(take);
	return interrupted_take ? CTL_EXIT_INPUT : r;
}

/* Blocks SIGINT and SIGTERM (delivered only inside ppoll) with a handler
 * that records them; *ret_wait is the mask to wait with. */
static void catch_signals(sigset_t *ret_old, sigset_t *ret_wait)
{
	struct sigaction sa = { .sa_handler = on_signal };
	sigset_t block;

	sigemptyset(&block);
	sigaddset(&block, SIGINT);
	sigaddset(&block, SIGTERM);
	sigprocmask(SIG_BLOCK, &block, ret_old);
	*ret_wait = *ret_old;
	sigdelset(ret_wait, SIGINT);
	sigdelset(ret_wait, SIGTERM);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
}

static int record(rt_client *c, const struct ctl_dopts *o,
		  struct rt_client_error *err)
{
	sigset_t old, wait_mask;
	json_t *take = NULL;
	char id[128];
	int r;

	r = rt_client_subscribe(c, RT_CLIENT_EV_TAKE |
				(o->preview_ref ? RT_CLIENT_EV_MATCH : 0), 0,
				NULL, NULL, err);
	if (r == 0)
		r = start(c, o, &take, err);
	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	snprintf(id, sizeof(id), "%s", ctl_jstr(take, "id"));
	json_decref(take);
	if (!o->json)
		fprintf(stderr, "retimectl: recording %s; %s\n", id,
			o->duration_s > 0 ? "Ctrl-C stops early"
					  : "press Enter or Ctrl-C to stop");
	catch_signals(&old, &wait_mask);
	r = wait_for_stop(c, o, id, &wait_mask);
	sigprocmask(SIG_SETMASK, &old, NULL);
	if (r < 0) {
		ctl_err("waiting for the take: %s", rt_client_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return finish(c, o, id, err);
}

int ctl_cmd_record(int argc, char **argv)
{
	struct rt_client_error err = { 0 };
	struct ctl_dopts o;
	rt_client *c = NULL;
	int r = ctl_dparse("record", RECORD_MASK, 0, argc, argv, &o);

	if (r || o.help) {
		if (!r)
			ctl_help_record();
		return r;
	}
	if (!o.role || !o.name)
		return ctl_usage("record", "expected --role reference|new and --name NAME");
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r == 0)
		r = record(c, &o, &err);
	rt_client_error_clear(&err);
	rt_client_free(c);
	return r;
}
