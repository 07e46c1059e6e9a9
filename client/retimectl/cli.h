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
	CTL_O_PARAM,
	CTL_O_QUIET,
	CTL_O_TITLE,
	CTL_O_COUNT
};

#define CTL_BIT(o) (1u << (o))

struct ctl_opts {
	const char	*ref;		/* reference take CSV */
	const char	*new_;		/* new take CSV */
	const char	*curves;	/* curves JSON, may be NULL */
	const char	*out;		/* -o */
	const char	*column;	/* value column, NULL = "s" */
	const char	*title;		/* plot title */
	double		rate_hz;	/* 0 = estimate from the timestamps */
	double		ref_frame_at_t0; /* frame = at_t0 + t * fps */
	double		new_frame_at_t0;
	const char	*channels[CTL_MAX_CHANNELS];	/* into channel_buf */
	size_t		n_channels;
	char		*channel_buf[CTL_MAX_CHANNELS];	/* owned copies */
	size_t		n_channel_buf;
	struct rt_params params;
	int		json;
	int		quiet;
	int		help;
};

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
/* Same, for a usage error, with a pointer to the subcommand's help;
 * returns CTL_EXIT_USAGE. */
int ctl_usage(const char *cmd, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

/* ---- the pipeline ---- */

/* How an edit of the reference signal maps onto the curves' timeline. */
struct ctl_edit_map {
	enum rt_edit_kind kind;
	double	split_f;	/* signal frame after which times moved */
	double	d_f;		/* signal shift, frames (>= 0) */
	double	shift_f;	/* curves shift, signed (0: edit not applied) */
};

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
	struct rt_curveset	edited;		/* in, with the corr's edits */
	struct rt_edit_frames	*edit_f;	/* per corr edit */
	struct ctl_edit_map	*edit_map;	/* per corr edit */
	double			*pair_ref_f;	/* per corr pair, curve frames */
	struct rt_frame_pair	*pairs;		/* handed to rt_retime */
	size_t			n_pairs;
	size_t			n_dropped;	/* pairs left out: not increasing */
	struct rt_retime_out	out;
	int			retimed;	/* out is filled */
};

/* Each step returns an exit code (0 or CTL_EXIT_INPUT, message printed);
 * run starts zeroed and is freed with ctl_run_clear() whatever happened. */

/* Loads both takes, resamples them onto one rate and corresponds them. */
int ctl_run_correspond(const struct ctl_opts *o, struct ctl_run *run);

/* Reads the curves and selects the channels: before the correspondence,
 * so a bad curves file is reported without waiting for it. */
int ctl_run_load_curves(const struct ctl_opts *o, struct ctl_run *run);

/* Applies the correspondence's edits to a copy of the curves, builds the
 * warp pairs and retimes (after the two above). */
int ctl_run_retime(const struct ctl_opts *o, struct ctl_run *run);

void ctl_run_clear(struct ctl_run *run);

/* Reference frame on the edited curves' timeline for a reference time on
 * the edited signal's timeline. */
double ctl_ref_frame(const struct ctl_opts *o, const struct ctl_run *run,
		     double ref_t_s);

/* Subcommands: argc/argv after the subcommand name. */
int ctl_cmd_correspond(int argc, char **argv);
int ctl_cmd_retime(int argc, char **argv);
int ctl_cmd_plot(int argc, char **argv);

/* Per-subcommand help, printed on stdout. */
void ctl_help_correspond(void);
void ctl_help_retime(void);
void ctl_help_plot(void);

#endif
