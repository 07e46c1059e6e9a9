/* signal_csv.c: the signal CSV reader (format in signal_csv.h and
 * docs/formats.md).
 *
 * The text is walked line by line; each line is copied into a fixed buffer
 * of RT_CSV_MAX_LINE bytes and split in place at commas, so no allocation
 * happens per line. Samples go into two arrays that double as they grow.
 * Cost O(file size) time; memory the file plus 16 bytes per sample. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "formats/signal_csv.h"

struct csv {
	const char	*name;		/* file name, for messages */
	const char	*p;		/* next unread byte */
	const char	*end;
	size_t		lineno;		/* of the current line, 1-based */
	struct rt_fmt_err *e;

	char		line[RT_CSV_MAX_LINE + 1];	/* current line */
	char		head[RT_CSV_MAX_LINE + 1];	/* the header line */
	char		*col[RT_CSV_MAX_COLUMNS];	/* names, into head */
	char		*field[RT_CSV_MAX_COLUMNS];	/* cells, into line */
	size_t		n_cols;
	size_t		head_line;

	size_t		t_col;		/* column giving time */
	size_t		v_col;		/* column giving the value */
	double		frame_rate_hz;	/* > 0: t_col is `frame` */

	double		*t;
	double		*v;
	size_t		n;
	size_t		cap;
	size_t		last_line;	/* line of sample n-1 */
	struct rt_csv_meta meta;	/* from "# key = value" comments */
};

static int is_blank(char c)
{
	return c == ' ' || c == '\t' || c == '\r';
}

/* Trims blanks (and a CR) off both ends of s, in place. */
static char *trim(char *s)
{
	size_t n;

	while (is_blank(*s))
		s++;
	n = strlen(s);
	while (n > 0 && is_blank(s[n - 1]))
		s[--n] = '\0';
	return s;
}

/* Next line into c->line, trimmed: 1, 0 at end of text, or an error. */
static int next_line(struct csv *c, char **ret)
{
	const char *nl, *start = c->p;
	size_t len;

	if (c->p >= c->end)
		return 0;
	nl = memchr(c->p, '\n', (size_t)(c->end - c->p));
	len = (size_t)((nl ? nl : c->end) - c->p);
	c->p = nl ? nl + 1 : c->end;
	c->lineno++;
	if (c->lineno == 1 && len >= 3 && memcmp(start, "\xEF\xBB\xBF", 3) == 0) {
		start += 3;	/* a UTF-8 byte-order mark, as some editors write */
		len -= 3;
	}
	if (len > 0 && start[len - 1] == '\r')
		len--;
	if (len > RT_CSV_MAX_LINE) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "line is %zu bytes long, more than the %d-byte limit",
			       len, RT_CSV_MAX_LINE);
		return RT_ETOOBIG;
	}
	if (memchr(start, '\0', len)) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "NUL byte in line: expected text (is this a CSV file?)");
		return RT_EINPUT;
	}
	memcpy(c->line, start, len);
	c->line[len] = '\0';
	*ret = trim(c->line);
	return 1;
}

/* positive: the value must be above 0 (a frame rate). */
static int meta_number(struct csv *c, const char *key, const char *v,
		       int positive, double *ret)
{
	char *end;
	double x = strtod(v, &end);

	if (end == v || *end || !isfinite(x) || fabs(x) > 1e12 ||
	    (positive && !(x > 0))) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "%s = '%.40s': expected a %snumber", key, v,
			       positive ? "positive " : "");
		return RT_EINPUT;
	}
	*ret = x;
	return 0;
}

/* "# key = value" for the keys of struct rt_csv_meta; any other comment
 * is text. */
