/* preview.h: live match preview (issue 19): the new take aligned online,
 * sample by sample, against a chosen reference take, and its impulses
 * matched to the reference's as they settle.
 *
 * Alignment: open-end DTW, the new take's prefix [0, y] against a
 * reference prefix of free length, with the offline local cost
 * C(x, y) = |a[x] - b[y]| and step pattern (method.md §3): one row of F
 * (new-take sample y, every reference x of the band) per sample. Past
 * 2 band_s of reference the row is the band of ± band_s around the
 * previous row's end (lo never moves back). The open end (the position,
 * and the band's centre) is the argmin of G / (x + y + 1), G the same
 * cells with a diagonal step counting twice (Dixon's online time
 * warping): on F a lagging path never pays for catching up.
 *
 * Impulses: a new-take sample is a candidate when |z| >= cand_z and it is
 * the largest |z| within the suppression window w = suppress_s * rate on
 * both sides, where on its left only candidates count (a sample in a
 * larger candidate's window is that gesture's, as offline only candidates
 * suppress); it settles when the window after it has been fed (w samples:
 * the latency). It is then matched with the method's tests restricted to
 * the settled part, rows [0, y]. The reference impulse it is judged
 * against is an anchor: of the next three reference impulses after the
 * last match (anchor_rel of the reference's H high, over the peak gate),
 * each gives an end of row y (at the tempo so far, short of the next
 * impulse) and a prior: the tempo change it implies, |ln(implied / so
 * far)|, plus anchor_skip per impulse passed over. The tempo so far is
 * the last two matches'; with one match, that match's from the origin,
 * unless past 4x either way (the lead-ins differ: the tempo is unknown,
 * taken as 1, its term weighted first_tempo_weight as before any match).
 * The path to each end is judged; of the anchors whose match lands on
 * them (within instant_radius_s) with a prior under anchor_max_prior,
 * the likeliest wins; with none, the candidate is projected at the tempo
 * so far onto the nearest reference impulse and judged there. The
 * tests: the peak gate (both takes peak_gate_sigmas noise levels high
 * within ±2 samples; the new take's noise level from a histogram of its
 * rows), ΔE exact for paths from (0, 0) to that end (the path avoiding a
 * cell crosses that cell's row entirely left or right of it: F from the
 * ring, B computed back from the end), at the best of the path cells
 * within ±2 rows of it; the detour area (min over the cell and its path
 * neighbours) against (N_ref - 1) times the new take's projected length;
 * a detour that leaves the ring of rows is not local (area +inf); the 3x3
 * square's ΔE (square_weight, square_gate) for broad impulses, as
 * offline. The match is placed where both takes peak along the path
 * within instant_radius_s, after the last match and the larger samples
 * of the window before the candidate. No rescue tier: online, with no
 * later match to keep it off a wrong anchor, it added contradictions.
 * A candidate that fails and is strong (unmatched_z) is reported
 * ambiguous when an anchor's match lands and passes every test but the
 * prior, up to ln 4 (the likeliest such anchor: an extra gesture, or the
 * pace changed that much; the real pairs' retimings do, 2-2.7x between
 * gestures);
 * else unmatched when it lies where the reference is quiet along the
 * path. Neither changes what later candidates are judged against, but
 * the candidate after an ambiguous one is judged under both readings:
 * when, read as an extra, it matches past the offered reference impulse
 * (leaving it unplayed) or fails (both matches of the pace-change
 * reading then over resolve_conf), and read as the pace change it
 * matches, the ambiguous gesture is matched after all (a MATCH with
 * resolved, sent before that candidate's) and the preview goes on from
 * the pace-change reading. When both readings match it (the extra one to
 * the offered impulse, the pace change to a later one: a tie), its match
 * waits: the extra reading's is sent when the next candidate settles and
 * that reading matches it; a next one neither matches waits too, once;
 * when only the pace change matches the one after it, or the take ends
 * first (rt_preview_finish), the pace change wins, the ambiguous gesture
 * resolved, the waiting ones sent as it reads them.
 * A weak match (ΔE under hold_rel delta_e_min: confidence under 0.26)
 * waits for the next candidate: a stronger match of that one to the same
 * reference impulse, judged as if the weak one had not been made,
 * replaces it; else the weak match is sent then (later than the
 * suppression window), before that candidate's own event.
 *
 * Normalization: the reference is z-scored over its whole take; the new
 * take by a running mean and variance seeded with the reference's raw
 * ones, weighted as norm_prior_s of samples: early rows are costed with
 * the statistics known then (not recomputed later).
 *
 * Input: raw (t, value per column) samples, resampled linearly onto the
 * reference's rate from the first sample's time, so new-take indices are
 * grid indices as offline after resampling.
 *
 * Costs: per pushed sample O(W) time, W = min(N_ref, 2 band_s rate + 1);
 * per settled candidate O((w + 8) W) more for each of <= 4 ends (B over
 * its rows, ΔE, detours), twice for one judged under both readings;
 * memory (4 w + 18) W doubles + O(N_ref) + 8 KiB (the noise histogram),
 * all allocated by rt_preview_new
 * (rt_preview_memory says how much): nothing allocated afterwards. */
#ifndef RT_CORE_PREVIEW_H
#define RT_CORE_PREVIEW_H

#include <stddef.h>

#include "core/params.h"
#include "core/signal.h"

