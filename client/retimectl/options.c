/* options.c: retimectl's option parser (ctl_parse_set, for every option
 * table) and the offline subcommands' table. Hand-written rather than
 * getopt_long so every refusal names the subcommand and the offending
 * word, and so --opt=value, --opt value, -o FILE and -oFILE all work the
 * same for every option. O(argc x options). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "client/retimectl/cli.h"
#include "formats/params_text.h"

static const struct ctl_optdef defs[] = {
	{ CTL_O_REF, "ref", 0, "REF", "reference take (signal CSV or video)" },
	{ CTL_O_NEW, "new", 0, "NEW", "new take (signal CSV or video)" },
	{ CTL_O_CURVES, "curves", 0, "IN.json", "animation curves (curves JSON)" },
	{ CTL_O_OUT, "output", 'o', "FILE", "output file (\"-\" = standard output for JSON)" },
	{ CTL_O_COLUMN, "column", 0, "NAME",
	  "value column of both CSVs, or signal of both videos (default s)" },
	{ CTL_O_RATE, "rate", 0, "HZ",
	  "resample at HZ (default: estimated); times = frame / HZ in files without t" },
	{ CTL_O_JSON, "json", 0, NULL, "print the result as JSON (docs/formats.md)" },
	{ CTL_O_REF_AT0, "ref-frame-at-t0", 0, "F",
	  "animation frame at reference time 0: frame = F + t * fps (default 0)" },
	{ CTL_O_NEW_AT0, "new-frame-at-t0", 0, "F",
	  "animation frame at new-take time 0 (default 0)" },
	{ CTL_O_REGULARIZATION, "regularization", 0, "W",
	  "tangent smoothness weight, 0 = plain piecewise scaling (default 1)" },
	{ CTL_O_CHANNELS, "channels", 0, "A,B",
	  "retime only these curves (name or \"object: name\"); repeatable (default all)" },
	{ CTL_O_TIME_ONLY, "time-only-handles", 0, NULL,
	  "scale only the time component of handles (default: keep their angle)" },
	{ CTL_O_AMPLITUDE, "amplitude", 0, NULL,
	  "also scale values by the impulses' strength: a harder tap, a higher bounce" },
	{ CTL_O_PARAM, "param", 0, "NAME=VALUE",
	  "set any analysis parameter (see 'retimectl help params'); repeatable" },
	{ CTL_O_QUIET, "quiet", 'q', NULL, "no summary or notes (warnings and errors still print)" },
	{ CTL_O_TITLE, "title", 0, "TEXT", "plot title (default: the reference's file name)" },
	{ CTL_O_SOCKET, "socket", 0, "PATH",
	  "ask the daemon at PATH (default $RETIMED_SOCKET, $XDG_RUNTIME_DIR/retimed.sock, /run/retimed/retimed.sock)" },
	{ CTL_O_ROI, "roi", 0, "NAME=X,Y,W,H",
	  "videos: a region (normalized, origin top-left) with its own signals s_*_NAME; repeatable (default: left and right halves)" },
	{ CTL_O_SIZE, "size", 0, "WxH",
	  "videos: analysis size, or W alone for the aspect ratio (default 256 wide)" },
	{ CTL_O_PRESET, "preset", 0, "NAME",
	  "videos: optical flow fine (default), ultrafast (low cost, with --size 320), fast, medium or farneback" },
	{ CTL_O_FRAMES, "frames", 0, "A:B",
	  "videos: only frames A to B, counted from 0 (either may be left out)" },
	{ CTL_O_HELP, "help", 'h', NULL, "this help" },
};

void ctl_err(const char *fmt, ...)
{
	va_list ap;

	fputs("retimectl: ", stderr);
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fputc('\n', stderr);
}

int ctl_usage(const char *cmd, const char *fmt, ...)
{
	va_list ap;

	fprintf(stderr, "retimectl%s%s: ", cmd ? " " : "", cmd ? cmd : "");
	va_start(ap, fmt);
	vfprintf(stderr, fmt, ap);
	va_end(ap);
	fprintf(stderr, "\nTry 'retimectl help%s%s'.\n", cmd ? " " : "",
		cmd ? cmd : "");
	return CTL_EXIT_USAGE;
}

void ctl_print_set(const struct ctl_optset *set, unsigned mask)
{
	for (size_t i = 0; i < set->n; i++) {
		const struct ctl_optdef *d = &set->defs[i];
		char left[64];

		if (!(mask & (1u << d->id)))
			continue;
		if (d->short_name)
			snprintf(left, sizeof(left), "-%c, --%s%s%s",
				 d->short_name, d->name, d->arg ? " " : "",
				 d->arg ? d->arg : "");
		else
			snprintf(left, sizeof(left), "    --%s%s%s", d->name,
				 d->arg ? " " : "", d->arg ? d->arg : "");
		printf("  %-30s %s\n", left, d->help);
	}
}

void ctl_print_params(void)
{
	struct rt_params p;
	const struct rt_param_info *pi;
	char val[64];

	rt_params_default(&p);
	printf("Parameters for --param NAME=VALUE (core/params.h):\n");
	for (size_t i = 0; (pi = rt_param_info_at(i)); i++) {
		rt_params_get(&p, pi->name, val, sizeof(val));
		printf("  %-22s %-7s default %-10s %s\n", pi->name, pi->kind,
		       val, pi->help);
	}
	printf("Values: real = a number (snap_max_frames also inf), count = a whole\n"
	       "number >= 0, switch = 0/1 (true/false), mode = keep_angle|time_only.\n");
}

static const struct ctl_optdef *find_long(const struct ctl_optset *set,
					  const char *name, size_t len)
{
	for (size_t i = 0; i < set->n; i++)
		if (strlen(set->defs[i].name) == len &&
		    strncmp(set->defs[i].name, name, len) == 0)
			return &set->defs[i];
	return NULL;
}

static const struct ctl_optdef *find_short(const struct ctl_optset *set,
					   char c)
{
	for (size_t i = 0; i < set->n; i++)
		if (set->defs[i].short_name && set->defs[i].short_name == c)
			return &set->defs[i];
	return NULL;
}

/* A finite number; lo: 'a' any, 'z' >= 0, 'p' > 0. */
static int parse_double(const char *cmd, const char *opt, const char *s,
			char lo, double *ret)
{
	char *end;
	double x;

	x = strtod(s, &end);
	if (end == s || *end != '\0' || !isfinite(x) || (lo == 'z' && x < 0) ||
	    (lo == 'p' && !(x > 0)))
		return ctl_usage(cmd, "--%s: '%s' is not valid: expected a finite number%s",
				 opt, s, lo == 'p' ? " > 0" : lo == 'z' ? " >= 0" : "");
	*ret = x;
	return 0;
}

