/* curves_json.c: curves JSON reader and writer (format in curves_json.h
 * and docs/formats.md).
 *
 * Reading: jansson parses the whole text (duplicate object keys refused);
 * a walk over $.curves[*].keys[*] fills the rt_curveset, naming any bad
 * value by its JSON path. Writing: each output key is a deep copy of its
 * source key object with our fields overwritten, each curve a shallow copy
 * of its source curve object with new keys. O(document size) both ways. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "formats/curves_json.h"

struct rt_curves_doc {
	json_t	*root;		/* the parsed document, owned */
	char	*name;		/* file name, for messages */
	double	frames_per_unit; /* 1 for "frame", fps for "second" */
};

struct reader {
	const char	*name;
	struct rt_fmt_err *e;
	double		frames_per_unit;
	char		path[128];	/* JSON path of the value being read */
};

static const char *const interp_names[] = {
	[RT_INTERP_CONSTANT] = "constant",
	[RT_INTERP_LINEAR] = "linear",
	[RT_INTERP_BEZIER] = "bezier",
	[RT_INTERP_OTHER] = "bezier",	/* only when the source name is lost */
};

static const char *const handle_names[] = {
	[RT_HANDLE_FREE] = "free",
	[RT_HANDLE_ALIGNED] = "aligned",
	[RT_HANDLE_VECTOR] = "vector",
	[RT_HANDLE_AUTO] = "auto",
	[RT_HANDLE_AUTO_CLAMPED] = "auto_clamped",
};

const char *rt_interp_name(enum rt_interp i)
{
	return (unsigned)i < RT_ARRAY_SIZE(interp_names) ? interp_names[i] :
		"bezier";
}

const char *rt_handle_name(enum rt_handle h)
{
	return (unsigned)h < RT_ARRAY_SIZE(handle_names) ? handle_names[h] :
		"free";
}

static enum rt_interp interp_of(const char *s)
{
	for (int i = RT_INTERP_CONSTANT; i <= RT_INTERP_BEZIER; i++)
		if (strcasecmp(s, interp_names[i]) == 0)
			return (enum rt_interp)i;
	return RT_INTERP_OTHER;
}

/* ---- reading ---- */

__attribute__((format(printf, 3, 4)))
static int fail(struct reader *rd, int code, const char *fmt, ...)
{
	char text[400];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(text, sizeof(text), fmt, ap);
	va_end(ap);
	rt_fmt_err_set_path(rd->e, rd->name, rd->path, "%s", text);
	return code;
}

/* Member key of object obj, whose own path is rd->path; on return
 * rd->path names the member. NULL when absent. */
static json_t *member(struct reader *rd, const json_t *obj, const char *base,
		      const char *key)
{
	snprintf(rd->path, sizeof(rd->path), "%s.%s", base, key);
	return json_object_get(obj, key);
}

static int want_number(struct reader *rd, const json_t *j, int required,
		       double *ret)
{
	if (!j) {
		if (required)
			return fail(rd, RT_EINPUT, "missing: expected a number");
		return 0;
	}
	if (!json_is_number(j))
		return fail(rd, RT_EINPUT, "expected a number, found %s",
			    rt_json_type_name(j));
	*ret = json_number_value(j);
	return 1;
}

static int want_string(struct reader *rd, const json_t *j, int required,
		       const char **ret)
{
	if (!j) {
		if (required)
			return fail(rd, RT_EINPUT, "missing: expected a string");
		return 0;
	}
	if (!json_is_string(j))
		return fail(rd, RT_EINPUT, "expected a string, found %s",
			    rt_json_type_name(j));
	*ret = json_string_value(j);
	return 1;
}

/* A time in seconds becomes time * fps frames, which may overflow: the
 * set promises finite times (curves.h), and an infinite one would only
 * fail later, far from its key, or pass for "not after" the key before
 * it. */
static int frames_of(struct reader *rd, double t, double *ret)
{
	double f = t * rd->frames_per_unit;

	if (!isfinite(f))
		return fail(rd, RT_ENONFINITE,
			    "%.15g seconds is past the largest time in frames at %.15g fps: expected a smaller time",
			    t, rd->frames_per_unit);
	*ret = f;
	return 0;
}

