/* test_formats.c: the format layer. Signal CSV: every error case gives its
 * code and a message naming file and line; the authors' files load with
 * their sample counts. Curves JSON: errors name the JSON path (or line and
 * column for syntax), the shared files round-trip to an equal document and
 * unknown fields survive. Params text, result JSON shapes, number output.
 * Inputs are built in memory; the shared data is found through RT_SHARED
 * and its absence fails the tests that need it. */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "core/curves.h"
#include "formats/curves_json.h"
#include "formats/fmt_common.h"
#include "formats/params_text.h"
#include "formats/result_json.h"
#include "formats/signal_csv.h"
#include "rt_test_data.h"

/* ---- helpers ---- */

static int csv(const char *text, const struct rt_csv_opts *o,
	       struct rt_csv_signal *s, struct rt_fmt_err *e)
{
	return rt_signal_csv_parse(text, strlen(text), "x.csv", o, s, e);
}

/* The parse fails with code; the message starts with where and holds what. */
static void csv_fails(const char *text, const struct rt_csv_opts *o, int code,
		      const char *where, const char *what)
{
	struct rt_csv_signal s = { .n = 12345 };
	struct rt_fmt_err e = { 0 };
	int r = csv(text, o, &s, &e);

	if (r != code)
		fail_msg("code %d (%s), expected %d; msg '%s'", r,
			 rt_strerror(r), code, e.msg);
	if (strncmp(e.msg, where, strlen(where)) != 0)
		fail_msg("message '%s' does not start with '%s'", e.msg, where);
	if (!strstr(e.msg, what))
		fail_msg("message '%s' lacks '%s'", e.msg, what);
	assert_int_equal(s.n, 12345);	/* output untouched on failure */
}

static int curves(const char *text, struct rt_curveset *s, rt_curves_doc **d,
		  struct rt_fmt_err *e)
{
	return rt_curves_json_parse(text, strlen(text), "c.json", s, d, e);
}

static void curves_fail(const char *text, int code, const char *what)
{
	struct rt_curveset s = { .n = 777 };
	struct rt_fmt_err e = { 0 };
	int r = curves(text, &s, NULL, &e);

	if (r != code)
		fail_msg("code %d (%s), expected %d; msg '%s'", r,
			 rt_strerror(r), code, e.msg);
	if (strncmp(e.msg, "c.json:", 7) != 0)
		fail_msg("message '%s' does not name the file", e.msg);
	if (!strstr(e.msg, what))
		fail_msg("message '%s' lacks '%s'", e.msg, what);
	assert_int_equal(s.n, 777);
}

/* A one-curve document around a keys array text. */
static char *doc_with_keys(const char *keys)
{
	static char buf[4096];

	snprintf(buf, sizeof(buf),
		 "{\"fps\": 24, \"curves\": [{\"name\": \"x\", \"keys\": %s}]}",
		 keys);
	return buf;
}

/* ---- signal CSV ---- */

static void csv_basic(void **state)
{
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(csv("t,s\n0,1\n0.5,2\n1,3\n", NULL, &s, &e), 0);
	assert_int_equal(s.n, 3);
	assert_true(s.t_s[1] == 0.5 && s.v[2] == 3);
	assert_int_equal(s.from_frame, 0);
	rt_csv_signal_clear(&s);
}

static void csv_tolerates_comments_blanks_spaces_crlf_bom(void **state)
{
	const char *text =
		"\xEF\xBB\xBF# made by hand\r\n"
		"  frame , t ,  s \r\n"
		"# a comment between rows\n"
		"\r\n"
		" 1 ,\t0.1 , -2.5 \r\n"
		"   # indented comment\n"
		"2,0.2,3e-1\n"
		"3 , 0.3, 4"; /* no final newline, as the shared files */
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(csv(text, NULL, &s, &e), 0);
	assert_int_equal(s.n, 3);
	assert_true(s.t_s[0] == 0.1 && s.v[0] == -2.5);
	assert_true(s.v[1] == 0.3 && s.t_s[2] == 0.3 && s.v[2] == 4);
	rt_csv_signal_clear(&s);
}

static void csv_quoted_header_names(void **state)
{
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(csv("\"t\",\"s\"\n0,1\n1,2\n", NULL, &s, &e), 0);
	assert_int_equal(s.n, 2);
	rt_csv_signal_clear(&s);
}

static void csv_frame_column_with_rate(void **state)
{
	struct rt_csv_opts o = { .frame_rate_hz = 50 };
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(csv("frame,s\n10,1\n11,2\n13,3\n", &o, &s, &e), 0);
	assert_int_equal(s.n, 3);
	assert_true(s.from_frame);
	assert_true(fabs(s.t_s[0] - 0.2) < 1e-15 &&
		    fabs(s.t_s[2] - 0.26) < 1e-15);
	rt_csv_signal_clear(&s);
	/* t wins over frame when both exist. */
	assert_int_equal(csv("frame,t,s\n10,0,1\n11,1,2\n", &o, &s, &e), 0);
	assert_true(s.t_s[1] == 1 && !s.from_frame);
	rt_csv_signal_clear(&s);
	csv_fails("frame,s\n10,1\n11,2\n", NULL, RT_EINPUT, "x.csv:1: ",
		  "--rate");
	csv_fails("frame,s\n10,1\n10,2\n", &o, RT_EORDER, "x.csv:3: ",
		  "frame 10 repeats line 2");
	o.frame_rate_hz = -1;
	csv_fails("frame,s\n10,1\n11,2\n", &o, -EINVAL, "x.csv: ",
		  "frame rate");
}

