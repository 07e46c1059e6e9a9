/* fmt_common.h: what every reader and writer of formats/ shares: the error
 * report handed back to the caller, bounded whole-file reads, and JSON text
 * output with the shortest exact numbers.
 *
 * formats/ never prints: a failing call fills a struct rt_fmt_err with one
 * human sentence that starts with where the problem is ("FILE:LINE: …",
 * "FILE:LINE:COL: …" or "FILE: $.json.path: …") and says what was expected.
 * The caller reports it once, e.g. "retimectl: " + msg. */
#ifndef RT_FORMATS_FMT_COMMON_H
#define RT_FORMATS_FMT_COMMON_H

#include <stddef.h>
#include <stdio.h>

#include <jansson.h>

/* The place is also kept apart from the sentence, as data, for callers
 * that report it in fields of their own (protocol/'s data.where and
 * data.message). */
struct rt_fmt_err {
	char	msg[1024];	/* "FILE:LINE: what, expected what"; "" = none */
	size_t	line;		/* 1-based line of the problem, 0 if none */
	size_t	column;		/* 1-based column, 0 if unknown */
	char	where[256];	/* msg's place: "FILE:LINE[:COL]", "FILE";
				 * "" = none (the caller names it) */
	char	path[256];	/* a JSON path inside FILE ("$.curves[2].t"),
				 * or "" */
	size_t	text;		/* offset in msg of what follows the place */
};

/* Fills e (may be NULL) with "name:line: " / "name:line:col: " / "name: "
 * (line 0 = no line; name "" and line 0 = no prefix, the caller names the
 * place) followed by the formatted text. Truncates at 1023
 * bytes, never overflows. */
void rt_fmt_err_set(struct rt_fmt_err *e, const char *name, size_t line,
		    size_t column, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));

/* The same for a place inside a JSON document: "name: path: text". */
void rt_fmt_err_set_path(struct rt_fmt_err *e, const char *name,
			 const char *path, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

/* Reads all of f into a fresh NUL-terminated buffer (*ret_len excludes the
 * NUL). Files past max_bytes are refused before being read when their size
 * is known (regular files), else as soon as the limit is crossed.
 * 0, RT_ETOOBIG, -EIO, -ENOMEM; e names the file. */
int rt_fmt_slurp(FILE *f, const char *name, size_t max_bytes, char **ret,
		 size_t *ret_len, struct rt_fmt_err *e);

/* Opens path ("-" = standard input) and slurps it: -errno from open,
 * -EISDIR or RT_ENOTREG (a FIFO, socket or device) before any read
 * (base/rt_file.h). */
int rt_fmt_slurp_path(const char *path, size_t max_bytes, char **ret,
		      size_t *ret_len, struct rt_fmt_err *e);

/* jansson type of j as a noun for messages: "a string", "null", … */
const char *rt_json_type_name(const json_t *j);

/* json_real() for any double: non-finite values become null (JSON has no
 * NaN or infinity). NULL only on allocation failure. */
json_t *rt_json_number(double x);

/* Serializes j (indent spaces per level, 0 = one line) with every real in
 * its shortest form that reads back to the same double (0.1, not
 * 0.10000000000000001), keeping a ".0" on integral reals so they stay
 * reals. malloc'd, NULL on allocation failure. O(text size). */
char *rt_json_dumps(const json_t *j, int indent);

/* Writes j plus a newline to path: to a temporary file beside it, renamed
 * over path on success, so a failure never leaves a half-written file.
 * path "-" writes to standard output. 0 or -errno; e names the file. */
int rt_json_write_path(const char *path, const json_t *j, int indent,
		       struct rt_fmt_err *e);

#endif
