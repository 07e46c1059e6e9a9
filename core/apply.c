/* apply.c: a correspondence applied to animation curves (apply.h). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "core/amplitude.h"
#include "core/apply.h"

/* Carries frame f of the signal's timeline after the first n edits to the
 * curves' timeline after the same edits. Crops keep times on both sides
 * and need no mapping. */
static double map_frame(const struct rt_applied *a, const struct rt_corr *c,
			size_t n, double f)
{
	double off = 0;

	for (size_t k = n; k-- > 0;) {
		const struct rt_edit_frames *m = &a->edits[k];
		enum rt_edit_kind kind = c->edits[k].kind;

		if (!(f > m->split_f))
			continue;
		if (kind == RT_EDIT_REPEAT) {
			f -= m->d_f;
			off += m->shift_f;
		} else if (kind == RT_EDIT_REMOVE) {
			f += m->d_f;
			off += m->shift_f;
		}
	}
	return f + off;
}

double rt_applied_ref_frame(const struct rt_applied *a,
			    const struct rt_corr *c, double ref_frame_at_t0,
			    double fps, double ref_t_s)
{
	double f = ref_frame_at_t0 + ref_t_s * fps;

	return a->edits ? map_frame(a, c, c->n_edits, f) : f;
}

static int edit_curves(struct rt_curveset *s, const struct rt_edit *e,
		       double f0, double f1, double *ret_shift)
{
	*ret_shift = 0;
	switch (e->kind) {
	case RT_EDIT_REPEAT:
		return rt_curveset_repeat(s, f0, f1, ret_shift);
	case RT_EDIT_REMOVE:
		return rt_curveset_remove(s, f0, f1, ret_shift);
	case RT_EDIT_CROP_AFTER:
		return rt_curveset_crop_after(s, f0);
	case RT_EDIT_CROP_BEFORE:
		return rt_curveset_crop_before(s, f1);
	}
	return -EINVAL;
}

/* Applies edit k to a->edited and records how it moved both timelines. If
 * the curves cannot take it, the signal was edited all the same: its later
 * times still move, so the mapping keeps the signal's side (shift 0). */
static void apply_edit(struct rt_applied *a, const struct rt_corr *c,
		       size_t k, double f_at_t0, double fps)
{
	const struct rt_edit *e = &c->edits[k];
	struct rt_edit_frames *ef = &a->edits[k];
	double f0 = f_at_t0 + e->t0_s * fps, f1 = f_at_t0 + e->t1_s * fps;
	double shift;
	int r;

	ef->f0 = map_frame(a, c, k, f0);
	ef->f1 = map_frame(a, c, k, f1);
	r = edit_curves(&a->edited, e, ef->f0, ef->f1, &shift);
	if (r < 0) {
		shift = 0;
		a->n_edits_failed++;
	}
	ef->shift_f = shift;
	ef->applied = r == 0;
	ef->split_f = e->kind == RT_EDIT_REPEAT ? f1 : f0;
	ef->d_f = f1 - f0;
}

/* Appends (ref_f, new_f) when it keeps the pairs strictly increasing. */
static int push_pair(struct rt_applied *a, double ref_f, double new_f)
{
	const struct rt_frame_pair *last =
		a->n_pairs ? &a->pairs[a->n_pairs - 1] : NULL;

	if (!isfinite(ref_f) || !isfinite(new_f) ||
	    (last && !(ref_f > last->ref_f && new_f > last->new_f))) {
		a->n_dropped++;
		return 0;
	}
	a->pairs[a->n_pairs++] = (struct rt_frame_pair){ ref_f, new_f };
	return 1;
}

struct frames {
	double	ref0;	/* animation frame at each take's t = 0 */
	double	new0;
	double	fps;
};

/* Anchor, impulses, anchor; an anchor joins only where it keeps the order,
 * so it never displaces an impulse. Records which pairs are impulses. */