static int meta_line(struct csv *c, char *s)
{
	char *key = s + 1, *eq = strchr(s, '='), *v;

	if (!eq)
		return 0;
	*eq = '\0';
	key = trim(key);
	v = trim(eq + 1);
	if (!strcmp(key, "frame_at_t0"))
		return meta_number(c, key, v, 0, &c->meta.frame_at_t0);
	if (!strcmp(key, "scene_fps"))
		return meta_number(c, key, v, 1, &c->meta.scene_fps);
	if (!strcmp(key, "name") && strlen(v) < sizeof(c->meta.name))
		snprintf(c->meta.name, sizeof(c->meta.name), "%s", v);
	else if (!strcmp(key, "role") &&
		 (!strcmp(v, "reference") || !strcmp(v, "new")))
		snprintf(c->meta.role, sizeof(c->meta.role), "%s", v);
	return 0;
}

/* Next line that is neither blank nor a comment; comments before the
 * header may carry the take's metadata. */
static int next_row(struct csv *c, char **ret)
{
	char *s;
	int r;

	while ((r = next_line(c, &s)) > 0) {
		if (*s == '#' && !c->head_line && (r = meta_line(c, s)) < 0)
			return r;
		if (*s != '\0' && *s != '#') {
			*ret = s;
			return 1;
		}
	}
	return r;
}

/* Splits s at commas into out[] (trimmed, at most max kept); returns how
 * many fields the line holds, even past max. */
static size_t split(char *s, char **out, size_t max)
{
	size_t n = 0;

	for (;;) {
		char *comma = strchr(s, ',');

		if (comma)
			*comma = '\0';
		if (n < max)
			out[n] = trim(s);
		n++;
		if (!comma)
			return n;
		s = comma + 1;
	}
}

/* "a, b, c" of the header names, shortened to fit buf. */
static const char *column_list(const struct csv *c, char *buf, size_t size)
{
	size_t len = 0;

	buf[0] = '\0';
	for (size_t i = 0; i < c->n_cols && len + 8 < size; i++) {
		int w = snprintf(buf + len, size - len, "%s'%s'",
				 i ? ", " : "", c->col[i]);

		if (w < 0 || (size_t)w >= size - len) {
			snprintf(buf + len, size - len, ", ...");
			break;
		}
		len += (size_t)w;
	}
	return buf;
}

/* 1 when every header name reads as a number: the header is missing. */
static int header_looks_numeric(const struct csv *c)
{
	for (size_t i = 0; i < c->n_cols; i++) {
		char *end;

		strtod(c->col[i], &end);
		if (end == c->col[i] || *end != '\0')
			return 0;
	}
	return 1;
}

/* Index of the column called name, SIZE_MAX if none; RT_EINPUT when it
 * appears twice (which one would be meant is unknowable). */
static int find_column(struct csv *c, const char *name, size_t *ret)
{
	size_t found = SIZE_MAX;

	for (size_t i = 0; i < c->n_cols; i++) {
		if (strcmp(c->col[i], name) != 0)
			continue;
		if (found != SIZE_MAX) {
			rt_fmt_err_set(c->e, c->name, c->head_line, 0,
				       "column '%s' appears twice (fields %zu and %zu): expected unique column names",
				       name, found + 1, i + 1);
			return RT_EINPUT;
		}
		found = i;
	}
	*ret = found;
	return 0;
}

static int missing_column(struct csv *c, const char *what)
{
	char list[256];

	rt_fmt_err_set(c->e, c->name, c->head_line, 0,
		       "%s; found columns %s%s", what,
		       column_list(c, list, sizeof(list)),
		       header_looks_numeric(c) ?
		       " (is the header line missing?)" : "");
	return RT_EINPUT;
}

/* Chooses the time column (`t`, else `frame` with a rate) and the value
 * column from the header. */