/* [time, value] of a handle, time converted to frames. */
static int read_handle(struct reader *rd, const json_t *j, double ret[2])
{
	if (!json_is_array(j) || json_array_size(j) != 2 ||
	    !json_is_number(json_array_get(j, 0)) ||
	    !json_is_number(json_array_get(j, 1)))
		return fail(rd, RT_EINPUT,
			    "expected [time, value] (two numbers), found %s%s",
			    json_is_array(j) ? "an array of " : "",
			    json_is_array(j) ? "other items" :
			    rt_json_type_name(j));
	ret[1] = json_number_value(json_array_get(j, 1));
	return frames_of(rd, json_number_value(json_array_get(j, 0)), &ret[0]);
}

static int read_handle_type(struct reader *rd, const json_t *j,
			    enum rt_handle *ret)
{
	const char *s = NULL;
	int r = want_string(rd, j, 0, &s);

	if (r <= 0)
		return r;
	for (size_t i = 0; i < RT_ARRAY_SIZE(handle_names); i++) {
		if (strcasecmp(s, handle_names[i]) == 0) {
			*ret = (enum rt_handle)i;
			return 0;
		}
	}
	return fail(rd, RT_EINPUT,
		    "'%.40s' is not a handle type: expected free, aligned, vector, auto or auto_clamped",
		    s);
}

/* Key point, then handles and their types, all optional but t and v. */
static int read_key(struct reader *rd, const json_t *j, const char *base,
		    struct rt_key *k)
{
	const char *interp = "bezier";
	json_t *h;
	int r;

	snprintf(rd->path, sizeof(rd->path), "%s", base);
	if (!json_is_object(j))
		return fail(rd, RT_EINPUT, "expected a key object, found %s",
			    rt_json_type_name(j));
	r = want_number(rd, member(rd, j, base, "t"), 1, &k->t);
	if (r >= 0)
		r = frames_of(rd, k->t, &k->t);
	if (r >= 0)
		r = want_number(rd, member(rd, j, base, "v"), 1, &k->v);
	if (r >= 0)
		r = want_string(rd, member(rd, j, base, "interp"), 0, &interp);
	if (r < 0)
		return r;
	k->interp = interp_of(interp);
	k->hl[0] = k->hr[0] = k->t;	/* missing handles: at the key point */
	k->hl[1] = k->hr[1] = k->v;
	k->hl_type = k->hr_type = RT_HANDLE_FREE;
	if ((h = member(rd, j, base, "hl")) && (r = read_handle(rd, h, k->hl)) < 0)
		return r;
	if ((h = member(rd, j, base, "hr")) && (r = read_handle(rd, h, k->hr)) < 0)
		return r;
	r = read_handle_type(rd, member(rd, j, base, "hl_type"), &k->hl_type);
	if (r == 0)
		r = read_handle_type(rd, member(rd, j, base, "hr_type"),
				     &k->hr_type);
	return r;
}

static int read_keys(struct reader *rd, const json_t *keys, size_t ci,
		     struct rt_curve *c)
{
	size_t n = json_array_size(keys);
	char base[80];
	int r;

	if (n == 0)
		return fail(rd, RT_ENOKEYS, "empty: expected at least one key");
	if (n > RT_CURVES_MAX_KEYS)
		return fail(rd, RT_ETOOBIG, "%zu keys, more than the limit of %zu",
			    n, RT_CURVES_MAX_KEYS);
	c->keys = calloc(n, sizeof(*c->keys));
	if (!c->keys)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++) {
		snprintf(base, sizeof(base), "$.curves[%zu].keys[%zu]", ci, i);
		r = read_key(rd, json_array_get(keys, i), base, &c->keys[i]);
		if (r < 0)
			return r;
		c->keys[i].src = (int32_t)i;
		c->n_keys = i + 1;
		if (i > 0 && !(c->keys[i].t > c->keys[i - 1].t)) {
			snprintf(rd->path, sizeof(rd->path), "%s.t", base);
			return fail(rd, RT_EORDER,
				    "%.15g is not after keys[%zu].t = %.15g: expected keys in strictly increasing time",
				    json_number_value(json_object_get(
					    json_array_get(keys, i), "t")),
				    i - 1,
				    json_number_value(json_object_get(
					    json_array_get(keys, i - 1), "t")));
		}
	}
	return 0;
}

/* Optional "amplitude": false opts a channel out of value scaling. */
static int read_amplitude_flag(struct reader *rd, const json_t *j,
			       const char *base, struct rt_curve *c)
{
	const json_t *a = member(rd, j, base, "amplitude");

	if (!a)
		return 0;
	if (!json_is_boolean(a))
		return fail(rd, RT_EINPUT,
			    "amplitude: expected true or false, found %s",
			    rt_json_type_name(a));
	c->no_amplitude = json_is_false(a);
	return 0;
}

