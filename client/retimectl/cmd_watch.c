/* cmd_watch.c: "retimectl watch": a live terminal meter of the daemon's
 * signal (event.signal) and capture health (event.health, and status
 * polled once a second), redrawn in place with ANSI codes until q, Ctrl-C
 * or SIGTERM. With --json, or when stdout is not a terminal, it prints
 * each event as one JSON line instead ({"method", "params"}).
 *
 * One ppoll() waits on the socket, the keyboard (raw mode, restored on
 * every exit) and the next status refresh, with SIGINT/SIGTERM unblocked
 * only inside it. Redraws are limited to 30 per second; each bar is |v|
 * over that column's running peak (decaying 0.5 % per event) so quiet and
 * loud columns both read. Costs: O(columns) per event. */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_time.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "formats/fmt_common.h"

#define WATCH_MASK (CTL_DBIT(CTL_D_SOCKET) | CTL_DBIT(CTL_D_JSON) | \
		    CTL_DBIT(CTL_D_TIMEOUT) | CTL_DBIT(CTL_D_RATE) |  \
		    CTL_DBIT(CTL_D_ROI))
#define MAX_COLS	12
#define BAR_WIDTH	40
#define REDRAW_S	(1.0 / 30)

static volatile sig_atomic_t quit_signal;

static void on_signal(int sig)
{
	quit_signal = sig;
}

void ctl_help_watch(void)
{
	printf("Usage: retimectl watch [--rate HZ] [--roi NAME] [--json] [--socket PATH]\n"
	       "Shows the live signal of the daemon's camera as bars, the camera's\n"
	       "state, fps and drops, the take recording and the last health event,\n"
	       "redrawn in place. q or Ctrl-C quits. With --json (or when standard\n"
	       "output is not a terminal) prints every event as a JSON line.\n\nOptions:\n");
	ctl_dprint_options(WATCH_MASK);
}

struct meter {
	json_t	*status;		/* last status result */
	json_t	*signal;		/* last event.signal params */
	char	health[160];		/* last event.health, as text */
	char	take[160];		/* last event.take, as text */
	double	peak[MAX_COLS];
	double	last_draw;
	int	drawn_lines;
	int	dirty;
};

/* ---- drawing ---- */

static int draw_header(const struct meter *m)
{
	const json_t *cam = json_object_get(m->status, "camera");
	const json_t *rec = json_object_get(m->status, "recording");
	const json_t *dr = json_object_get(cam, "drops");

	printf("\033[K%s · up %.0f s · %.0f client(s)\n",
	       ctl_jstr(m->status, "version"), ctl_jnum(m->status, "uptime_s"),
	       ctl_jnum(m->status, "clients"));
	if (!ctl_jstr(cam, "device")[0])
		printf("\033[Kcamera  %s\n", ctl_jstr(cam, "state"));
	else
		printf("\033[Kcamera  %s %s %.0fx%.0f %s · %.1f / %.4g fps · drops %.0f+%.0f · errors %.0f\n",
		       ctl_jstr(cam, "state"), ctl_jstr(cam, "device"),
		       ctl_jnum(cam, "width"), ctl_jnum(cam, "height"),
		       ctl_jstr(cam, "format"), ctl_jnum(cam, "fps"),
		       ctl_jnum(cam, "fps_negotiated"), ctl_jnum(dr, "ring"),
		       ctl_jnum(dr, "capture"), ctl_jnum(cam, "errors"));
	if (json_is_object(rec))
		printf("\033[Ktake    recording \"%s\" (%s) %.1f s\n",
		       ctl_jstr(rec, "name"), ctl_jstr(rec, "role"),
		       ctl_jnum(rec, "elapsed_s"));
	else
		printf("\033[Ktake    not recording%s%s\n", m->take[0] ? " · last: " : "",
		       m->take);
	printf("\033[Khealth  %s\n", m->health[0] ? m->health : "no event yet");
	return 4;
}

static void bar(double frac)
{
	int n = (int)lround(frac * BAR_WIDTH);

	for (int i = 0; i < BAR_WIDTH; i++)
		fputs(i < n ? "█" : "·", stdout);
}

