/* cli.h: retimectl's shared pieces: the options every offline subcommand
 * may take, their parser, and the pipeline they run (load both takes,
 * resample, correspond; then, with curves, edit and retime them).
 *
 * Exit codes: 0 success, 1 input or processing error (the message names the
 * file and line or JSON path), 2 usage error (unknown option, bad value).
 * Everything is reported once, on stderr, as "retimectl: ...". */
#ifndef RT_CLIENT_RETIMECTL_CLI_H
#define RT_CLIENT_RETIMECTL_CLI_H

#include <stddef.h>

#include "core/apply.h"
#include "core/correspond.h"
#include "core/curves.h"
#include "core/params.h"
#include "core/retime.h"
#include "formats/curves_json.h"
#include "formats/result_json.h"
#include "formats/signal_csv.h"

#define CTL_EXIT_OK	0
#define CTL_EXIT_INPUT	1
#define CTL_EXIT_USAGE	2

#define CTL_MAX_CHANNELS 256

/* Which options a subcommand accepts (bit per option). */
enum ctl_opt_id {
	CTL_O_HELP,
	CTL_O_REF,
	CTL_O_NEW,
	CTL_O_CURVES,
	CTL_O_OUT,
	CTL_O_COLUMN,
	CTL_O_RATE,
	CTL_O_JSON,
	CTL_O_REF_AT0,
	CTL_O_NEW_AT0,
	CTL_O_REGULARIZATION,
	CTL_O_CHANNELS,
	CTL_O_TIME_ONLY,
	CTL_O_AMPLITUDE,
	CTL_O_PARAM,
	CTL_O_QUIET,
	CTL_O_TITLE,
	CTL_O_SOCKET,
	CTL_O_ROI,
	CTL_O_SIZE,
	CTL_O_PRESET,
	CTL_O_FRAMES,
	CTL_O_COUNT
};

#define CTL_BIT(o) (1u << (o))
/* The options of takes given as videos (video_take.c). */
#define CTL_VIDEO_MASK (CTL_BIT(CTL_O_ROI) | CTL_BIT(CTL_O_SIZE) | \
			CTL_BIT(CTL_O_PRESET) | CTL_BIT(CTL_O_FRAMES))
#define CTL_MAX_ROIS	7	/* besides the whole frame: RT_FLOW_MAX_ROIS - 1 */

/* How videos are analysed: as given, checked by the parser; defaults in
 * capture/extract.h. */
struct ctl_video_opts {
	const char	*rois[CTL_MAX_ROIS];	/* "NAME=X,Y,W,H" (argv) */
	size_t		n_rois;
	unsigned	width;		/* --size; 0 = default */
	unsigned	height;		/* 0 = by the aspect ratio */
	const char	*preset;	/* --preset; NULL = default */
	unsigned long long first_frame;	/* --frames A:B */
	unsigned long long last_frame;
	int		frames_given;
};

struct ctl_opts {
	const char	*ref;		/* reference take: CSV or video */
	const char	*new_;		/* new take: CSV or video */
	const char	*curves;	/* curves JSON, may be NULL */
	const char	*out;		/* -o */
	const char	*column;	/* value column, NULL = "s" */
	const char	*title;		/* plot title */
	double		rate_hz;	/* 0 = estimate from the timestamps */
	double		ref_frame_at_t0; /* frame = at_t0 + t * fps */
	double		new_frame_at_t0;
	int		ref_at0_given;	/* the two above were given: the */
	int		new_at0_given;	/* daemon defaults to the take's */
	const char	*socket;	/* --socket: the daemon's, NULL = default */
	const char	*channels[CTL_MAX_CHANNELS];	/* into channel_buf */
	size_t		n_channels;
	char		*channel_buf[CTL_MAX_CHANNELS];	/* owned copies */
	size_t		n_channel_buf;
	struct rt_params params;
	struct ctl_video_opts video;
	int		json;
	int		quiet;
	int		help;
};