static int read_curve(struct reader *rd, const json_t *j, size_t ci,
		      struct rt_curve *c)
{
	char base[64];
	const char *name = NULL, *object = NULL;
	json_t *keys;
	int r;

	snprintf(base, sizeof(base), "$.curves[%zu]", ci);
	snprintf(rd->path, sizeof(rd->path), "%s", base);
	if (!json_is_object(j))
		return fail(rd, RT_EINPUT, "expected a curve object, found %s",
			    rt_json_type_name(j));
	r = want_string(rd, member(rd, j, base, "name"), 1, &name);
	if (r >= 0)
		r = want_string(rd, member(rd, j, base, "object"), 0, &object);
	if (r < 0)
		return r;
	c->name = strdup(name);
	if (!c->name)
		return -ENOMEM;
	c->src = (int32_t)ci;
	c->retime = 1;
	r = read_amplitude_flag(rd, j, base, c);
	if (r < 0)
		return r;
	keys = member(rd, j, base, "keys");
	if (!keys)
		return fail(rd, RT_EINPUT, "missing: expected an array of keys");
	if (!json_is_array(keys))
		return fail(rd, RT_EINPUT, "expected an array of keys, found %s",
			    rt_json_type_name(keys));
	return read_keys(rd, keys, ci, c);
}

static int read_time_unit(struct reader *rd, const json_t *root, double fps)
{
	const char *unit = "frame";
	int r = want_string(rd, member(rd, root, "$", "time_unit"), 0, &unit);

	if (r < 0)
		return r;
	if (!strcmp(unit, "frame") || !strcmp(unit, "frames")) {
		rd->frames_per_unit = 1;
	} else if (!strcmp(unit, "second") || !strcmp(unit, "seconds") ||
		   !strcmp(unit, "s")) {
		rd->frames_per_unit = fps;
	} else {
		return fail(rd, RT_EINPUT,
			    "'%.40s' is not a time unit: expected \"frame\" or \"second\"",
			    unit);
	}
	return 0;
}

static void free_curves(struct rt_curve *c, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		free(c[i].name);
		free(c[i].keys);
	}
	free(c);
}

static int read_root(struct reader *rd, const json_t *root,
		     struct rt_curveset *ret)
{
	struct rt_curve *curves;
	json_t *arr;
	double fps = 0;
	size_t n;
	int r;

	snprintf(rd->path, sizeof(rd->path), "$");
	if (!json_is_object(root))
		return fail(rd, RT_EINPUT,
			    "expected an object with \"fps\" and \"curves\", found %s",
			    rt_json_type_name(root));
	r = want_number(rd, member(rd, root, "$", "fps"), 1, &fps);
	if (r < 0)
		return r;
	if (!(fps > 0))
		return fail(rd, RT_EINPUT, "%g: expected frames per second > 0",
			    fps);
	r = read_time_unit(rd, root, fps);
	if (r < 0)
		return r;
	arr = member(rd, root, "$", "curves");
	if (!json_is_array(arr))
		return fail(rd, RT_EINPUT, "%s: expected an array of curves",
			    arr ? rt_json_type_name(arr) : "missing");
	n = json_array_size(arr);
	if (n > RT_CURVES_MAX_CURVES)
		return fail(rd, RT_ETOOBIG, "%zu curves, more than the limit of %d",
			    n, RT_CURVES_MAX_CURVES);
	curves = calloc(n ? n : 1, sizeof(*curves));
	if (!curves)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++) {
		r = read_curve(rd, json_array_get(arr, i), i, &curves[i]);
		if (r < 0) {
			free_curves(curves, i + 1);
			return r;
		}
	}
	*ret = (struct rt_curveset){ .fps = fps, .curves = curves, .n = n };
	return 0;
}

/* jansson refuses NaN/Infinity literals as "invalid token" and huge
 * numbers as overflow; both mean a non-finite number was written. */
static int syntax_code(const json_error_t *je, const char *text, size_t len)
{
	size_t pos = je->position > 0 ? (size_t)je->position : 0;
	size_t lo = pos > 12 ? pos - 12 : 0, hi = pos + 12 < len ? pos + 12 : len;

	if (json_error_code(je) == json_error_numeric_overflow)
		return RT_ENONFINITE;
	if (json_error_code(je) != json_error_invalid_syntax)
		return RT_EINPUT;
	for (size_t i = lo; i < hi; i++) {
		if ((i + 3 <= len && !strncasecmp(text + i, "nan", 3)) ||
		    (i + 3 <= len && !strncasecmp(text + i, "inf", 3)))
			return RT_ENONFINITE;
	}
	return RT_EINPUT;
}

