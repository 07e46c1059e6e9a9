/* params.c: the method's default parameters (method.md §4-§6). */
#include <math.h>

#include "core/params.h"

void rt_params_default(struct rt_params *p)
{
	*p = (struct rt_params){
		.delta_e_min = 2.0,
		.area_max_pct = 0.1,
		.area_use_neighbours = 1,
		.suppress_s = 0.25,
		.local_max_rel_eps = 1e-9,
		.square_weight = 0.5,
		.square_gate = 2.0,
		.peak_gate_sigmas = 2.5,
		.rescue_sigmas = 3.0,
		.rescue_snr_max = 20.0,
		.guide_radius_s = 0.05,
		.rescue_delta_e = 0.35,
		.instant_radius_s = 0.1,
		.instant_de_rel = 1.0,
		.instant_subsample = 1,
		.local_weight = 0.0,
		.local_window_s = 0.25,
		.local_snr_off = 6.0,
		.local_snr_full = 12.0,
		.fix_counts = 1,
		.bar_cost = 7.0,
		.bar_rel = 0.6,
		.bar_cost_min = 5.0,
		.bar_window_cells = 10,
		.max_rounds = 3,
		.hypotheses = 1,
		.hyp_cand_rel = 0.12,
		.hyp_noise_sigmas = 3.0,
		.hyp_report_rel = 0.3,
		.hyp_report_sigmas = 5.0,
		.hyp_partner_rel = 0.3,
		.hyp_partner_sigmas = 2.5,
		.hyp_skip = 1.0,
		.hyp_end_factor = 0.85,
		.hyp_tempo_w = 3.0,
		.hyp_tempo_clip = 2.0,
		.hyp_sign = 0.0,
		.hyp_amp_w = 0.5,
		.hyp_amp_clip = 8.0,
		.hyp_trust_de = 8.0,
		.hyp_sure_sigmas = 4.0,
		.blend_samples = 4,
		.full_max_cells = (size_t)16 << 20,
		.band_radius = 96,
		.coarse_factor = 0,
		.regularization = 1.0,
		.w_aligned = 1.0,
		.w_broken = 0.2,
		.w_neighbour = 0.2,
		.handle_mode = RT_HANDLES_KEEP_ANGLE,
		.snap_max_frames = INFINITY,
		.warp_anchors = 0,
		.amplitude = 0,
		.amplitude_window = 3,
		.gain_min = 0.25,
		.gain_max = 4.0,
		.smooth_strict = 0,
		.ends_unit_scale = 0,
		.no_overshoot = 1,
		.authors_compat = 0,
	};
}

int rt_params_warp_anchors(const struct rt_params *p)
{
	return p->warp_anchors || p->authors_compat;
}

int rt_params_ends_unit_scale(const struct rt_params *p)
{
	return p->ends_unit_scale || p->authors_compat;
}

int rt_params_smooth_strict(const struct rt_params *p)
{
	return p->smooth_strict || p->authors_compat;
}

int rt_params_no_overshoot(const struct rt_params *p)
{
	return p->no_overshoot && !p->authors_compat;
}

int rt_params_snap_by_offset(const struct rt_params *p)
{
	return !p->authors_compat;
}