/* One option of a table. The offline subcommands' table (options.c) and
 * the daemon subcommands' (ctl_daemon.c) share one parser and one help
 * printer, so --opt=value, --opt value, -o FILE and -oFILE behave and are
 * refused the same everywhere. */
struct ctl_optdef {
	int		id;		/* its bit in a subcommand's mask */
	const char	*name;		/* long name, without "--" */
	char		short_name;	/* 0 = none */
	const char	*arg;		/* argument's name, NULL = a flag */
	const char	*help;
};

struct ctl_optset {
	const struct ctl_optdef *defs;
	size_t		n;
	/* Stores d's value v (NULL for a flag) in o; 0 or CTL_EXIT_USAGE. */
	int		(*apply)(const char *cmd, const struct ctl_optdef *d,
				 const char *v, void *o);
	/* Stores the n-th positional word (n < max_pos) in o; 0 or
	 * CTL_EXIT_USAGE. */
	int		(*positional)(const char *cmd, size_t n, const char *w,
				      void *o);
};

/* Parses argv[0..argc) with set, accepting the options in mask and up to
 * max_pos positional words; "--" ends the options. O(argc x options).
 * 0 or CTL_EXIT_USAGE after printing why (naming cmd and the word). */
int ctl_parse_set(const char *cmd, const struct ctl_optset *set,
		  unsigned mask, size_t max_pos, int argc, char **argv,
		  void *o);
/* Prints the options of set in mask, one per line with their help. */
void ctl_print_set(const struct ctl_optset *set, unsigned mask);

/* Parses argv[0..argc) (after the subcommand name) into o, accepting the
 * options in mask and up to max_pos positional arguments, which fill
 * ref and new in order. Returns 0 or CTL_EXIT_USAGE after printing why. */
int ctl_parse(const char *cmd, unsigned mask, size_t max_pos, int argc,
	      char **argv, struct ctl_opts *o);
void ctl_opts_clear(struct ctl_opts *o);

/* Prints the options in mask, one per line with their help. */
void ctl_print_options(unsigned mask);
/* Prints the --param names with kind and help. */
void ctl_print_params(void);

