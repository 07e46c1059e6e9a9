/* curves_json.h: keyframed curves as JSON (docs/formats.md), read into
 * struct rt_curveset and written back with every field we do not interpret
 * kept as it was.
 *
 * Layout (as in ../shared/data/pairs/<scene>/curves.json):
 *   { "fps": 59.94, "time_unit": "frame",
 *     "curves": [ { "name": "location Z", "object": "Ball",
 *                   "keys": [ { "t": 1, "v": 1.7, "interp": "bezier",
 *                               "hl": [-2.7, 1.7], "hl_type": "auto_clamped",
 *                               "hr": [4.7, 1.7],  "hr_type": "auto_clamped",
 *                               "easing": "auto", "type": "keyframe" } ] } ] }
 * Required: fps (> 0), curves[], each curve's name and a non-empty keys[],
 * each key's t and v, keys strictly increasing in t. Optional, with their
 * defaults: time_unit "frame" ("second" times are converted to frames on
 * read and back on write); interp "bezier" (constant, linear, bezier; any
 * other string, e.g. "sine", is RT_INTERP_OTHER and is written back as it
 * was); hl/hr at the key point itself (zero-length handles); hl_type and
 * hr_type "free" (free, aligned, vector, auto, auto_clamped; case ignored).
 * Any other field (object, easing, type, anything) is carried through.
 *
 * The parsed document stays alive in rt_curves_doc: rt_curve.src and
 * rt_key.src index its curves[] and keys[], so a written key starts from
 * its source key object (a fresh one when src is -1) and only the fields we
 * own are overwritten: t, v, interp, hl, hl_type, hr, hr_type, a curve's
 * name and keys, the top level's fps and curves.
 * Cost O(file size); the document is held until rt_curves_doc_free(). */
#ifndef RT_FORMATS_CURVES_JSON_H
#define RT_FORMATS_CURVES_JSON_H

#include <stddef.h>

#include <jansson.h>

#include "core/curves.h"
#include "formats/fmt_common.h"

/* Limits; past them a read fails with RT_ETOOBIG. */
#define RT_CURVES_MAX_BYTES	((size_t)64 << 20)	/* whole file */
#define RT_CURVES_MAX_CURVES	4096
#define RT_CURVES_MAX_KEYS	((size_t)1 << 20)	/* per curve */

typedef struct rt_curves_doc rt_curves_doc;

/* Parses text[0..len) read from a file called name. On success *ret holds
 * fresh curves (free with rt_curveset_clear()), every curve retime = 1, and
 * *ret_doc the document (may be NULL when the caller writes nothing back).
 * On failure nothing is returned and e says "name: $.curves[2].keys[5].t:
 * …" (or "name:LINE:COL: …" for JSON syntax). Returns 0 or:
 *   RT_EINPUT     JSON syntax, wrong type, missing field, unknown value of
 *                 time_unit or a handle type;
 *   RT_ENONFINITE a NaN or Infinity literal, or a number too large;
 *   RT_EORDER     keys not strictly increasing in t;
 *   RT_ENOKEYS    a curve with an empty keys[];
 *   RT_ETOOBIG    a limit above; -ENOMEM. */
int rt_curves_json_parse(const char *text, size_t len, const char *name,
			 struct rt_curveset *ret, rt_curves_doc **ret_doc,
			 struct rt_fmt_err *e);

/* Reads path ("-" = standard input) and parses it; also -errno. */
int rt_curves_json_read(const char *path, struct rt_curveset *ret,
			rt_curves_doc **ret_doc, struct rt_fmt_err *e);

void rt_curves_doc_free(rt_curves_doc *d);

/* The curve's "object" field, or NULL. Borrowed from doc. */
const char *rt_curves_doc_object(const rt_curves_doc *doc,
				 const struct rt_curve *c);

/* Sets retime on the curves named in names[0..n) and clears it on the
 * others; n == 0 selects every curve. A selector matches a curve's name or
 * "object: name" (as scene.json writes them). RT_EINPUT when a selector
 * matches nothing (e lists the curves there are); s untouched then.
 * doc may be NULL (names only). */
int rt_curves_json_select(struct rt_curveset *s, const rt_curves_doc *doc,
			  const char *const *names, size_t n,
			  struct rt_fmt_err *e);

/* The curves document for s, starting from doc (may be NULL: everything
 * fresh). *ret is a new reference. 0, -ENOMEM. */
int rt_curves_json_build(const rt_curves_doc *doc, const struct rt_curveset *s,
			 json_t **ret);

/* rt_curves_json_build() then rt_json_write_path() (indent 1, as the
 * shared files are). */
int rt_curves_json_write(const char *path, const rt_curves_doc *doc,
			 const struct rt_curveset *s, struct rt_fmt_err *e);

/* Names of the enums as written ("bezier", "auto_clamped"); never NULL. */
const char *rt_interp_name(enum rt_interp i);
const char *rt_handle_name(enum rt_handle h);

#endif
