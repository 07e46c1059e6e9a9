/* cmd_daemon.c: the daemon subcommands that are one or two calls each:
 * "status", "takes" (list, show, rm, rename, save), "import" and "export".
 * Each connects, calls, prints the answer (human, or --json the result as
 * docs/protocol.md gives it) and exits. Costs: the calls'. */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/rt_cleanup.h"
#include "client/retimectl/cli.h"
#include "client/retimectl/ctl_daemon.h"
#include "formats/fmt_common.h"
#include "formats/signal_csv.h"

#define COMMON (CTL_DBIT(CTL_D_SOCKET) | CTL_DBIT(CTL_D_JSON) | \
		CTL_DBIT(CTL_D_TIMEOUT))

/* ---- status ---- */

void ctl_help_status(void)
{
	printf("Usage: retimectl status [--json] [--socket PATH]\n"
	       "Asks retimed how it is: version, uptime, clients, the camera (device,\n"
	       "format, measured and negotiated fps, frames, drops, errors) and the take\n"
	       "recording now, if any.\n\nOptions:\n");
	ctl_dprint_options(COMMON);
}

static void print_uptime(double s)
{
	long t = isfinite(s) && s > 0 ? (long)s : 0;

	printf("up %ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
}

/* A counter the daemon leaves out counts nothing. */
static double zero_nan(double v)
{
	return isfinite(v) ? v : 0;
}

/* A camera that is configured but absent (or not open yet) has a device
 * and nothing else: only what the daemon knows is printed, never "nan". */
static void print_camera(const json_t *cam)
{
	const json_t *drops = json_object_get(cam, "drops");

	printf("camera     %s", ctl_jstr(cam, "state"));
	if (!json_is_object(cam) || !ctl_jstr(cam, "device")[0]) {
		printf("\n");
		return;
	}
	printf("  %s", ctl_jstr(cam, "device"));
	if (ctl_jstr(cam, "card")[0])
		printf(" \"%s\"", ctl_jstr(cam, "card"));
	if (isfinite(ctl_jnum(cam, "width")) && isfinite(ctl_jnum(cam, "height")))
		printf("  %.0fx%.0f %s", ctl_jnum(cam, "width"),
		       ctl_jnum(cam, "height"), ctl_jstr(cam, "format"));
	printf("\n");
	if (!isfinite(ctl_jnum(cam, "fps"))) {
		printf("           no frames: %s\n", ctl_jstr(cam, "state")[0] ?
		       "the camera is not streaming" : "no camera state");
		return;
	}
	printf("           %.1f fps", ctl_jnum(cam, "fps"));
	if (isfinite(ctl_jnum(cam, "fps_negotiated")))
		printf(" (%.4g negotiated)", ctl_jnum(cam, "fps_negotiated"));
	printf(", %.0f frames, drops %.0f ring + %.0f capture + %.0f loop, %.0f errors\n",
	       zero_nan(ctl_jnum(cam, "frames")), zero_nan(ctl_jnum(drops, "ring")),
	       zero_nan(ctl_jnum(drops, "capture")), zero_nan(ctl_jnum(drops, "loop")),
	       zero_nan(ctl_jnum(cam, "errors")));
}

static void print_status(const json_t *st)
{
	const json_t *rec = json_object_get(st, "recording");

	printf("%s, ", ctl_jstr(st, "version"));
	print_uptime(ctl_jnum(st, "uptime_s"));
	printf(", %.0f client%s\n", ctl_jnum(st, "clients"),
	       ctl_jnum(st, "clients") == 1 ? "" : "s");
	print_camera(json_object_get(st, "camera"));
	if (json_is_object(rec))
		printf("recording  %s (%s, %s), %.1f s\n", ctl_jstr(rec, "name"),
		       ctl_jstr(rec, "role"), ctl_jstr(rec, "id"),
		       ctl_jnum(rec, "elapsed_s"));
	else
		printf("recording  nothing\n");
}

int ctl_cmd_status(int argc, char **argv)
{
	struct rt_client_error err = { 0 };
	struct ctl_dopts o;
	rt_client *c = NULL;
	json_t *st = NULL;
	int r = ctl_dparse("status", COMMON, 0, argc, argv, &o);

	if (r || o.help) {
		if (!r)
			ctl_help_status();
		return r;
	}
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r)
		return r;
	r = rt_client_status(c, &st, &err);
	if (r < 0)
		r = ctl_fail_call(r, &err, o.json);
	else if (o.json)
		r = ctl_print_json(st);
	else
		print_status(st);
	json_decref(st);
	rt_client_error_clear(&err);
	rt_client_free(c);
	return r;
}

