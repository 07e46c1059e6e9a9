/* store.c: takes on disk (store.h).
 *
 * Every file is written through a FILE with a large buffer on an fd we
 * fsync ourselves; every error (ENOSPC first of all) is carried back, never
 * ignored, and the staging directory is removed on the way out. Reading a
 * take at start parses meta.json with jansson and signals.csv with a strict
 * reader for our own layout (one pass, strtod per cell), and checks that
 * the two agree. Costs: O(take size) per save or load, plus three fsyncs
 * per save (files, staging directory, takes/). */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define RT_LOG_TAG "store"
#include "base/rt_err.h"
#include "base/rt_file.h"
#include "base/rt_log.h"
#include "capture/rtv.h"
#include "daemon/store.h"
#include "formats/fmt_common.h"
#include "formats/signal_csv.h"

#define CSV_BUF		((size_t)1 << 20)
#define META_MAX	((size_t)1 << 20)

int rtd_store_path(const char *state_dir, const char *id, const char *file,
		   char *buf, size_t size)
{
	int n = file ? snprintf(buf, size, "%s/takes/%s/%s", state_dir, id, file)
		     : snprintf(buf, size, "%s/takes/%s", state_dir, id);

	return n < 0 || (size_t)n >= size ? -ENAMETOOLONG : 0;
}

static int sub_path(const char *state_dir, const char *sub, char *buf,
		    size_t size)
{
	int n = snprintf(buf, size, "%s/%s", state_dir, sub);

	return n < 0 || (size_t)n >= size ? -ENAMETOOLONG : 0;
}

static int fsync_path(const char *dir)
{
	int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
	int r = 0;

	if (fd < 0)
		return -errno;
	if (fsync(fd) < 0)
		r = -errno;
	close(fd);
	return r;
}

static int mkdir_p1(const char *path)
{
	if (mkdir(path, 0750) < 0 && errno != EEXIST)
		return -errno;
	return 0;
}

/* Removes dir and what it holds, two levels deep at most (our layout). */
static int rm_tree(const char *dir, int depth)
{
	DIR *d = opendir(dir);
	struct dirent *e;
	char p[RTD_PATH_BUF];
	int r = 0;

	if (!d)
		return errno == ENOENT ? 0 : -errno;
	while ((e = readdir(d))) {
		if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
			continue;
		if ((size_t)snprintf(p, sizeof(p), "%s/%s", dir, e->d_name) >=
		    sizeof(p))
			continue;
		if (unlink(p) < 0) {
			if ((errno == EISDIR || errno == EPERM) && depth > 0)
				r = rm_tree(p, depth - 1);
			else if (errno != ENOENT)
				r = -errno;
		}
	}
	closedir(d);
	if (rmdir(dir) < 0 && errno != ENOENT && r == 0)
		r = -errno;
	return r;
}

/* ---- init ---- */

static int clean_tmp(const char *tmp)
{
	DIR *d = opendir(tmp);
	struct dirent *e;
	char p[RTD_PATH_BUF];
	size_t n = 0;

	if (!d)
		return -errno;
	while ((e = readdir(d))) {
		if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
			continue;
		if ((size_t)snprintf(p, sizeof(p), "%s/%s", tmp, e->d_name) >=
		    sizeof(p))
			continue;
		if (unlink(p) < 0 && (errno == EISDIR || errno == EPERM))
			rm_tree(p, 1);
		n++;
	}
	closedir(d);
	if (n)
		rt_log(LOG_NOTICE, "removed %zu unfinished write%s from %s (an interrupted save or delete)",
		       n, n == 1 ? "" : "s", tmp);
	return 0;
}

/* The state directory is the daemon's, as PostgreSQL's data directory and
 * sshd's StrictModes want theirs: a real directory (not a symlink), owned
 * by the daemon's user (or root), writable by nobody else. Whoever else
 * could write there could plant a symlink for the daemon to write
 * through, or a staging directory for it to reuse. */