static int draw_signal(struct meter *m)
{
	const json_t *vals = json_object_get(m->signal, "values"), *v;
	const char *key;
	int i = 0;

	if (!vals) {
		printf("\033[Ksignal  waiting for the camera...\n");
		return 1;
	}
	printf("\033[Ksignal  t %.3f s%s\n", ctl_jnum(m->signal, "t_s"),
	       json_object_get(m->signal, "take_t_s") ? " (recording)" : "");
	json_object_foreach((json_t *)vals, key, v) {
		double x = json_number_value(v), a = fabs(x);

		if (i == MAX_COLS)
			break;
		printf("\033[K  %-14.14s %+9.4f ", key, x);
		bar(m->peak[i] > 0 ? fmin(a / m->peak[i], 1) : 0);
		printf("\n");
		i++;
	}
	return 1 + i;
}

static void draw(struct meter *m)
{
	if (m->drawn_lines)
		printf("\033[%dF\033[J", m->drawn_lines);
	m->drawn_lines = draw_header(m) + draw_signal(m);
	printf("\033[Kq or Ctrl-C quits\n");
	m->drawn_lines++;
	fflush(stdout);
	m->last_draw = rt_time_now_s();
	m->dirty = 0;
}

/* ---- events ---- */

static void on_signal_event(struct meter *m, json_t *params)
{
	const json_t *vals = json_object_get(params, "values"), *v;
	const char *key;
	int i = 0;

	json_object_foreach((json_t *)vals, key, v) {
		double a = fabs(json_number_value(v));

		if (i == MAX_COLS)
			break;
		m->peak[i] = fmax(m->peak[i] * 0.995, a);
		i++;
	}
	json_decref(m->signal);
	m->signal = json_incref(params);
}

static void on_event(struct meter *m, const char *method, json_t *params)
{
	if (!strcmp(method, "event.signal")) {
		on_signal_event(m, params);
	} else if (!strcmp(method, "event.health")) {
		snprintf(m->health, sizeof(m->health), "%s (camera %s)",
			 ctl_jstr(params, "reason"),
			 ctl_jstr(json_object_get(params, "camera"), "state"));
	} else if (!strcmp(method, "event.take")) {
		const json_t *t = json_object_get(params, "take");

		snprintf(m->take, sizeof(m->take), "%s \"%s\" %s",
			 ctl_jstr(t, "id"), ctl_jstr(t, "name"),
			 ctl_jstr(params, "state"));
	}
	m->dirty = 1;
}

/* Prints one event as a JSON line. */
static int print_event_line(const char *method, json_t *params)
{
	json_t *j = json_pack("{s:s,s:O?}", "method", method, "params", params);
	char *text = j ? rt_json_dumps(j, 0) : NULL;
	int r = text && puts(text) >= 0 && fflush(stdout) == 0 ? 0 : -EIO;

	free(text);
	json_decref(j);
	return r;
}

/* Takes every event that arrived. 0 or <0 (the daemon closed). */
static int take_events(rt_client *c, struct meter *m, int lines)
{
	char *method;
	json_t *params;
	int r;

	while ((r = rt_client_next_event(c, 0, &method, &params)) == 1) {
		if (lines)
			r = print_event_line(method, params);
		else
			on_event(m, method, params);
		free(method);
		json_decref(params);
		if (r < 0)
			return r;
	}
	return r;
}

/* ---- the terminal ---- */

struct term {
	struct termios	saved;
	int		raw;		/* saved holds the mode to restore */
	sigset_t	old_mask;
	sigset_t	wait_mask;
};

static void term_enter(struct term *t, int meter)
{
	struct sigaction sa = { .sa_handler = on_signal };
	struct termios raw;
	sigset_t block;

	sigemptyset(&block);
	sigaddset(&block, SIGINT);
	sigaddset(&block, SIGTERM);
	sigprocmask(SIG_BLOCK, &block, &t->old_mask);
	t->wait_mask = t->old_mask;
	sigdelset(&t->wait_mask, SIGINT);
	sigdelset(&t->wait_mask, SIGTERM);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	t->raw = 0;
	if (meter && isatty(STDIN_FILENO) && tcgetattr(STDIN_FILENO, &t->saved) == 0) {
		raw = t->saved;
		raw.c_lflag &= ~(tcflag_t)(ICANON | ECHO);
		raw.c_cc[VMIN] = 0;
		raw.c_cc[VTIME] = 0;
		t->raw = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
	}
	if (meter)
		fputs("\033[?25l", stdout);	/* hide the cursor */
}