static void csv_named_column(void **state)
{
	struct rt_csv_opts o = { .column = "vy" };
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(csv("t,vx,vy\n0,1,7\n1,2,8\n", &o, &s, &e), 0);
	assert_true(s.v[0] == 7 && s.v[1] == 8);
	rt_csv_signal_clear(&s);
	/* Other columns need not be numbers. */
	assert_int_equal(csv("t,label,vy\n0,a,7\n1,b c,8\n", &o, &s, &e), 0);
	rt_csv_signal_clear(&s);
}

static void csv_missing_columns_list_what_was_found(void **state)
{
	struct rt_csv_opts o = { .column = "vz" };

	(void)state;
	csv_fails("# c\nt,vx,vy\n0,1,2\n1,2,3\n", &o, RT_EINPUT, "x.csv:2: ",
		  "no value column 'vz' (choose one with --column NAME); found columns 't', 'vx', 'vy'");
	csv_fails("time,s\n0,1\n1,2\n", NULL, RT_EINPUT, "x.csv:1: ",
		  "found columns 'time', 's'");
	csv_fails("0,1\n1,2\n", NULL, RT_EINPUT, "x.csv:1: ",
		  "header line missing");
	csv_fails("t,s,s\n0,1,1\n1,2,2\n", NULL, RT_EINPUT, "x.csv:1: ",
		  "column 's' appears twice");
}