static int check_ours(const char *path)
{
	int fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	struct stat st;
	int r = 0;

	if (fd < 0) {
		r = -errno;
		rt_log(LOG_ERR, "%s: %s%s", path, rt_strerror(r),
		       r == -ELOOP || r == -ENOTDIR ?
		       " (a symlink or not a directory: refusing it)" : "");
		return r;
	}
	if (fstat(fd, &st) < 0)
		r = -errno;
	close(fd);
	if (r == 0 && st.st_uid != geteuid() && st.st_uid != 0) {
		rt_log(LOG_ERR, "%s is owned by uid %u, not by the daemon's uid %u "
		       "(or root): refusing it, as its owner could make the daemon "
		       "write through it; chown it, run the daemon as that user, "
		       "or choose another --state-dir", path, (unsigned)st.st_uid,
		       (unsigned)geteuid());
		r = -EPERM;
	} else if (r == 0 && (st.st_mode & (S_IWGRP | S_IWOTH))) {
		rt_log(LOG_ERR, "%s is writable by its group or by others (mode %04o): "
		       "refusing it, as they could make the daemon write through "
		       "it; chmod go-w it", path, (unsigned)(st.st_mode & 07777));
		r = -EPERM;
	}
	return r;
}

/* The state directory's parent must not let others rename it away and put
 * theirs in its place: not writable by group or others, unless sticky
 * (/tmp: only an entry's owner may rename it). */
static int check_parent(const char *state_dir)
{
	char buf[RTD_PATH_BUF];
	const char *parent;
	struct stat st;

	if ((size_t)snprintf(buf, sizeof(buf), "%s", state_dir) >= sizeof(buf))
		return -ENAMETOOLONG;
	parent = dirname(buf);	/* trailing slashes, "/" and "x" as POSIX says */
	if (stat(parent, &st) < 0)
		return -errno;
	if ((st.st_mode & (S_IWGRP | S_IWOTH)) && !(st.st_mode & S_ISVTX)) {
		rt_log(LOG_ERR, "%s: its parent %s is writable by others and not "
		       "sticky (mode %04o): refusing it, as they could put "
		       "another directory in its place", state_dir, parent,
		       (unsigned)(st.st_mode & 07777));
		return -EPERM;
	}
	return 0;
}

static int make_ours(const char *path)
{
	int r = mkdir_p1(path);

	return r < 0 ? r : check_ours(path);
}

int rtd_store_init(const char *state_dir)
{
	char p[RTD_PATH_BUF];
	int r;

	r = make_ours(state_dir);
	if (r == 0)
		r = check_parent(state_dir);
	if (r == 0)
		r = sub_path(state_dir, "takes", p, sizeof(p));
	if (r == 0)
		r = make_ours(p);
	if (r == 0)
		r = sub_path(state_dir, "tmp", p, sizeof(p));
	if (r == 0)
		r = make_ours(p);
	if (r == 0)
		r = clean_tmp(p);
	return r;
}

/* ---- writing ---- */

/* fd-backed FILE for writing with our buffer; closing is finish_file. */
/* A fresh file: O_EXCL never follows a planted symlink nor reuses a file
 * someone left there. */
static int create_fd(int dirfd, const char *name)
{
	return openat(dirfd, name, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW |
		      O_CLOEXEC, 0640);
}

static FILE *create_file(int dirfd, const char *name, char **buf)
{
	int fd = create_fd(dirfd, name);
	FILE *f;

	if (fd < 0)
		return NULL;
	f = fdopen(fd, "w");
	if (!f) {
		close(fd);
		return NULL;
	}
	*buf = malloc(CSV_BUF);
	if (*buf)
		setvbuf(f, *buf, _IOFBF, CSV_BUF);
	return f;
}

/* Flushes, fsyncs and closes; the first error wins. */
static int finish_file(FILE *f, char *buf, int r)
{
	int e = 0;

	if (fflush(f) != 0 || ferror(f))
		e = errno ? -errno : -EIO;
	if (!e && fsync(fileno(f)) < 0)
		e = -errno;
	if (fclose(f) != 0 && !e)
		e = -errno;
	free(buf);
	return r < 0 ? r : e;
}

int rtd_store_write_csv(const struct rtd_signals *s,
			const struct rtd_take_meta *m, FILE *f)
{
	fprintf(f, "# retimed take %s: impulse signals (docs/formats.md), t in seconds from the take's start\n",
		m->id);
	/* What the take says of itself, for whoever reads the file later
	 * (names have no control characters: take.start checks them). */
	fprintf(f, "# name = %s\n# role = %s\n", m->name, rtd_role_name(m->role));
	if (isfinite(m->frame_at_t0))
		fprintf(f, "# frame_at_t0 = %.17g\n", m->frame_at_t0);
	if (isfinite(m->scene_fps))
		fprintf(f, "# scene_fps = %.17g\n", m->scene_fps);
	fputc('t', f);
	for (size_t c = 0; c < s->n_cols; c++)
		fprintf(f, ",%s", s->names[c]);
	fputs(",gap\n", f);
	for (size_t i = 0; i < s->n; i++) {
		const double *row = &s->v[i * s->n_cols];

		/* %.17g reads back to the same double: a reloaded take gives
		 * the same results to the bit. */
		fprintf(f, "%.17g", s->t[i]);
		for (size_t c = 0; c < s->n_cols; c++)
			fprintf(f, ",%.17g", row[c]);
		if (fprintf(f, ",%d\n", s->gap[i]) < 0)
			return errno ? -errno : -EIO;
	}
	return ferror(f) ? (errno ? -errno : -EIO) : 0;
}