static void term_leave(struct term *t, int meter)
{
	if (t->raw)
		tcsetattr(STDIN_FILENO, TCSANOW, &t->saved);
	if (meter) {
		fputs("\033[?25h", stdout);
		fflush(stdout);
	}
	sigprocmask(SIG_SETMASK, &t->old_mask, NULL);
}

/* 1 when q was typed. */
static int quit_key(void)
{
	char buf[64];
	ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));

	return n > 0 && (memchr(buf, 'q', (size_t)n) || memchr(buf, 'Q', (size_t)n));
}

/* ---- the loop ---- */

static int refresh_status(rt_client *c, struct meter *m)
{
	struct rt_client_error err = { 0 };
	json_t *st = NULL;
	int r = rt_client_status(c, &st, &err);

	rt_client_error_clear(&err);
	if (r < 0)
		return r == -EREMOTEIO ? 0 : r;
	json_decref(m->status);
	m->status = st;
	m->dirty = 1;
	return 0;
}

/* Runs until q/signal (0) or a lost connection (<0). */
static int loop(rt_client *c, struct meter *m, const struct term *t, int lines)
{
	double next_status = 0;
	int r;

	for (;;) {
		struct pollfd p[2] = {
			{ .fd = rt_client_fd(c), .events = POLLIN },
			{ .fd = t->raw ? STDIN_FILENO : -1, .events = POLLIN },
		};
		double wait, now = rt_time_now_s();
		struct timespec ts;

		if (!lines && now >= next_status) {
			if ((r = refresh_status(c, m)) < 0)
				return r;
			next_status = now + 1;
		}
		if ((r = take_events(c, m, lines)) < 0)
			return r;
		if (!lines && m->dirty && rt_time_now_s() - m->last_draw >= REDRAW_S)
			draw(m);
		if (quit_signal)
			return 0;
		wait = lines ? 1 : m->dirty ? REDRAW_S : fmax(0, next_status - rt_time_now_s());
		ts.tv_sec = (time_t)wait;
		ts.tv_nsec = (long)((wait - (double)ts.tv_sec) * 1e9);
		r = ppoll(p, 2, &ts, &t->wait_mask);
		if (r < 0 && errno != EINTR)
			return -errno;
		if (r > 0 && (p[1].revents & POLLIN) && quit_key())
			return 0;
	}
}

static int watch(rt_client *c, const struct ctl_dopts *o)
{
	struct rt_client_error err = { 0 };
	struct meter m = { 0 };
	struct term t;
	int lines = o->json || !isatty(STDOUT_FILENO), r;

	r = rt_client_subscribe(c, RT_CLIENT_EV_TAKE | RT_CLIENT_EV_HEALTH |
				RT_CLIENT_EV_SIGNAL, o->rate_hz, o->roi, NULL, &err);
	if (r < 0) {
		r = ctl_fail_call(r, &err, o->json);
		rt_client_error_clear(&err);
		return r;
	}
	term_enter(&t, !lines);
	r = loop(c, &m, &t, lines);
	term_leave(&t, !lines);
	json_decref(m.status);
	json_decref(m.signal);
	if (r < 0) {
		ctl_err("lost the daemon: %s", rt_client_strerror(r));
		return CTL_EXIT_INPUT;
	}
	return 0;
}

int ctl_cmd_watch(int argc, char **argv)
{
	struct ctl_dopts o;
	rt_client *c = NULL;
	int r = ctl_dparse("watch", WATCH_MASK, 0, argc, argv, &o);

	if (r || o.help) {
		if (!r)
			ctl_help_watch();
		return r;
	}
	if (o.rate_hz > 60)
		return ctl_usage("watch", "--rate: at most 60 updates per second");
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r == 0)
		r = watch(c, &o);
	rt_client_free(c);
	return r;
}