/* ---- takes ---- */

void ctl_help_takes(void)
{
	printf("Usage: retimectl takes [list] [--json]\n"
	       "       retimectl takes show ID [--signals] [--json]\n"
	       "       retimectl takes rename ID NAME [--json]\n"
	       "       retimectl takes rm ID [--json]\n"
	       "       retimectl takes save ID [--json]\n"
	       "Lists the daemon's takes (oldest first), shows one (every field; with\n"
	       "--signals --json also its signals), renames one (the id stays),\n"
	       "removes one, or saves an \"unsaved\" one again (its save failed, a\n"
	       "full disk: the daemon also retries by itself).\n\nOptions:\n");
	ctl_dprint_options(COMMON | CTL_DBIT(CTL_D_SIGNALS));
}

static int takes_list(rt_client *c, const struct ctl_dopts *o,
		      struct rt_client_error *err)
{
	json_t *takes = NULL, *t;
	size_t i;
	int r = rt_client_take_list(c, &takes, err);

	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	if (o->json) {
		/* The method's result, as every other --json prints. */
		json_t *res = json_pack("{s:O}", "takes", takes);

		r = res ? ctl_print_json(res) : CTL_EXIT_INPUT;
		json_decref(res);
	} else if (json_array_size(takes) == 0) {
		printf("no takes\n");
	} else {
		ctl_print_take_header();
		json_array_foreach(takes, i, t)
			ctl_print_take_row(t);
	}
	json_decref(takes);
	return r;
}

/* Where the daemon keeps the raw frames (for a replay), when it does. */
static void print_frames(const json_t *fr)
{
	if (!json_is_object(fr))
		return;
	printf("%-18s %lld frames, %.1f MB: %s\n", "frames",
	       (long long)json_integer_value(json_object_get(fr, "n_frames")),
	       (double)json_integer_value(json_object_get(fr, "bytes")) / 1e6,
	       json_string_value(json_object_get(fr, "path")) ?
	       json_string_value(json_object_get(fr, "path")) : "?");
}

static int takes_show(rt_client *c, const struct ctl_dopts *o,
		      struct rt_client_error *err)
{
	json_t *res = NULL, *sig;
	int r = rt_client_take_get(c, o->pos[0], o->signals, &res, err);

	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	if (o->json) {
		r = ctl_print_json(res);
	} else {
		ctl_print_take_long(json_object_get(res, "take"));
		sig = json_object_get(res, "signals");
		if (sig)
			printf("%-18s %zu samples of %zu columns (use --json to see them)\n",
			       "signals", json_array_size(json_object_get(sig, "t")),
			       json_object_size(json_object_get(sig, "columns")));
		print_frames(json_object_get(res, "frames"));
	}
	json_decref(res);
	return r;
}

static int takes_rename(rt_client *c, const struct ctl_dopts *o,
			struct rt_client_error *err)
{
	json_t *take = NULL;
	int r = rt_client_take_rename(c, o->pos[0], o->pos[1], &take, err);

	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	if (o->json)
		r = ctl_print_json(take);
	else
		printf("renamed %s to \"%s\"\n", ctl_jstr(take, "id"),
		       ctl_jstr(take, "name"));
	json_decref(take);
	return r;
}

