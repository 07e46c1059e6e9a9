/* hypotheses.h: which impulses one take has and the other lacks, decided
 * on the impulses themselves rather than on the DTW path (issue 12).
 *
 * Each take's impulse candidates are its local maxima of |z|, one per
 * suppression window, at least params.hyp_cand_rel times the take's own
 * impulse height H (the median of the maxima above half the largest).
 * The two candidate lists are then aligned in order, each candidate
 * either paired with one of the other take or left out ("extra"); the
 * chosen alignment minimizes
 *   sum over pairs   clipped |log(ha/Ha) - log(hb/Hb)| + sign mismatch
 * + sum over triples of consecutive pairs (Δ log tempo)^2 * hyp_tempo_w
 * + sum over left-out candidates hyp_skip * min(1, h/H)^2, times
 *   hyp_end_factor before the first pair or after the last one
 * (the paper's common case: a gesture more or fewer at an end).
 * A left-out candidate of height >= hyp_report_rel * H and >=
 * hyp_report_sigmas noise levels is an unmatched impulse; lower ones are
 * noise (the threshold adapts to each take's SNR); and not when the
 * other take peaks where it would pair (hyp_partner_*: a weak partner
 * the candidates missed at low SNR). Its confidence is the margin: the best
 * cost with it forced into a pair, minus the chosen cost.
 *
 * Data: state (i, j, di, dj) = candidate i of the reference paired with
 * candidate j of the new take, the previous pair di and dj candidates
 * back (1..RT_HYP_STEP): na * w * (1 + RT_HYP_STEP^2) doubles and back
 * pointers, w = nb, or 2 RT_HYP_BAND + 1 around the first pass's path
 * when nb is larger. Costs: O(n log n) for candidates, O(na * w *
 * RT_HYP_STEP^4) for an alignment, one more per unmatched impulse for its
 * margin; refused (-E2BIG) past RT_HYP_MAX_CELLS states' cells. */
#ifndef RT_CORE_HYPOTHESES_H
#define RT_CORE_HYPOTHESES_H

#include <stddef.h>

#include "core/correspond.h"
#include "core/params.h"

#define RT_HYP_STEP		3	/* at most 2 left out between pairs */
#define RT_HYP_BAND		12	/* new candidates either side, banded */
#define RT_HYP_MAX_CELLS	(1u << 20)

struct rt_imp {
	size_t	at;	/* sample index */
	double	h;	/* |z| at the peak */
	int	sign;	/* of z there */
};

struct rt_hyp_extra {
	enum rt_take	take;
	size_t		cand;	/* index into that take's candidates */
	size_t		at;	/* sample index */
	double		margin;	/* cost units; +inf: no alternative */
};

struct rt_hyp {
	struct rt_imp	*cand[2];	/* per take (RT_TAKE_REF, RT_TAKE_NEW) */
	size_t		n_cand[2];
	double		height[2];	/* H per take */
	double		noise[2];	/* noise level per take, std units */
	size_t		(*pair)[2];	/* paired candidate indices, in order */
	size_t		n_pair;
	struct rt_hyp_extra *extra;	/* reported unmatched, in time order */
	size_t		n_extra;
	double		cost;		/* of the chosen alignment */
	size_t		n_close;	/* extras whose margin is < 10 % of cost */
};

/* Candidates of one z-scored series, w the suppression window in
 * samples. *ret malloc'd (may be empty), *ret_h the take's H, *ret_noise
 * its noise level (1.4826 times the median |z|). */
int rt_hyp_candidates(const double *z, size_t n, size_t w,
		      const struct rt_params *p, struct rt_imp **ret,
		      size_t *ret_n, double *ret_h, double *ret_noise);

/* Candidates of both takes and their alignment; path (may be NULL) is a
 * first DTW pass's, which bands the alignment of many candidates.
 * 0, -ENOMEM, -E2BIG. */
int rt_hyp_choose(const double *a, size_t na, const double *b, size_t nb,
		  double rate_hz, const struct rt_cell *path, size_t n_path,
		  const struct rt_params *p, struct rt_hyp *ret);
void rt_hyp_clear(struct rt_hyp *h);

#endif