static void csv_bad_cells(void **state)
{
	(void)state;
	csv_fails("t,s\n0,1\n0.1,abc\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "column 's': expected a number, found 'abc'");
	csv_fails("t,s\n0,1\n0.1x,2\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "column 't': expected a number, found '0.1x'");
	csv_fails("t,s\n0,1\n0.1,\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "empty cell in column 's'");
	csv_fails("t,s\n0,1\n0.1,NaN\n0.2,1\n", NULL, RT_ENONFINITE,
		  "x.csv:3: ", "is NaN");
	csv_fails("t,s\n0,1\n0.1,-inf\n", NULL, RT_ENONFINITE, "x.csv:3: ",
		  "'-inf' is infinite");
	csv_fails("t,s\n0,1\n1e999,1\n", NULL, RT_ENONFINITE, "x.csv:3: ",
		  "'1e999' is infinite or too large");
	csv_fails("t,s\n0,1\n0.1,1,2\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "3 fields, expected 2 as in the header (line 1)");
	csv_fails("t,s,u\n0,1,1\n0.1,1\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "2 fields, expected 3");
}

static void csv_nul_byte(void **state)
{
	static const char text[] = "t,s\n0,1\n0.1,\0001\n0.2,1\n";
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(rt_signal_csv_parse(text, sizeof(text) - 1, "x.csv",
					     NULL, &s, &e),
			 RT_EINPUT);
	assert_non_null(strstr(e.msg, "x.csv:3: NUL byte"));
}

static void csv_empty_short_and_only_comments(void **state)
{
	(void)state;
	csv_fails("", NULL, RT_EINPUT, "x.csv:1: ", "empty file");
	csv_fails("# a\n# b\n\n", NULL, RT_EINPUT, "x.csv:3: ",
		  "only comments: expected a header line");
	csv_fails("# a\nt,s\n# b\n", NULL, RT_ESHORT, "x.csv:2: ",
		  "no data rows");
	csv_fails("t,s\n\n0.5,1\n", NULL, RT_ESHORT, "x.csv:3: ",
		  "only one sample");
}

static void csv_order(void **state)
{
	(void)state;
	csv_fails("t,s\n0,1\n0.2,1\n0.1,1\n", NULL, RT_EORDER, "x.csv:4: ",
		  "time 0.1 is before 0.2 on line 3");
	csv_fails("t,s\n0,1\n# c\n0,1\n", NULL, RT_EORDER, "x.csv:4: ",
		  "time 0 repeats line 2's");
}

static void csv_limits(void **state)
{
	size_t n = RT_CSV_MAX_LINE + 10;
	char *text = malloc(n + 32);

	(void)state;
	strcpy(text, "t,s\n0,");
	memset(text + 6, '1', n);
	strcpy(text + 6 + n, "\n");
	csv_fails(text, NULL, RT_ETOOBIG, "x.csv:2: ", "byte limit");
	free(text);
}

static void csv_read_missing_file(void **state)
{
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(rt_signal_csv_read("/nonexistent/q.csv", NULL, &s, &e),
			 -ENOENT);
	assert_non_null(strstr(e.msg, "/nonexistent/q.csv: cannot open"));
}

struct scene_counts {
	const char	*scene;
	const char	*ref;
	const char	*new_;
	size_t		n_ref;
	size_t		n_new;
};

static const struct scene_counts scenes[] = {
	{ "bouncing_ball_retiming", "ref.csv", "new.csv", 172, 184 },
	{ "bouncing_ball_samenumber", "ref.csv", "new.csv", 519, 803 },
	{ "semantic_ball", "ref.csv", "new.csv", 269, 376 },
	{ "bouncing_ball_x2", "ref.csv", "new.csv", 289, 144 },
	{ "bouncing_ball_plus1_pretty", "ref.csv", "new.csv", 519, 901 },
};

static void check_shared_csv(const char *scene, const char *file, size_t n)
{
	struct rt_csv_signal s = { 0 };
	struct rt_fmt_err e = { 0 };
	double rate;

	if (rt_signal_csv_read(rt_test_pair_file(scene, file), NULL, &s, &e))
		fail_msg("%s", e.msg);
	if (s.n != n)
		fail_msg("%s/%s: %zu samples, expected %zu", scene, file, s.n, n);
	assert_true(fabs(s.t_s[0] - 0.016683) < 1e-9);
	assert_int_equal(rt_signal_validate(s.t_s, s.v, s.n, NULL), 0);
	assert_int_equal(rt_signal_rate(s.t_s, s.n, &rate), 0);
	assert_true(fabs(rate - 59.94) < 0.05);
	rt_csv_signal_clear(&s);
}

static void csv_shared_pairs_load(void **state)
{
	(void)state;
	for (size_t i = 0; i < sizeof(scenes) / sizeof(scenes[0]); i++) {
		check_shared_csv(scenes[i].scene, scenes[i].ref, scenes[i].n_ref);
		check_shared_csv(scenes[i].scene, scenes[i].new_,
				 scenes[i].n_new);
	}
}

/* ---- curves JSON ---- */

static void curves_minimal_defaults(void **state)
{
	struct rt_curveset s = { 0 };
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_int_equal(curves(doc_with_keys("[{\"t\":1,\"v\":2},"
					      "{\"t\":5,\"v\":3,\"interp\":\"CONSTANT\","
					      "\"hl_type\":\"Auto_Clamped\"},"
					      "{\"t\":7,\"v\":3,\"interp\":\"elastic\"}]"),
				&s, NULL, &e),
			 0);
	assert_int_equal(s.n, 1);
	assert_true(s.fps == 24);
	assert_string_equal(s.curves[0].name, "x");
	assert_int_equal(s.curves[0].n_keys, 3);
	assert_int_equal(s.curves[0].retime, 1);
	assert_int_equal(s.curves[0].src, 0);
	{
		const struct rt_key *k = s.curves[0].keys;

		assert_int_equal(k[0].interp, RT_INTERP_BEZIER);
		assert_true(k[0].hl[0] == 1 && k[0].hl[1] == 2 &&
			    k[0].hr[0] == 1 && k[0].hr[1] == 2);
		assert_int_equal(k[0].hl_type, RT_HANDLE_FREE);
		assert_int_equal(k[1].interp, RT_INTERP_CONSTANT);
		assert_int_equal(k[1].hl_type, RT_HANDLE_AUTO_CLAMPED);
		assert_int_equal(k[2].interp, RT_INTERP_OTHER);
		assert_int_equal(k[2].src, 2);
	}
	rt_curveset_clear(&s);
}

static void curves_seconds_convert_both_ways(void **state)
{
	const char *text =
		"{\"fps\": 24, \"time_unit\": \"second\", \"curves\": [{\"name\": \"x\","
		" \"keys\": [{\"t\": 0.5, \"v\": 1, \"hl\": [0.25, 1], \"hr\": [0.75, 1]},"
		" {\"t\": 1, \"v\": 0}]}]}";
	struct rt_curveset s = { 0 };
	rt_curves_doc *d = NULL;
	struct rt_fmt_err e = { 0 };
	json_t *out, *k0;

	(void)state;
	assert_int_equal(curves(text, &s, &d, &e), 0);
	assert_true(s.curves[0].keys[0].t == 12 && s.curves[0].keys[1].t == 24);
	assert_true(s.curves[0].keys[0].hl[0] == 6 &&
		    s.curves[0].keys[0].hr[0] == 18);
	assert_int_equal(rt_curves_json_build(d, &s, &out), 0);
	k0 = json_array_get(json_object_get(json_array_get(
		json_object_get(out, "curves"), 0), "keys"), 0);
	assert_true(json_number_value(json_object_get(k0, "t")) == 0.5);
	assert_true(json_number_value(json_array_get(json_object_get(k0, "hl"),
						     0)) == 0.25);
	assert_string_equal(json_string_value(json_object_get(out, "time_unit")),
			    "second");
	json_decref(out);
	rt_curves_doc_free(d);
	rt_curveset_clear(&s);
}

/* Seconds times fps may overflow a double: refused at the key, as a
 * number too large. The reader used to return infinite frames, against
 * curves.h's finite keys, and two such keys came out as "not after" one
 * another (found by fuzz_curves_json). */
static void curves_seconds_past_the_frames_are_refused(void **state)
{
	(void)state;
	curves_fail("{\"fps\": 1e300, \"time_unit\": \"second\", \"curves\": "
		    "[{\"name\": \"x\", \"keys\": [{\"t\": 1e10, \"v\": 0}]}]}",
		    RT_ENONFINITE, "c.json: $.curves[0].keys[0].t: 10000000000 seconds is past");
	curves_fail("{\"fps\": 1e300, \"time_unit\": \"second\", \"curves\": "
		    "[{\"name\": \"x\", \"keys\": [{\"t\": 1e-300, \"v\": 0, "
		    "\"hr\": [1e10, 0]}]}]}",
		    RT_ENONFINITE, "$.curves[0].keys[0].hr: 10000000000 seconds is past");
}

static void curves_errors_name_the_path(void **state)
{
	(void)state;
	curves_fail("[1]", RT_EINPUT, "c.json: $: expected an object");
	curves_fail("{\"curves\": []}", RT_EINPUT,
		    "$.fps: missing: expected a number");
	curves_fail("{\"fps\": \"24\", \"curves\": []}", RT_EINPUT,
		    "$.fps: expected a number, found a string");
	curves_fail("{\"fps\": -1, \"curves\": []}", RT_EINPUT,
		    "$.fps: -1: expected frames per second > 0");
	curves_fail("{\"fps\": 24}", RT_EINPUT,
		    "$.curves: missing: expected an array of curves");
	curves_fail("{\"fps\": 24, \"time_unit\": \"ms\", \"curves\": []}",
		    RT_EINPUT, "$.time_unit: 'ms' is not a time unit");
	curves_fail("{\"fps\": 24, \"curves\": [3]}", RT_EINPUT,
		    "$.curves[0]: expected a curve object, found an integer");
	curves_fail("{\"fps\": 24, \"curves\": [{\"keys\": []}]}", RT_EINPUT,
		    "$.curves[0].name: missing: expected a string");
	curves_fail("{\"fps\": 24, \"curves\": [{\"name\": \"x\"}]}", RT_EINPUT,
		    "$.curves[0].keys: missing");
	curves_fail(doc_with_keys("[]"), RT_ENOKEYS,
		    "c.json: $.curves[0].keys: empty: expected at least one key");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0}, {\"t\": \"2\", \"v\": 0}]"),
		    RT_EINPUT,
		    "c.json: $.curves[0].keys[1].t: expected a number, found a string");
	curves_fail(doc_with_keys("[{\"t\": 1}]"), RT_EINPUT,
		    "$.curves[0].keys[0].v: missing: expected a number");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0, \"hl\": [1]}]"),
		    RT_EINPUT, "$.curves[0].keys[0].hl: expected [time, value]");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0, \"hr\": null}]"),
		    RT_EINPUT, "$.curves[0].keys[0].hr: expected [time, value]");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0, \"hr_type\": \"smooth\"}]"),
		    RT_EINPUT,
		    "$.curves[0].keys[0].hr_type: 'smooth' is not a handle type");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0, \"interp\": 3}]"),
		    RT_EINPUT, "$.curves[0].keys[0].interp: expected a string");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0}, {\"t\": 3, \"v\": 0},"
				  " {\"t\": 2, \"v\": 0}]"),
		    RT_EORDER,
		    "$.curves[0].keys[2].t: 2 is not after keys[1].t = 3");
	curves_fail(doc_with_keys("[{\"t\": 1, \"v\": 0}, {\"t\": 1, \"v\": 0}]"),
		    RT_EORDER, "$.curves[0].keys[1].t: 1 is not after");
}