/* "retimectl: " + formatted text + newline, on stderr. */
void ctl_err(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* progress.c: a progress line on a terminal (stderr), else nothing. */
struct ctl_progress {
	const char	*what;		/* the line's head: the file */
	int		on;
	int		shown;
	double		t0;
	double		last;
};
void ctl_progress_init(struct ctl_progress *p, const char *what, int quiet);
/* total 0 = unknown; rate <= 0: measured here. */
void ctl_progress_show(struct ctl_progress *p, unsigned long long done,
		       unsigned long long total, double rate);
void ctl_progress_end(struct ctl_progress *p);
/* Same, for a usage error, with a pointer to the subcommand's help;
 * returns CTL_EXIT_USAGE. */
int ctl_usage(const char *cmd, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

/* ---- the matched impulses' table ---- */

/* One row of the table "retimectl correspond" prints, from a local
 * correspondence or from a daemon's result. */
struct ctl_pair_row {
	double	ref_t, new_t;	/* s; ref_t offline on the original
				 * reference, from a daemon's result on
				 * the edited timeline (all it carries) */
	double	ref_fr, new_fr;	/* sample indices */
	double	delta_e, area_pct;
	int	rescued;	/* marked "*" after ΔE */
	double	ref_t_edited;	/* NAN: the edits did not move it */
};

/* The header; edited adds the "ref t (edited)" column. */
void ctl_print_pair_header(int edited);
/* Row i (from 0) of the table. */
void ctl_print_pair_row(size_t i, const struct ctl_pair_row *r);

/* ---- the pipeline ---- */

/* How an edit of the reference signal maps onto the curves' timeline. */

struct ctl_run {
	struct rt_csv_signal	ref_raw;
	struct rt_csv_signal	new_raw;
	struct rt_series	ref;		/* resampled */
	struct rt_series	new_;
	double			rate_hz;	/* the common grid's rate */
	struct rt_corr		*corr;

	/* With curves only. */
	rt_curves_doc		*doc;
	struct rt_curveset	in;		/* as read, channels selected */
	struct rt_applied	applied;	/* edits, pairs, retimed curves */
	int			retimed;	/* applied.out is filled */
};

/* Each step returns an exit code (0 or CTL_EXIT_INPUT, message printed);
 * run starts zeroed and is freed with ctl_run_clear() whatever happened. */

/* Loads both takes, resamples them onto one rate and corresponds them. */
int ctl_run_correspond(const struct ctl_opts *o, struct ctl_run *run);

/* The takes' frames at t = 0 that the options left unset, from what the
 * CSVs say of themselves ("# frame_at_t0 = 3": retimectl export). */
void ctl_run_frame_defaults(struct ctl_opts *o, const struct ctl_run *run);

/* Reads the curves and selects the channels: before the correspondence,
 * so a bad curves file is reported without waiting for it. */
int ctl_run_load_curves(const struct ctl_opts *o, struct ctl_run *run);

/* Applies the correspondence's edits to a copy of the curves, builds the
 * warp pairs and retimes (after the two above). */
int ctl_run_retime(const struct ctl_opts *o, struct ctl_run *run);

void ctl_run_clear(struct ctl_run *run);


/* ---- takes given as videos (video_take.c) ---- */

struct rt_extract_opts;
struct rt_extract_table;

/* 1 when path is read as a video: not "-", not .csv/.txt/.tsv, and a
 * video's name (.mp4, .mkv, .rtv, ...) or binary content. */
int ctl_is_video(const char *path);
/* Checks a --roi or --preset value; 0 or CTL_EXIT_USAGE (printed). */
int ctl_video_check_roi(const char *cmd, const char *text);
int ctl_video_check_preset(const char *cmd, const char *name);
/* The extraction options from o->video. 0 or -EINVAL. */
int ctl_video_extract_opts(const struct ctl_opts *o,
			   struct rt_extract_opts *ret);
/* Extracts a video's signals into *ret; exit code (message printed). */
int ctl_video_extract(const struct ctl_opts *o, const char *path,
		      struct rt_extract_table *ret);
/* A take: a signal CSV (column o->column), or the column o->column (default
 * s) of a video's extracted signals. Exit code (message printed). */
int ctl_take_read(const struct ctl_opts *o, const char *path,
		  struct rt_csv_signal *ret);

/* Subcommands: argc/argv after the subcommand name. */
int ctl_cmd_correspond(int argc, char **argv);
int ctl_cmd_retime(int argc, char **argv);
int ctl_cmd_plot(int argc, char **argv);
int ctl_cmd_signal(int argc, char **argv);

/* Per-subcommand help, printed on stdout. */
void ctl_help_correspond(void);
void ctl_help_retime(void);
void ctl_help_plot(void);
void ctl_help_signal(void);

/* ---- against the daemon (ctl_daemon.h has the shared pieces) ---- */
int ctl_cmd_status(int argc, char **argv);
int ctl_cmd_takes(int argc, char **argv);
int ctl_cmd_record(int argc, char **argv);
int ctl_cmd_import(int argc, char **argv);
int ctl_cmd_export(int argc, char **argv);
int ctl_cmd_watch(int argc, char **argv);
void ctl_help_status(void);
void ctl_help_takes(void);
void ctl_help_record(void);
void ctl_help_import(void);
void ctl_help_export(void);
void ctl_help_watch(void);

/* correspond/retime take files or take ids: a word is a file when it is
 * "-", exists, or has a '/' or a '.' (take ids are [a-z0-9-]). */
int ctl_is_file_arg(const char *word);
/* The daemon's correspond and retime for the options parsed above (files
 * among REF/NEW are read here and sent inline). Exit codes. */
int ctl_daemon_correspond(const struct ctl_opts *o);
int ctl_daemon_retime(const struct ctl_opts *o);

#endif
