/* synth_preview.h: the live match preview (core/preview.h) scored against
 * the final correspondence (rt_correspond, default parameters, on the
 * whole takes), for the accuracy report (tests/synth) and its unit test.
 *
 * A pair is replayed sample by sample through the preview (time t0 + i /
 * rate, then rt_preview_finish); the final pairs' reference times are
 * carried back through the reference's edits. Scoring:
 * - a final pair that holds a new-take extra is a *repeat pair* (the §5
 *   handling pairs an extra on a repeated reference segment, before or
 *   after the gesture it repeats): one whose new impulse the final
 *   correspondence itself reports unmatched (within SYNTH_EXTRA_TOL), and
 *   of a reference impulse paired twice with neither reported, the later
 *   pairs. Counted apart (no correspondence of gestures; online that
 *   gesture has no counterpart so far), with whether the preview reported
 *   it unmatched or ambiguous; a preview match on it agrees (it does what
 *   the final handling does);
 * - a final pair is *found* when a preview match lies within SYNTH_TOL
 *   frames of it on both axes (any match; matches are few and apart);
 * - a preview match *agrees* when it is within SYNTH_TOL of a final pair
 *   (repeat pairs included) on both axes, *contradicts* one when within
 *   SYNTH_TOL on one axis only (it pairs one of a final pair's impulses
 *   with something else; of a repeat pair only the new-take impulse
 *   counts: its reference impulse has its gesture's pair elsewhere), else
 *   it is *other* (impulses the final correspondence left unpaired);
 * - latency of a found pair: the new-take time its match was emitted at
 *   minus the final pair's new-take time;
 * - an unmatched event is *right* when a final new-take unmatched impulse
 *   lies within SYNTH_EXTRA_TOL samples;
 * - an ambiguous event (a match, or an extra) is *a final pair* when the
 *   match it offers is one (within SYNTH_TOL on both axes, repeat pairs
 *   apart), else *a final extra* when its new impulse is one (unmatched
 *   within SYNTH_EXTRA_TOL, or a repeat pair's); a match resolving one
 *   later (rt_preview_event.resolved) is scored as any match, and counted
 *   apart too.
 * Cost: one rt_correspond plus one replay, O(N_ref * N_new). */
#ifndef RT_TESTS_SYNTH_PREVIEW_H
#define RT_TESTS_SYNTH_PREVIEW_H

#include <stddef.h>
#include <stdint.h>

#include "core/params.h"
#include "core/preview.h"
#include "core/signal.h"
#include "synth/synth_gen.h"

struct synth_preview_score {
	size_t	cases;
	size_t	failed;		/* an error other than RT_ENOMATCH */
	size_t	refused;	/* the final correspondence: RT_ENOMATCH */
	size_t	n_final;	/* final pairs, repeat pairs apart */
	size_t	n_repeat;	/* final pairs on a repeated segment */
	size_t	n_repeat_unmatched;	/* ... where the preview says
					 * unmatched or ambiguous (within
					 * SYNTH_EXTRA_TOL) */
	size_t	n_found;
	size_t	n_preview;	/* preview matches */
	size_t	n_agree;
	size_t	n_contra;
	size_t	n_other;
	size_t	n_unmatched;	/* unmatched events */
	size_t	n_unmatched_right;
	size_t	n_final_unmatched;	/* final new-take unmatched impulses */
	size_t	n_ambiguous;	/* ambiguous events */
	size_t	n_ambiguous_pair;	/* ... offering a final pair */
	size_t	n_ambiguous_extra;	/* ... on a final extra */
	size_t	n_resolved;	/* preview matches resolving an ambiguous
				 * event (in n_preview) */
	size_t	n_resolved_agree;	/* ... agreeing */
	size_t	samples;	/* pushed */
	double	push_s;		/* CPU time in push and finish */
	double	*lat;		/* latencies of found pairs, s; malloc'd */
	size_t	n_lat;
	size_t	cap_lat;
};

/* Replays one pair and adds to *acc. 0, or the first failing call's code
 * (counted in acc->failed; RT_ENOMATCH of the final is counted in
 * acc->refused and returns 0). */
int synth_preview_replay(const struct rt_series *ref,
			 const struct rt_series *new_,
			 const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc);

/* Seeds seed0 .. seed0 + n - 1 of a family. */
int synth_preview_family(enum synth_family f, uint64_t seed0, size_t n,
			 const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc);

/* Seeds seed0 .. seed0 + n - 1 of synth_stress_config. */
int synth_preview_stress(uint64_t seed0, size_t n, const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc);

/* ref.csv / new.csv of one scene of dir (a pairs directory). 0, -ENOENT
 * when the scene has no such files, or the failing call's code. */
int synth_preview_scene(const char *dir, const char *scene,
			const struct rt_params *p,
			const struct rt_preview_params *pp,
			struct synth_preview_score *acc);

void synth_preview_add(struct synth_preview_score *into,
		       const struct synth_preview_score *s);
void synth_preview_clear(struct synth_preview_score *s);
double synth_preview_found(const struct synth_preview_score *s);  /* share */
double synth_preview_contra(const struct synth_preview_score *s); /* share */
double synth_preview_latency(const struct synth_preview_score *s,
			     double q);	/* quantile q of the latencies, s */

#endif