static void curves_syntax_errors_give_line_and_column(void **state)
{
	(void)state;
	curves_fail("{\"fps\": 24,\n \"curves\": [\n  {\"name\": \"x\", \"keys\":"
		    " [{\"t\": NaN, \"v\": 0}]}]}",
		    RT_ENONFINITE, "c.json:3:");
	curves_fail("{\"fps\": 24,\n \"curves\": [{\"name\": \"x\", \"keys\":"
		    " [{\"t\": 0, \"v\": -Infinity}]}]}",
		    RT_ENONFINITE, "JSON has no NaN or Infinity");
	curves_fail("{\"fps\": 1e999, \"curves\": []}", RT_ENONFINITE,
		    "c.json:1:");
	curves_fail("{\"fps\": 24,\n \"curves\": [}", RT_EINPUT, "c.json:2:");
	curves_fail("", RT_EINPUT, "c.json:1:");
	curves_fail("{\"fps\": 24, \"fps\": 25, \"curves\": []}", RT_EINPUT,
		    "duplicate object key");
}

static const char unknown_doc[] =
	"{\"fps\": 24, \"meta\": {\"by\": \"hand\", \"n\": [1, 2]},\n"
	" \"curves\": [{\"name\": \"x\", \"object\": \"Ball\", \"color\": \"red\",\n"
	"   \"keys\": [{\"t\": 1, \"v\": 2, \"interp\": \"sine\", \"easing\": \"ease_in\","
	" \"type\": \"breakdown\", \"custom\": {\"a\": [true, null]}},\n"
	"            {\"t\": 4, \"v\": 0.1, \"hl\": [3, 0.1], \"hr\": [5, 0.1],"
	" \"hl_type\": \"aligned\", \"hr_type\": \"aligned\"}]},\n"
	"  {\"name\": \"y\", \"keys\": [{\"t\": 0, \"v\": 0}]}]}";

