/* ctl_daemon.h: what retimectl's daemon subcommands share (status, takes,
 * record, import, export, watch, and correspond/retime on take ids): their
 * options and parser, connecting through libretime-client, reporting a
 * failure once, and printing JSON and takes.
 *
 * Output: human text on stdout, or with --json the method's result as
 * JSON (indent 2). Failures go to stderr as "retimectl: MESSAGE" (the
 * daemon's own sentence for its errors); with --json the error object
 * {"error": {code, message, data}} is also printed on stdout, so scripts
 * can switch on the code. Exit codes as cli.h: 0, 1 (the daemon refused
 * or could not be reached), 2 (usage). */
#ifndef RT_CLIENT_RETIMECTL_CTL_DAEMON_H
#define RT_CLIENT_RETIMECTL_CTL_DAEMON_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "client/lib/retime.h"

enum ctl_dopt_id {
	CTL_D_HELP,
	CTL_D_SOCKET,
	CTL_D_JSON,
	CTL_D_NAME,
	CTL_D_ROLE,
	CTL_D_OUT,
	CTL_D_DURATION,
	CTL_D_PLAYBACK,
	CTL_D_SCENE_FPS,
	CTL_D_FRAME_AT0,
	CTL_D_KEEP_FRAMES,
	CTL_D_ROIS,
	CTL_D_RATE,
	CTL_D_ROI,
	CTL_D_SIGNALS,
	CTL_D_TIMEOUT,
	CTL_D_PREVIEW_REF,
	CTL_D_PREVIEW_COLUMN,
	CTL_D_COUNT
};

#define CTL_DBIT(o) (1u << (o))
#define CTL_D_MAX_POS 3

struct ctl_dopts {
	const char	*socket;
	const char	*name;
	const char	*role;		/* "reference" or "new" (checked) */
	const char	*out;
	const char	*rois;		/* "left,right,..." */
	const char	*roi;
	const char	*preview_ref;	/* record's live match preview */
	const char	*preview_column;
	const char	*pos[CTL_D_MAX_POS];
	size_t		n_pos;
	double		duration_s;	/* > 0 when given */
	double		scene_fps;
	double		frame_at_t0;
	double		rate_hz;	/* watch's signal rate, 0 = default */
	double		timeout_s;	/* per call; 0 = the library's */
	int64_t		playback_start_us;
	int		has_playback;
	int		has_scene_fps;
	int		has_frame_at_t0;
	int		keep_frames;	/* -1 = the daemon's config */
	int		signals;
	int		json;
	int		help;
};

/* Parses argv (after the subcommand, and after its verb for takes) into o,
 * accepting the options in mask and up to max_pos positional words.
 * 0 or CTL_EXIT_USAGE (printed). */
int ctl_dparse(const char *cmd, unsigned mask, size_t max_pos, int argc,
	       char **argv, struct ctl_dopts *o);

/* Prints the options in mask with their help. */
void ctl_dprint_options(unsigned mask);

/* Connects to socket (NULL = the default path) and says hello;
 * timeout_s 0 = the library's default. 0, or CTL_EXIT_INPUT after
 * reporting why (json: also on stdout). */
int ctl_connect(const char *socket, double timeout_s, int json,
		rt_client **ret);

/* Reports a failed call once: "retimectl: " + err's message (the
 * daemon's sentences name the place); with json also {"error": ...} on
 * stdout. Returns CTL_EXIT_INPUT. */
int ctl_fail_call(int r, const struct rt_client_error *err, int json);

/* A daemon message about a param read from a file ("params.curves: $.x:
 * ...") named after the file instead ("IN.json: $.x: ..."). */
void ctl_err_rename(struct rt_client_error *err, const char *param,
		    const char *file);

/* j on stdout, indent 2, a newline after; CTL_EXIT_INPUT when writing
 * fails. */
int ctl_print_json(const json_t *j);

/* text to path ("-" = standard output) through a temporary file renamed
 * over it: whole or not at all. 0 or -errno. */
int ctl_write_text(const char *path, const char *text);

/* Members of a TakeMeta, "" / NAN / 0 when missing. */
const char *ctl_jstr(const json_t *o, const char *key);
double ctl_jnum(const json_t *o, const char *key);

/* One line per take, for lists: ID NAME ROLE DURATION SAMPLES CREATED. */
void ctl_print_take_header(void);
void ctl_print_take_row(const json_t *take);
/* Every member of a take, "key: value" per line. */
void ctl_print_take_long(const json_t *take);

#endif
