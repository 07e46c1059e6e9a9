/* config.c: retimed.conf parsing and validation (config.h).
 *
 * One table lists every key with its section, kind and field; the file
 * parser, the command-line flags (rtd_config_set) and the printer of
 * --check-config all walk it, so a key cannot exist in one and not the
 * others. inih splits the file; our line reader in front of it counts
 * lines (the library build does not hand line numbers to handlers) and
 * checks section headers, so errors name FILE:LINE even for an unknown
 * empty section or an over-long line. Cost O(file); no heap. */
#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <grp.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "base/rt_file.h"
#include "capture/extract.h"
#include "daemon/config.h"

enum kind {
	K_STR,		/* char[] at off, size bytes */
	K_U32,
	K_DOUBLE,
	K_BOOL,		/* int 0/1 */
	K_CONTROL,	/* int32-sized control, -1 = leave the driver's */
	K_SIZE,		/* size_t bytes, K/M/G suffixes */
	K_UINT,		/* unsigned */
	K_MODE,		/* octal permission bits */
	K_FORMAT,
	K_BACKEND,
	K_PRESET,
	K_ASIZE,	/* analysis size WxH or W */
	K_ROI,		/* appended, repeatable */
};

struct key {
	const char	*section;
	const char	*name;
	enum kind	kind;
	size_t		off;
	size_t		size;		/* K_STR buffer size; K_CONTROL width */
	double		lo;		/* numeric range */
	double		hi;
};

#define F(field) offsetof(struct rtd_config, field), \
	sizeof(((struct rtd_config *)0)->field)

static const struct key keys[] = {
	{ "camera", "device", K_STR, F(device), 0, 0 },
	{ "camera", "backend", K_BACKEND, F(backend), 0, 0 },
	{ "camera", "width", K_U32, F(width), 0, 16384 },
	{ "camera", "height", K_U32, F(height), 0, 16384 },
	{ "camera", "fps", K_DOUBLE, F(fps), 1, 1000 },
	{ "camera", "format", K_FORMAT, F(format), 0, 0 },
	{ "camera", "auto_exposure_off", K_CONTROL, F(controls.auto_exposure_off), -1, 1 },
	{ "camera", "exposure_max_100us", K_CONTROL, F(controls.exposure_max_100us), -1, 100000 },
	{ "camera", "focus_lock", K_CONTROL, F(controls.focus_lock), -1, 1 },
	{ "camera", "realtime", K_BOOL, F(realtime), 0, 1 },
	{ "analysis", "size", K_ASIZE, 0, 0, 0, 0 },
	{ "analysis", "preset", K_PRESET, F(preset), 0, 0 },
	{ "analysis", "roi", K_ROI, 0, 0, 0, 0 },
	{ "analysis", "fps_low_ratio", K_DOUBLE, F(fps_low_ratio), 0.05, 1 },
	{ "server", "socket", K_STR, F(socket_path), 0, 0 },
	{ "server", "group", K_STR, F(group), 0, 0 },
	{ "server", "admin_group", K_STR, F(admin_group), 0, 0 },
	{ "server", "mode", K_MODE, F(socket_mode), 0, 0777 },
	{ "server", "max_line_bytes", K_SIZE, F(max_line_bytes), 4096, (double)((size_t)1 << 30) },
	{ "server", "max_clients", K_UINT, F(max_clients), 1, 4096 },
	{ "server", "client_out_bytes", K_SIZE, F(client_out_bytes), 65536, (double)((size_t)4 << 30) },
	{ "server", "client_stall_s", K_DOUBLE, F(client_stall_s), 0.5, 3600 },
	{ "server", "max_clients_per_uid", K_UINT, F(max_clients_per_uid), 1, 4096 },
	{ "server", "first_request_s", K_DOUBLE, F(first_request_s), 0.1, 3600 },
	{ "server", "partial_line_s", K_DOUBLE, F(partial_line_s), 0.1, 3600 },
	{ "server", "max_correspond_cells", K_SIZE, F(max_correspond_cells), 1e4, 1e15 },
	{ "server", "max_input_bytes", K_SIZE, F(max_input_bytes), (double)((size_t)1 << 20), (double)((size_t)64 << 30) },
	{ "storage", "state_dir", K_STR, F(state_dir), 0, 0 },
	{ "storage", "keep_frames", K_BOOL, F(keep_frames), 0, 1 },
	{ "storage", "frame_queue", K_SIZE, F(frame_queue_bytes), (double)((size_t)1 << 20), (double)((size_t)4 << 30) },
	{ "storage", "max_take_s", K_DOUBLE, F(max_take_s), 1, 86400 },
	{ "storage", "save_retry_s", K_DOUBLE, F(save_retry_s), 1, 3600 },
};