static void curves_round_trip_keeps_unknown_fields(void **state)
{
	struct rt_curveset s = { 0 };
	rt_curves_doc *d = NULL;
	struct rt_fmt_err e = { 0 };
	json_t *out, *c0, *k0, *k1, *k2;
	struct rt_key *nk;

	(void)state;
	assert_int_equal(curves(unknown_doc, &s, &d, &e), 0);
	assert_string_equal(rt_curves_doc_object(d, &s.curves[0]), "Ball");
	assert_null(rt_curves_doc_object(d, &s.curves[1]));
	/* Move the keys and add a fresh one (src -1) after them. */
	nk = realloc(s.curves[0].keys, 3 * sizeof(*nk));
	assert_non_null(nk);
	s.curves[0].keys = nk;
	nk[0].t = 2;
	nk[1].t = 6;
	nk[1].hl[0] = 5.5;
	nk[2] = (struct rt_key){ .t = 9, .v = 1, .hl = { 9, 1 }, .hr = { 9, 1 },
				 .interp = RT_INTERP_LINEAR, .src = -1 };
	s.curves[0].n_keys = 3;
	assert_int_equal(rt_curves_json_build(d, &s, &out), 0);

	assert_non_null(json_object_get(out, "meta"));
	assert_int_equal(json_integer_value(json_array_get(json_object_get(
		json_object_get(out, "meta"), "n"), 1)), 2);
	c0 = json_array_get(json_object_get(out, "curves"), 0);
	assert_string_equal(json_string_value(json_object_get(c0, "color")), "red");
	assert_string_equal(json_string_value(json_object_get(c0, "object")), "Ball");
	k0 = json_array_get(json_object_get(c0, "keys"), 0);
	k1 = json_array_get(json_object_get(c0, "keys"), 1);
	k2 = json_array_get(json_object_get(c0, "keys"), 2);
	assert_true(json_number_value(json_object_get(k0, "t")) == 2);
	assert_string_equal(json_string_value(json_object_get(k0, "interp")), "sine");
	assert_string_equal(json_string_value(json_object_get(k0, "easing")), "ease_in");
	assert_string_equal(json_string_value(json_object_get(k0, "type")), "breakdown");
	assert_true(json_is_true(json_array_get(json_object_get(json_object_get(
		k0, "custom"), "a"), 0)));
	assert_true(json_number_value(json_object_get(k1, "t")) == 6);
	assert_true(json_number_value(json_array_get(json_object_get(k1, "hl"),
						     0)) == 5.5);
	assert_string_equal(json_string_value(json_object_get(k1, "hl_type")), "aligned");
	/* The fresh key has only our fields. */
	assert_int_equal(json_object_size(k2), 7);
	assert_string_equal(json_string_value(json_object_get(k2, "interp")), "linear");
	json_decref(out);
	rt_curves_doc_free(d);
	rt_curveset_clear(&s);
}

static void curves_write_and_read_back(void **state)
{
	char path[] = "/tmp/rt-test-formats-XXXXXX";
	int fd = mkstemp(path);
	struct rt_curveset s = { 0 }, t = { 0 };
	rt_curves_doc *d = NULL, *d2 = NULL;
	struct rt_fmt_err e = { 0 };

	(void)state;
	assert_true(fd >= 0);
	close(fd);
	assert_int_equal(curves(unknown_doc, &s, &d, &e), 0);
	if (rt_curves_json_write(path, d, &s, &e) != 0)
		fail_msg("%s", e.msg);
	if (rt_curves_json_read(path, &t, &d2, &e) != 0)
		fail_msg("%s", e.msg);
	assert_int_equal(t.n, 2);
	assert_int_equal(t.curves[0].n_keys, 2);
	assert_true(t.curves[0].keys[1].v == 0.1);
	assert_string_equal(rt_curves_doc_object(d2, &t.curves[0]), "Ball");
	unlink(path);
	rt_curves_doc_free(d);
	rt_curves_doc_free(d2);
	rt_curveset_clear(&s);
	rt_curveset_clear(&t);
}

