/* synth_gen.h: synthetic impulse-signal pairs with known ground truth, for
 * the accuracy report (tests/synth), its unit test and the benchmarks.
 *
 * A case is a reference take and a new take of the same gestures: sharp
 * biphasic spikes (a Ricker wavelet plus a share of the first derivative of
 * a Gaussian, main lobe 1-6 samples wide) over white + AR(1) noise at
 * 59.94 Hz, like ../shared/data/pairs/<scene>/ref.csv. Impulse times live on
 * one "virtual" reference timeline; a monotone piecewise-linear tempo map
 * takes them to the new take. An impulse may be drawn in one take only
 * (an extra in that take, at the end or in the middle).
 *
 * Everything is deterministic from (config, seed): a private xoshiro256**
 * generator seeded by splitmix64, no rand(). Cost O(n_ref + n_new). */
#ifndef RT_TESTS_SYNTH_GEN_H
#define RT_TESTS_SYNTH_GEN_H

#include <stddef.h>
#include <stdint.h>

#define SYNTH_RATE_HZ (60000.0 / 1001.0)	/* 59.94 Hz, as the real takes */

enum synth_take { SYNTH_REF = 0, SYNTH_NEW = 1 };

/* Where extra impulses go (in the take named by the field). */
struct synth_extras {
	unsigned ref_end;	/* after the last shared impulse */
	unsigned new_end;
	unsigned ref_mid;	/* between two shared impulses */
	unsigned new_mid;
};

/* The knobs of one scenario family. Ranges are [min, max]; "log" ranges
 * are drawn log-uniformly. */
struct synth_config {
	unsigned n_min, n_max;		/* shared impulses (ignored if n_ref_fixed) */
	double	gap_min_s, gap_max_s;	/* impulse spacing, log, both takes */
	double	tempo_min, tempo_max;	/* global speed of the new take, log:
					 * 2 = new take twice as fast */
	double	local_tempo;		/* log-amplitude of local speed changes,
					 * 0 = none; 0.35 = about ±40 % */
	double	seg_min_s, seg_max_s;	/* length of a constant-speed segment */
	double	snr_min, snr_max;	/* peak / noise std, log, per take */
	double	width_min, width_max;	/* main-lobe width, samples */
	double	width_jitter;		/* new/ref width ratio, log, ± this */
	double	amp_ratio;		/* new/ref amplitude ratio in [1/r, r], log */
	double	amp_spread;		/* |amp| per impulse in [1/s, s], log */
	double	lead_min_s, lead_max_s;	/* quiet time before the first impulse */
	double	tail_min_s, tail_max_s;	/* and after the last one, per take */
	struct synth_extras extras;
	int	same_height;		/* an extra as high as its neighbours
					 * in its take (their geometric mean) */
	size_t	n_ref_fixed;		/* benchmarks: exact lengths, 0 = free */
	size_t	n_new_fixed;
};

/* One impulse as drawn in one take. */
struct synth_impulse {
	double	t_s;		/* centre, continuous time */
	size_t	index;		/* nearest sample */
	double	amp;		/* signed peak value */
	double	width;		/* main lobe, samples */
	double	skew;		/* share of the antisymmetric part, [-1, 1] */
};

/* A true correspondence: the same gesture in both takes. */
struct synth_truth {
	size_t	ref_index;
	size_t	new_index;
	double	ref_t_s;
	double	new_t_s;
	double	width;		/* reference width, samples, for strata */
	double	amp_ratio;	/* |new amp| / |ref amp| */
};

/* An impulse one take has and the other lacks. lo..hi brackets, in the
 * other take, the stretch where it "should" be (from the neighbouring
 * shared impulses, or that take's end). */
struct synth_extra {
	enum synth_take take;
	size_t	index;		/* in its own take */
	double	t_s;
	int	at_end;		/* 1: after the last shared impulse */
	size_t	other_lo;
	size_t	other_hi;
};

struct synth_case {
	uint64_t seed;
	double	rate_hz;
	double	*ref;		/* n_ref samples, owned */
	size_t	n_ref;
	double	*new_;		/* n_new samples, owned */
	size_t	n_new;
	struct synth_truth *truth;	/* in time order */
	size_t	n_truth;
	struct synth_extra *extra;
	size_t	n_extra;
	double	tempo;		/* global speed drawn */
	double	snr_ref;	/* drawn SNRs */
	double	snr_new;
};

/* The scenario families of docs/accuracy.md. */
enum synth_family {
	SYNTH_BASE = 0,
	SYNTH_TEMPO_LOCAL,
	SYNTH_SNR8,
	SYNTH_SNR4,
	SYNTH_AMPLITUDE,
	SYNTH_BROAD,
	SYNTH_CLOSE,
	SYNTH_EXTRA_NEW_END,
	SYNTH_EXTRA_REF_END,
	SYNTH_EXTRA_NEW_MID,
	SYNTH_EXTRA_REF_MID,
	SYNTH_MIXED,
	/* issue 12: extras that height alone cannot tell apart */
	SYNTH_SAME_NEW_END,
	SYNTH_SAME_REF_END,
	SYNTH_SAME_NEW_MID,
	SYNTH_SAME_REF_MID,
	SYNTH_TWO_EXTRAS,
	SYNTH_MISS_PLUS_EXTRA,
	SYNTH_N_FAMILIES
};

const char *synth_family_name(enum synth_family f);
const char *synth_family_what(enum synth_family f);	/* one line */
/* SYNTH_N_FAMILIES when the name is unknown. */
enum synth_family synth_family_by_name(const char *name);
void synth_family_config(enum synth_family f, struct synth_config *ret);
/* Not a family (no row of the correspondence tables, not in any
 * overall): tempo_local with pace changes as large as the authors'
 * retimings, speed x e^U(-0.7, 0.7) per 0.5-1.5 s segment (up to 2x
 * either way; theirs 2-2.7x between gestures), for the preview's stress
 * row. Its case seeds: synth_case_seed(SYNTH_N_FAMILIES, seed). */
void synth_stress_config(struct synth_config *ret);
extern const char synth_stress_what[];

/* Draws one case; *ret owns its arrays (synth_case_clear). Gaps that the
 * tempo map would squeeze below gap_min_s in the new take are stretched,
 * so every draw succeeds. synth_generate_family also draws which extras
 * the end and mixed families get. 0, -EINVAL (bad config), -ENOMEM. */
int synth_generate(const struct synth_config *cfg, uint64_t seed,
		   struct synth_case *ret);
int synth_generate_family(enum synth_family f, uint64_t seed,
			  struct synth_case *ret);
void synth_case_clear(struct synth_case *c);

/* Per-family, per-seed case seed, so families never share draws. */
uint64_t synth_case_seed(enum synth_family f, uint64_t seed);

#endif
