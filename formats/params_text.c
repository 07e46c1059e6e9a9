/* params_text.c: the rt_params field table, text parsing and JSON.
 * One row per field: name, kind, offset, allowed range, help. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "formats/params_text.h"

enum kind { K_REAL, K_COUNT, K_SWITCH, K_MODE };

struct row {
	struct rt_param_info info;
	enum kind	kind;
	size_t		off;
	double		min;		/* reals: inclusive range */
	double		max;		/* INFINITY allows "inf" */
};

#define REAL(f, lo, hi, h) \
	{ { #f, "real", h }, K_REAL, offsetof(struct rt_params, f), lo, hi }
#define COUNT(f, lo, h) \
	{ { #f, "count", h }, K_COUNT, offsetof(struct rt_params, f), lo, 0 }
#define SWITCH(f, h) \
	{ { #f, "switch", h }, K_SWITCH, offsetof(struct rt_params, f), 0, 1 }

/* A max of DBL_MAX keeps a real finite; INFINITY admits "inf". */
#define FINITE DBL_MAX

static const struct row rows[] = {
	REAL(delta_e_min, 0, FINITE,
	     "ΔE a peak must exceed, std units (2)"),
	REAL(area_max_pct, 0, 100,
	     "detour area below this, % of the grid rectangle (0.1)"),
	SWITCH(area_use_neighbours,
	       "area = min over the cell and its two path neighbours (1)"),
	REAL(suppress_s, 0, FINITE,
	     "one peak per window on both axes, seconds (0.25)"),
	REAL(local_max_rel_eps, 0, 1,
	     "ΔE ties within this relative gap (1e-9)"),
	REAL(square_weight, 0, FINITE,
	     "weight of the 3x3-square ΔE that adds broad impulses, 0 = the spec's cell test only (0.5)"),
	REAL(square_gate, 0, FINITE,
	     "... counted where both takes exceed this |z| within +-2 samples (2)"),
	SWITCH(fix_counts, "detect and handle unmatched impulses (1)"),
	REAL(bar_cost, 0, FINITE,
	     "cost above this is a bar, std units (7)"),
	REAL(bar_rel, 0, FINITE,
	     "... or above this times the median matched height, 0 = off (0.6)"),
	REAL(bar_cost_min, 0, FINITE,
	     "... but never below this, std units (5)"),
	COUNT(bar_window_cells, 0, "\"far from a peak\", path cells (10)"),
	COUNT(max_rounds, 0, "edit and rematch rounds at most (3)"),
	COUNT(blend_samples, 0, "cross-fade at a signal splice, samples (4)"),
	COUNT(full_max_cells, 1,
	      "full DTW tables up to this many cells, else banded (16777216)"),
	COUNT(band_radius, 1, "band half-width, samples (96)"),
	COUNT(coarse_factor, 0, "coarse pass decimation, 0 = auto (0)"),
	REAL(regularization, 0, FINITE,
	     "weight of the tangent smoothness terms, 0 = piecewise (1)"),
	REAL(w_aligned, 0, FINITE, "λ- vs λ+ at a smooth key (1)"),
	REAL(w_broken, 0, FINITE, "λ- vs λ+ at a broken key (0.2)"),
	REAL(w_neighbour, 0, FINITE, "λk+ vs λk+1- (0.2)"),
	{ { "handle_mode", "mode",
	    "keep_angle scales whole handles, time_only their time (keep_angle)" },
	  K_MODE, offsetof(struct rt_params, handle_mode), 0, 1 },
	REAL(snap_max_frames, 0, INFINITY,
	     "snap matches to keys only within this many frames (inf)"),
	SWITCH(warp_anchors, "the path's end points join the warp (0)"),
	SWITCH(amplitude,
	       "scale values by the impulses' gains (docs/formats.md) (0)"),
	COUNT(amplitude_window, 0,
	      "gain window: +- samples around each impulse (3)"),
	REAL(gain_min, 0, FINITE, "gains clamped to at least this (0.25)"),
	REAL(gain_max, 0, FINITE, "gains clamped to at most this (4)"),
	SWITCH(smooth_strict,
	       "the authors' smooth-key test (exactly collinear handles) (0)"),
	SWITCH(ends_unit_scale,
	       "target 1 for the outermost tangent scales, as the authors (0)"),
	SWITCH(no_overshoot,
	       "clamp handles so no retimed segment leaves its value range (1)"),
	SWITCH(authors_compat,
	       "retime as the authors did: keys onto the impulses, end points in the warp, no clamp (0)"),
	/* the correspondence's instants, local ΔE and hypotheses (issue 12) */
	REAL(local_weight, 0, FINITE,
	     "share of the local ΔE (detours within local_window_s of the path) added to the global ΔE (0)"),
	REAL(local_window_s, 0, FINITE,
	     "... the band's half-width around the path, seconds (0.25)"),
	REAL(peak_gate_sigmas, 0, FINITE,
	     "a match needs both takes this many noise levels high within 2 samples, 0 = off (0)"),
	REAL(rescue_sigmas, 0, FINITE,
	     "... where both are this many noise levels high, rescue_delta_e will do, 0 = off (0)"),
	REAL(guide_radius_s, 0, FINITE,
	     "a DTW path that misses a clear pair of the hypothesis is matched again within this of its pairs, seconds, 0 = off (0.25)"),
	REAL(rescue_snr_max, 0, INFINITY,
	     "... only in takes whose SNR (typical impulse height over noise level) is below this (20)"),
	REAL(rescue_delta_e, 0, FINITE,
	     "... that lower ΔE threshold (1)"),
	REAL(local_snr_off, 0, FINITE,
	     "... none of it at this SNR (impulse height over noise level) or below (6)"),
	REAL(local_snr_full, 0, FINITE,
	     "... all of it at this SNR or above (12)"),
	REAL(instant_radius_s, 0, FINITE,
	     "a peak moves along the path to the cell where both takes peak, within this, seconds, 0 = off (0.1)"),
	SWITCH(instant_subsample,
	       "... then a sub-sample offset from the peak's parabola, within one lobe (1)"),
	REAL(instant_de_rel, 0, 1,
	     "... among the cells whose ΔE is within this share of the peak's, 1 = any (1)"),
	SWITCH(hypotheses,
	       "decide unmatched impulses on impulse candidates, 0 = by bars on the path (1)"),
	REAL(hyp_cand_rel, 0, FINITE,
	     "impulse candidate: |z| at least this times the take's impulse height (0.12)"),
	REAL(hyp_noise_sigmas, 0, FINITE,
	     "... and at least this many noise levels (3)"),
	REAL(hyp_report_rel, 0, FINITE,
	     "a candidate left out at least this times the height is unmatched (0.3)"),
	REAL(hyp_report_sigmas, 0, FINITE,
	     "... and at least this many noise levels (5)"),
	REAL(hyp_partner_rel, 0, FINITE,
	     "... unless the other take peaks where it would pair, this share of its relative height, 0 = no check (0.3)"),
	REAL(hyp_partner_sigmas, 0, FINITE,
	     "... and this many noise levels (2.5)"),
	REAL(hyp_skip, 0, FINITE,
	     "cost of leaving out a candidate of the take's height (1)"),
	REAL(hyp_end_factor, 0, FINITE,
	     "... times this before the first or after the last pair (0.85)"),
	REAL(hyp_tempo_w, 0, FINITE,
	     "weight of the squared change of log tempo between pairs (3)"),
	REAL(hyp_tempo_clip, 1, FINITE,
	     "... tempo changes clipped at this ratio (2)"),
	REAL(hyp_sign, 0, FINITE, "cost of pairing impulses of opposite sign (0)"),
	REAL(hyp_amp_w, 0, FINITE,
	     "weight of the height mismatch of a pair, |log ratio| to each take's height (0.5)"),
	REAL(hyp_amp_clip, 1, FINITE,
	     "height ratios between takes clipped at this (8)"),
	REAL(hyp_trust_de, 0, INFINITY,
	     "first-pass pairs a hypothesis contradicts veto it when their ΔE sums to this and more than the kept ones' (8)"),
	REAL(hyp_sure_sigmas, 0, FINITE,
	     "... never when it leaves out no candidate of either take this many noise levels high, 0 = off (4)"),
};

static const char *const mode_names[] = {
	[RT_HANDLES_KEEP_ANGLE] = "keep_angle",
	[RT_HANDLES_TIME_ONLY] = "time_only",
};

const struct rt_param_info *rt_param_info_at(size_t i)
{
	return i < RT_ARRAY_SIZE(rows) ? &rows[i].info : NULL;
}

static const struct row *find_row(const char *name)
{
	for (size_t i = 0; i < RT_ARRAY_SIZE(rows); i++)
		if (strcmp(rows[i].info.name, name) == 0)
			return &rows[i];
	return NULL;
}

int rt_params_names(char *buf, size_t size)
{
	size_t len = 0;

	if (size)
		buf[0] = '\0';
	for (size_t i = 0; i < RT_ARRAY_SIZE(rows); i++) {
		int w = snprintf(buf + len, size - len, "%s%s", i ? ", " : "",
				 rows[i].info.name);

		if (w < 0 || (size_t)w >= size - len)
			return -ENAMETOOLONG;
		len += (size_t)w;
	}
	return 0;
}

int rt_params_known(const char *name)
{
	return find_row(name) != NULL;
}

static int unknown_name(const char *name, struct rt_fmt_err *e)
{
	char list[RT_PARAMS_NAMES_MAX];

	rt_params_names(list, sizeof(list));
	rt_fmt_err_set(e, "", 0, 0,
		       "unknown parameter '%.60s': expected one of: %s", name,
		       list);
	return RT_EINPUT;
}

static int parse_real(const struct row *r, const char *s, double *ret,
		      struct rt_fmt_err *e)
{
	char *end;
	double x;

	errno = 0;
	x = strtod(s, &end);
	if (end == s || *end != '\0' || isnan(x) ||
	    (isinf(x) && r->max != INFINITY) || x < r->min || x > r->max) {
		char range[64];

		if (r->max == INFINITY)
			snprintf(range, sizeof(range), ">= %g (or inf)", r->min);
		else if (r->max == DBL_MAX)
			snprintf(range, sizeof(range), ">= %g", r->min);
		else
			snprintf(range, sizeof(range), "in [%g, %g]", r->min,
				 r->max);
		rt_fmt_err_set(e, "", 0, 0,
			       "%s: '%.40s' is not valid: expected a number %s",
			       r->info.name, s, range);
		return RT_EINPUT;
	}
	*ret = x;
	return 0;
}

static int parse_count(const struct row *r, const char *s, size_t *ret,
		       struct rt_fmt_err *e)
{
	unsigned long long x;
	char *end;

	errno = 0;
	x = strtoull(s, &end, 10);
	if (end == s || *end != '\0' || s[0] == '-' || s[0] == '+' ||
	    errno == ERANGE || x > SIZE_MAX || (double)x < r->min) {
		rt_fmt_err_set(e, "", 0, 0,
			       "%s: '%.40s' is not valid: expected a whole number >= %g",
			       r->info.name, s, r->min);
		return RT_EINPUT;
	}
	*ret = (size_t)x;
	return 0;
}

static int parse_switch(const struct row *r, const char *s, int *ret,
			struct rt_fmt_err *e)
{
	static const char *const on[] = { "1", "true", "yes", "on" };
	static const char *const off[] = { "0", "false", "no", "off" };

	for (size_t i = 0; i < RT_ARRAY_SIZE(on); i++) {
		if (strcasecmp(s, on[i]) == 0) {
			*ret = 1;
			return 0;
		}
		if (strcasecmp(s, off[i]) == 0) {
			*ret = 0;
			return 0;
		}
	}
	rt_fmt_err_set(e, "", 0, 0,
		       "%s: '%.40s' is not valid: expected 0 or 1 (true/false)",
		       r->info.name, s);
	return RT_EINPUT;
}

static int parse_mode(const struct row *r, const char *s,
		      enum rt_handle_mode *ret, struct rt_fmt_err *e)
{
	for (size_t i = 0; i < RT_ARRAY_SIZE(mode_names); i++) {
		if (strcasecmp(s, mode_names[i]) == 0) {
			*ret = (enum rt_handle_mode)i;
			return 0;
		}
	}
	rt_fmt_err_set(e, "", 0, 0,
		       "%s: '%.40s' is not valid: expected keep_angle or time_only",
		       r->info.name, s);
	return RT_EINPUT;
}

int rt_params_set(struct rt_params *p, const char *name, const char *value,
		  struct rt_fmt_err *e)
{
	const struct row *r = find_row(name);
	char *field = (char *)p;

	if (!r)
		return unknown_name(name, e);
	field += r->off;
	switch (r->kind) {
	case K_REAL: {
		double x;
		int rc = parse_real(r, value, &x, e);

		if (rc == 0)
			memcpy(field, &x, sizeof(x));
		return rc;
	}
	case K_COUNT: {
		size_t x;
		int rc = parse_count(r, value, &x, e);

		if (rc == 0)
			memcpy(field, &x, sizeof(x));
		return rc;
	}
	case K_SWITCH: {
		int x;
		int rc = parse_switch(r, value, &x, e);

		if (rc == 0)
			memcpy(field, &x, sizeof(x));
		return rc;
	}
	case K_MODE: {
		enum rt_handle_mode x;
		int rc = parse_mode(r, value, &x, e);

		if (rc == 0)
			memcpy(field, &x, sizeof(x));
		return rc;
	}
	}
	return -EINVAL;
}

int rt_params_set_kv(struct rt_params *p, const char *kv,
		     struct rt_fmt_err *e)
{
	const char *eq = strchr(kv, '=');
	char name[64];
	size_t n;

	if (!eq) {
		rt_fmt_err_set(e, "", 0, 0,
			       "'%.60s': expected NAME=VALUE", kv);
		return RT_EINPUT;
	}
	n = (size_t)(eq - kv);
	if (n >= sizeof(name))
		return unknown_name(kv, e);
	memcpy(name, kv, n);
	name[n] = '\0';
	return rt_params_set(p, name, eq + 1, e);
}

int rt_params_get(const struct rt_params *p, const char *name, char *buf,
		  size_t size)
{
	const struct row *r = find_row(name);
	const char *field = (const char *)p;

	if (!r)
		return -ENOENT;
	field += r->off;
	switch (r->kind) {
	case K_REAL: {
		double x;

		memcpy(&x, field, sizeof(x));
		if (isinf(x)) {
			snprintf(buf, size, "inf");
			break;
		}
		/* Shortest text that reads back exactly: 0.1, not
		 * 0.10000000000000001. */
		for (int prec = 15; prec <= 17; prec++) {
			snprintf(buf, size, "%.*g", prec, x);
			if (strtod(buf, NULL) == x)
				break;
		}
		break;
	}
	case K_COUNT: {
		size_t x;

		memcpy(&x, field, sizeof(x));
		snprintf(buf, size, "%zu", x);
		break;
	}
	case K_SWITCH: {
		int x;

		memcpy(&x, field, sizeof(x));
		snprintf(buf, size, "%d", x != 0);
		break;
	}
	case K_MODE: {
		enum rt_handle_mode x;

		memcpy(&x, field, sizeof(x));
		snprintf(buf, size, "%s",
			 (unsigned)x < RT_ARRAY_SIZE(mode_names) ?
			 mode_names[x] : "keep_angle");
		break;
	}
	}
	return 0;
}

static json_t *row_json(const struct row *r, const struct rt_params *p)
{
	const char *field = (const char *)p + r->off;
	char buf[64];

	switch (r->kind) {
	case K_REAL: {
		double x;

		memcpy(&x, field, sizeof(x));
		return isfinite(x) ? json_real(x) : json_string("inf");
	}
	case K_COUNT: {
		size_t x;

		memcpy(&x, field, sizeof(x));
		return json_integer((json_int_t)x);
	}
	case K_SWITCH: {
		int x;

		memcpy(&x, field, sizeof(x));
		return json_boolean(x);
	}
	case K_MODE:
		rt_params_get(p, r->info.name, buf, sizeof(buf));
		return json_string(buf);
	}
	return NULL;
}

json_t *rt_params_json(const struct rt_params *p)
{
	json_t *o = json_object();

	if (!o)
		return NULL;
	for (size_t i = 0; i < RT_ARRAY_SIZE(rows); i++) {
		if (json_object_set_new(o, rows[i].info.name,
					row_json(&rows[i], p)) < 0) {
			json_decref(o);
			return NULL;
		}
	}
	return o;
}