static void curves_select(void **state)
{
	struct rt_curveset s = { 0 };
	rt_curves_doc *d = NULL;
	struct rt_fmt_err e = { 0 };
	const char *by_name[] = { "y" };
	const char *by_object[] = { "Ball: x" };
	const char *bad[] = { "x", "z" };

	(void)state;
	assert_int_equal(curves(unknown_doc, &s, &d, &e), 0);
	assert_int_equal(rt_curves_json_select(&s, d, by_name, 1, &e), 0);
	assert_true(!s.curves[0].retime && s.curves[1].retime);
	assert_int_equal(rt_curves_json_select(&s, d, by_object, 1, &e), 0);
	assert_true(s.curves[0].retime && !s.curves[1].retime);
	assert_int_equal(rt_curves_json_select(&s, d, bad, 2, &e), RT_EINPUT);
	assert_non_null(strstr(e.msg, "no curve is called 'z'; the curves are 'Ball: x', 'y'"));
	assert_true(s.curves[0].retime && !s.curves[1].retime); /* untouched */
	assert_int_equal(rt_curves_json_select(&s, d, NULL, 0, &e), 0);
	assert_true(s.curves[0].retime && s.curves[1].retime);
	rt_curves_doc_free(d);
	rt_curveset_clear(&s);
}

struct curve_counts {
	const char	*scene;
	size_t		n_curves;
	size_t		n_keys0;
};

static void curves_shared_files_round_trip_equal(void **state)
{
	static const struct curve_counts cc[] = {
		{ "bouncing_ball_retiming", 1, 16 },
		{ "bouncing_ball_samenumber", 1, 9 },
		{ "semantic_ball", 2, 8 },
		{ "bouncing_ball_plus1_pretty", 6, 1 },
	};

	(void)state;
	for (size_t i = 0; i < sizeof(cc) / sizeof(cc[0]); i++) {
		const char *path = rt_test_pair_file(cc[i].scene, "curves.json");
		struct rt_curveset s = { 0 };
		rt_curves_doc *d = NULL;
		struct rt_fmt_err e = { 0 };
		json_error_t je;
		json_t *orig, *out;
		char *text;

		if (rt_curves_json_read(path, &s, &d, &e) != 0)
			fail_msg("%s", e.msg);
		assert_int_equal(s.n, cc[i].n_curves);
		assert_int_equal(s.curves[0].n_keys, cc[i].n_keys0);
		assert_true(fabs(s.fps - 59.94005994005994) < 1e-12);
		assert_int_equal(rt_curveset_validate(&s, NULL, NULL), 0);
		assert_int_equal(rt_curves_json_build(d, &s, &out), 0);
		orig = json_load_file(path, 0, &je);
		assert_non_null(orig);
		if (!json_equal(orig, out))
			fail_msg("%s: rebuilt document differs", cc[i].scene);
		/* And through text, with the shortest number forms. */
		text = rt_json_dumps(out, 1);
		json_decref(out);
		out = json_loads(text, 0, &je);
		assert_non_null(out);
		assert_true(json_equal(orig, out));
		free(text);
		json_decref(out);
		json_decref(orig);
		rt_curves_doc_free(d);
		rt_curveset_clear(&s);
	}
}

/* ---- JSON output ---- */

static void json_numbers_shortest_and_exact(void **state)
{
	json_t *a = json_pack("[f,f,f,f,f,i,s]", 0.1, 5.0, 1.0 / 3, 1e-300,
			      1.697605848312378, 7, "-1.5e3 \"q\" 0.10");
	char *s = rt_json_dumps(a, 0);
	json_error_t je;
	json_t *b;

	(void)state;
	assert_string_equal(s, "[0.1,5.0,0.3333333333333333,1e-300,"
			       "1.697605848312378,7,\"-1.5e3 \\\"q\\\" 0.10\"]");
	b = json_loads(s, 0, &je);
	assert_true(json_equal(a, b));
	free(s);
	json_decref(a);
	json_decref(b);
	a = json_pack("[o]", rt_json_number(NAN));
	s = rt_json_dumps(a, 0);
	assert_string_equal(s, "[null]");
	free(s);
	json_decref(a);
}

/* ---- params ---- */

