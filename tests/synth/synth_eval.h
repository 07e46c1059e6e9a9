/* synth_eval.h: scores rt_correspond() against a synthetic case's ground
 * truth (synth_gen.h). Shared by the accuracy report (tests/synth), its
 * unit test (tests/unit/test_synth.c) and the benchmarks.
 *
 * Scoring, per case:
 * - predicted ref times on an edited reference are mapped back to the
 *   original through the edits (in reverse order);
 * - a prediction is correct when it lies within SYNTH_TOL samples on both
 *   axes of a true pair, one-to-one (greedy, closest first);
 * - a true pair with no correct prediction but one within SYNTH_NEAR_TOL
 *   samples is a near miss (found, placed badly), counted apart;
 * - a prediction whose new index is a new-take extra, on a reference where
 *   a segment was repeated, is the §5 handling (a repeat pair), not a
 *   false positive; without a repeat it is one;
 * - a true extra is reported right when an unmatched entry of the same
 *   take lies within SYNTH_EXTRA_TOL samples; on the wrong take when an
 *   entry of the other take lies in its bracket; else missed. Unmatched
 *   entries used by neither are spurious.
 * Cost: one rt_correspond() plus O(pairs * truth). */
#ifndef RT_TESTS_SYNTH_EVAL_H
#define RT_TESTS_SYNTH_EVAL_H

#include <stddef.h>
#include <stdint.h>

#include "core/params.h"
#include "synth/synth_gen.h"

#define SYNTH_TOL	2	/* samples, both axes */
#define SYNTH_NEAR_TOL	15	/* 0.25 s: the suppression window */
#define SYNTH_EXTRA_TOL	6	/* 0.1 s */

#define SYNTH_STRATA	3

struct synth_score {
	size_t	cases;
	size_t	runs_failed;	/* rt_correspond() returned an error */
	size_t	runs_refused;	/* ... RT_ENOMATCH: no pair found (not failed) */
	size_t	n_true;
	size_t	n_pred;		/* scored predictions (repeat pairs apart) */
	size_t	n_correct;
	size_t	n_near;
	double	err_sum;	/* correct ones: max(|d ref|, |d new|), samples */
	double	err_max;
	double	near_err_sum;
	size_t	repeat_pairs;
	size_t	n_extra;
	size_t	extra_right;
	size_t	extra_wrong_take;
	size_t	extra_missed;
	size_t	unmatched_spurious;
	size_t	cases_spurious;	/* cases with at least one spurious entry */
	size_t	perfect;	/* every pair and extra right, nothing else */
	double	seconds;	/* in rt_correspond() */
	/* Recall strata: reference width <=2, <=4, >4 samples; amplitude
	 * ratio new/ref < 0.5, 0.5-2, > 2. */
	size_t	width_true[SYNTH_STRATA];
	size_t	width_hit[SYNTH_STRATA];
	size_t	ratio_true[SYNTH_STRATA];
	size_t	ratio_hit[SYNTH_STRATA];
};

/* Runs one case and adds its figures to *acc (zero it first). 0, or
 * rt_correspond()'s error (also counted in acc->runs_failed); RT_ENOMATCH
 * counts in acc->runs_refused and returns 0. */
int synth_eval_case(const struct synth_case *c, const struct rt_params *p,
		    struct synth_score *acc);

/* Seeds seed0 .. seed0 + n_seeds - 1 of a family, added to *acc. */
int synth_eval_family(enum synth_family f, uint64_t seed0, size_t n_seeds,
		      const struct rt_params *p, struct synth_score *acc);

void synth_score_add(struct synth_score *into, const struct synth_score *s);
double synth_precision(const struct synth_score *s);	/* 1 when no pred */
double synth_recall(const struct synth_score *s);	/* 1 when no truth */

#endif
