/* fuzz_signal_csv.c: libFuzzer target for formats/signal_csv.c, the reader
 * of impulse signals (retimectl's ref.csv/new.csv, take.import's csv, a
 * take's signals.csv at daemon start).
 *
 * The input is the file's text, not NUL-terminated (the reader takes a
 * length; ASan sees any read past it). The options are picked from the
 * input's hash, as callers pass them: the default column or a named one
 * (as take.import reads every column), with or without a frame rate for
 * files that only have `frame`. Checks:
 *   - a refusal is one of the codes signal_csv.h lists, its message starts
 *     with the file's name, and *ret is untouched;
 *   - an accepted signal has n >= 2 samples, finite values and finite,
 *     strictly increasing times; times come from `frame` only when a rate
 *     was given;
 *   - the same text with CRLF line endings reads the same: the header
 *     promises both.
 * Cost: two parses per input. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "base/rt_err.h"
#include "formats/signal_csv.h"
#include "fuzz/fuzz.h"

static const char *const columns[] = { NULL, "s_mag", "v", "s" };

static int documented(int r)
{
	return r == RT_EINPUT || r == RT_ENONFINITE || r == RT_EORDER ||
	       r == RT_ESHORT || r == RT_ETOOBIG;
}

static void check_signal(const struct rt_csv_signal *s,
			 const struct rt_csv_opts *o)
{
	FUZZ_CHECK(s->n >= 2 && s->t_s && s->v);
	FUZZ_CHECK(!s->from_frame || o->frame_rate_hz > 0);
	for (size_t i = 0; i < s->n; i++) {
		FUZZ_CHECK(isfinite(s->t_s[i]) && isfinite(s->v[i]));
		FUZZ_CHECK(i == 0 || s->t_s[i] > s->t_s[i - 1]);
	}
}

/* The text with every LF made CRLF. */
static char *crlf_endings(const uint8_t *d, size_t n, size_t *ret_len)
{
	char *out = malloc(2 * n + 1), *p = out;

	if (!out)
		abort();
	for (size_t i = 0; i < n; i++) {
		if (d[i] == '\n')
			*p++ = '\r';
		*p++ = (char)d[i];
	}
	*ret_len = (size_t)(p - out);
	return out;
}

static int same(const struct rt_csv_signal *a, const struct rt_csv_signal *b)
{
	return a->n == b->n && a->from_frame == b->from_frame &&
	       !memcmp(a->t_s, b->t_s, a->n * sizeof(double)) &&
	       !memcmp(a->v, b->v, a->n * sizeof(double));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	uint64_t h = fuzz_hash(data, size);
	struct rt_csv_opts o = { columns[h % 4], h & 4 ? 59.94005994005994 : 0 };
	struct rt_csv_signal s = { 0 }, s2 = { 0 };
	struct rt_fmt_err fe = { 0 };
	size_t len2;
	char *text2;
	int r, r2;

	r = rt_signal_csv_parse((const char *)data, size, "signal.csv", &o, &s, &fe);
	if (r != 0) {
		FUZZ_CHECK(documented(r));
		FUZZ_CHECK(!strncmp(fe.msg, "signal.csv", 10));
		FUZZ_CHECK(s.n == 0 && s.t_s == NULL && s.v == NULL);
	} else {
		check_signal(&s, &o);
	}
	/* A text that has CRs already says what they are. The line limit
	 * does not count the line end (docs/formats.md), so it holds too. */
	if (memchr(data, '\r', size))
		goto out;
	text2 = crlf_endings(data, size, &len2);
	r2 = rt_signal_csv_parse(text2, len2, "signal.csv", &o, &s2, NULL);
	FUZZ_CHECK(r == r2 && (r != 0 || same(&s, &s2)));
	free(text2);
	rt_csv_signal_clear(&s2);
out:
	rt_csv_signal_clear(&s);
	return 0;
}
