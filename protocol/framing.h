/* framing.h: the protocol's line framer (docs/protocol.md, "Framing"): bytes
 * from a stream in, complete lines out, one JSON text per LF-ended line.
 *
 * Layout: one growable buffer; [start, line_start) holds complete lines not
 * yet taken, [line_start, end) the partial line being received. Each byte
 * is scanned for LF once when it arrives (the limit check) and once when
 * its line is taken; the partial line is moved to the buffer's front at
 * most once per line taken, so the cost is O(bytes) whatever the read
 * sizes. Nothing is allocated per byte or per line: the buffer doubles when
 * full and shrinks back once emptied after a large line.
 *
 * Rules: a CR right before the LF is dropped; lines that are empty or hold
 * only spaces, tabs and CRs are skipped; a line longer than max_line bytes
 * (the LF and its CR not counted) puts the framer in the over-limit state
 * for good: the lines complete before it are still handed out, then
 * rt_framer_next() answers RT_ETOOBIG and further bytes are discarded. The
 * over-long line itself is never held beyond max_line + 1 bytes.
 * Memory: the bytes fed since the last lines were taken, plus at most
 * max_line + 1 for the partial line. Pure: no I/O, no logging, no locks
 * (one framer per connection, one thread at a time). */
#ifndef RT_PROTOCOL_FRAMING_H
#define RT_PROTOCOL_FRAMING_H

#include <stddef.h>

struct rt_framer {
	char	*buf;
	size_t	cap;		/* bytes allocated */
	size_t	start;		/* first byte not yet taken */
	size_t	line_start;	/* first byte of the partial line */
	size_t	end;		/* bytes held */
	size_t	max_line;	/* bytes per line, without LF and CR */
	int	over;		/* a line went past max_line: sticky */
};

/* max_line >= 1. Allocates nothing yet. 0 or -EINVAL. */
int rt_framer_init(struct rt_framer *f, size_t max_line);

/* Frees the buffer; the framer may be initialized again. NULL is fine. */
void rt_framer_clear(struct rt_framer *f);

/* Copies data[0..n) in. 0, -ENOMEM (nothing of this call kept past the
 * bytes already copied), or RT_ETOOBIG once over the limit (the rest is
 * discarded; lines before the offending one stay available). */
int rt_framer_feed(struct rt_framer *f, const void *data, size_t n);

/* Zero-copy feeding, for read(2) straight into the buffer: *ret_ptr gets
 * room for at least want (>= 1) bytes, then rt_framer_commit() says how
 * many arrived. The pointer is valid until the next call on f.
 * 0, -EINVAL (want 0), -ENOMEM, RT_ETOOBIG (over the limit: read nothing
 * more, answer and close). */
int rt_framer_space(struct rt_framer *f, size_t want, char **ret_ptr);
/* n <= the want of the last rt_framer_space(). 0 or RT_ETOOBIG. */
int rt_framer_commit(struct rt_framer *f, size_t n);

/* The next complete non-blank line: *ret_line points into the buffer,
 * NUL-terminated in place of its CR or LF, *ret_len excludes them; valid
 * until the next feed, space or clear. Returns 1 (a line), 0 (none
 * complete yet) or RT_ETOOBIG (every earlier line was taken and the next
 * one is over the limit). */
int rt_framer_next(struct rt_framer *f, const char **ret_line,
		   size_t *ret_len);

/* Bytes of the partial (unterminated) line held: what an EOF discards. */
size_t rt_framer_partial(const struct rt_framer *f);

#endif
