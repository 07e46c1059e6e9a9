/* signal_csv.h: reads an impulse signal from CSV (docs/formats.md).
 *
 * Layout: one header line naming the columns, then one sample per line,
 * comma-separated. Lines whose first non-blank character is '#' are comments
 * and may appear anywhere; blank lines are skipped; spaces and tabs around
 * cells are ignored; LF, CRLF and a leading UTF-8 BOM are accepted. Header
 * names may be double-quoted; data cells may not.
 * Time: column `t` in seconds when present; otherwise column `frame`
 * divided by the caller's frame rate. Value: column `s`, or the caller's
 * named column. Only the time and value cells must be numbers; other
 * columns may hold anything, but every row has the header's field count.
 *
 * Output is the raw samples, times as read (strictly increasing, finite),
 * not resampled: see core/signal.h for the uniform grid.
 * Cost: O(file size) time and memory (the file is read whole). */
#ifndef RT_FORMATS_SIGNAL_CSV_H
#define RT_FORMATS_SIGNAL_CSV_H

#include <stddef.h>

#include "formats/fmt_common.h"

/* Limits; past them a read fails with RT_ETOOBIG and says which. */
#define RT_CSV_MAX_BYTES	((size_t)256 << 20)	/* whole file */
#define RT_CSV_MAX_LINE		4096	/* bytes per line, without newline */
#define RT_CSV_MAX_COLUMNS	256
#define RT_CSV_MAX_SAMPLES	((size_t)1 << 22)	/* 4 Mi: 19 h at 60 Hz */

struct rt_csv_opts {
	const char	*column;	/* value column; NULL = "s" */
	double		frame_rate_hz;	/* > 0: time = frame / rate when the
					 * file has no `t`; 0 = none given */
};

/* A take's metadata, as `take.export` writes it in comment lines before
 * the header ("# name = bounce", "# role = reference", "# frame_at_t0 = 3",
 * "# scene_fps = 24"): what a CSV says of itself, for the defaults of
 * `retimectl import`, `retime`, `plot` and of `take.import`. Other
 * comments are free text; a known key with a bad value is an error. */
struct rt_csv_meta {
	char	name[129];	/* "" = not given */
	char	role[16];	/* "reference", "new", or "" */
	double	frame_at_t0;	/* NAN = not given */
	double	scene_fps;	/* NAN = not given */
};

struct rt_csv_signal {
	double	*t_s;		/* n times, seconds, strictly increasing */
	double	*v;		/* n values */
	size_t	n;		/* >= 2 */
	int	from_frame;	/* 1: times came from `frame` / rate */
	struct rt_csv_meta meta;
};

/* Parses text[0..len) (need not be NUL-terminated) read from a file called
 * name (used in messages only). opts may be NULL (defaults). On success
 * *ret owns fresh arrays; on failure *ret is untouched and e says
 * "name:LINE: …". Returns 0 or:
 *   RT_EINPUT     no header, missing column, non-numeric cell, ragged row,
 *                 NUL byte;
 *   RT_ENONFINITE NaN or infinity (also a number too large for a double);
 *   RT_EORDER     a time not after the previous one (e->line: the later);
 *   RT_ESHORT     no data rows or a single sample;
 *   RT_ETOOBIG    a limit above; -EINVAL bad opts; -ENOMEM. */
int rt_signal_csv_parse(const char *text, size_t len, const char *name,
			const struct rt_csv_opts *opts,
			struct rt_csv_signal *ret, struct rt_fmt_err *e);

/* Reads path ("-" = standard input) and parses it; also -errno when the
 * file cannot be opened or read. */
int rt_signal_csv_read(const char *path, const struct rt_csv_opts *opts,
		       struct rt_csv_signal *ret, struct rt_fmt_err *e);

void rt_csv_signal_clear(struct rt_csv_signal *s);

#endif
