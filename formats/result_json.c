/* result_json.c: correspondence and retime results as JSON (shapes in
 * result_json.h). Builds jansson trees only; writing is rt_json_write_path.
 * O(pairs + edits + unmatched + curves). */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "base/rt_cleanup.h"
#include "formats/params_text.h"
#include "formats/result_json.h"

const char *rt_result_take_name(enum rt_take t)
{
	return t == RT_TAKE_REF ? "ref" : "new";
}

const char *rt_unmatched_action(const struct rt_corr *c,
				const struct rt_unmatched *u)
{
	if (u->edit == SIZE_MAX || u->edit >= c->n_edits)
		return "none";
	switch (c->edits[u->edit].kind) {
	case RT_EDIT_REPEAT:
		return "segment repeated";
	case RT_EDIT_REMOVE:
		return "segment removed";
	case RT_EDIT_CROP_AFTER:
	case RT_EDIT_CROP_BEFORE:
		return "cropped";
	}
	return "none";
}

/* Sets key to v (a new reference, NULL = allocation failed). */
static int set(json_t *o, const char *key, json_t *v)
{
	return json_object_set_new(o, key, v) < 0 ? -ENOMEM : 0;
}

static int append(json_t *a, json_t *v)
{
	return json_array_append_new(a, v) < 0 ? -ENOMEM : 0;
}

static json_t *pair_json(const struct rt_match *m)
{
	return json_pack("{s:o,s:o,s:I,s:I,s:o,s:o,s:o,s:b}",
			 "ref_t", rt_json_number(m->ref_t_s),
			 "new_t", rt_json_number(m->new_t_s),
			 "ref_index", (json_int_t)m->ref_index,
			 "new_index", (json_int_t)m->new_index,
			 "delta_e", rt_json_number(m->delta_e),
			 "area_pct", rt_json_number(m->area_pct),
			 "de_margin", rt_json_number(m->de_margin),
			 "rescued", m->rescued != 0);
}

/* margin: +inf (no alternative pairs it) is written as the string
 * "inf", NAN (found by a bar, no hypothesis) as null. */
static json_t *margin_json(double m)
{
	return isinf(m) && m > 0 ? json_string("inf") : rt_json_number(m);
}

static json_t *unmatched_json(const struct rt_corr *c,
			      const struct rt_unmatched *u)
{
	return json_pack("{s:s,s:o,s:s,s:o,s:o}", "take", rt_result_take_name(u->take),
			 "t", rt_json_number(rt_unmatched_time(c, u)),
			 "action", rt_unmatched_action(c, u),
			 "height", rt_json_number(u->cost),
			 "margin", margin_json(u->margin));
}

static size_t count_take(const struct rt_corr *c, enum rt_take t)
{
	size_t n = 0;

	for (size_t i = 0; i < c->n_unmatched; i++)
		n += c->unmatched[i].take == t;
	return n;
}

size_t rt_corr_warnings(const struct rt_corr *c, char (*out)[RT_WARN_LEN],
			size_t max)
{
	size_t n = 0;

	if ((c->warnings & RT_CORR_WARN_FEW_PAIRS) && n < max)
		snprintf(out[n++], RT_WARN_LEN,
			 "only %zu matched impulse%s: the warp is a plain offset or one segment; check the takes",
			 c->n_pairs, c->n_pairs == 1 ? "" : "s");
	if ((c->warnings & RT_CORR_WARN_COUNTS) && n < max)
		snprintf(out[n++], RT_WARN_LEN,
			 "the takes differ by impulses: %zu only in the reference, %zu only in the new take",
			 count_take(c, RT_TAKE_REF), count_take(c, RT_TAKE_NEW));
	if ((c->warnings & RT_CORR_WARN_CLOSE) && n < max)
		snprintf(out[n++], RT_WARN_LEN,
			 "%zu unmatched impulse%s chosen within 10 %% of another hypothesis: check %s",
			 c->n_hyp_close, c->n_hyp_close == 1 ? "" : "s",
			 c->n_hyp_close == 1 ? "it" : "them");
	if ((c->warnings & RT_CORR_WARN_VETOED) && n < max)
		snprintf(out[n++], RT_WARN_LEN,
			 "the impulse-count hypothesis contradicted clear matches and was not used");
	if ((c->warnings & RT_CORR_WARN_RESCUED) && n < max)
		snprintf(out[n++], RT_WARN_LEN,
			 "rescued: %zu matched impulse%s under the ΔE threshold, both takes peaking clearly; check %s",
			 rt_corr_n_rescued(c), rt_corr_n_rescued(c) == 1 ? "" : "s",
			 rt_corr_n_rescued(c) == 1 ? "it" : "them");
	return n;
}