static void doc_freep(rt_curves_doc **d)
{
	rt_curves_doc_free(*d);
}

int rt_curves_json_parse(const char *text, size_t len, const char *name,
			 struct rt_curveset *ret, rt_curves_doc **ret_doc,
			 struct rt_fmt_err *e)
{
	RT_CLEANUP(json_decrefp) json_t *root = NULL;
	RT_CLEANUP(doc_freep) rt_curves_doc *doc = NULL;
	struct reader rd = { .name = name, .e = e, .frames_per_unit = 1 };
	json_error_t je;
	int r;

	root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
	if (!root) {
		r = syntax_code(&je, text, len);
		rt_fmt_err_set(e, name, je.line > 0 ? (size_t)je.line : 1,
			       je.column > 0 ? (size_t)je.column : 0, "%s%s",
			       je.text,
			       r == RT_ENONFINITE ?
			       " (JSON has no NaN or Infinity: expected a finite number)" :
			       "");
		return r;
	}
	doc = calloc(1, sizeof(*doc));
	if (!doc)
		return -ENOMEM;
	doc->name = strdup(name);
	if (!doc->name)
		return -ENOMEM;
	r = read_root(&rd, root, ret);
	if (r < 0)
		return r;
	doc->root = RT_TAKE_PTR(root);
	doc->frames_per_unit = rd.frames_per_unit;
	if (ret_doc)
		*ret_doc = RT_TAKE_PTR(doc);
	return 0;
}

int rt_curves_json_read(const char *path, struct rt_curveset *ret,
			rt_curves_doc **ret_doc, struct rt_fmt_err *e)
{
	RT_CLEANUP(rt_freep) char *text = NULL;
	size_t len;
	int r;

	r = rt_fmt_slurp_path(path, RT_CURVES_MAX_BYTES, &text, &len, e);
	if (r < 0)
		return r;
	return rt_curves_json_parse(text, len,
				    strcmp(path, "-") ? path : "<stdin>", ret,
				    ret_doc, e);
}

void rt_curves_doc_free(rt_curves_doc *d)
{
	if (!d)
		return;
	json_decref(d->root);
	free(d->name);
	free(d);
}

/* ---- selection ---- */

static const json_t *src_curve(const rt_curves_doc *doc,
			       const struct rt_curve *c)
{
	if (!doc || c->src < 0)
		return NULL;
	return json_array_get(json_object_get(doc->root, "curves"),
			      (size_t)c->src);
}

const char *rt_curves_doc_object(const rt_curves_doc *doc,
				 const struct rt_curve *c)
{
	return json_string_value(json_object_get(src_curve(doc, c), "object"));
}

static int selector_matches(const char *sel, const char *object,
			    const char *name)
{
	size_t lo;

	if (strcmp(sel, name) == 0)
		return 1;
	if (!object)
		return 0;
	lo = strlen(object);
	return strncmp(sel, object, lo) == 0 && sel[lo] == ':' &&
	       strcmp(sel + lo + 1 + (sel[lo + 1] == ' '), name) == 0;
}

static int unknown_selector(const struct rt_curveset *s,
			    const rt_curves_doc *doc, const char *sel,
			    struct rt_fmt_err *e)
{
	char list[360] = "";
	size_t len = 0;

	for (size_t i = 0; i < s->n && len + 8 < sizeof(list); i++) {
		const char *obj = rt_curves_doc_object(doc, &s->curves[i]);
		int w = snprintf(list + len, sizeof(list) - len, "%s'%s%s%s'",
				 i ? ", " : "", obj ? obj : "", obj ? ": " : "",
				 s->curves[i].name);

		if (w < 0 || (size_t)w >= sizeof(list) - len)
			break;
		len += (size_t)w;
	}
	rt_fmt_err_set(e, doc ? doc->name : "curves", 0, 0,
		       "no curve is called '%.80s'; the curves are %s", sel,
		       s->n ? list : "none");
	return RT_EINPUT;
}