static void params_text(void **state)
{
	struct rt_params p, q;
	struct rt_fmt_err e = { 0 };
	char buf[64];
	json_t *j;
	size_t n = 0;

	(void)state;
	rt_params_default(&p);
	assert_int_equal(rt_params_set_kv(&p, "delta_e_min=2.5", &e), 0);
	assert_true(p.delta_e_min == 2.5);
	assert_int_equal(rt_params_set_kv(&p, "band_radius=120", &e), 0);
	assert_int_equal(p.band_radius, 120);
	assert_int_equal(rt_params_set_kv(&p, "fix_counts=false", &e), 0);
	assert_int_equal(p.fix_counts, 0);
	assert_int_equal(rt_params_set_kv(&p, "handle_mode=time_only", &e), 0);
	assert_int_equal(p.handle_mode, RT_HANDLES_TIME_ONLY);
	assert_int_equal(rt_params_set_kv(&p, "snap_max_frames=3", &e), 0);
	assert_int_equal(rt_params_set_kv(&p, "snap_max_frames=inf", &e), 0);
	assert_true(isinf(p.snap_max_frames));
	q = p;
	assert_int_equal(rt_params_set_kv(&p, "delta_e_min=inf", &e), RT_EINPUT);
	assert_non_null(strstr(e.msg, "delta_e_min: 'inf' is not valid"));
	assert_int_equal(rt_params_set_kv(&p, "delta_e_min=-1", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "band_radius=-3", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "band_radius=0", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "max_rounds=2x", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "fix_counts=2", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "handle_mode=sideways", &e), RT_EINPUT);
	assert_int_equal(rt_params_set_kv(&p, "bogus=1", &e), RT_EINPUT);
	assert_non_null(strstr(e.msg, "unknown parameter 'bogus'"));
	assert_non_null(strstr(e.msg, "regularization"));
	assert_int_equal(rt_params_set_kv(&p, "regularization", &e), RT_EINPUT);
	assert_non_null(strstr(e.msg, "expected NAME=VALUE"));
	assert_memory_equal(&p, &q, sizeof(p));	/* failures change nothing */
	assert_int_equal(rt_params_get(&p, "handle_mode", buf, sizeof(buf)), 0);
	assert_string_equal(buf, "time_only");
	while (rt_param_info_at(n))
		n++;
	assert_int_equal(n, 60);	/* every field of struct rt_params */
	/* The unknown-name messages list them all, never a cut list. */
	{
		char names[RT_PARAMS_NAMES_MAX];

		assert_int_equal(rt_params_names(names, sizeof(names)), 0);
		assert_non_null(strstr(names, "hyp_trust_de"));
	}
	j = rt_params_json(&p);
	assert_int_equal(json_object_size(j), n);
	assert_string_equal(json_string_value(json_object_get(j, "snap_max_frames")),
			    "inf");
	json_decref(j);
}

/* ---- result JSON ---- */

static void keys_are(const json_t *o, const char *const *keys, size_t n)
{
	assert_int_equal(json_object_size(o), n);
	for (size_t i = 0; i < n; i++)
		if (!json_object_get(o, keys[i]))
			fail_msg("missing key '%s'", keys[i]);
}

static void result_corr_shape(void **state)
{
	struct rt_match pairs[2] = {
		{ .ref_index = 10, .new_index = 12, .ref_t_s = 0.2, .new_t_s = 0.25,
		  .delta_e = 5.5, .area_pct = 0.01 },
		{ .ref_index = 40, .new_index = 50, .ref_t_s = 0.7, .new_t_s = 0.9,
		  .delta_e = 9, .area_pct = 0.02 },
	};
	struct rt_edit edits[1] = { { RT_EDIT_REPEAT, 0.2, 0.7 } };
	struct rt_unmatched um[2] = {
		{ .take = RT_TAKE_NEW, .t_s = 1.5, .edit = 0, .cost = 6,
		  .margin = 0.05 },
		{ .take = RT_TAKE_REF, .t_s = 0.1, .edit = SIZE_MAX,
		  .margin = INFINITY },
	};
	struct rt_corr c = { .pairs = pairs, .n_pairs = 2, .edits = edits,
			     .n_edits = 1, .unmatched = um, .n_unmatched = 2,
			     .dtw_cost = 12.5, .n_ref = 100, .n_new = 120,
			     .warnings = RT_CORR_WARN_COUNTS | RT_CORR_WARN_CLOSE,
			     .n_hyp_close = 1 };
	static const char *const top[] = { "pairs", "unmatched", "dtw_cost",
					   "n_ref", "n_new", "warnings" };
	static const char *const pk[] = { "ref_t", "new_t", "ref_index",
					  "new_index", "delta_e", "area_pct",
					  "de_margin", "rescued" };
	static const char *const uk[] = { "take", "t", "action", "height",
					  "margin" };
	json_t *j, *u, *w;

	(void)state;
	assert_int_equal(rt_result_corr_json(&c, &j), 0);
	keys_are(j, top, 6);
	keys_are(json_array_get(json_object_get(j, "pairs"), 1), pk, 8);
	assert_int_equal(json_integer_value(json_object_get(json_array_get(
		json_object_get(j, "pairs"), 1), "new_index")), 50);
	u = json_object_get(j, "unmatched");
	keys_are(json_array_get(u, 0), uk, 5);
	assert_true(json_real_value(json_object_get(json_array_get(u, 0),
						    "margin")) == 0.05);
	assert_string_equal(json_string_value(json_object_get(json_array_get(u, 1),
							      "margin")), "inf");
	w = json_object_get(j, "warnings");
	assert_int_equal(json_array_size(w), 2);
	assert_non_null(strstr(json_string_value(json_array_get(w, 0)),
			       "1 only in the reference, 1 only in the new take"));
	assert_non_null(strstr(json_string_value(json_array_get(w, 1)),
			       "within 10 %"));
	assert_string_equal(json_string_value(json_object_get(json_array_get(u, 0),
							      "take")), "new");
	assert_string_equal(json_string_value(json_object_get(json_array_get(u, 0),
							      "action")),
			    "segment repeated");
	assert_string_equal(json_string_value(json_object_get(json_array_get(u, 1),
							      "action")), "none");
	assert_int_equal(json_integer_value(json_object_get(j, "n_new")), 120);
	json_decref(j);
	edits[0].kind = RT_EDIT_CROP_BEFORE;
	assert_string_equal(rt_unmatched_action(&c, &um[0]), "cropped");
	edits[0].kind = RT_EDIT_REMOVE;
	assert_string_equal(rt_unmatched_action(&c, &um[0]), "segment removed");
}

