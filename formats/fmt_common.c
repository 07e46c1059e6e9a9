/* fmt_common.c: error reports, bounded whole-file reads and JSON output
 * shared by the format readers and writers.
 *
 * Reads are whole-file: every input here is small (a 10-minute take is about
 * 1.5 MB of CSV), and holding the text lets the CSV reader see exact line
 * lengths and NUL bytes and lets the JSON reader point at the token jansson
 * refused. Cost O(file size) memory and time, bounded by the caller's limit.
 * JSON output re-formats each real to its shortest exact form: one pass over
 * the text jansson produced, at most three snprintf/strtod per number. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "base/rt_file.h"
#include "formats/fmt_common.h"

static void err_vset(struct rt_fmt_err *e, const char *name, size_t line,
		     size_t column, const char *path, const char *fmt,
		     va_list ap)
{
	int n;

	if (line && column)
		snprintf(e->where, sizeof(e->where), "%s:%zu:%zu", name, line,
			 column);
	else if (line)
		snprintf(e->where, sizeof(e->where), "%s:%zu", name, line);
	else
		snprintf(e->where, sizeof(e->where), "%s", name);
	snprintf(e->path, sizeof(e->path), "%s", path);
	/* No place at all: the caller names it (a field, an option). */
	n = snprintf(e->msg, sizeof(e->msg), "%s%s%s%s", e->where,
		     e->where[0] ? ": " : "", path, path[0] ? ": " : "");
	if (n < 0)
		n = 0;
	if ((size_t)n >= sizeof(e->msg))
		n = (int)sizeof(e->msg) - 1;
	vsnprintf(e->msg + n, sizeof(e->msg) - (size_t)n, fmt, ap);
	e->text = (size_t)n;
	e->line = line;
	e->column = column;
}

void rt_fmt_err_set(struct rt_fmt_err *e, const char *name, size_t line,
		    size_t column, const char *fmt, ...)
{
	va_list ap;

	if (!e)
		return;
	va_start(ap, fmt);
	err_vset(e, name, line, column, "", fmt, ap);
	va_end(ap);
}

void rt_fmt_err_set_path(struct rt_fmt_err *e, const char *name,
			 const char *path, const char *fmt, ...)
{
	va_list ap;

	if (!e)
		return;
	va_start(ap, fmt);
	err_vset(e, name, 0, 0, path, fmt, ap);
	va_end(ap);
}

/* Size of a regular file, or -1 when it cannot be known up front (a pipe). */
static long long known_size(FILE *f)
{
	struct stat st;

	if (fstat(fileno(f), &st) < 0 || !S_ISREG(st.st_mode))
		return -1;
	return (long long)st.st_size;
}

int rt_fmt_slurp(FILE *f, const char *name, size_t max_bytes, char **ret,
		 size_t *ret_len, struct rt_fmt_err *e)
{
	RT_CLEANUP(rt_freep) char *buf = NULL;
	long long size = known_size(f);
	size_t len = 0, cap;

	if (size >= 0 && (unsigned long long)size > max_bytes) {
		rt_fmt_err_set(e, name, 0, 0,
			       "file is %lld bytes, more than the %zu-byte limit",
			       size, max_bytes);
		return RT_ETOOBIG;
	}
	cap = size > 0 ? (size_t)size + 1 : 4096;
	buf = malloc(cap);
	if (!buf)
		return -ENOMEM;
	for (;;) {
		size_t got;

		if (len + 1 >= cap) {
			char *nb;

			cap *= 2;
			nb = realloc(buf, cap);
			if (!nb)
				return -ENOMEM;
			buf = nb;
		}
		got = fread(buf + len, 1, cap - 1 - len, f);
		len += got;
		if (len > max_bytes) {
			rt_fmt_err_set(e, name, 0, 0,
				       "file is more than the %zu-byte limit",
				       max_bytes);
			return RT_ETOOBIG;
		}
		if (got == 0)
			break;
	}
	if (ferror(f)) {
		rt_fmt_err_set(e, name, 0, 0, "read failed: %s", strerror(EIO));
		return -EIO;
	}
	buf[len] = '\0';
	*ret_len = len;
	*ret = RT_TAKE_PTR(buf);
	return 0;
}

int rt_fmt_slurp_path(const char *path, size_t max_bytes, char **ret,
		      size_t *ret_len, struct rt_fmt_err *e)
{
	FILE *f;
	int r;

	if (strcmp(path, "-") == 0)
		return rt_fmt_slurp(stdin, "<stdin>", max_bytes, ret, ret_len,
				    e);
	/* No wait on a FIFO, no endless read of a device. */
	r = rt_file_fopen_read(path, &f);
	if (r < 0) {
		rt_fmt_err_set(e, path, 0, 0, "cannot open: %s",
			       r == -EISDIR ? "is a directory" : rt_strerror(r));
		return r;
	}
	r = rt_fmt_slurp(f, path, max_bytes, ret, ret_len, e);
	fclose(f);
	return r;
}

const char *rt_json_type_name(const json_t *j)
{
	switch (j ? json_typeof(j) : JSON_NULL) {
	case JSON_OBJECT:
		return "an object";
	case JSON_ARRAY:
		return "an array";
	case JSON_STRING:
		return "a string";
	case JSON_INTEGER:
		return "an integer";
	case JSON_REAL:
		return "a number";
	case JSON_TRUE:
	case JSON_FALSE:
		return "a boolean";
	case JSON_NULL:
	default:
		return "null";
	}
}

