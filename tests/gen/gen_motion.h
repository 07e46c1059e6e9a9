/* gen_motion.h: when and how each hand moves: a track per hand (its rest
 * pose, a slow idle sway, and a list of gestures at known impulse frames),
 * and the pose at any instant.
 *
 * THE TRUTH. Every gesture is a fast motion that ends abruptly: the tap's
 * fall meets the desk, the snap's flick hits its stop, the opening fingers
 * reach full spread. Its impulse frame K is the frame whose timestamp
 * t_K = K / fps is exactly the instant of that stop: the hand's speed
 * grows over the wind-up (position ~ u^2: constant acceleration, the speed
 * peaking at twice its mean) and drops to zero at t_K, so the acceleration
 * — the time derivative of the mean flow, the impulse signal s — is a
 * Dirac at t_K. In a sampled signal the step of mean flow lies between
 * the pair (K-1, K), still moving, and the pair (K, K+1), at rest (with
 * motion blur, K's own exposure still moves a little); the central
 * difference of the mean flow peaks on the samples of those two pairs,
 * whichever instant of its pair a pipeline dates a sample with: within
 * one frame of K. Around it, the wind-up accelerates windup * fps / 2
 * times more gently (2 for a snap, 5 for a tap) just before t_K; the
 * preparation, return and idle sway are kinematically gentler still (10x
 * and more with 0.6 s between impulses, ~3x at the closest gap), though
 * DIS measures them with bumps of up to ~0.2 of an impulse.
 *
 * A gesture's phases, in time order: preparation (ease to the start state,
 * e.g. lift the hand, close the fist), a short pre-hold, the wind-up to
 * the stop at t_K, a hold, and the return to rest (raised cosine). Between
 * close impulses the wind-up shortens (at most 30 % of the gap), the
 * return and the next preparation shorten and overlap; gen_track_plan()
 * refuses impulses closer than GEN_MIN_GAP_S (where the return would get
 * as violent as the impulse). A first impulse too early for its
 * preparation finds the hand already prepared when the take starts (hand
 * raised, fist closed), as a supervisor would hold it. */
#ifndef GEN_MOTION_H
#define GEN_MOTION_H

#include <stddef.h>
#include <stdint.h>

#include "gen/gen_hand.h"
#include "gen/gen_rng.h"

#define GEN_MAX_GESTURES 256
#define GEN_MIN_GAP_S 0.30

enum gen_kind { GEN_TAP = 0, GEN_SNAP, GEN_OPEN, GEN_N_KINDS };
enum gen_side { GEN_FULL = 0, GEN_LEFT, GEN_RIGHT };

const char *gen_kind_name(enum gen_kind k);	/* "tap", "snap", "open" */
int gen_kind_parse(const char *s, enum gen_kind *ret);
const char *gen_side_name(enum gen_side s);	/* "full", "left", "right" */

struct gen_gesture {
	int64_t		frame;		/* impulse frame K */
	enum gen_kind	kind;
	double		amp;		/* amplitude factor, ~1 */
	double		dir;		/* snap direction, +1 or -1 */
	/* phase durations, seconds (set by gen_track_plan) */
	double		prep, pre_hold, windup, hold, ret;
	int		prepared;	/* in its start state from t = 0 on */
};

struct gen_track {
	enum gen_side	side;
	struct gen_pose	rest;
	double		frame_h;	/* pixels: motion amplitudes scale with it */
	double		sway_amp, sway_f[2], sway_ph[2];
	size_t		n;
	struct gen_gesture g[GEN_MAX_GESTURES];
};

/* Rest pose and sway for a hand on side `side` of a w x h frame. */
void gen_track_init(struct gen_track *tr, enum gen_side side, int w, int h,
		    struct gen_rng *rng);

/* Appends a gesture at impulse frame `frame` (amplitude and direction
 * drawn from rng). -ENOSPC when full. */
int gen_track_add(struct gen_track *tr, int64_t frame, enum gen_kind kind,
		  struct gen_rng *rng);

/* Random impulse times over [0.5 s, seconds - 0.4 s], gaps in
 * [min_gap, 1.6 min_gap], kinds drawn from the `kinds` bit mask. */
int gen_track_random(struct gen_track *tr, double fps, double seconds,
		     double min_gap, unsigned kinds, struct gen_rng *rng);

/* Sorts the gestures and fits their phases between neighbours.
 * 0, or -ERANGE when two impulses are closer than GEN_MIN_GAP_S or the
 * first comes before its wind-up can happen (*ret_bad = its index). */
int gen_track_plan(struct gen_track *tr, double fps, size_t *ret_bad);

/* The pose at time t (seconds). */
void gen_track_pose(const struct gen_track *tr, double fps, double t,
		    struct gen_pose *ret);

#endif
