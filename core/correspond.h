/* correspond.h: impulse correspondence between a reference and a new take
 * (method.md §2-§5): z-score, DTW, robust peaks by exact alternative-path
 * costs, then detection and handling of impulses one take lacks.
 *
 * Indices are samples of the two input series; times are the series' own
 * time base (t0_s + i / rate_hz). When the reference is edited (a segment
 * repeated or removed to balance impulse counts), ref indices and times of
 * the final matches refer to the edited reference timeline: it starts at
 * the same t0_s, except after a crop-before, where it starts at the cut
 * (ref_norm.t0_s) so times stay in the original base; the edits list says
 * how it maps to the original. */
#ifndef RT_CORE_CORRESPOND_H
#define RT_CORE_CORRESPOND_H

#include <stddef.h>

#include "core/dtw.h"
#include "core/params.h"
#include "core/signal.h"

struct rt_match {
	size_t	ref_index;
	size_t	new_index;
	double	ref_t_s;
	double	new_t_s;
	double	delta_e;	/* std units; +inf for the path's end points */
	double	area_pct;	/* detour area, % of the (na-1)(nb-1) rectangle */
	size_t	path_index;	/* position on the final path */
	double	de_margin;	/* confidence: ΔE above delta_e_min, std units */
	int	rescued;	/* ΔE under delta_e_min, kept because both
				 * takes peak clearly (rescue_sigmas) */
};

enum rt_take { RT_TAKE_REF = 0, RT_TAKE_NEW = 1 };

enum rt_edit_kind {
	RT_EDIT_CROP_AFTER,	/* reference cut after t0 (extras at its end) */
	RT_EDIT_CROP_BEFORE,	/* reference cut before t1 (extras at its start) */
	RT_EDIT_REPEAT,		/* reference segment [t0, t1] played twice */
	RT_EDIT_REMOVE,		/* reference segment (t0, t1] taken out */
};

/* One edit of the reference, in the reference's time base *at the moment it
 * was applied* (edits apply in order; each sees the previous ones' output). */
struct rt_edit {
	enum rt_edit_kind kind;
	double	t0_s;
	double	t1_s;
};

struct rt_unmatched {
	enum rt_take take;	/* which take has the impulse the other lacks */
	double	t_s;		/* its time, that take's time base; for the
				 * reference, on the timeline of the first
				 * n_edits_before edits (rt_corr_ref_time_original) */
	size_t	n_edits_before;	/* reference edits made before the pass that
				 * found it */
	size_t	index;
	double	cost;		/* C at the bar, or |z| of the impulse left
				 * out by a hypothesis, std units */
	size_t	edit;		/* index into edits[], or SIZE_MAX: none done */
	double	margin;		/* confidence: how much worse the best
				 * alignment pairing this impulse is
				 * (hypotheses.h cost units); +inf when no
				 * such alignment exists, NAN for a bar */
};

/* Result-level warnings (rt_corr.warnings), worded by formats/ */
enum rt_corr_warning {
	RT_CORR_WARN_FEW_PAIRS	= 1u << 0,	/* fewer than two pairs */
	RT_CORR_WARN_COUNTS	= 1u << 1,	/* the takes' impulse counts differ */
	RT_CORR_WARN_CLOSE	= 1u << 2,	/* another hypothesis within 10 % */
	RT_CORR_WARN_VETOED	= 1u << 3,	/* the first pass outvoted the
						 * hypothesis: bars decided */
	RT_CORR_WARN_RESCUED	= 1u << 4,	/* a pair is rescued */
};

struct rt_corr {
	struct rt_match	*pairs;		/* impulses only, in path order */
	size_t		n_pairs;
	struct rt_match	anchors[2];	/* path start and end */
	struct rt_unmatched *unmatched;
	size_t		n_unmatched;
	struct rt_edit	*edits;
	size_t		n_edits;
	size_t		rounds;		/* correspondence passes run */
	double		dtw_cost;	/* E(P) of the final pass */
	size_t		n_ref;		/* input sample counts */
	size_t		n_new;
	int		banded;		/* 1 when the final pass used a band */
	double		ref_scale;	/* population std of the (edited) raw */
	double		new_scale;	/* reference and new take: z = (v-m)/std */
	unsigned	warnings;	/* enum rt_corr_warning bits */
	double		hyp_cost;	/* cost of the chosen hypothesis, NAN if
					 * none was used */
	size_t		n_hyp_close;	/* unmatched impulses whose margin is
					 * under 10 % of hyp_cost */

	/* For plots and diagnostics: the final pass. */
	struct rt_series ref_norm;	/* edited, z-scored reference */
	struct rt_series new_norm;	/* z-scored new take */
	struct rt_cell	*path;
	double		*path_delta_e;	/* per path cell */
	size_t		n_path;
};

/* ref and new must share one rate within 1e-4 relative (resample first;
 * the reference's rate is used for both); n >= 2 each.
 * 0, RT_ESHORT, -EINVAL (rates differ), -ENOMEM, RT_ENOMATCH (no impulse
 * pair found: never an empty result). *ret owned by caller. */
int rt_correspond(const struct rt_series *ref, const struct rt_series *new_,
		  const struct rt_params *p, struct rt_corr **ret);
/* Pairs kept by the rescue tier (rt_match.rescued). */
size_t rt_corr_n_rescued(const struct rt_corr *c);
void rt_corr_free(struct rt_corr *c);

const char *rt_edit_kind_name(enum rt_edit_kind k);	/* "crop-after", … */

/* A reference time on the timeline of c's first n edits, back on the
 * original reference's: each repeat and removal undone, last first (a
 * time inside a repeated copy maps to the segment it copies; crops keep
 * times). For the pairs n = c->n_edits; for an unmatched impulse its
 * n_edits_before. O(n). */
double rt_corr_ref_time_original(const struct rt_corr *c, double t_s,
				 size_t n);
/* An unmatched impulse's time on its own take's timeline (a reference one
 * carried back through the edits made before it was found). */
double rt_unmatched_time(const struct rt_corr *c, const struct rt_unmatched *u);

/* One correspondence pass without §5 handling, on normalized inputs:
 * the building block of rt_correspond (exposed for tests and benches). */
int rt_correspond_pass(const double *a, size_t na, const double *b,
		       size_t nb, double rate_hz, const struct rt_params *p,
		       struct rt_corr **ret);

#endif