int rt_curves_json_select(struct rt_curveset *s, const rt_curves_doc *doc,
			  const char *const *names, size_t n,
			  struct rt_fmt_err *e)
{
	/* Check every selector before changing anything. */
	for (size_t k = 0; k < n; k++) {
		size_t hits = 0;

		for (size_t i = 0; i < s->n; i++)
			hits += (size_t)selector_matches(
				names[k], rt_curves_doc_object(doc, &s->curves[i]),
				s->curves[i].name);
		if (hits == 0)
			return unknown_selector(s, doc, names[k], e);
	}
	for (size_t i = 0; i < s->n; i++) {
		const char *obj = rt_curves_doc_object(doc, &s->curves[i]);

		s->curves[i].retime = n == 0;
		for (size_t k = 0; k < n; k++)
			if (selector_matches(names[k], obj, s->curves[i].name))
				s->curves[i].retime = 1;
	}
	return 0;
}

/* ---- writing ---- */

static json_t *pair_json(double a, double b)
{
	return json_pack("[oo]", rt_json_number(a), rt_json_number(b));
}

/* "interp" to write: an easing family keeps the name its source had. */
static json_t *interp_json(const json_t *src, enum rt_interp interp)
{
	const char *was = json_string_value(json_object_get(src, "interp"));

	if (interp == RT_INTERP_OTHER && was && interp_of(was) == RT_INTERP_OTHER)
		return json_string(was);
	return json_string(rt_interp_name(interp));
}

static json_t *key_json(const json_t *src, const struct rt_key *k,
			double fpu)
{
	json_t *o = src ? json_deep_copy(src) : json_object();

	if (!o)
		return NULL;
	if (json_object_set_new(o, "t", rt_json_number(k->t / fpu)) < 0 ||
	    json_object_set_new(o, "v", rt_json_number(k->v)) < 0 ||
	    json_object_set_new(o, "interp", interp_json(src, k->interp)) < 0 ||
	    json_object_set_new(o, "hl", pair_json(k->hl[0] / fpu, k->hl[1])) < 0 ||
	    json_object_set_new(o, "hl_type",
				json_string(rt_handle_name(k->hl_type))) < 0 ||
	    json_object_set_new(o, "hr", pair_json(k->hr[0] / fpu, k->hr[1])) < 0 ||
	    json_object_set_new(o, "hr_type",
				json_string(rt_handle_name(k->hr_type))) < 0) {
		json_decref(o);
		return NULL;
	}
	return o;
}

static json_t *curve_json(const rt_curves_doc *doc, const struct rt_curve *c)
{
	const json_t *src = src_curve(doc, c);
	const json_t *src_keys = json_object_get(src, "keys");
	double fpu = doc ? doc->frames_per_unit : 1;
	json_t *o = src ? json_copy((json_t *)src) : json_object();
	json_t *keys = json_array();

	if (!o || !keys)
		goto fail;
	for (size_t i = 0; i < c->n_keys; i++) {
		const json_t *sk = c->keys[i].src >= 0 ?
			json_array_get(src_keys, (size_t)c->keys[i].src) : NULL;

		if (json_array_append_new(keys, key_json(sk, &c->keys[i], fpu)) < 0)
			goto fail;
	}
	if (json_object_set_new(o, "name", json_string(c->name ? c->name : "")) < 0)
		goto fail;
	if (json_object_set_new(o, "keys", keys) < 0) {
		keys = NULL;	/* set_new consumed it even on failure */
		goto fail;
	}
	return o;
fail:
	json_decref(keys);
	json_decref(o);
	return NULL;
}

int rt_curves_json_build(const rt_curves_doc *doc, const struct rt_curveset *s,
			 json_t **ret)
{
	RT_CLEANUP(json_decrefp) json_t *root =
		doc ? json_copy(doc->root) : json_object();
	json_t *curves;

	if (!root)
		return -ENOMEM;
	if (json_object_set_new(root, "fps", rt_json_number(s->fps)) < 0)
		return -ENOMEM;
	curves = json_array();
	/* set_new takes curves even when it fails: nothing to free here. */
	if (!curves || json_object_set_new(root, "curves", curves) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < s->n; i++)
		if (json_array_append_new(curves,
					  curve_json(doc, &s->curves[i])) < 0)
			return -ENOMEM;
	*ret = RT_TAKE_PTR(root);
	return 0;
}

int rt_curves_json_write(const char *path, const rt_curves_doc *doc,
			 const struct rt_curveset *s, struct rt_fmt_err *e)
{
	RT_CLEANUP(json_decrefp) json_t *j = NULL;
	int r = rt_curves_json_build(doc, s, &j);

	if (r < 0)
		return r;
	return rt_json_write_path(path, j, 1, e);
}