/* Splits a --channels value at commas into owned names. */
static int add_channels(const char *cmd, const char *s, struct ctl_opts *o)
{
	char *copy, *tok, *save = NULL;

	if (o->n_channel_buf == CTL_MAX_CHANNELS)
		return ctl_usage(cmd, "--channels: more than %d given",
				 CTL_MAX_CHANNELS);
	copy = strdup(s);
	if (!copy) {
		ctl_err("out of memory");
		return CTL_EXIT_INPUT;
	}
	o->channel_buf[o->n_channel_buf++] = copy;
	for (tok = strtok_r(copy, ",", &save); tok;
	     tok = strtok_r(NULL, ",", &save)) {
		while (*tok == ' ')
			tok++;
		if (*tok == '\0')
			continue;
		if (o->n_channels == CTL_MAX_CHANNELS)
			return ctl_usage(cmd, "--channels: more than %d given",
					 CTL_MAX_CHANNELS);
		o->channels[o->n_channels++] = tok;
	}
	if (o->n_channels == 0)
		return ctl_usage(cmd, "--channels: expected curve names");
	return 0;
}

/* "W" or "WxH", each a whole number; H 0 or absent = by the aspect. */
static int parse_size(const char *cmd, const char *s, struct ctl_opts *o)
{
	char *end;
	unsigned long w = strtoul(s, &end, 10), h = 0;

	if (end != s && (*end == 'x' || *end == 'X')) {
		const char *p = end + 1;

		h = strtoul(p, &end, 10);
		if (end == p)
			end = (char *)s;	/* "320x": refused below */
	}
	if (end == s || *end != '\0' || s[0] == '-' || w < 16 || w > 16384 ||
	    (h != 0 && (h < 16 || h > 16384)))
		return ctl_usage(cmd, "--size: '%s' is not valid: expected WxH or W, whole numbers from 16 to 16384",
				 s);
	o->video.width = (unsigned)w;
	o->video.height = (unsigned)h;
	return 0;
}