static void build_pairs(struct rt_applied *a, const struct rt_corr *c,
			const struct frames *fr, const struct rt_params *p,
			size_t *impulse_at)
{
	const struct rt_match *a0 = &c->anchors[0], *a1 = &c->anchors[1];
	double fps = fr->fps;

	if (rt_params_warp_anchors(p)) {
		double f = rt_applied_ref_frame(a, c, fr->ref0, fps, a0->ref_t_s);

		if (c->n_pairs == 0 ||
		    (f < rt_applied_ref_frame(a, c, fr->ref0, fps,
					      c->pairs[0].ref_t_s) &&
		     a0->new_t_s < c->pairs[0].new_t_s))
			push_pair(a, f, fr->new0 + a0->new_t_s * fps);
	}
	for (size_t i = 0; i < c->n_pairs; i++) {
		a->pair_ref_f[i] = rt_applied_ref_frame(a, c, fr->ref0, fps,
							c->pairs[i].ref_t_s);
		impulse_at[i] = push_pair(a, a->pair_ref_f[i],
					  fr->new0 + c->pairs[i].new_t_s * fps)
					? a->n_pairs - 1 : SIZE_MAX;
	}
	if (rt_params_warp_anchors(p))
		push_pair(a, rt_applied_ref_frame(a, c, fr->ref0, fps,
						  a1->ref_t_s),
			  fr->new0 + a1->new_t_s * fps);
}

/* The gains' knots are the impulse pairs as snapped by rt_retime. */
static int apply_amplitude(struct rt_applied *a, const struct rt_corr *c,
			   const struct rt_params *p, const size_t *impulse_at)
{
	double *knot = malloc((c->n_pairs + 1) * sizeof(*knot));
	double *g = malloc((c->n_pairs + 1) * sizeof(*g));
	size_t n = 0;
	int r = -ENOMEM;

	if (!knot || !g)
		goto out;
	r = rt_amplitude_gains(c, p, a->gain);
	if (r < 0)
		goto out;
	for (size_t i = 0; i < c->n_pairs; i++) {
		if (impulse_at[i] == SIZE_MAX)
			continue;
		knot[n] = a->out.warp[impulse_at[i]].ref_f;
		g[n++] = a->gain[i];
	}
	r = rt_amplitude_apply(&a->edited, &a->out.curves, knot, g, n);
out:
	free(knot);
	free(g);
	return r;
}

int rt_apply_corr(const struct rt_corr *c, const struct rt_curveset *in,
		  double ref_frame_at_t0, double new_frame_at_t0,
		  const struct rt_params *p, struct rt_applied *ret)
{
	struct frames fr = { ref_frame_at_t0, new_frame_at_t0, in->fps };
	size_t n = c->n_pairs, *impulse_at;
	int r = -ENOMEM;

	memset(ret, 0, sizeof(*ret));
	/* No impulse matched: any warp would be a guess (the path's end
	 * points alone squeezed whole shots), so the curves stay as they are
	 * and the caller says why. */
	if (n == 0)
		return RT_ENOMATCH;
	ret->edits = calloc(c->n_edits + 1, sizeof(*ret->edits));
	ret->pair_ref_f = calloc(n + 1, sizeof(*ret->pair_ref_f));
	ret->gain = malloc((n + 1) * sizeof(*ret->gain));
	ret->pairs = calloc(n + 2, sizeof(*ret->pairs));
	impulse_at = malloc((n + 1) * sizeof(*impulse_at));
	if (!ret->edits || !ret->pair_ref_f || !ret->gain || !ret->pairs ||
	    !impulse_at || rt_curveset_copy(in, &ret->edited) < 0)
		goto out;
	for (size_t i = 0; i < n; i++)
		ret->gain[i] = 1.0;
	for (size_t k = 0; k < c->n_edits; k++)
		apply_edit(ret, c, k, fr.ref0, fr.fps);
	build_pairs(ret, c, &fr, p, impulse_at);
	r = rt_retime(&ret->edited, ret->pairs, ret->n_pairs, p, &ret->out);
	if (r == 0 && p->amplitude)
		r = apply_amplitude(ret, c, p, impulse_at);
out:
	free(impulse_at);
	return r;
}

void rt_applied_clear(struct rt_applied *a)
{
	rt_curveset_clear(&a->edited);
	free(a->edits);
	free(a->pair_ref_f);
	free(a->gain);
	free(a->pairs);
	rt_retime_out_clear(&a->out);
	memset(a, 0, sizeof(*a));
}