static int write_signals(int dirfd, const struct rtd_take_meta *m,
			 const struct rtd_signals *s)
{
	char *buf = NULL;
	FILE *f = create_file(dirfd, "signals.csv", &buf);

	if (!f)
		return -errno;
	return finish_file(f, buf, rtd_store_write_csv(s, m, f));
}

static int write_meta_file(int dirfd, const char *name,
			   const struct rtd_take_meta *m)
{
	json_t *j = rtd_take_meta_json(m);
	char *text = NULL, *buf = NULL;
	FILE *f;
	int r;

	/* The state is the daemon's view at run time, not a property. */
	if (j && json_object_del(j, "state") == 0 &&
	    json_object_set_new(j, "format", json_integer(1)) == 0)
		text = rt_json_dumps(j, 1);
	json_decref(j);
	if (!text)
		return -ENOMEM;
	f = create_file(dirfd, name, &buf);
	if (!f) {
		r = -errno;
		free(text);
		return r;
	}
	r = fputs(text, f) < 0 || fputc('\n', f) < 0 ? (errno ? -errno : -EIO) : 0;
	free(text);
	return finish_file(f, buf, r);
}

/* Copies src into dirfd/name, fsynced. */
static int copy_file(const char *src, int dirfd, const char *name)
{
	int in = open(src, O_RDONLY | O_CLOEXEC), out, r = 0;
	char *buf;
	ssize_t n;

	if (in < 0)
		return -errno;
	out = create_fd(dirfd, name);
	buf = malloc(CSV_BUF);
	if (out < 0 || !buf) {
		r = out < 0 ? -errno : -ENOMEM;
		goto out;
	}
	while ((n = read(in, buf, CSV_BUF)) > 0) {
		for (ssize_t off = 0; off < n;) {
			ssize_t w = write(out, buf + off, (size_t)(n - off));

			if (w < 0) {
				r = -errno;
				goto out;
			}
			off += w;
		}
	}
	if (n < 0)
		r = -errno;
	if (r == 0 && fsync(out) < 0)
		r = -errno;
out:
	free(buf);
	if (out >= 0 && close(out) < 0 && r == 0)
		r = -errno;
	close(in);
	return r;
}

/* A staging directory made now, never one found there: a leftover of
 * ours (an interrupted run) is removed first. */
static int fresh_dir(const char *path)
{
	if (mkdir(path, 0750) == 0)
		return 0;
	if (errno != EEXIST)
		return -errno;
	rt_log(LOG_NOTICE, "%s: removing a leftover staging directory", path);
	rm_tree(path, 0);
	return mkdir(path, 0750) < 0 ? -errno : 0;
}

static int stage_dir(const char *state_dir, const char *id, char *buf,
		     size_t size)
{
	int n = snprintf(buf, size, "%s/tmp/%s", state_dir, id);

	return n < 0 || (size_t)n >= size ? -ENAMETOOLONG : 0;
}

int rtd_store_staged_frames(const char *state_dir, const char *id, char *buf,
			    size_t size)
{
	char stage[RTD_PATH_BUF];
	int n;

	if (!rtd_take_id_valid(id) ||
	    stage_dir(state_dir, id, stage, sizeof(stage)) < 0)
		return -EINVAL;
	n = snprintf(buf, size, "%s/frames.rtv", stage);
	return n < 0 || (size_t)n >= size ? -ENAMETOOLONG : 0;
}

int rtd_store_stage_frames(const char *state_dir, const char *id, char *buf,
			   size_t size)
{
	char stage[RTD_PATH_BUF];
	int r = rtd_store_staged_frames(state_dir, id, buf, size);

	if (r == 0)
		r = stage_dir(state_dir, id, stage, sizeof(stage));
	return r < 0 ? r : fresh_dir(stage);
}