/* "A:B", "A:" or ":B" (frames from 0, A <= B). */
static int parse_frames(const char *cmd, const char *s, struct ctl_opts *o)
{
	const char *colon = strchr(s, ':');
	unsigned long long a = 0, b = ~0ull;
	char *end;

	if (!colon || strchr(s, '-'))
		goto bad;
	if (colon > s) {
		a = strtoull(s, &end, 10);
		if (end != colon)
			goto bad;
	}
	if (colon[1]) {
		b = strtoull(colon + 1, &end, 10);
		if (*end)
			goto bad;
	}
	if (a > b)
		goto bad;
	o->video.first_frame = a;
	o->video.last_frame = b;
	o->video.frames_given = 1;
	return 0;
bad:
	return ctl_usage(cmd, "--frames: '%s' is not valid: expected FIRST:LAST (frames from 0, FIRST <= LAST; either may be left out)",
			 s);
}

static int add_roi(const char *cmd, const char *v, struct ctl_opts *o)
{
	int r;

	size_t len = strcspn(v, "=");

	if (o->video.n_rois == CTL_MAX_ROIS)
		return ctl_usage(cmd, "--roi: more than %d given", CTL_MAX_ROIS);
	for (size_t i = 0; i < o->video.n_rois; i++)
		if (!strncmp(o->video.rois[i], v, len) &&
		    o->video.rois[i][len] == '=')
			return ctl_usage(cmd, "--roi: '%.*s' is given twice",
					 (int)len, v);
	r = ctl_video_check_roi(cmd, v);
	if (r == 0)
		o->video.rois[o->video.n_rois++] = v;
	return r;
}

static int set_param(const char *cmd, struct ctl_opts *o, const char *kv)
{
	struct rt_fmt_err e = { 0 };

	if (rt_params_set_kv(&o->params, kv, &e) < 0)
		return ctl_usage(cmd, "--param: %s", e.msg);
	return 0;
}

static int apply(const char *cmd, const struct ctl_optdef *d, const char *v,
		 void *vo)
{
	struct ctl_opts *o = vo;

	switch ((enum ctl_opt_id)d->id) {
	case CTL_O_HELP:
		o->help = 1;
		return 0;
	case CTL_O_REF:
		o->ref = v;
		return 0;
	case CTL_O_NEW:
		o->new_ = v;
		return 0;
	case CTL_O_CURVES:
		o->curves = v;
		return 0;
	case CTL_O_OUT:
		o->out = v;
		return 0;
	case CTL_O_COLUMN:
		if (*v == '\0')
			return ctl_usage(cmd, "--column: expected a column name");
		o->column = v;
		return 0;
	case CTL_O_TITLE:
		o->title = v;
		return 0;
	case CTL_O_RATE:
		return parse_double(cmd, d->name, v, 'p', &o->rate_hz);
	case CTL_O_REF_AT0:
		o->ref_at0_given = 1;
		return parse_double(cmd, d->name, v, 'a',
				    &o->ref_frame_at_t0);
	case CTL_O_NEW_AT0:
		o->new_at0_given = 1;
		return parse_double(cmd, d->name, v, 'a',
				    &o->new_frame_at_t0);
	case CTL_O_SOCKET:
		o->socket = v;
		return 0;
	case CTL_O_REGULARIZATION:
		return parse_double(cmd, d->name, v, 'z', &o->params.regularization);
	case CTL_O_CHANNELS:
		return add_channels(cmd, v, o);
	case CTL_O_TIME_ONLY:
		o->params.handle_mode = RT_HANDLES_TIME_ONLY;
		return 0;
	case CTL_O_AMPLITUDE:
		o->params.amplitude = 1;
		return 0;
	case CTL_O_PARAM:
		return set_param(cmd, o, v);
	case CTL_O_JSON:
		o->json = 1;
		return 0;
	case CTL_O_QUIET:
		o->quiet = 1;
		return 0;
	case CTL_O_ROI:
		return add_roi(cmd, v, o);
	case CTL_O_SIZE:
		return parse_size(cmd, v, o);
	case CTL_O_PRESET:
		o->video.preset = v;
		return ctl_video_check_preset(cmd, v);
	case CTL_O_FRAMES:
		return parse_frames(cmd, v, o);
	case CTL_O_COUNT:
		break;
	}
	return ctl_usage(cmd, "internal: unhandled option --%s", d->name);
}