static int add_warnings(json_t *o, const struct rt_corr *c)
{
	char w[8][RT_WARN_LEN];
	size_t n = rt_corr_warnings(c, w, 8);
	json_t *a = json_array();
	int r;

	if (set(o, "warnings", a) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++)
		if ((r = append(a, json_string(w[i]))) < 0)
			return r;
	return 0;
}

int rt_result_corr_json(const struct rt_corr *c, json_t **ret)
{
	json_auto_t *o = json_object();
	json_t *pairs = json_array(), *um = json_array();
	int r;

	if (!o || set(o, "pairs", pairs) < 0 || set(o, "unmatched", um) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < c->n_pairs; i++)
		if ((r = append(pairs, pair_json(&c->pairs[i]))) < 0)
			return r;
	for (size_t i = 0; i < c->n_unmatched; i++)
		if ((r = append(um, unmatched_json(c, &c->unmatched[i]))) < 0)
			return r;
	if (set(o, "dtw_cost", rt_json_number(c->dtw_cost)) < 0 ||
	    set(o, "n_ref", json_integer((json_int_t)c->n_ref)) < 0 ||
	    set(o, "n_new", json_integer((json_int_t)c->n_new)) < 0 ||
	    add_warnings(o, c) < 0)
		return -ENOMEM;
	*ret = json_incref(o);
	return 0;
}

/* ---- retime document ---- */

static json_t *match_json(const struct rt_retime_report *r, size_t i,
			  double fps)
{
	const struct rt_match *m = &r->corr->pairs[i];
	double ref_f = r->pair_ref_f ? r->pair_ref_f[i] :
		r->ref_frame_at_t0 + m->ref_t_s * fps;

	json_t *j = json_pack("{s:o,s:o,s:o,s:o,s:I,s:I,s:o,s:o}",
			      "ref_t", rt_json_number(m->ref_t_s),
			      "new_t", rt_json_number(m->new_t_s),
			      "ref_frame", rt_json_number(ref_f),
			      "new_frame", rt_json_number(r->new_frame_at_t0 +
							  m->new_t_s * fps),
			      "ref_index", (json_int_t)m->ref_index,
			      "new_index", (json_int_t)m->new_index,
			      "delta_e", rt_json_number(m->delta_e),
			      "area_pct", rt_json_number(m->area_pct));

	if (j && r->gain &&
	    json_object_set_new(j, "gain", rt_json_number(r->gain[i])) < 0) {
		json_decref(j);
		return NULL;
	}
	return j;
}

static json_t *edit_json(const struct rt_retime_report *r, size_t i,
			 double fps)
{
	const struct rt_edit *e = &r->corr->edits[i];
	struct rt_edit_frames f = {
		.f0 = r->ref_frame_at_t0 + e->t0_s * fps,
		.f1 = r->ref_frame_at_t0 + e->t1_s * fps,
	};

	if (r->edits)
		f = r->edits[i];
	return json_pack("{s:s,s:o,s:o,s:o,s:o,s:o,s:b}",
			 "kind", rt_edit_kind_name(e->kind),
			 "t0", rt_json_number(e->t0_s),
			 "t1", rt_json_number(e->t1_s),
			 "f0", rt_json_number(f.f0),
			 "f1", rt_json_number(f.f1),
			 "shift_frames", rt_json_number(f.shift_f),
			 "applied", r->edits ? f.applied : 0);
}