static int takes_save(rt_client *c, const struct ctl_dopts *o,
		      struct rt_client_error *err)
{
	json_t *take = NULL;
	int r = rt_client_take_save(c, o->pos[0], &take, err);

	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	if (o->json)
		r = ctl_print_json(take);
	else
		printf("%s %s\n", ctl_jstr(take, "id"), ctl_jstr(take, "state"));
	json_decref(take);
	return r;
}

static int takes_rm(rt_client *c, const struct ctl_dopts *o,
		    struct rt_client_error *err)
{
	json_t *res;
	int r = rt_client_take_delete(c, o->pos[0], err);

	if (r < 0)
		return ctl_fail_call(r, err, o->json);
	if (!o->json) {
		printf("removed %s\n", o->pos[0]);
		return 0;
	}
	res = json_pack("{s:s}", "deleted", o->pos[0]);
	r = res ? ctl_print_json(res) : CTL_EXIT_INPUT;
	json_decref(res);
	return r;
}

struct takes_verb {
	const char	*name;
	size_t		n_pos;		/* exactly */
	const char	*what;		/* for the usage message */
	int		(*run)(rt_client *c, const struct ctl_dopts *o,
			       struct rt_client_error *err);
};

static const struct takes_verb verbs[] = {
	{ "list", 0, "no arguments", takes_list },
	{ "show", 1, "a take id", takes_show },
	{ "rename", 2, "a take id and a new name", takes_rename },
	{ "rm", 1, "a take id", takes_rm },
	{ "save", 1, "a take id", takes_save },
};

int ctl_cmd_takes(int argc, char **argv)
{
	const struct takes_verb *v = &verbs[0];
	struct rt_client_error err = { 0 };
	struct ctl_dopts o;
	rt_client *c = NULL;
	int r;

	for (size_t i = 0; argc > 0 && i < RT_ARRAY_SIZE(verbs); i++)
		if (!strcmp(argv[0], verbs[i].name)) {
			v = &verbs[i];
			argc--;
			argv++;
			break;
		}
	r = ctl_dparse("takes", COMMON | CTL_DBIT(CTL_D_SIGNALS), v->n_pos,
		       argc, argv, &o);
	if (r || o.help) {
		if (!r)
			ctl_help_takes();
		return r;
	}
	if (o.n_pos != v->n_pos)
		return ctl_usage("takes", "'takes %s' expects %s", v->name, v->what);
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r)
		return r;
	r = v->run(c, &o, &err);
	rt_client_error_clear(&err);
	rt_client_free(c);
	return r;
}

/* ---- import ---- */

#define IMPORT_MASK (COMMON | CTL_DBIT(CTL_D_NAME) | CTL_DBIT(CTL_D_ROLE) | \
		     CTL_DBIT(CTL_D_SCENE_FPS) | CTL_DBIT(CTL_D_FRAME_AT0) | \
		     CTL_DBIT(CTL_D_ROIS))

void ctl_help_import(void)
{
	printf("Usage: retimectl import FILE --name NAME --role reference|new [OPTIONS]\n"
	       "Makes a take from FILE: a signal CSV (docs/formats.md; read here and sent\n"
	       "to the daemon, \"-\" = standard input; a CSV that 'retimectl export'\n"
	       "wrote names its take, role, frame at t0 and scene fps: the defaults)\n"
	       "or a video (a recorded .rtv take or\n"
	       "any video OpenCV opens; the daemon reads it by its absolute path and\n"
	       "computes its signals, which may take a while).\n\nOptions:\n");
	ctl_dprint_options(IMPORT_MASK);
}

static int is_csv(const char *path)
{
	size_t n = strlen(path);

	return !strcmp(path, "-") || (n > 4 && !strcasecmp(path + n - 4, ".csv"));
}

/* "a,b" -> ["a","b"]; NULL when none given. */
static json_t *roi_list(const char *s)
{
	json_t *arr;
	char *copy, *tok, *save = NULL;

	if (!s)
		return NULL;
	arr = json_array();
	copy = strdup(s);
	for (tok = copy ? strtok_r(copy, ",", &save) : NULL; tok && arr;
	     tok = strtok_r(NULL, ",", &save))
		json_array_append_new(arr, json_string(tok));
	free(copy);
	return arr;
}