json_t *rt_json_number(double x)
{
	return isfinite(x) ? json_real(x) : json_null();
}

/* Shortest "%.Ng" (N = 15..17) that reads back to x: %g already drops
 * trailing zeros, so the first N that round-trips is the shortest text. */
static int format_shortest(double x, char *out, size_t size)
{
	int n = 0;

	for (int prec = 15; prec <= 17; prec++) {
		n = snprintf(out, size, "%.*g", prec, x);
		if (strtod(out, NULL) == x)
			break;
	}
	/* Integral reals keep a fraction so a reader sees a real again. */
	if (!strpbrk(out, ".eEn") && (size_t)n + 2 < size) {
		memcpy(out + n, ".0", 3);
		n += 2;
	}
	return n;
}

/* Appends s[0..n) to the growing buffer *b (capacity *cap, length *len). */
static int append(char **b, size_t *len, size_t *cap, const char *s,
		  size_t n)
{
	if (*len + n + 1 > *cap) {
		size_t nc = (*cap + n + 1) * 2;
		char *nb = realloc(*b, nc);

		if (!nb)
			return -ENOMEM;
		*b = nb;
		*cap = nc;
	}
	memcpy(*b + *len, s, n);
	*len += n;
	(*b)[*len] = '\0';
	return 0;
}

/* Length of the JSON string token at s (s[0] == '"'), quotes included. */
static size_t string_token_len(const char *s)
{
	size_t i = 1;

	while (s[i] && s[i] != '"')
		i += (s[i] == '\\' && s[i + 1]) ? 2 : 1;
	return s[i] ? i + 1 : i;
}

char *rt_json_dumps(const json_t *j, int indent)
{
	RT_CLEANUP(rt_freep) char *raw = NULL;
	char *out = NULL;
	size_t len = 0, cap = 0;
	size_t flags = JSON_REAL_PRECISION(17) | JSON_INDENT(indent);

	if (indent == 0)
		flags |= JSON_COMPACT;
	raw = json_dumps(j, flags);
	if (!raw)
		return NULL;
	cap = strlen(raw) + 1;
	out = malloc(cap);
	if (!out)
		return NULL;
	out[0] = '\0';
	for (const char *s = raw; *s;) {
		size_t n;
		char num[40];

		if (*s == '"') {
			n = string_token_len(s);
		} else if (*s == '-' || (*s >= '0' && *s <= '9')) {
			n = strspn(s, "-+.eE0123456789");
			if (memchr(s, '.', n) || memchr(s, 'e', n) ||
			    memchr(s, 'E', n)) {
				size_t m = (size_t)format_shortest(
					strtod(s, NULL), num, sizeof(num));

				if (append(&out, &len, &cap, num, m) < 0)
					goto fail;
				s += n;
				continue;
			}
		} else {
			n = strcspn(s, "\"-0123456789");
		}
		if (append(&out, &len, &cap, s, n) < 0)
			goto fail;
		s += n;
	}
	return out;
fail:
	free(out);
	return NULL;
}

/* Creates "path.tmp.PID.N" exclusively (mode 0666 less umask, like a plain
 * fopen would give the final file). */
static int open_temp(const char *path, char *tmp, size_t size)
{
	for (unsigned k = 0; k < 100; k++) {
		int fd;

		snprintf(tmp, size, "%s.tmp.%ld.%u", path, (long)getpid(), k);
		fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
		if (fd >= 0 || errno != EEXIST)
			return fd < 0 ? -errno : fd;
	}
	return -EEXIST;
}

static int write_all(int fd, const char *s, size_t n)
{
	while (n > 0) {
		ssize_t w = write(fd, s, n);

		if (w < 0) {
			if (errno == EINTR)
				continue;
			return -errno;
		}
		s += w;
		n -= (size_t)w;
	}
	return 0;
}

int rt_json_write_path(const char *path, const json_t *j, int indent,
		       struct rt_fmt_err *e)
{
	RT_CLEANUP(rt_freep) char *text = rt_json_dumps(j, indent);
	RT_CLEANUP(rt_freep) char *tmp = NULL;
	size_t tmp_size;
	int fd, r;

	if (!text)
		return -ENOMEM;
	if (strcmp(path, "-") == 0) {
		if (fputs(text, stdout) < 0 || fputc('\n', stdout) < 0 ||
		    fflush(stdout) != 0) {
			rt_fmt_err_set(e, "<stdout>", 0, 0, "write failed: %s",
				       strerror(errno));
			return -EIO;
		}
		return 0;
	}
	tmp_size = strlen(path) + 32;
	tmp = malloc(tmp_size);
	if (!tmp)
		return -ENOMEM;
	fd = open_temp(path, tmp, tmp_size);
	if (fd < 0) {
		rt_fmt_err_set(e, path, 0, 0, "cannot create: %s",
			       strerror(-fd));
		return fd;
	}
	r = write_all(fd, text, strlen(text));
	if (r == 0)
		r = write_all(fd, "\n", 1);
	if (close(fd) < 0 && r == 0)
		r = -errno;
	if (r == 0 && rename(tmp, path) < 0)
		r = -errno;
	if (r < 0) {
		unlink(tmp);
		rt_fmt_err_set(e, path, 0, 0, "cannot write: %s",
			       strerror(-r));
	}
	return r;
}
