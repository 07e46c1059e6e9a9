/* ctl_daemon.c: the daemon subcommands' option table (parsed by
 * options.c's ctl_parse_set, as the offline subcommands' are), connecting,
 * reporting failures and printing takes. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "formats/fmt_common.h"

static const struct ctl_optdef defs[] = {
	{ CTL_D_NAME, "name", 0, "NAME", "the take's name" },
	{ CTL_D_ROLE, "role", 0, "ROLE", "reference or new" },
	{ CTL_D_OUT, "output", 'o', "FILE", "output file (\"-\" = standard output)" },
	{ CTL_D_DURATION, "duration", 0, "S",
	  "stop after S seconds (default: at Enter or Ctrl-C)" },
	{ CTL_D_PLAYBACK, "playback-start-us", 0, "T",
	  "CLOCK_MONOTONIC microsecond at which playback started = the take's t = 0 (default now)" },
	{ CTL_D_SCENE_FPS, "scene-fps", 0, "FPS", "the animation's frame rate" },
	{ CTL_D_FRAME_AT0, "frame-at-t0", 0, "F", "the animation frame at t = 0" },
	{ CTL_D_KEEP_FRAMES, "keep-frames", 0, NULL,
	  "keep the raw frames (default: the daemon's config)" },
	{ CTL_D_ROIS, "rois", 0, "A,B", "regions of interest (default left,right)" },
	{ CTL_D_PREVIEW_REF, "preview-ref", 0, "ID",
	  "match the take against reference take ID while it records, printing each match" },
	{ CTL_D_PREVIEW_COLUMN, "preview-column", 0, "COL",
	  "the signal column the preview matches on (default s)" },
	{ CTL_D_RATE, "rate", 0, "HZ", "signal updates per second, at most 60 (default 20)" },
	{ CTL_D_ROI, "roi", 0, "NAME", "show only this region's columns" },
	{ CTL_D_SIGNALS, "signals", 0, NULL, "include the signals (with --json)" },
	{ CTL_D_TIMEOUT, "timeout", 0, "S", "seconds to wait for each answer (default 30)" },
	{ CTL_D_JSON, "json", 0, NULL, "print the daemon's answer as JSON (docs/protocol.md)" },
	{ CTL_D_SOCKET, "socket", 0, "PATH",
	  "the daemon's socket (default $RETIMED_SOCKET, $XDG_RUNTIME_DIR/retimed.sock, /run/retimed/retimed.sock)" },
	{ CTL_D_HELP, "help", 'h', NULL, "this help" },
};

/* A finite number; positive when pos. */
static int number(const char *cmd, const char *opt, const char *s, int pos,
		  double *ret)
{
	char *end;
	double x = strtod(s, &end);

	if (end == s || *end || !isfinite(x) || (pos && !(x > 0)))
		return ctl_usage(cmd, "--%s: '%s' is not valid: expected a finite number%s",
				 opt, s, pos ? " > 0" : "");
	*ret = x;
	return 0;
}

static int apply_num(const char *cmd, const struct ctl_optdef *d,
		     const char *v, struct ctl_dopts *o)
{
	long long us;
	char *end;

	switch ((enum ctl_dopt_id)d->id) {
	case CTL_D_DURATION:
		return number(cmd, d->name, v, 1, &o->duration_s);
	case CTL_D_SCENE_FPS:
		o->has_scene_fps = 1;
		return number(cmd, d->name, v, 1, &o->scene_fps);
	case CTL_D_FRAME_AT0:
		o->has_frame_at_t0 = 1;
		return number(cmd, d->name, v, 0, &o->frame_at_t0);
	case CTL_D_RATE:
		return number(cmd, d->name, v, 1, &o->rate_hz);
	case CTL_D_TIMEOUT:
		return number(cmd, d->name, v, 1, &o->timeout_s);
	case CTL_D_PLAYBACK:
		errno = 0;
		us = strtoll(v, &end, 10);
		if (end == v || *end || errno || us < 0)
			return ctl_usage(cmd, "--%s: '%s' is not valid: expected microseconds (an integer >= 0)",
					 d->name, v);
		o->playback_start_us = us;
		o->has_playback = 1;
		return 0;
	default:
		return ctl_usage(cmd, "internal: unhandled option --%s", d->name);
	}
}

static int apply(const char *cmd, const struct ctl_optdef *d, const char *v,
		 void *vo)
{
	struct ctl_dopts *o = vo;

	switch ((enum ctl_dopt_id)d->id) {
	case CTL_D_HELP:
		o->help = 1;
		return 0;
	case CTL_D_SOCKET:
		o->socket = v;
		return 0;
	case CTL_D_JSON:
		o->json = 1;
		return 0;
	case CTL_D_NAME:
		o->name = v;
		return 0;
	case CTL_D_ROLE:
		if (strcmp(v, "reference") && strcmp(v, "new"))
			return ctl_usage(cmd, "--role: '%s' is not valid: expected reference or new", v);
		o->role = v;
		return 0;
	case CTL_D_OUT:
		o->out = v;
		return 0;
	case CTL_D_KEEP_FRAMES:
		o->keep_frames = 1;
		return 0;
	case CTL_D_ROIS:
		o->rois = v;
		return 0;
	case CTL_D_ROI:
		o->roi = v;
		return 0;
	case CTL_D_SIGNALS:
		o->signals = 1;
		return 0;
	case CTL_D_PREVIEW_REF:
		o->preview_ref = v;
		return 0;
	case CTL_D_PREVIEW_COLUMN:
		o->preview_column = v;
		return 0;
	default:
		return apply_num(cmd, d, v, o);
	}
}