/* An exported take's CSV names itself ("# name = ...", "# role = ...",
 * formats/signal_csv.h): those are the defaults of --name and --role (the
 * daemon takes its frame_at_t0 and scene_fps from the text itself). */
static int csv_names(const struct ctl_dopts *o, const char *text, size_t len,
		     struct rt_client_take_import *a, struct rt_csv_meta *m)
{
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err fe = { 0 };
	int r = rt_signal_csv_parse(text, len, o->pos[0], NULL, &s, &fe);

	if (r < 0) {
		ctl_err("%s", fe.msg);
		return CTL_EXIT_INPUT;
	}
	*m = s.meta;
	rt_csv_signal_clear(&s);
	if (!a->name && m->name[0])
		a->name = m->name;
	if (!a->role && m->role[0])
		a->role = m->role;
	return 0;
}

/* The daemon's event.progress for the import (rt_client_on_progress). */
static void import_progress(void *ctx, const json_t *p)
{
	ctl_progress_show(ctx,
			  (unsigned long long)json_integer_value(json_object_get(p, "done")),
			  (unsigned long long)json_integer_value(json_object_get(p, "total")),
			  json_number_value(json_object_get(p, "rate")));
}

static int import_file(rt_client *c, const struct ctl_dopts *o,
		       struct rt_client_take_import *a, json_t **ret,
		       struct rt_client_error *err)
{
	struct ctl_progress pr;
	struct rt_fmt_err fe = { 0 };
	struct rt_csv_meta meta;
	char *text = NULL, *abs = NULL;
	size_t len;
	int r;

	if (is_csv(o->pos[0])) {
		r = rt_fmt_slurp_path(o->pos[0], RT_CSV_MAX_BYTES, &text, &len, &fe);
		if (r < 0) {
			ctl_err("%s", fe.msg[0] ? fe.msg : o->pos[0]);
			return CTL_EXIT_INPUT;
		}
		a->csv = text;
		r = csv_names(o, text, len, a, &meta);
		if (r == 0 && (!a->name || !a->role))
			r = ctl_usage("import", "expected --name NAME and --role reference|new "
				      "(%s does not say them)", o->pos[0]);
		if (r) {
			free(text);
			return r;
		}
	} else if (!a->name || !a->role) {
		return ctl_usage("import", "expected --name NAME and --role reference|new");
	} else {
		abs = realpath(o->pos[0], NULL);
		if (!abs) {
			ctl_err("%s: %s", o->pos[0], strerror(errno));
			return CTL_EXIT_INPUT;
		}
		a->path = abs;
	}
	if (a->path) {
		ctl_progress_init(&pr, o->pos[0], o->json);
		rt_client_on_progress(c, import_progress, &pr);
	}
	r = rt_client_take_import(c, a, ret, err);
	if (a->path) {
		rt_client_on_progress(c, NULL, NULL);
		ctl_progress_end(&pr);
	}
	free(text);
	free(abs);
	if (r < 0 && a->csv)
		ctl_err_rename(err, "params.csv", o->pos[0]);
	return r < 0 ? ctl_fail_call(r, err, o->json) : 0;
}

int ctl_cmd_import(int argc, char **argv)
{
	struct rt_client_take_import a = { 0 };
	struct rt_client_error err = { 0 };
	struct ctl_dopts o;
	rt_client *c = NULL;
	json_t *take = NULL, *rois;
	int r = ctl_dparse("import", IMPORT_MASK, 1, argc, argv, &o);

	if (r || o.help) {
		if (!r)
			ctl_help_import();
		return r;
	}
	if (o.n_pos != 1)
		return ctl_usage("import", "expected the file to import");
	a.name = o.name;
	a.role = o.role;
	a.frame_at_t0 = o.has_frame_at_t0 ? &o.frame_at_t0 : NULL;
	a.scene_fps = o.has_scene_fps ? &o.scene_fps : NULL;
	a.rois = rois = roi_list(o.rois);
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r == 0)
		r = import_file(c, &o, &a, &take, &err);
	if (r == 0 && o.json)
		r = ctl_print_json(take);
	else if (r == 0)
		printf("imported %s \"%s\" (%s): %.0f samples, %.2f s\n",
		       ctl_jstr(take, "id"), ctl_jstr(take, "name"),
		       ctl_jstr(take, "role"), ctl_jnum(take, "n_samples"),
		       ctl_jnum(take, "duration_s"));
	json_decref(take);
	json_decref(rois);
	rt_client_error_clear(&err);
	rt_client_free(c);
	return r;
}

