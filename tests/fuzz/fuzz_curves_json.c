/* fuzz_curves_json.c: libFuzzer target for formats/curves_json.c, the
 * reader of the curves documents clients send (retimectl --curves, the
 * retime method's params.curves, the Blender add-on), and its writer.
 *
 * The input is the document's text (not NUL-terminated: the reader takes
 * a length). Checks:
 *   - a refusal is one of the codes curves_json.h lists, with a message
 *     that starts with the file's name, and leaves *ret and the document
 *     untouched;
 *   - an accepted set holds what the header promises: fps > 0 and finite,
 *     every curve named with at least one key, keys finite and strictly
 *     increasing (rt_curveset_validate), retime set on every curve;
 *   - selecting every curve, and the first curve by name, succeeds;
 *   - the document written back (rt_curves_json_build, then the daemon's
 *     dump) reads again, to the same curves and keys; in frames (the
 *     default time unit) to the same numbers exactly.
 * Cost: two parses and one write per accepted input. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "base/rt_err.h"
#include "formats/curves_json.h"
#include "fuzz/fuzz.h"

static int documented(int r)
{
	return r == RT_EINPUT || r == RT_ENONFINITE || r == RT_EORDER ||
	       r == RT_ENOKEYS || r == RT_ETOOBIG;
}

static void check_set(const struct rt_curveset *s)
{
	FUZZ_CHECK(isfinite(s->fps) && s->fps > 0);
	FUZZ_CHECK(rt_curveset_validate(s, NULL, NULL) == 0);
	for (size_t i = 0; i < s->n; i++) {
		FUZZ_CHECK(s->curves[i].name && s->curves[i].n_keys >= 1);
		FUZZ_CHECK(s->curves[i].retime == 1);
	}
}

static int same_key(const struct rt_key *a, const struct rt_key *b)
{
	return a->t == b->t && a->v == b->v && a->hl[0] == b->hl[0] &&
	       a->hl[1] == b->hl[1] && a->hr[0] == b->hr[0] &&
	       a->hr[1] == b->hr[1] && a->interp == b->interp &&
	       a->hl_type == b->hl_type && a->hr_type == b->hr_type;
}

/* The written document against the set it came from. */
static void check_written(const struct rt_curveset *s, const json_t *j)
{
	const char *unit = json_string_value(json_object_get(j, "time_unit"));
	int frames = !unit || !strcmp(unit, "frame");
	struct rt_curveset back = { 0 };
	struct rt_fmt_err fe = { 0 };
	char *text = rt_json_dumps(j, 0);

	FUZZ_CHECK(text);
	if (rt_curves_json_parse(text, strlen(text), "written", &back, NULL, &fe) != 0) {
		fprintf(stderr, "fuzz_curves_json: %s\n", fe.msg);
		FUZZ_CHECK(!"the written document reads back");
	}
	FUZZ_CHECK(back.n == s->n && back.fps == s->fps);
	for (size_t i = 0; i < s->n; i++) {
		const struct rt_curve *a = &s->curves[i], *b = &back.curves[i];

		FUZZ_CHECK(!strcmp(a->name, b->name) && a->n_keys == b->n_keys);
		for (size_t k = 0; frames && k < a->n_keys; k++)
			FUZZ_CHECK(same_key(&a->keys[k], &b->keys[k]));
	}
	rt_curveset_clear(&back);
	free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct rt_curveset s = { 0 };
	struct rt_fmt_err fe = { 0 };
	rt_curves_doc *doc = NULL;
	json_t *j = NULL;
	const char *first;
	int r;

	r = rt_curves_json_parse((const char *)data, size, "curves.json", &s,
				 &doc, &fe);
	if (r != 0) {
		FUZZ_CHECK(documented(r));
		FUZZ_CHECK(!strncmp(fe.msg, "curves.json", 11));
		FUZZ_CHECK(s.n == 0 && s.curves == NULL && doc == NULL);
		return 0;
	}
	check_set(&s);
	FUZZ_CHECK(rt_curves_json_select(&s, doc, NULL, 0, &fe) == 0);
	first = s.n ? s.curves[0].name : NULL;
	if (first)
		FUZZ_CHECK(rt_curves_json_select(&s, doc, &first, 1, &fe) == 0);
	FUZZ_CHECK(rt_curves_json_build(doc, &s, &j) == 0);
	check_written(&s, j);
	json_decref(j);
	rt_curves_doc_free(doc);
	rt_curveset_clear(&s);
	return 0;
}
