/* params.h: every tunable of the analysis and of the retiming, in one struct.
 * rt_params_default() gives the method's defaults (../shared/method.md);
 * callers change fields afterwards. Units are in the field names. */
#ifndef RT_CORE_PARAMS_H
#define RT_CORE_PARAMS_H

#include <stddef.h>

enum rt_handle_mode {
	RT_HANDLES_KEEP_ANGLE = 0,	/* scale the whole handle vector */
	RT_HANDLES_TIME_ONLY,		/* scale only its time component */
};

struct rt_params {
	/* §4 peak correspondences */
	double	delta_e_min;		/* ΔE must exceed this (std units), 2 */
	double	area_max_pct;		/* detour area below this, % of rect, 0.1 */
	int	area_use_neighbours;	/* D = min over k-1, k, k+1; 1 */
	double	suppress_s;		/* one peak per window on both axes, 0.25 s */
	double	local_max_rel_eps;	/* ΔE ties within this relative gap, 1e-9 */
	double	square_weight;		/* weight of the 3x3-square ΔE in the
					 * score, 0 = the spec's cell ΔE only */
	double	local_weight;	/* share of the local ΔE (detours within
					 * local_window_s of the path) added to
					 * the global one, 0 = spec only */
	double	local_window_s;	/* ... band half-width, s, 0.25 */
	double	local_snr_off;	/* ... none at this SNR (H / noise) or
					 * below, 6 */
	double	local_snr_full;	/* ... all of it at this or above, 12 */
	double	instant_radius_s;	/* a peak moves along the path to where
					 * both takes peak, within this, 0.1 s */
	int	instant_subsample;	/* ... then a sub-sample offset from the
					 * peak's parabola; 1 */
	double	instant_de_rel;		/* ... among cells of a ΔE within this
					 * share of the peak's, 1 = any */
	double	square_gate;		/* ... counted where both takes exceed
					 * this |z| within ±2 samples, 2 */
	double	peak_gate_sigmas;	/* a match needs both takes this many
					 * noise levels high within ±2, 0 = off */
	double	rescue_sigmas;		/* ... at this many, rescue_delta_e will
					 * do, 0 = off */
	double	guide_radius_s;	/* a path that misses a clear pair of
					 * the hypothesis is matched again in
					 * a band this wide around its pairs,
					 * 0 = off */
	double	rescue_snr_max;	/* ... only where the lower take's SNR
					 * (H over noise) is below this */
	double	rescue_delta_e;		/* ... that lower ΔE */

	/* §5 different impulse counts */
	int	fix_counts;		/* detect and handle extras; 1 */
	double	bar_cost;		/* C above this is a bar (std units), 7 */
	double	bar_rel;		/* ... or above this times the median
					 * matched impulse height; 0 = off, 0.6 */
	double	bar_cost_min;		/* ... but never below this, 5 */
	size_t	bar_window_cells;	/* "far from a peak", path cells, 10 */
	size_t	max_rounds;		/* edit + rematch rounds at most, 3 */
	/* ... which impulses one take lacks (core/hypotheses.h): */
	int	hypotheses;		/* decide on impulse candidates, else
					 * by bars on the path; 1 */
	double	hyp_cand_rel;		/* candidate: |z| >= this * H, 0.12 */
	double	hyp_noise_sigmas;	/* ... and >= this * noise level, 3 */
	double	hyp_report_rel;		/* left out and >= this * H: an
					 * unmatched impulse, 0.3 */
	double	hyp_report_sigmas;	/* ... and >= this * noise level, 5 */
	double	hyp_partner_rel;	/* ... unless the other take peaks where
					 * it would pair, this share of its
					 * relative height, 0 = no check; 0.3 */
	double	hyp_partner_sigmas;	/* ... and this many noise levels, 2.5 */
	double	hyp_skip;		/* cost of leaving an impulse of height
					 * H out, 1 */
	double	hyp_end_factor;		/* ... times this before the first or
					 * after the last pair, 0.85 */
	double	hyp_tempo_w;		/* weight of (Δ log tempo)^2, 3 */
	double	hyp_tempo_clip;		/* ... tempo ratios clipped at this, 2 */
	double	hyp_sign;		/* cost of pairing opposite signs, 0:
					 * the peak sample's lobe may differ */
	double	hyp_amp_w;		/* weight of |Δ log height|, 0.5 */
	double	hyp_amp_clip;		/* height ratios clipped at this, 8 */
	double	hyp_trust_de;		/* first-pass pairs a hypothesis
					 * contradicts veto it when their ΔE
					 * sums to this and more than the
					 * kept ones', 8 */
	double	hyp_sure_sigmas;	/* ... never when it leaves out no
					 * candidate this many noise levels
					 * high, 0 = off; 4 */
	size_t	blend_samples;		/* cross-fade at a signal splice, 4 */

	/* Memory: full tables up to this many cells, else a band around a
	 * coarse-to-fine path (see dtw.h); at least 1. */
	size_t	full_max_cells;		/* 16 Mi cells = 132 MiB of tables */
	size_t	band_radius;		/* band half-width, samples, 96 */
	size_t	coarse_factor;		/* decimation per coarse level, 0 = 2 */

	/* §6 retiming. The w_* and regularization are ROW weights of the
	 * least-squares system, as in the authors' code: a term's energy
	 * weight is (regularization * w)^2 (see retime.h). */
	double	regularization;		/* user weight on the smoothness terms, 1 */
	double	w_aligned;		/* λ- vs λ+ at a smooth key, 1 */
	double	w_broken;		/* λ- vs λ+ at a broken key, 0.2 */
	double	w_neighbour;		/* λk+ vs λk+1-, 0.2 */
	enum rt_handle_mode handle_mode;
	double	snap_max_frames;	/* snap only within this, INFINITY = any */
	int	warp_anchors;		/* include the path end points in the warp; 0
					 * (§6.2: keys outside the matches move
					 * with the neighbouring interval's rate) */
	int	amplitude;		/* scale values by impulse gains; 0 */
	size_t	amplitude_window;	/* ± samples around an impulse, 3 */
	double	gain_min;		/* gains clamped to [min, max]: 0.25, 4 */
	double	gain_max;
	int	smooth_strict;		/* the authors' smooth-key test (curves.h),
					 * for comparison only; 0 */
	int	ends_unit_scale;	/* target 1 for λ0- and λn-1+ (the authors'),
					 * else the extrapolated slope; 0 */
	int	no_overshoot;		/* clamp handles so that no retimed bezier
					 * segment leaves its original value
					 * range (retime.h); 1 */
	int	authors_compat;		/* the authors' retiming, for their
					 * expected.json: keys snapped onto the
					 * new impulses, the path's end points in
					 * the warp, unit end scales, their smooth
					 * test, no clamp; 0 */
};

void rt_params_default(struct rt_params *p);

/* The retiming switches as in force: authors_compat turns on warp_anchors,
 * ends_unit_scale and smooth_strict and turns off no_overshoot and the
 * snap by offset, whatever those fields say. */
int rt_params_warp_anchors(const struct rt_params *p);
int rt_params_ends_unit_scale(const struct rt_params *p);
int rt_params_smooth_strict(const struct rt_params *p);
int rt_params_no_overshoot(const struct rt_params *p);
int rt_params_snap_by_offset(const struct rt_params *p);

#endif