static int pick_columns(struct csv *c, const char *value_name)
{
	size_t t_col, frame_col;
	char what[160];
	int r;

	r = find_column(c, "t", &t_col);
	if (r == 0)
		r = find_column(c, "frame", &frame_col);
	if (r == 0)
		r = find_column(c, value_name, &c->v_col);
	if (r < 0)
		return r;
	if (t_col != SIZE_MAX) {
		c->t_col = t_col;
		c->frame_rate_hz = 0;	/* seconds as written win over frames */
	} else if (frame_col != SIZE_MAX && c->frame_rate_hz > 0) {
		c->t_col = frame_col;
	} else if (frame_col != SIZE_MAX) {
		return missing_column(c,
			"no time column 't'; column 'frame' needs a frame rate (--rate HZ) to give times");
	} else {
		return missing_column(c,
			"no time column: expected 't' (seconds) or 'frame' with a frame rate");
	}
	if (c->v_col == SIZE_MAX) {
		snprintf(what, sizeof(what),
			 "no value column '%.100s' (choose one with --column NAME)",
			 value_name);
		return missing_column(c, what);
	}
	return 0;
}

static int read_header(struct csv *c, const char *value_name)
{
	char *s;
	size_t n;
	int r;

	r = next_row(c, &s);
	if (r < 0)
		return r;
	if (r == 0) {
		rt_fmt_err_set(c->e, c->name, c->lineno ? c->lineno : 1, 0,
			       "%s: expected a header line naming the columns (e.g. 't,s')",
			       c->lineno ? "only comments" : "empty file");
		return RT_EINPUT;
	}
	c->head_line = c->lineno;
	memcpy(c->head, s, strlen(s) + 1);
	n = split(c->head, c->col, RT_CSV_MAX_COLUMNS);
	if (n > RT_CSV_MAX_COLUMNS) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "header has %zu columns, more than the limit of %d",
			       n, RT_CSV_MAX_COLUMNS);
		return RT_ETOOBIG;
	}
	c->n_cols = n;
	for (size_t i = 0; i < n; i++) {
		size_t len = strlen(c->col[i]);

		/* "t" and t are the same name: spreadsheets quote headers. */
		if (len >= 2 && c->col[i][0] == '"' && c->col[i][len - 1] == '"') {
			c->col[i][len - 1] = '\0';
			c->col[i]++;
		}
	}
	return pick_columns(c, value_name);
}

/* Parses the cell of column col as a finite double. */
static int parse_cell(struct csv *c, size_t col, double *ret)
{
	const char *s = c->field[col];
	char *end;
	double x;

	if (*s == '\0') {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "empty cell in column '%s': expected a number",
			       c->col[col]);
		return RT_EINPUT;
	}
	x = strtod(s, &end);
	if (end == s || *end != '\0') {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "column '%s': expected a number, found '%.60s'",
			       c->col[col], s);
		return RT_EINPUT;
	}
	if (!isfinite(x)) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "column '%s': '%.60s' is %s, expected a finite number",
			       c->col[col], s,
			       isnan(x) ? "NaN" : "infinite or too large");
		return RT_ENONFINITE;
	}
	*ret = x;
	return 0;
}

static int push_sample(struct csv *c, double t, double v)
{
	if (c->n == RT_CSV_MAX_SAMPLES) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "more than %zu samples, the limit",
			       RT_CSV_MAX_SAMPLES);
		return RT_ETOOBIG;
	}
	if (c->n == c->cap) {
		size_t cap = c->cap ? c->cap * 2 : 1024;
		double *nt = realloc(c->t, cap * sizeof(*nt));

		if (!nt)
			return -ENOMEM;
		c->t = nt;
		nt = realloc(c->v, cap * sizeof(*nt));
		if (!nt)
			return -ENOMEM;
		c->v = nt;
		c->cap = cap;
	}
	c->t[c->n] = t;
	c->v[c->n] = v;
	c->n++;
	c->last_line = c->lineno;
	return 0;
}

static int check_order(struct csv *c, double t, double raw)
{
	const char *what = c->frame_rate_hz > 0 ? "frame" : "time";
	double prev;

	if (c->n == 0 || t > c->t[c->n - 1])
		return 0;
	prev = c->frame_rate_hz > 0 ? c->t[c->n - 1] * c->frame_rate_hz :
		c->t[c->n - 1];
	if (t == c->t[c->n - 1])
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "%s %.15g repeats line %zu's: expected times to strictly increase",
			       what, raw, c->last_line);
	else
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "%s %.15g is before %.15g on line %zu: expected times to strictly increase",
			       what, raw, prev, c->last_line);
	return RT_EORDER;
}