#define N_KEYS RT_ARRAY_SIZE(keys)

static void set_err(char *err, size_t n, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static void set_err(char *err, size_t n, const char *fmt, ...)
{
	va_list ap;

	if (!err || !n)
		return;
	va_start(ap, fmt);
	vsnprintf(err, n, fmt, ap);
	va_end(ap);
}

/* ---- defaults ---- */

static void join(char *dst, size_t n, const char *a, const char *b)
{
	if ((size_t)snprintf(dst, n, "%s%s", a, b) >= n)
		dst[0] = '\0';	/* too long: no default, the check says so */
}

static void default_paths(struct rtd_config *c)
{
	const char *state = getenv("STATE_DIRECTORY");
	const char *run = getenv("RUNTIME_DIRECTORY");
	const char *xs = getenv("XDG_STATE_HOME");
	const char *xr = getenv("XDG_RUNTIME_DIR");
	const char *home = getenv("HOME");
	int root = geteuid() == 0;

	/* systemd may list several directories, colon-separated: the first
	 * is ours. */
	if (state && *state && !strchr(state, ':'))
		join(c->state_dir, sizeof(c->state_dir), state, "");
	else if (root)
		join(c->state_dir, sizeof(c->state_dir), "/var/lib/retimed", "");
	else if (xs && *xs)
		join(c->state_dir, sizeof(c->state_dir), xs, "/retimed");
	else if (home && *home)
		join(c->state_dir, sizeof(c->state_dir), home,
		     "/.local/state/retimed");
	if (run && *run && !strchr(run, ':'))
		join(c->socket_path, sizeof(c->socket_path), run,
		     "/retimed.sock");
	else if (root)
		join(c->socket_path, sizeof(c->socket_path),
		     "/run/retimed/retimed.sock", "");
	else if (xr && *xr)
		join(c->socket_path, sizeof(c->socket_path), xr,
		     "/retimed.sock");
}

void rtd_config_default(struct rtd_config *c)
{
	struct rt_capture_config cc;

	memset(c, 0, sizeof(*c));
	rt_capture_config_default(&cc);
	join(c->device, sizeof(c->device), cc.device, "");
	c->backend = RT_CAPTURE_AUTO;
	c->width = cc.width;
	c->height = cc.height;
	c->fps = cc.fps;
	c->format = cc.fmt;
	c->controls = cc.controls;
	c->preset = RT_EXTRACT_DEFAULT_PRESET;
	c->fps_low_ratio = 0.9;
	join(c->group, sizeof(c->group), RTD_DEFAULT_GROUP, "");
	c->socket_mode = 0660;
	c->max_line_bytes = (size_t)64 << 20;
	c->max_clients = 64;
	c->client_out_bytes = (size_t)16 << 20;
	c->client_stall_s = 30;
	c->max_clients_per_uid = 16;
	c->first_request_s = 10;
	c->partial_line_s = 30;
	c->max_correspond_cells = (size_t)1 << 32;
	c->max_input_bytes = (size_t)1 << 30;
	c->frame_queue_bytes = (size_t)32 << 20;
	c->max_take_s = 3600;
	c->save_retry_s = 30;
	default_paths(c);
}

int rtd_config_no_camera(const struct rtd_config *c)
{
	return !c->device[0] || !strcmp(c->device, "none");
}

/* ---- values ---- */

/* Plain decimal, as a person writes it: [-]digits[.digits][e[+-]digits].
 * strtod alone also takes "0x40", "+64", "inf" and leading blanks: a
 * value that means 64 to the parser should look like 64 to the reader. */
static int plain_decimal(const char *v)
{
	const char *p = v + (*v == '-');
	int digits = 0;

	while (isdigit((unsigned char)*p))
		p++, digits++;
	if (*p == '.')
		for (p++; isdigit((unsigned char)*p); p++)
			digits++;
	if (!digits)
		return 0;
	if (*p == 'e' || *p == 'E') {
		p += 1 + (p[1] == '-' || p[1] == '+');
		if (!isdigit((unsigned char)*p))
			return 0;
		while (isdigit((unsigned char)*p))
			p++;
	}
	return *p == '\0';
}

static int parse_double(const char *v, double lo, double hi, double *ret)
{
	char *end;
	double x;

	if (!plain_decimal(v))
		return -EINVAL;
	errno = 0;
	x = strtod(v, &end);
	if (end == v || *end || errno || !isfinite(x) || x < lo || x > hi)
		return -EINVAL;
	*ret = x;
	return 0;
}

static int parse_bool(const char *v, int *ret)
{
	static const char *const yes[] = { "1", "yes", "true", "on" };
	static const char *const no[] = { "0", "no", "false", "off" };

	for (size_t i = 0; i < 4; i++) {
		if (!strcasecmp(v, yes[i])) {
			*ret = 1;
			return 0;
		}
		if (!strcasecmp(v, no[i])) {
			*ret = 0;
			return 0;
		}
	}
	return -EINVAL;
}

/* "16M", "65536", "1G": binary multiples. */
static int parse_size(const char *v, double lo, double hi, size_t *ret)
{
	char *end;
	unsigned long long x;
	double mul = 1;

	if (!isdigit((unsigned char)*v))
		return -EINVAL;
	errno = 0;
	x = strtoull(v, &end, 10);
	if (errno)
		return -EINVAL;
	if (*end == 'K' || *end == 'k')
		mul = 1024;
	else if (*end == 'M' || *end == 'm')
		mul = 1024.0 * 1024;
	else if (*end == 'G' || *end == 'g')
		mul = 1024.0 * 1024 * 1024;
	if (mul > 1)
		end++;
	if (*end || (double)x * mul < lo || (double)x * mul > hi)
		return -EINVAL;
	*ret = (size_t)((double)x * mul);
	return 0;
}

static int parse_asize(struct rtd_config *c, const char *v)
{
	unsigned w = 0, h = 0;
	char tail;

	/* sscanf's %u takes blanks, signs: plain digits only. */
	if (!isdigit((unsigned char)*v) || strspn(v, "0123456789x") != strlen(v))
		return -EINVAL;
	if (sscanf(v, "%ux%u%c", &w, &h, &tail) == 2 ||
	    (sscanf(v, "%u%c", &w, &tail) == 1 && (h = 0, 1))) {
		if (w < 16 || w > 4096 || (h && (h < 16 || h > 4096)))
			return -EINVAL;
		c->analysis_width = w;
		c->analysis_height = h;
		return 0;
	}
	return -EINVAL;
}

static int add_roi(struct rtd_config *c, const char *v, char *err, size_t n)
{
	struct rt_roi roi;

	if (rt_extract_parse_roi(v, &roi) < 0) {
		set_err(err, n, "'%s': expected NAME=X,Y,W,H (normalized, inside [0, 1]; name of [A-Za-z0-9_-], not 'full' or 's')", v);
		return -EINVAL;
	}
	if (c->n_rois == RTD_MAX_EXTRA_ROIS) {
		set_err(err, n, "more than %d ROIs", RTD_MAX_EXTRA_ROIS);
		return -EINVAL;
	}
	for (size_t i = 0; i < c->n_rois; i++)
		if (!strcmp(c->rois[i].name, roi.name)) {
			set_err(err, n, "ROI '%s' given twice", roi.name);
			return -EINVAL;
		}
	c->rois[c->n_rois++] = roi;
	return 0;
}

static int parse_enum(const struct key *k, const char *v, void *field)
{
	if (k->kind == K_FORMAT) {
		if (!strcasecmp(v, "mjpeg"))
			*(enum rt_pixfmt *)field = RT_PIX_MJPEG;
		else if (!strcasecmp(v, "yuyv"))
			*(enum rt_pixfmt *)field = RT_PIX_YUYV;
		else
			return -EINVAL;
		return 0;
	}
	if (k->kind == K_PRESET)
		return rt_flow_preset_parse(v, field);
	for (int b = RT_CAPTURE_AUTO; b <= RT_CAPTURE_FILE; b++)
		if (!strcmp(v, rt_capture_kind_name(b))) {
			*(enum rt_capture_kind *)field = b;
			return 0;
		}
	return -EINVAL;
}

static const char *expected(const struct key *k)
{
	switch (k->kind) {
	case K_STR:
		return "a string";
	case K_U32:
	case K_UINT:
		return "a plain decimal whole number in range";
	case K_DOUBLE:
		return "a plain decimal number in range";
	case K_BOOL:
		return "yes/no, true/false, on/off or 1/0";
	case K_CONTROL:
		return "a plain decimal whole number in range, or -1 to leave the driver's value";
	case K_SIZE:
		return "a byte count in range (K, M, G suffixes)";
	case K_MODE:
		return "octal permission bits such as 0660, not writable by others";
	case K_FORMAT:
		return "mjpeg or yuyv";
	case K_BACKEND:
		return "auto, v4l2, libcamera or file";
	case K_PRESET:
		return "fine, ultrafast, fast, medium or farneback";
	case K_ASIZE:
		return "WIDTHxHEIGHT or WIDTH, 16..4096";
	case K_ROI:
		return "NAME=X,Y,W,H";
	}
	return "a value";
}

static int parse_int_field(const struct key *k, const char *v, void *field)
{
	double x;
	char *end;

	if (k->kind == K_BOOL)
		return parse_bool(v, field);
	if (k->kind == K_MODE) {
		unsigned long m;

		if (strspn(v, "01234567") != strlen(v))
			return -EINVAL;
		errno = 0;
		m = strtoul(v, &end, 8);
		if (end == v || *end || errno || m > (unsigned long)k->hi)
			return -EINVAL;
		/* Anyone who may write the socket drives the daemon. */
		if (m & S_IWOTH)
			return -EPERM;
		*(mode_t *)field = (mode_t)m;
		return 0;
	}
	if (strpbrk(v, ".eE") || parse_double(v, k->lo, k->hi, &x) < 0 ||
	    x != floor(x))
		return -EINVAL;
	if (k->kind == K_U32)
		*(uint32_t *)field = (uint32_t)x;
	else if (k->kind == K_UINT)
		*(unsigned *)field = (unsigned)x;
	else if (k->size == sizeof(int32_t))
		*(int32_t *)field = (int32_t)x;
	else
		*(int *)field = (int)x;
	return 0;
}

/* v without the blanks around it, into buf: the file's values come
 * trimmed by inih, flags (--set server.max_clients="64 ") the same way. */
static const char *trimmed(const char *v, char *buf, size_t size)
{
	size_t n;

	while (isspace((unsigned char)*v))
		v++;
	n = strlen(v);
	while (n && isspace((unsigned char)v[n - 1]))
		n--;
	if (n >= size)
		return v;	/* too long for any non-string value anyway */
	memcpy(buf, v, n);
	buf[n] = '\0';
	return buf;
}

static int apply(struct rtd_config *c, const struct key *k, const char *v,
		 char *err, size_t n)
{
	void *field = (char *)c + k->off;
	char buf[256];
	int r = 0;

	if (k->kind != K_STR)
		v = trimmed(v, buf, sizeof(buf));
	switch (k->kind) {
	case K_STR:
		if (strlen(v) >= k->size) {
			set_err(err, n, "%s: '%s' is longer than %zu bytes", k->name, v, k->size - 1);
			return -EINVAL;
		}
		memcpy(field, v, strlen(v) + 1);
		return 0;
	case K_ROI:
		return add_roi(c, v, err, n);
	case K_ASIZE:
		r = parse_asize(c, v);
		break;
	case K_DOUBLE:
		r = parse_double(v, k->lo, k->hi, field);
		break;
	case K_SIZE:
		r = parse_size(v, k->lo, k->hi, field);
		break;
	case K_FORMAT:
	case K_BACKEND:
	case K_PRESET:
		r = parse_enum(k, v, field);
		break;
	default:
		r = parse_int_field(k, v, field);
		break;
	}
	if (r == -EPERM)
		set_err(err, n, "%s = '%s': lets every local user write to the socket and drive the daemon; expected at most 0770 (the group is the trust boundary)", k->name, v);
	else if (r < 0)
		set_err(err, n, "%s = '%s': expected %s", k->name, v, expected(k));
	return r < 0 ? -EINVAL : 0;
}

static const struct key *find_key(const char *section, const char *name)
{
	for (size_t i = 0; i < N_KEYS; i++)
		if (!strcmp(keys[i].section, section) && !strcmp(keys[i].name, name))
			return &keys[i];
	return NULL;
}

static int known_section(const char *s)
{
	for (size_t i = 0; i < N_KEYS; i++)
		if (!strcmp(keys[i].section, s))
			return 1;
	return 0;
}

int rtd_config_set(struct rtd_config *c, const char *section,
		   const char *key, const char *value, char *err,
		   size_t err_size)
{
	const struct key *k = find_key(section, key);

	if (!k) {
		set_err(err, err_size, "unknown key '%s' in [%s]", key, section);
		return -ENOENT;
	}
	return apply(c, k, value, err, err_size);
}

/* ---- the file ---- */

struct load_ctx {
	struct rtd_config *c;
	const char	*path;
	FILE		*f;
	size_t		line;
	int		failed;
	unsigned char	seen[N_KEYS];
	int		read_errno;	/* the file could not be read to its end */
	char		*err;
	size_t		err_size;
};

static void ctx_fail(struct load_ctx *x, const char *fmt, ...)
	__attribute__((format(printf, 2, 3)));

static void ctx_fail(struct load_ctx *x, const char *fmt, ...)
{
	char msg[512];
	va_list ap;

	if (x->failed++)
		return;	/* the first error is the one reported */
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	set_err(x->err, x->err_size, "%s:%zu: %s", x->path, x->line, msg);
}

/* A "[name]" header line: known sections only. */
static void check_header(struct load_ctx *x, const char *s)
{
	const char *end;
	char name[64];
	size_t n;

	while (isspace((unsigned char)*s))
		s++;
	if (*s != '[')
		return;
	end = strchr(s, ']');
	if (!end)
		return;	/* inih reports it */
	n = (size_t)(end - s - 1);
	if (n >= sizeof(name)) {
		ctx_fail(x, "unknown section: expected [camera], [analysis], [server] or [storage]");
		return;
	}
	memcpy(name, s + 1, n);
	name[n] = '\0';
	if (!known_section(name))
		ctx_fail(x, "unknown section [%s]: expected [camera], [analysis], [server] or [storage]", name);
}

/* fgets for inih that counts lines and refuses over-long ones, NUL bytes
 * (binary, not text: fgets would hide them and read on) and read errors
 * (fgets says those as the end of the file). After a failure it says
 * end of file, so inih stops there: a 2 GB file of NULs costs one line. */
/* The line's bytes without its CR LF / LF. */
static size_t line_bytes(const char *s, size_t len)
{
	if (len && s[len - 1] == '\n')
		len--;
	if (len && s[len - 1] == '\r')
		len--;
	return len;
}

static char *read_line(char *str, int num, void *stream)
{
	struct load_ctx *x = stream;
	int len = 0, ch = 0;

	if (x->failed)
		return NULL;
	while (len < num - 1 && (ch = getc(x->f)) != EOF) {
		if (ch == '\0') {
			x->line++;
			ctx_fail(x, "a NUL byte at column %d: not a text file", len + 1);
			return NULL;
		}
		str[len++] = (char)ch;
		if (ch == '\n')
			break;
	}
	if (ch == EOF && ferror(x->f)) {
		x->line++;
		x->read_errno = errno ? errno : EIO;
		ctx_fail(x, "cannot read: %s", strerror(x->read_errno));
		return NULL;
	}
	if (len == 0)
		return NULL;
	str[len] = '\0';
	x->line++;
	/* One limit for every line, the last one too (a last line without
	 * its newline used to pass at 199 bytes and print back longer than
	 * a line in the middle may be: found by fuzz_config): num - 3 bytes
	 * before the line end, room for CR LF. */
	if (line_bytes(str, len) > (size_t)num - 3 ||
	    (str[len - 1] != '\n' && len == num - 1 && getc(x->f) != EOF)) {
		ctx_fail(x, "line longer than %d bytes", num - 3);
		return NULL;
	}
	check_header(x, str);
	return str;
}

static int on_key(void *user, const char *section, const char *name,
		  const char *value)
{
	struct load_ctx *x = user;
	const struct key *k = find_key(section, name);
	char msg[512];

	if (!known_section(section)) {
		ctx_fail(x, section[0] ? "unknown section [%s]" :
			 "key '%s' outside a section: expected it under [camera], [analysis], [server] or [storage]",
			 section[0] ? section : name);
		return 1;
	}
	if (!k) {
		ctx_fail(x, "unknown key '%s' in [%s] (see retimed.conf(5))", name, section);
		return 1;
	}
	if (k->kind != K_ROI && x->seen[k - keys]++) {
		ctx_fail(x, "'%s' set twice in [%s]", name, section);
		return 1;
	}
	if (apply(x->c, k, value, msg, sizeof(msg)) < 0)
		ctx_fail(x, "%s", msg);
	return 1;
}

/* The file, if it is one (base/rt_file.h: a FIFO, /dev/zero or a
 * directory is refused before any read) of a size a configuration has. */
static int open_config(const char *path, FILE **ret, char *err,
		       size_t err_size)
{
	struct stat st;
	FILE *f;
	int r = rt_file_fopen_read(path, &f);

	/* /dev/null is the usual "no configuration" (tests, --config
	 * /dev/null): an empty file, the one device allowed. */
	if (r == RT_ENOTREG && stat(path, &st) == 0 && S_ISCHR(st.st_mode) &&
	    st.st_rdev == makedev(1, 3)) {
		*ret = NULL;
		return 0;
	}
	if (r < 0) {
		set_err(err, err_size, "%s: cannot open: %s", path,
			r == -EISDIR ? "is a directory" : rt_strerror(r));
		return r;
	}
	if (fstat(fileno(f), &st) == 0 && st.st_size > RTD_CONFIG_MAX_BYTES) {
		set_err(err, err_size, "%s: %lld bytes, more than the %d a configuration may have",
			path, (long long)st.st_size, RTD_CONFIG_MAX_BYTES);
		fclose(f);
		return -EFBIG;
	}
	*ret = f;
	return 0;
}

int rtd_config_load(struct rtd_config *c, const char *path, int required,
		    char *err, size_t err_size)
{
	struct load_ctx x = { .c = c, .path = path, .err = err,
			      .err_size = err_size };
	int r;

	r = open_config(path, &x.f, err, err_size);
	if (r < 0)
		return !required && r == -ENOENT ? 0 : r;
	if (!x.f)
		goto done;	/* /dev/null */
	r = ini_parse_stream(read_line, &x, on_key, &x);
	fclose(x.f);
	if (r > 0 && !x.failed) {
		x.line = (size_t)r;
		ctx_fail(&x, "expected 'key = value' or '[section]'");
	} else if (r < 0 && !x.failed) {
		set_err(err, err_size, "%s: cannot read", path);
		return -EIO;
	}
	if (x.failed)
		return x.read_errno ? -x.read_errno : -EINVAL;
done:
	join(c->source, sizeof(c->source), path, "");
	return 0;
}

int rtd_config_check(const struct rtd_config *c, char *err, size_t err_size)
{
	if (!c->state_dir[0] || c->state_dir[0] != '/') {
		set_err(err, err_size, "state directory '%s': expected an absolute path (set [storage] state_dir or --state-dir)", c->state_dir);
		return -EINVAL;
	}
	if (!c->socket_path[0] || c->socket_path[0] != '/') {
		set_err(err, err_size, "socket '%s': expected an absolute path (set [server] socket or --socket; a user daemon needs $XDG_RUNTIME_DIR)", c->socket_path);
		return -EINVAL;
	}
	/* The default group is used when it exists (a user daemon has none);
	 * a group named on purpose must exist, or the socket would quietly
	 * keep the daemon's own group. */
	if (c->group[0] && strcmp(c->group, RTD_DEFAULT_GROUP) && !getgrnam(c->group)) {
		set_err(err, err_size, "[server] group '%s': no such group", c->group);
		return -EINVAL;
	}
	if (c->format == RT_PIX_YUYV && (c->width & 1)) {
		set_err(err, err_size, "[camera] width %u: YUYV needs an even width", c->width);
		return -EINVAL;
	}
	if (c->backend != RT_CAPTURE_AUTO && !rt_capture_backend_available(c->backend)) {
		set_err(err, err_size, "[camera] backend %s: not built in",
			rt_capture_kind_name(c->backend));
		return -EINVAL;
	}
	return 0;
}

/* ---- printing ---- */

/* The shortest of %.15g / %.17g that reads back to x. */
static void print_double(FILE *f, double x)
{
	char buf[32];

	snprintf(buf, sizeof(buf), "%.15g", x);
	if (strtod(buf, NULL) != x)
		snprintf(buf, sizeof(buf), "%.17g", x);
	fputs(buf, f);
}

static void print_value(const struct rtd_config *c, const struct key *k,
			FILE *f)
{
	const void *p = (const char *)c + k->off;

	switch (k->kind) {
	case K_STR:
		fprintf(f, "%s", (const char *)p);
		break;
	case K_U32:
		fprintf(f, "%u", *(const uint32_t *)p);
		break;
	case K_UINT:
		fprintf(f, "%u", *(const unsigned *)p);
		break;
	case K_DOUBLE:
		print_double(f, *(const double *)p);
		break;
	case K_BOOL:
		fprintf(f, "%s", *(const int *)p ? "yes" : "no");
		break;
	case K_CONTROL:
		fprintf(f, "%d", k->size == sizeof(int32_t) ?
			(int)*(const int32_t *)p : *(const int *)p);
		break;
	case K_SIZE:
		fprintf(f, "%zu", *(const size_t *)p);
		break;
	case K_MODE:
		fprintf(f, "%04o", (unsigned)*(const mode_t *)p);
		break;
	case K_FORMAT:
		fprintf(f, "%s", rt_pixfmt_name(*(const enum rt_pixfmt *)p));
		break;
	case K_BACKEND:
		fprintf(f, "%s", rt_capture_kind_name(*(const enum rt_capture_kind *)p));
		break;
	case K_PRESET:
		fprintf(f, "%s", rt_flow_preset_name(*(const enum rt_flow_preset *)p));
		break;
	case K_ASIZE:
		if (c->analysis_height)
			fprintf(f, "%ux%u", c->analysis_width, c->analysis_height);
		else
			fprintf(f, "%u", c->analysis_width ? c->analysis_width :
				RT_EXTRACT_DEFAULT_WIDTH);
		break;
	case K_ROI:
		break;
	}
}

static void print_rois(const struct rtd_config *c, FILE *f)
{
	if (!c->n_rois)
		fprintf(f, "# roi: none given: the left and right halves\n");
	for (size_t i = 0; i < c->n_rois; i++) {
		fprintf(f, "roi = %s=", c->rois[i].name);
		print_double(f, c->rois[i].x);
		fputc(',', f);
		print_double(f, c->rois[i].y);
		fputc(',', f);
		print_double(f, c->rois[i].w);
		fputc(',', f);
		print_double(f, c->rois[i].h);
		fputc('\n', f);
	}
}

/* inih takes a ';' after "= " for an inline comment, but keeps one right
 * after the '=': a string that starts with one is printed that way, or
 * the printout would read back as "" (found by fuzz_config). A string
 * whose "key = value" would pass the line limit (INI_MAX_LINE - 3 bytes,
 * room for CR LF) is printed "key=value", no longer than the line it was
 * read from (found by fuzz_config: a 198-byte "device =v..." line printed
 * one byte too long to read back). */
static const char *assign(const struct rtd_config *c, const struct key *k)
{
	const char *v = (const char *)c + k->off;

	if (k->kind != K_STR)
		return " = ";
	if (strlen(k->name) + 3 + strlen(v) > INI_MAX_LINE - 3)
		return "=";
	return v[0] == ';' ? " =" : " = ";
}

void rtd_config_print(const struct rtd_config *c, FILE *f)
{
	const char *section = "";

	fprintf(f, "# retimed effective configuration (%s)\n",
		c->source[0] ? c->source : "built-in defaults");
	for (size_t i = 0; i < N_KEYS; i++) {
		const struct key *k = &keys[i];

		if (strcmp(section, k->section)) {
			section = k->section;
			fprintf(f, "\n[%s]\n", section);
		}
		if (k->kind == K_ROI) {
			print_rois(c, f);
			continue;
		}
		fprintf(f, "%s%s", k->name, assign(c, k));
		print_value(c, k, f);
		fputc('\n', f);
	}
}