struct rt_preview_params {
	size_t	column;		/* which value of each pushed sample, 0 */
	double	band_s;		/* band half-width, s; 0 = full rows, 20 */
	double	cand_z;		/* candidate: new-take |z| >= this, 1.5 */
	double	unmatched_z;	/* unmatched: |z| >= this, 4 */
	double	unmatched_rel;	/* ... and the reference's |z| within
				 * instant_radius_s of the path below this
				 * share of it, 0.35 */
	double	norm_prior_s;	/* weight of the reference's statistics in
				 * the new take's running ones, s, 1 */
	double	max_gap_s;	/* longest hole between pushed samples, 1 */
	double	max_sigmas;	/* a value further than this many running
				 * std from the running mean is refused, 1e4 */
	/* Which reference impulse a settled candidate is judged against
	 * (preview.c anchors): */
	double	anchor_rel;	/* an anchor is this share of H high, 0.2 */
	double	anchor_skip;	/* prior per anchor passed over, in shares
				 * of H, 0.2 */
	double	anchor_max_prior; /* likelier than this or not used, 0.35 */
	double	first_tempo_weight; /* the tempo term while the tempo is
				 * unknown, 0.25 */
	double	hold_rel;	/* a match with ΔE under this many
				 * delta_e_min waits for the next candidate,
				 * 1.3; 0 = none */
	double	resolve_conf;	/* an ambiguous gesture matched when the
				 * next one fails unless read as a pace
				 * change: both matches' confidence at least
				 * this, 0.5 (preview.c pace_explains);
				 * 0 to 1 */
};

void rt_preview_params_default(struct rt_preview_params *pp);

enum rt_preview_kind {
	RT_PREVIEW_MATCH = 0,	/* a new-take impulse and its reference one */
	RT_PREVIEW_UNMATCHED,	/* a new-take impulse with no counterpart */
	RT_PREVIEW_AMBIGUOUS,	/* a strong one that matches a reference
				 * impulse only if the pace changed past
				 * the prior: that match, or an extra */
};

struct rt_preview_event {
	enum rt_preview_kind kind;
	size_t	ref_index;	/* UNMATCHED: where the path puts it */
	size_t	new_index;	/* sample of the new take's grid */
	double	ref_t_s;	/* ref->t0_s + ref_index / rate */
	double	new_t_s;	/* first pushed time + new_index / rate */
	double	delta_e;	/* std units; NAN when not computed */
	double	area_pct;	/* detour area, % of the projected rectangle */
	double	confidence;	/* [0, 1): MATCH, AMBIGUOUS 1 - exp(-(ΔE -
				 * delta_e_min) / delta_e_min); UNMATCHED
				 * 1 - the reference/new height ratio */
	double	tempo_change;	/* AMBIGUOUS: the tempo the match implies
				 * over the tempo so far (> 1: the new take
				 * sped up); NAN otherwise */
	double	ahead_s;	/* (ref_t - ref t0) - (new_t - new t0): > 0
				 * when the new take is early; a copy of the
				 * reference delayed by d gives -d */
	int	resolved;	/* MATCH: of a gesture sent AMBIGUOUS
				 * before (same new_index), settled as a
				 * pace change by later ones or the take's
				 * end */
	size_t	emitted_at;	/* new-take sample fed when it settled */
	double	emitted_t_s;	/* ... and its time */
};

typedef struct rt_preview rt_preview;

/* ref: the reference take's series (raw, as rt_correspond takes it;
 * copied). p: the analysis parameters (delta_e_min, area_max_pct,
 * area_use_neighbours, suppress_s, instant_radius_s, square_weight,
 * square_gate, and rt_hyp_candidates' hyp_cand_rel, hyp_noise_sigmas);
 * pp NULL = defaults. 0, RT_ESHORT (n < 2), -EINVAL (rate, params),
 * RT_ENONFINITE, -ENOMEM. O(N_ref log N_ref). */
int rt_preview_new(const struct rt_series *ref, const struct rt_params *p,
		   const struct rt_preview_params *pp, rt_preview **ret);
void rt_preview_free(rt_preview *pv);

/* The most events one rt_preview_push or rt_preview_finish can write. */
size_t rt_preview_max_events(const rt_preview *pv);

/* Feeds one new-take sample: n_v values (the column of the params used)
 * at t_s. Writes the events it settles into ev (cap >= max_events) and
 * returns their count, or: -EINVAL (cap, n_v), RT_ENONFINITE (t or the
 * value not finite), RT_EORDER (t not after the previous one), -ERANGE
 * (a hole over max_gap_s, or a value past max_sigmas). A refused sample
 * changes nothing. O(W) per grid sample it completes. */
int rt_preview_push(rt_preview *pv, double t_s, const double *v,
		    size_t n_v, struct rt_preview_event *ev, size_t cap);

/* The take ended: settles the candidates whose window the end cut short,
 * and the decisions still waiting (a tie, then a held match; an
 * ambiguous gesture no later one settled stays ambiguous). Returns the
 * count written; pushing afterwards is -EINVAL. */
int rt_preview_finish(rt_preview *pv, struct rt_preview_event *ev,
		      size_t cap);

/* Grid samples of the new take aligned so far. */
size_t rt_preview_rows(const rt_preview *pv);

/* Where the new take's last sample aligns: the path's end in the
 * reference, and ahead_s there. -EAGAIN before the first sample. */
int rt_preview_position(const rt_preview *pv, size_t *ret_ref_index,
			double *ret_ahead_s);

/* Bytes allocated by rt_preview_new; constant for the object's life. */
size_t rt_preview_memory(const rt_preview *pv);

/* For tests: ΔE of cell (x, y) (h = 0) or of the 3x3 square around it
 * (h = 1) for the current problem: the best path from (0, 0) to the open
 * end of the last row (rt_preview_position) avoiding it, minus the best
 * path; (x, y) must lie on that path, y within the last w rows but not
 * the last h + 1. 0, -EINVAL. */
int rt_preview_delta_e(rt_preview *pv, size_t x, size_t y, size_t h,
		       double *ret);

#endif
