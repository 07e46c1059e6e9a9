/* result_json.h: what retimed found and did, as JSON (docs/formats.md).
 *
 * Correspondence ("retimectl correspond --json"), exactly:
 *   {"pairs":[{"ref_t":s,"new_t":s,"ref_index":i,"new_index":j,
 *              "delta_e":x,"area_pct":x,"de_margin":x,"rescued":b}, ...],
 *    "unmatched":[{"take":"ref"|"new","t":s,"action":"...",
 *                  "height":x,"margin":x|"inf"|null}, ...],
 *    "dtw_cost":x,"n_ref":n,"n_new":m,"warnings":["...", ...]}
 * Times in seconds in the input files' own time base (ref times on the
 * edited reference timeline when edits were made, see core/correspond.h);
 * pairs are the impulses only, not the path's end points; action is what
 * the unmatched impulse caused: "segment repeated", "segment removed",
 * "cropped" or "none". Confidence: de_margin is a pair's ΔE above
 * delta_e_min (std units), negative for a rescued pair (kept under the
 * threshold because both takes peak clearly); an unmatched impulse's margin is how much worse
 * the best alignment pairing it would be (core/hypotheses.h cost units;
 * "inf": none can, null: found by a bar, no hypothesis), height its |z|.
 *
 * Retime document: the retimed curves (a curves document, so it can be fed
 * back as input) with these top-level members added:
 *   "matches":  [{"ref_t","new_t","ref_frame","new_frame","ref_index",
 *                 "new_index","delta_e","area_pct"[,"gain"]}]  (impulses;
 *                 "gain" with the amplitude option)
 *   "edits":    [{"kind","t0","t1","f0","f1","shift_frames","applied"}]
 *   "warp":     [{"ref_frame","new_frame","snapped"}]  (pairs after snap)
 *   "tangent_scales": {"left":[...], "right":[...]}   (one per warp pair)
 *   "unmatched": [{"take","t","frame","action","height","margin"}]
 *   "warnings", "dtw_cost", "n_ref", "n_new", "params" (every rt_params
 *   field).
 * Non-finite numbers are written as null. Cost O(result size). */
#ifndef RT_FORMATS_RESULT_JSON_H
#define RT_FORMATS_RESULT_JSON_H

#include <stddef.h>

#include <jansson.h>

#include "core/apply.h"
#include "core/correspond.h"
#include "core/params.h"
#include "core/retime.h"
#include "formats/curves_json.h"

/* "segment repeated", "segment removed", "cropped" or "none". */
const char *rt_unmatched_action(const struct rt_corr *c,
				const struct rt_unmatched *u);

/* "ref" or "new". */
const char *rt_result_take_name(enum rt_take t);

#define RT_WARN_LEN 160

/* The result-level warnings of c (core/correspond.h rt_corr.warnings) as
 * sentences, at most max; returns how many. */
size_t rt_corr_warnings(const struct rt_corr *c, char (*out)[RT_WARN_LEN],
			size_t max);

/* The correspondence object above. *ret a new reference; 0 or -ENOMEM. */
int rt_result_corr_json(const struct rt_corr *c, json_t **ret);


struct rt_retime_report {
	const struct rt_corr	*corr;		/* required */
	const struct rt_retime_out *out;	/* required */
	const struct rt_params	*params;	/* may be NULL */
	double			ref_frame_at_t0; /* frame = at_t0 + t * fps */
	double			new_frame_at_t0;
	const double		*pair_ref_f;	/* per corr pair: reference
						 * frame on the edited curves'
						 * timeline; NULL: at_t0 + t*fps */
	const struct rt_edit_frames *edits;	/* per corr edit; may be NULL */
	const double		*gain;		/* per corr pair; NULL: no
						 * amplitude gains reported */
};

/* The retime document above, built on doc (may be NULL) and the retimed
 * curves in r->out. *ret a new reference; 0 or -ENOMEM. */
int rt_result_retime_json(const rt_curves_doc *doc,
			  const struct rt_retime_report *r, json_t **ret);

#endif