void rtd_store_unstage(const char *state_dir, const char *id)
{
	char stage[RTD_PATH_BUF];

	if (rtd_take_id_valid(id) &&
	    stage_dir(state_dir, id, stage, sizeof(stage)) == 0)
		rm_tree(stage, 0);
}

/* frames_from inside the staging directory already (a live take's
 * streamed frames, fsynced by their writer): nothing to copy. */
static int is_staged(const char *stage, const char *frames_from)
{
	size_t n = strlen(stage);

	return !strncmp(frames_from, stage, n) &&
	       !strcmp(frames_from + n, "/frames.rtv");
}

static int stage_take(const char *stage, const struct rtd_take_meta *m,
		      const struct rtd_signals *s, const char *frames_from)
{
	int dfd, r;

	/* A live take's frames were streamed into its staging directory,
	 * made fresh at its start; anything else stages from nothing. */
	r = frames_from && is_staged(stage, frames_from) ? 0 : fresh_dir(stage);
	if (r < 0)
		return r;
	dfd = open(stage, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (dfd < 0)
		return -errno;
	r = write_signals(dfd, m, s);
	if (r == 0 && frames_from && !is_staged(stage, frames_from))
		r = copy_file(frames_from, dfd, "frames.rtv");
	/* meta.json last: a staged take is complete once it is there. */
	if (r == 0)
		r = write_meta_file(dfd, "meta.json", m);
	if (r == 0 && fsync(dfd) < 0)
		r = -errno;
	close(dfd);
	return r;
}

int rtd_store_save(const char *state_dir, const struct rtd_take_meta *m,
		   const struct rtd_signals *s, const char *frames_from)
{
	char stage[RTD_PATH_BUF], dst[RTD_PATH_BUF], takes[RTD_PATH_BUF];
	int r;

	if (!rtd_take_id_valid(m->id))
		return -EINVAL;
	if (stage_dir(state_dir, m->id, stage, sizeof(stage)) < 0 ||
	    rtd_store_path(state_dir, m->id, NULL, dst, sizeof(dst)) < 0 ||
	    sub_path(state_dir, "takes", takes, sizeof(takes)) < 0)
		return -ENAMETOOLONG;
	if (access(dst, F_OK) == 0)
		return -EEXIST;
	r = stage_take(stage, m, s, frames_from);
	/* The commit point: one rename of the whole directory. */
	if (r == 0 && rename(stage, dst) < 0)
		r = -errno;
	if (r == 0)
		r = fsync_path(takes);
	if (r < 0)
		rm_tree(stage, 0);
	return r;
}

int rtd_store_write_meta(const char *state_dir, const struct rtd_take_meta *m)
{
	char dir[RTD_PATH_BUF];
	int dfd, r;

	if (!rtd_take_id_valid(m->id) ||
	    rtd_store_path(state_dir, m->id, NULL, dir, sizeof(dir)) < 0)
		return -EINVAL;
	dfd = open(dir, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
	if (dfd < 0)
		return -errno;
	/* A leftover of an interrupted rename goes first: the file is made
	 * exclusively, never written through what was there. */
	if (unlinkat(dfd, "meta.json.tmp", 0) == 0)
		rt_log(LOG_NOTICE, "take %s: removed a leftover meta.json.tmp", m->id);
	r = write_meta_file(dfd, "meta.json.tmp", m);
	if (r == 0 && renameat(dfd, "meta.json.tmp", dfd, "meta.json") < 0)
		r = -errno;
	if (r == 0 && fsync(dfd) < 0)
		r = -errno;
	if (r < 0)
		unlinkat(dfd, "meta.json.tmp", 0);
	close(dfd);
	return r;
}

int rtd_store_delete(const char *state_dir, const char *id)
{
	char src[RTD_PATH_BUF], dst[RTD_PATH_BUF], takes[RTD_PATH_BUF];
	int r = 0;

	if (!rtd_take_id_valid(id) ||
	    rtd_store_path(state_dir, id, NULL, src, sizeof(src)) < 0 ||
	    (size_t)snprintf(dst, sizeof(dst), "%s/tmp/del-%s", state_dir, id) >=
	    sizeof(dst) || sub_path(state_dir, "takes", takes, sizeof(takes)) < 0)
		return -EINVAL;
	/* Out of takes/ in one step; the files go afterwards, and if we die
	 * in between, the start-up clean of tmp/ finishes the job. */
	if (rename(src, dst) < 0)
		return -errno;
	r = fsync_path(takes);
	rm_tree(dst, 0);
	return r;
}

/* ---- reading ---- */

struct csv_reader {
	char	*p;		/* cursor in the NUL-terminated text */
	size_t	line;
};

/* Next line that is not a comment or blank; NUL-terminated in place. */
static char *next_line(struct csv_reader *x)
{
	while (*x->p) {
		char *s = x->p, *e = strchr(s, '\n');

		x->line++;
		if (e) {
			*e = '\0';
			x->p = e + 1;
		} else {
			x->p = s + strlen(s);
		}
		if (*s && *s != '#')
			return s;
	}
	return NULL;
}

static int parse_header(struct csv_reader *x, char *h,
			char names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX],
			size_t *ret_n)
{
	size_t n = 0;
	char *tok, *save = NULL;

	tok = strtok_r(h, ",", &save);
	if (!tok || strcmp(tok, "t"))
		return -EINVAL;
	while ((tok = strtok_r(NULL, ",", &save))) {
		if (!strcmp(tok, "gap"))
			break;
		if (n == RTD_MAX_COLS || strlen(tok) >= RT_EXTRACT_NAME_MAX)
			return -EINVAL;
		memcpy(names[n++], tok, strlen(tok) + 1);
	}
	(void)x;
	if (!tok || strtok_r(NULL, ",", &save) || n == 0)
		return -EINVAL;
	*ret_n = n;
	return 0;
}

static int parse_row(char *line, size_t n_cols, double *t, double *v,
		     int *gap)
{
	char *p = line, *end;

	*t = strtod(p, &end);
	if (end == p || *end != ',' || !isfinite(*t))
		return -EINVAL;
	for (size_t c = 0; c < n_cols; c++) {
		p = end + 1;
		v[c] = strtod(p, &end);
		if (end == p || *end != ',' || !isfinite(v[c]))
			return -EINVAL;
	}
	p = end + 1;
	*gap = (int)strtol(p, &end, 10);
	return end == p || *end || (*gap != 0 && *gap != 1) ? -EINVAL : 0;
}

static int read_signals(const char *path, struct rtd_signals **ret,
			char *err, size_t err_size)
{
	char names[RTD_MAX_COLS][RT_EXTRACT_NAME_MAX];
	struct csv_reader x = { 0 };
	struct rtd_signals *s = NULL;
	double v[RTD_MAX_COLS], t;
	size_t len, n_cols;
	char *text = NULL, *line;
	int gap, r;

	r = rt_fmt_slurp_path(path, RT_CSV_MAX_BYTES, &text, &len, NULL);
	if (r < 0) {
		snprintf(err, err_size, "%s: cannot read: %s", path, rt_strerror(r));
		return r;
	}
	x.p = text;
	line = next_line(&x);
	r = line ? parse_header(&x, line, names, &n_cols) : -EINVAL;
	if (r == 0 && !(s = rtd_signals_new(n_cols, (const char (*)[RT_EXTRACT_NAME_MAX])names)))
		r = -ENOMEM;
	while (r == 0 && (line = next_line(&x))) {
		r = parse_row(line, n_cols, &t, v, &gap);
		if (r == 0 && s->n && !(t > s->t[s->n - 1]))
			r = -EINVAL;
		if (r == 0)
			r = rtd_signals_append(s, t, v, gap);
	}
	if (r < 0)
		snprintf(err, err_size, "%s:%zu: not a signal table of ours", path, x.line);
	free(text);
	if (r < 0) {
		rtd_signals_unref(s);
		return r;
	}
	*ret = s;
	return 0;
}

static int read_meta(const char *path, struct rtd_take_meta *m, char *err,
		     size_t err_size)
{
	json_error_t je;
	/* Never through a symlink, and a regular file only (base/rt_file.h):
	 * what the daemon reads at start is its own. */
	int fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
	struct stat st;
	json_t *j = NULL;
	char why[256];
	int r;

	if (fd < 0 || fstat(fd, &st) < 0 || rt_file_check_mode(st.st_mode) < 0) {
		snprintf(err, err_size, "%s: %s", path, fd < 0 && errno == ELOOP ?
			 "a symlink, not our file" : fd < 0 ? strerror(errno) :
			 "not a regular file");
		if (fd >= 0)
			close(fd);
		return -EINVAL;
	}
	j = json_loadfd(fd, JSON_REJECT_DUPLICATES, &je);
	close(fd);
	if (!j) {
		snprintf(err, err_size, "%s:%d: %s", path, je.line, je.text);
		return -EINVAL;
	}
	r = rtd_take_meta_parse(j, m, why, sizeof(why));
	json_decref(j);
	if (r < 0)
		snprintf(err, err_size, "%s: %s", path, why);
	return r;
}

static int same_columns(const struct rtd_signals *s,
			const struct rtd_take_meta *m)
{
	if (s->n_cols != m->n_cols)
		return 0;
	for (size_t c = 0; c < s->n_cols; c++)
		if (strcmp(s->names[c], m->columns[c]))
			return 0;
	return 1;
}

/* frames.rtv must be a finished take (its writer patched the count in):
 * anything else is logged and the take keeps its signals only. The header
 * alone is read: O(1) per take. */
static void check_frames(const char *id, const char *path,
			 struct rtd_take_meta *m)
{
	struct rt_rtv_header h;
	int e = rt_rtv_probe(path, &h);
	uint64_t n = e == 0 ? h.n_frames : 0;

	if (e < 0 || n == 0 || (m->n_frames && n != m->n_frames)) {
		rt_log(LOG_WARNING, "take %s: frames.rtv %s, ignoring the frames", id,
		       e < 0 ? rt_strerror(e) : n == 0 ? "was never finished" :
		       "does not hold the frame count meta.json says");
		m->has_frames = 0;
		return;
	}
	m->n_frames = n;
}

/* One take directory: meta.json and signals.csv, consistent. */
static int load_take(const char *state_dir, const char *id,
		     struct rtd_take_meta *m, struct rtd_signals **ret,
		     char *err, size_t err_size)
{
	char p[RTD_PATH_BUF];
	struct rtd_signals *s;
	int r;

	if (rtd_store_path(state_dir, id, "meta.json", p, sizeof(p)) < 0)
		return -ENAMETOOLONG;
	r = read_meta(p, m, err, err_size);
	if (r < 0)
		return r;
	if (strcmp(m->id, id)) {
		snprintf(err, err_size, "%s: id '%s' is not its directory's", p, m->id);
		return -EINVAL;
	}
	rtd_store_path(state_dir, id, "signals.csv", p, sizeof(p));
	r = read_signals(p, &s, err, err_size);
	if (r < 0)
		return r;
	if (s->n != m->n_samples || s->n < 2 || !same_columns(s, m)) {
		snprintf(err, err_size, "%s: %zu samples, %zu columns; meta.json says %zu, %zu",
			 p, s->n, s->n_cols, m->n_samples, m->n_cols);
		rtd_signals_unref(s);
		return -EINVAL;
	}
	rtd_store_path(state_dir, id, "frames.rtv", p, sizeof(p));
	if (m->has_frames)
		check_frames(id, p, m);
	*ret = s;
	return 0;
}

/* A leftover meta.json.tmp of an interrupted rename: the old meta.json
 * still stands. */
static void drop_meta_tmp(const char *state_dir, const char *id)
{
	char p[RTD_PATH_BUF];

	if (rtd_store_path(state_dir, id, "meta.json.tmp", p, sizeof(p)) == 0 &&
	    unlink(p) == 0)
		rt_log(LOG_NOTICE, "take %s: removed an unfinished rename", id);
}

int rtd_store_scan(const char *state_dir, rtd_store_found_fn found,
		   void *user, size_t *ret_skipped)
{
	char p[RTD_PATH_BUF], err[RTD_PATH_BUF + 512];
	size_t skipped = 0;
	struct dirent *e;
	DIR *d;

	if (sub_path(state_dir, "takes", p, sizeof(p)) < 0)
		return -ENAMETOOLONG;
	d = opendir(p);
	if (!d)
		return -errno;
	while ((e = readdir(d))) {
		struct rtd_take_meta m;
		struct rtd_signals *s;

		if (e->d_name[0] == '.')
			continue;
		if (!rtd_take_id_valid(e->d_name)) {
			rt_log(LOG_WARNING, "%s/%s: not a take directory, ignoring", p, e->d_name);
			skipped++;
			continue;
		}
		drop_meta_tmp(state_dir, e->d_name);
		if (load_take(state_dir, e->d_name, &m, &s, err, sizeof(err)) < 0) {
			rt_log(LOG_WARNING, "take %s is broken (%s), ignoring", e->d_name, err);
			skipped++;
			continue;
		}
		found(user, &m, s);
	}
	closedir(d);
	if (ret_skipped)
		*ret_skipped = skipped;
	return 0;
}
