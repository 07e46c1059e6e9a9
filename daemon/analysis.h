/* analysis.h: correspondence and retiming as the daemon runs them, on the
 * worker thread: the same steps as `retimectl correspond` / `retime`
 * (docs/formats.md), so a daemon answer and the command line's output are
 * the same JSON for the same inputs:
 *   1. each take's rate is its median interval; both are resampled, each
 *      from its first to its last sample, at the higher of the two rates;
 *   2. rt_correspond();
 *   3. retime: the curves parsed and channels selected, then
 *      rt_apply_corr() (core/apply.h, the step retimectl runs too: edits,
 *      timelines, warp pairs, rt_retime, amplitude gains); the result
 *      document of formats/result_json.h.
 * Pure computation plus jansson; no I/O, no logging (errors go back in
 * struct rt_rpc_err). Costs: those of the core calls. */
#ifndef RT_DAEMON_ANALYSIS_H
#define RT_DAEMON_ANALYSIS_H

#include <jansson.h>
#include <stddef.h>

#include "core/params.h"
#include "protocol/rpc.h"

/* One take's raw samples (borrowed), named for messages ("ref"). */
struct rtd_sig_in {
	const double	*t;
	const double	*v;
	size_t		n;
	const char	*field;
};

struct rtd_retime_in {
	const char	*curves;		/* a curves document as JSON text */
	size_t		curves_len;
	double		ref_frame_at_t0;
	double		new_frame_at_t0;
	const char	**channels;		/* NULL with n 0: every curve */
	size_t		n_channels;
};

/* The correspondence object of `retimectl correspond --json`.
 * max_cells: the cap on ref x new samples of the common grid (the
 * server's max_correspond_cells; 0 = none), checked before the DTW.
 * 0, RT_ESHORT, RT_ETOOBIG (resampling past the sample limit, or over
 * max_cells: data {limit, max, value, ref_samples, new_samples}),
 * RT_ENOMATCH, -ENOMEM; err says which side. */
int rtd_analysis_correspond(const struct rtd_sig_in *ref,
			    const struct rtd_sig_in *new_,
			    const struct rt_params *p, size_t max_cells,
			    json_t **ret, struct rt_rpc_err *err);

/* The retime document of `retimectl retime -o`. Also RT_EINPUT and the
 * curves codes with err's where naming "params.curves...". */
int rtd_analysis_retime(const struct rtd_sig_in *ref,
			const struct rtd_sig_in *new_,
			const struct rt_params *p, size_t max_cells,
			const struct rtd_retime_in *in, json_t **ret,
			struct rt_rpc_err *err);

/* Applies {NAME: VALUE} (numbers, booleans or strings as --param takes
 * them) to p. 0 or -EINVAL naming "params.NAME". */
int rtd_analysis_params(const json_t *obj, struct rt_params *p,
			struct rt_rpc_err *err);

#endif