/* ---- export ---- */

#define EXPORT_MASK (COMMON | CTL_DBIT(CTL_D_OUT))

void ctl_help_export(void)
{
	printf("Usage: retimectl export ID [-o OUT.csv] [--json]\n"
	       "Writes a take's signals as a signal CSV (docs/formats.md: t, then every\n"
	       "column) to OUT.csv (default standard output); the file is replaced\n"
	       "whole or not at all. With --json, prints the take's metadata.\n\nOptions:\n");
	ctl_dprint_options(EXPORT_MASK);
}

int ctl_write_text(const char *path, const char *text)
{
	size_t n = strlen(text), tl = strlen(path) + 16;
	mode_t mask;
	char *tmp;
	int fd, r = 0;

	if (!strcmp(path, "-"))
		return fwrite(text, 1, n, stdout) == n && fflush(stdout) == 0
			? 0 : -EIO;
	tmp = malloc(tl);
	if (!tmp)
		return -ENOMEM;
	snprintf(tmp, tl, "%s.XXXXXX", path);
	fd = mkstemp(tmp);
	if (fd < 0) {
		r = -errno;
		free(tmp);
		return r;
	}
	for (size_t off = 0; off < n && r == 0;) {
		ssize_t w = write(fd, text + off, n - off);

		if (w < 0 && errno != EINTR)
			r = -errno;
		else if (w > 0)
			off += (size_t)w;
	}
	mask = umask(0);	/* mkstemp made it 0600: give the usual mode */
	umask(mask);
	if (fchmod(fd, 0666 & ~mask) < 0 && r == 0)
		r = -errno;
	if (close(fd) < 0 && r == 0)
		r = -errno;
	if (r == 0 && rename(tmp, path) < 0)
		r = -errno;
	if (r < 0)
		unlink(tmp);
	free(tmp);
	return r;
}

int ctl_cmd_export(int argc, char **argv)
{
	struct rt_client_error err = { 0 };
	struct ctl_dopts o;
	rt_client *c = NULL;
	json_t *meta = NULL;
	char *csv = NULL;
	int r = ctl_dparse("export", EXPORT_MASK, 1, argc, argv, &o);

	if (r || o.help) {
		if (!r)
			ctl_help_export();
		return r;
	}
	if (o.n_pos != 1)
		return ctl_usage("export", "expected a take id");
	if (!o.out)
		o.out = "-";
	if (o.json && !strcmp(o.out, "-"))
		return ctl_usage("export", "--json prints the metadata: give the CSV a file (-o)");
	r = ctl_connect(o.socket, o.timeout_s, o.json, &c);
	if (r == 0 && (r = rt_client_take_export(c, o.pos[0], &csv, &meta, &err)) < 0)
		r = ctl_fail_call(r, &err, o.json);
	if (r == 0 && (r = ctl_write_text(o.out, csv)) < 0) {
		ctl_err("%s: cannot write: %s", o.out, strerror(-r));
		r = CTL_EXIT_INPUT;
	}
	if (r == 0 && o.json)
		r = ctl_print_json(meta);
	else if (r == 0 && strcmp(o.out, "-"))
		printf("wrote %s (%s)\n", o.out, o.pos[0]);
	free(csv);
	json_decref(meta);
	rt_client_error_clear(&err);
	rt_client_free(c);
	return r;
}