static void result_retime_document(void **state)
{
	struct rt_curveset s = { 0 };
	rt_curves_doc *d = NULL;
	struct rt_fmt_err e = { 0 };
	struct rt_match pairs[1] = { { .ref_index = 10, .new_index = 12,
				       .ref_t_s = 0.5, .new_t_s = 1.0,
				       .delta_e = 5, .area_pct = 0.01 } };
	struct rt_corr c = { .pairs = pairs, .n_pairs = 1, .dtw_cost = 3,
			     .n_ref = 30, .n_new = 40 };
	struct rt_frame_pair warp[2] = { { 2, 3 }, { 4, 8 } };
	int snapped[2] = { 1, 0 };
	double left[2] = { 1, 2.5 }, right[2] = { 2.5, 1 };
	struct rt_retime_out out = { .warp = warp, .snapped = snapped,
				     .lambda_left = left, .lambda_right = right,
				     .n = 2 };
	struct rt_params p;
	struct rt_retime_report rep = { .corr = &c, .out = &out, .params = &p,
					.ref_frame_at_t0 = 1,
					.new_frame_at_t0 = 2 };
	json_t *j, *m;
	struct rt_curveset back = { 0 };
	char *text;

	(void)state;
	rt_params_default(&p);
	assert_int_equal(curves(unknown_doc, &s, &d, &e), 0);
	out.curves = s;
	assert_int_equal(rt_result_retime_json(d, &rep, &j), 0);
	assert_non_null(json_object_get(j, "meta"));	/* still a curves doc */
	m = json_array_get(json_object_get(j, "matches"), 0);
	assert_true(json_number_value(json_object_get(m, "ref_frame")) == 13);
	assert_true(json_number_value(json_object_get(m, "new_frame")) == 26);
	assert_int_equal(json_array_size(json_object_get(j, "warp")), 2);
	assert_true(json_is_true(json_object_get(json_array_get(
		json_object_get(j, "warp"), 0), "snapped")));
	assert_true(json_number_value(json_array_get(json_object_get(json_object_get(
		j, "tangent_scales"), "left"), 1)) == 2.5);
	assert_non_null(json_object_get(j, "edits"));
	assert_non_null(json_object_get(j, "unmatched"));
	assert_non_null(json_object_get(j, "params"));
	/* It reads back as curves. */
	text = rt_json_dumps(j, 1);
	assert_int_equal(curves(text, &back, NULL, &e), 0);
	assert_int_equal(back.n, 2);
	free(text);
	json_decref(j);
	rt_curveset_clear(&back);
	rt_curves_doc_free(d);
	rt_curveset_clear(&s);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(csv_basic),
		cmocka_unit_test(csv_tolerates_comments_blanks_spaces_crlf_bom),
		cmocka_unit_test(csv_quoted_header_names),
		cmocka_unit_test(csv_frame_column_with_rate),
		cmocka_unit_test(csv_named_column),
		cmocka_unit_test(csv_missing_columns_list_what_was_found),
		cmocka_unit_test(csv_bad_cells),
		cmocka_unit_test(csv_nul_byte),
		cmocka_unit_test(csv_empty_short_and_only_comments),
		cmocka_unit_test(csv_order),
		cmocka_unit_test(csv_limits),
		cmocka_unit_test(csv_read_missing_file),
		cmocka_unit_test(csv_shared_pairs_load),
		cmocka_unit_test(curves_minimal_defaults),
		cmocka_unit_test(curves_seconds_convert_both_ways),
		cmocka_unit_test(curves_seconds_past_the_frames_are_refused),
		cmocka_unit_test(curves_errors_name_the_path),
		cmocka_unit_test(curves_syntax_errors_give_line_and_column),
		cmocka_unit_test(curves_round_trip_keeps_unknown_fields),
		cmocka_unit_test(curves_write_and_read_back),
		cmocka_unit_test(curves_select),
		cmocka_unit_test(curves_shared_files_round_trip_equal),
		cmocka_unit_test(json_numbers_shortest_and_exact),
		cmocka_unit_test(params_text),
		cmocka_unit_test(result_corr_shape),
		cmocka_unit_test(result_retime_document),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