static int positional(const char *cmd, size_t n, const char *w, void *vo)
{
	struct ctl_dopts *o = vo;

	(void)cmd;
	o->pos[n] = w;
	o->n_pos = n + 1;
	return 0;
}

static const struct ctl_optset daemon_set = {
	defs, RT_ARRAY_SIZE(defs), apply, positional
};

void ctl_dprint_options(unsigned mask)
{
	ctl_print_set(&daemon_set, mask);
}

int ctl_dparse(const char *cmd, unsigned mask, size_t max_pos, int argc,
	       char **argv, struct ctl_dopts *o)
{
	memset(o, 0, sizeof(*o));
	o->keep_frames = -1;
	if (max_pos > CTL_D_MAX_POS)
		max_pos = CTL_D_MAX_POS;
	return ctl_parse_set(cmd, &daemon_set, mask | CTL_DBIT(CTL_D_HELP),
			     max_pos, argc, argv, o);
}

/* ---- talking to the daemon ---- */

static void print_error_json(int code, const char *message, const json_t *data)
{
	json_t *j = json_pack("{s:{s:i,s:s,s:O?}}", "error", "code", code,
			      "message", message, "data", data);

	if (j)
		ctl_print_json(j);
	json_decref(j);
}

int ctl_connect(const char *socket, double timeout_s, int json,
		rt_client **ret)
{
	struct rt_client_opts co = {
		.socket_path = socket,
		.client_name = "retimectl",
		.timeout_ms = timeout_s > 0 ? (int)(timeout_s * 1000) : 0,
	};
	struct rt_client_error err = { 0 };
	int r = rt_client_connect(&co, ret, &err);

	if (r < 0)
		return ctl_fail_call(r, &err, json);
	return 0;
}

int ctl_fail_call(int r, const struct rt_client_error *err, int json)
{
	const char *msg = err && err->message[0] ? err->message
						 : rt_client_strerror(r);
	const json_t *data = err ? err->data : NULL;

	/* The daemon's sentences name the place (data.where) already. */
	ctl_err("%s", msg);
	if (json)
		print_error_json(err && err->code ? err->code : r, msg, data);
	return CTL_EXIT_INPUT;
}

int ctl_print_json(const json_t *j)
{
	char *text = rt_json_dumps(j, 2);

	if (!text) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	puts(text);
	free(text);
	if (fflush(stdout) != 0) {
		ctl_err("writing the output failed");
		return CTL_EXIT_INPUT;
	}
	return 0;
}

void ctl_err_rename(struct rt_client_error *err, const char *param,
		    const char *file)
{
	size_t n = strlen(param);
	char buf[sizeof(err->message)];

	if (strncmp(err->message, param, n) ||
	    (err->message[n] != ':' && err->message[n] != '\0'))
		return;
	snprintf(buf, sizeof(buf), "%s%s", file, err->message + n);
	memcpy(err->message, buf, sizeof(buf));
}

/* ---- takes ---- */

const char *ctl_jstr(const json_t *o, const char *key)
{
	const char *s = json_string_value(json_object_get(o, key));

	return s ? s : "";
}

double ctl_jnum(const json_t *o, const char *key)
{
	json_t *v = json_object_get(o, key);

	return json_is_number(v) ? json_number_value(v) : NAN;
}

void ctl_print_take_header(void)
{
	printf("%-28s %-20s %-9s %9s %8s  %-24s %s\n", "ID", "NAME", "ROLE",
	       "DURATION", "SAMPLES", "CREATED (UTC)", "STATE");
}

void ctl_print_take_row(const json_t *t)
{
	printf("%-28s %-20s %-9s %8.2fs %8.0f  %-24s %s\n", ctl_jstr(t, "id"),
	       ctl_jstr(t, "name"), ctl_jstr(t, "role"),
	       ctl_jnum(t, "duration_s"), ctl_jnum(t, "n_samples"),
	       ctl_jstr(t, "created_utc"), ctl_jstr(t, "state"));
}

/* A member's value as one short word: reals at 10 digits (a take's
 * durations and rates, not their last bits), the rest as JSON. */
static void print_value(const json_t *v)
{
	char *text;

	if (json_is_string(v)) {
		printf("%s\n", json_string_value(v));
	} else if (json_is_real(v)) {
		printf("%.10g\n", json_real_value(v));
	} else if (json_is_object(v) || json_is_array(v)) {
		text = rt_json_dumps(v, 0);
		printf("%s\n", text ? text : "?");
		free(text);
	} else {
		text = json_dumps(v, JSON_ENCODE_ANY);
		printf("%s\n", text ? text : "?");
		free(text);
	}
}

void ctl_print_take_long(const json_t *t)
{
	const char *key;
	json_t *v;

	json_object_foreach((json_t *)t, key, v) {
		printf("%-18s ", key);
		print_value(v);
	}
}