/* One option word at argv[*i]; may consume the next word as its value. */
static int parse_option(const char *cmd, const struct ctl_optset *set,
			unsigned mask, int argc, char **argv, int *i, void *o)
{
	const char *w = argv[*i], *val = NULL;
	const struct ctl_optdef *d;
	char shown[80];

	if (w[1] == '-') {
		const char *eq = strchr(w + 2, '=');
		size_t len = eq ? (size_t)(eq - w - 2) : strlen(w + 2);

		d = find_long(set, w + 2, len);
		if (eq)
			val = eq + 1;
		snprintf(shown, sizeof(shown), "--%.*s", (int)len, w + 2);
	} else {
		d = find_short(set, w[1]);
		if (w[2])
			val = w + 2;
		snprintf(shown, sizeof(shown), "-%c", w[1]);
	}
	if (!d || !(mask & (1u << d->id)))
		return ctl_usage(cmd, "unknown option '%s'", shown);
	if (!d->arg && val)
		return ctl_usage(cmd, "option '%s' takes no value", shown);
	if (d->arg && !val) {
		if (*i + 1 >= argc)
			return ctl_usage(cmd, "option '%s' needs a value (%s)",
					 shown, d->arg);
		val = argv[++*i];
	}
	return set->apply(cmd, d, val, o);
}

int ctl_parse_set(const char *cmd, const struct ctl_optset *set,
		  unsigned mask, size_t max_pos, int argc, char **argv,
		  void *o)
{
	size_t n_pos = 0;
	int only_pos = 0, r;

	for (int i = 0; i < argc; i++) {
		const char *w = argv[i];

		if (!only_pos && strcmp(w, "--") == 0) {
			only_pos = 1;
			continue;
		}
		if (!only_pos && w[0] == '-' && w[1] != '\0')
			r = parse_option(cmd, set, mask, argc, argv, &i, o);
		else if (n_pos >= max_pos)
			r = ctl_usage(cmd, "unexpected argument '%s'", w);
		else
			r = set->positional(cmd, n_pos++, w, o);
		if (r)
			return r;
	}
	return 0;
}

/* Positional words fill ref, then new. */
static int add_positional(const char *cmd, size_t n, const char *w, void *vo)
{
	struct ctl_opts *o = vo;

	if (n == 0) {
		if (o->ref)
			return ctl_usage(cmd, "the reference is given twice ('%s')", w);
		o->ref = w;
	} else {
		if (o->new_)
			return ctl_usage(cmd, "the new take is given twice ('%s')", w);
		o->new_ = w;
	}
	return 0;
}

static const struct ctl_optset offline_set = {
	defs, RT_ARRAY_SIZE(defs), apply, add_positional
};

int ctl_parse(const char *cmd, unsigned mask, size_t max_pos, int argc,
	      char **argv, struct ctl_opts *o)
{
	memset(o, 0, sizeof(*o));
	rt_params_default(&o->params);
	return ctl_parse_set(cmd, &offline_set, mask, max_pos, argc, argv, o);
}

void ctl_print_options(unsigned mask)
{
	ctl_print_set(&offline_set, mask);
}

void ctl_opts_clear(struct ctl_opts *o)
{
	for (size_t i = 0; i < o->n_channel_buf; i++)
		free(o->channel_buf[i]);
	o->n_channel_buf = 0;
	o->n_channels = 0;
}