static json_t *unmatched_frames_json(const struct rt_retime_report *r,
				     const struct rt_unmatched *u, double fps)
{
	double at0 = u->take == RT_TAKE_REF ? r->ref_frame_at_t0 :
		r->new_frame_at_t0;
	double t = rt_unmatched_time(r->corr, u);

	return json_pack("{s:s,s:o,s:o,s:s,s:o,s:o}", "take", rt_result_take_name(u->take),
			 "t", rt_json_number(t),
			 "frame", rt_json_number(at0 + t * fps),
			 "action", rt_unmatched_action(r->corr, u),
			 "height", rt_json_number(u->cost),
			 "margin", margin_json(u->margin));
}

static int add_warp(json_t *root, const struct rt_retime_out *out)
{
	json_t *warp = json_array(), *left = json_array(), *right = json_array();
	json_t *scales = json_pack("{s:o,s:o}", "left", left, "right", right);
	int r;

	if (set(root, "warp", warp) < 0 || set(root, "tangent_scales", scales) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < out->n; i++) {
		r = append(warp, json_pack("{s:o,s:o,s:b}",
					   "ref_frame", rt_json_number(out->warp[i].ref_f),
					   "new_frame", rt_json_number(out->warp[i].new_f),
					   "snapped", out->snapped ? out->snapped[i] : 0));
		if (r == 0)
			r = append(left, rt_json_number(out->lambda_left[i]));
		if (r == 0)
			r = append(right, rt_json_number(out->lambda_right[i]));
		if (r < 0)
			return r;
	}
	return 0;
}

/* Keys whose handles the no-overshoot clamp flattened in value. */
static int add_clamped(json_t *root, const struct rt_retime_out *out)
{
	json_t *list = json_array();
	int r;

	if (set(root, "clamped_handles", list) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < out->n_clamped; i++) {
		const struct rt_clamped *c = &out->clamped[i];

		r = append(list, json_pack("{s:s,s:I,s:o,s:o}", "curve",
			   out->curves.curves[c->curve].name, "key",
			   (json_int_t)c->key, "frame", rt_json_number(c->t),
			   "factor", rt_json_number(c->factor)));
		if (r < 0)
			return r;
	}
	return 0;
}

static int add_lists(json_t *root, const struct rt_retime_report *r,
		     double fps)
{
	const struct rt_corr *c = r->corr;
	json_t *matches = json_array(), *edits = json_array(),
	       *um = json_array();
	int rc;

	if (set(root, "matches", matches) < 0 || set(root, "edits", edits) < 0 ||
	    set(root, "unmatched", um) < 0 || add_warnings(root, c) < 0)
		return -ENOMEM;
	for (size_t i = 0; i < c->n_pairs; i++)
		if ((rc = append(matches, match_json(r, i, fps))) < 0)
			return rc;
	for (size_t i = 0; i < c->n_edits; i++)
		if ((rc = append(edits, edit_json(r, i, fps))) < 0)
			return rc;
	for (size_t i = 0; i < c->n_unmatched; i++)
		if ((rc = append(um, unmatched_frames_json(r, &c->unmatched[i],
							   fps))) < 0)
			return rc;
	return 0;
}

int rt_result_retime_json(const rt_curves_doc *doc,
			  const struct rt_retime_report *r, json_t **ret)
{
	json_auto_t *root = NULL;
	double fps = r->out->curves.fps;
	int rc;

	rc = rt_curves_json_build(doc, &r->out->curves, &root);
	if (rc < 0)
		return rc;
	rc = add_lists(root, r, fps);
	if (rc == 0)
		rc = add_warp(root, r->out);
	if (rc == 0)
		rc = add_clamped(root, r->out);
	if (rc < 0)
		return rc;
	if (set(root, "dtw_cost", rt_json_number(r->corr->dtw_cost)) < 0 ||
	    set(root, "n_ref", json_integer((json_int_t)r->corr->n_ref)) < 0 ||
	    set(root, "n_new", json_integer((json_int_t)r->corr->n_new)) < 0)
		return -ENOMEM;
	if (r->params && set(root, "params", rt_params_json(r->params)) < 0)
		return -ENOMEM;
	*ret = json_incref(root);
	return 0;
}