static int read_row(struct csv *c, char *s)
{
	size_t n = split(s, c->field, RT_CSV_MAX_COLUMNS);
	double t, v;
	int r;

	if (n != c->n_cols) {
		rt_fmt_err_set(c->e, c->name, c->lineno, 0,
			       "%zu fields, expected %zu as in the header (line %zu)",
			       n, c->n_cols, c->head_line);
		return RT_EINPUT;
	}
	r = parse_cell(c, c->t_col, &t);
	if (r == 0)
		r = parse_cell(c, c->v_col, &v);
	if (r < 0)
		return r;
	r = check_order(c, c->frame_rate_hz > 0 ? t / c->frame_rate_hz : t, t);
	if (r < 0)
		return r;
	return push_sample(c, c->frame_rate_hz > 0 ? t / c->frame_rate_hz : t,
			   v);
}

static int read_rows(struct csv *c)
{
	char *s;
	int r;

	while ((r = next_row(c, &s)) > 0) {
		r = read_row(c, s);
		if (r < 0)
			return r;
	}
	if (r < 0)
		return r;
	if (c->n == 0) {
		rt_fmt_err_set(c->e, c->name, c->head_line, 0,
			       "no data rows after the header: expected at least 2 samples");
		return RT_ESHORT;
	}
	if (c->n == 1) {
		rt_fmt_err_set(c->e, c->name, c->last_line, 0,
			       "only one sample: expected at least 2");
		return RT_ESHORT;
	}
	return 0;
}

static void csv_freep(struct csv **c)
{
	if (*c) {
		free((*c)->t);
		free((*c)->v);
		free(*c);
	}
}

int rt_signal_csv_parse(const char *text, size_t len, const char *name,
			const struct rt_csv_opts *opts,
			struct rt_csv_signal *ret, struct rt_fmt_err *e)
{
	RT_CLEANUP(csv_freep) struct csv *c = NULL;
	const char *value_name = opts && opts->column ? opts->column : "s";
	double rate = opts ? opts->frame_rate_hz : 0;
	int r;

	if (!(rate >= 0) || !isfinite(rate)) {
		rt_fmt_err_set(e, name, 0, 0,
			       "frame rate %g Hz: expected a positive number",
			       rate);
		return -EINVAL;
	}
	c = calloc(1, sizeof(*c));
	if (!c)
		return -ENOMEM;
	c->name = name;
	c->p = text;
	c->end = text + len;
	c->e = e;
	c->frame_rate_hz = rate;
	c->meta.frame_at_t0 = NAN;
	c->meta.scene_fps = NAN;
	r = read_header(c, value_name);
	if (r == 0)
		r = read_rows(c);
	if (r < 0)
		return r;
	*ret = (struct rt_csv_signal){
		.t_s = RT_TAKE_PTR(c->t),
		.v = RT_TAKE_PTR(c->v),
		.n = c->n,
		.from_frame = c->frame_rate_hz > 0,
		.meta = c->meta,
	};
	return 0;
}

int rt_signal_csv_read(const char *path, const struct rt_csv_opts *opts,
		       struct rt_csv_signal *ret, struct rt_fmt_err *e)
{
	RT_CLEANUP(rt_freep) char *text = NULL;
	size_t len;
	int r;

	r = rt_fmt_slurp_path(path, RT_CSV_MAX_BYTES, &text, &len, e);
	if (r < 0)
		return r;
	return rt_signal_csv_parse(text, len,
				   strcmp(path, "-") ? path : "<stdin>", opts,
				   ret, e);
}

void rt_csv_signal_clear(struct rt_csv_signal *s)
{
	if (!s)
		return;
	free(s->t_s);
	free(s->v);
	*s = (struct rt_csv_signal){ 0 };
}
