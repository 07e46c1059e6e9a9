/* framing.c: the incremental line framer of framing.h. Limit checks run on
 * the bytes as they are committed (memchr for each LF), so an over-long
 * line is cut before it is stored whole; rt_framer_next() walks the
 * complete lines already checked. Costs O(bytes); see framing.h. */
#include <errno.h>
#include <stdint.h>
#include <string.h>
#include <stdlib.h>

#include "base/rt_err.h"
#include "protocol/framing.h"

#define FRAMER_MIN_CAP	4096
/* An emptied buffer larger than this is given back: one huge line must not
 * pin 64 MiB per idle connection. */
#define FRAMER_KEEP_CAP	((size_t)256 << 10)

int rt_framer_init(struct rt_framer *f, size_t max_line)
{
	if (!f || max_line == 0)
		return -EINVAL;
	memset(f, 0, sizeof(*f));
	f->max_line = max_line;
	return 0;
}

void rt_framer_clear(struct rt_framer *f)
{
	if (!f)
		return;
	free(f->buf);
	f->buf = NULL;
	f->cap = f->start = f->line_start = f->end = 0;
	f->over = 0;
}

/* Drops the taken bytes so the partial line starts at 0. */
static void compact(struct rt_framer *f)
{
	if (f->start == 0)
		return;
	memmove(f->buf, f->buf + f->start, f->end - f->start);
	f->line_start -= f->start;
	f->end -= f->start;
	f->start = 0;
}

static int shrink_if_idle(struct rt_framer *f)
{
	char *p;

	if (f->end != 0 || f->cap <= FRAMER_KEEP_CAP)
		return 0;
	p = realloc(f->buf, FRAMER_MIN_CAP);
	if (!p)
		return 0;	/* keeping the big buffer is harmless */
	f->buf = p;
	f->cap = FRAMER_MIN_CAP;
	return 0;
}

int rt_framer_space(struct rt_framer *f, size_t want, char **ret_ptr)
{
	size_t need, cap;
	char *p;

	if (want == 0)
		return -EINVAL;
	if (f->over)
		return RT_ETOOBIG;
	compact(f);
	shrink_if_idle(f);
	if (want > SIZE_MAX - f->end - 1)
		return -ENOMEM;
	need = f->end + want + 1;	/* + 1: room to NUL-terminate */
	if (need > f->cap) {
		cap = f->cap ? f->cap : FRAMER_MIN_CAP;
		while (cap < need)
			cap = cap > SIZE_MAX / 2 ? need : cap * 2;
		p = realloc(f->buf, cap);
		if (!p)
			return -ENOMEM;
		f->buf = p;
		f->cap = cap;
	}
	*ret_ptr = f->buf + f->end;
	return 0;
}

/* Enters the over-limit state at the line starting at at: its bytes go. */
static int go_over(struct rt_framer *f, size_t at)
{
	f->over = 1;
	f->end = at;
	f->line_start = at;
	return RT_ETOOBIG;
}

/* Length of the line [from, lf) without a trailing CR. */
static size_t line_len(const struct rt_framer *f, size_t from, size_t lf)
{
	size_t n = lf - from;

	if (n > 0 && f->buf[lf - 1] == '\r')
		n--;
	return n;
}

int rt_framer_commit(struct rt_framer *f, size_t n)
{
	size_t pos = f->end, stop = f->end + n, partial;
	const char *lf;

	if (f->over)
		return RT_ETOOBIG;
	while (pos < stop && (lf = memchr(f->buf + pos, '\n', stop - pos))) {
		size_t at = (size_t)(lf - f->buf);

		if (line_len(f, f->line_start, at) > f->max_line)
			return go_over(f, f->line_start);
		f->line_start = at + 1;
		pos = at + 1;
	}
	f->end = stop;
	/* The partial line may still end in the CR of a CRLF. */
	partial = f->end - f->line_start;
	if (partial > f->max_line &&
	    (partial > f->max_line + 1 || f->buf[f->end - 1] != '\r'))
		return go_over(f, f->line_start);
	return 0;
}

int rt_framer_feed(struct rt_framer *f, const void *data, size_t n)
{
	const char *src = data;
	char *dst;
	int r;

	while (n > 0) {
		/* Chunks bound what an over-long line may occupy. */
		size_t k = n < ((size_t)1 << 20) ? n : ((size_t)1 << 20);

		r = rt_framer_space(f, k, &dst);
		if (r < 0)
			return r;
		memcpy(dst, src, k);
		r = rt_framer_commit(f, k);
		if (r < 0)
			return r;
		src += k;
		n -= k;
	}
	return f->over ? RT_ETOOBIG : 0;
}

static int blank(const char *s, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r')
			return 0;
	return 1;
}

int rt_framer_next(struct rt_framer *f, const char **ret_line,
		   size_t *ret_len)
{
	while (f->start < f->line_start) {
		const char *lf = memchr(f->buf + f->start, '\n',
					f->line_start - f->start);
		size_t from = f->start, at = (size_t)(lf - f->buf);
		size_t n = line_len(f, from, at);

		f->start = at + 1;
		if (blank(f->buf + from, n))
			continue;
		f->buf[from + n] = '\0';
		*ret_line = f->buf + from;
		*ret_len = n;
		return 1;
	}
	return f->over ? RT_ETOOBIG : 0;
}

size_t rt_framer_partial(const struct rt_framer *f)
{
	return f->end - f->line_start;
}
