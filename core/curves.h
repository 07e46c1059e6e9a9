/* curves.h: keyframed animation curves, as DCCs hold them, and the edits
 * §5 of the method makes to them (repeat or remove a segment, crop).
 *
 * Times are animation frames (double), values are the channel's own units.
 * Handles are absolute [frame, value] positions, as in Blender's F-curves.
 * src fields let the format layer carry fields it does not interpret
 * through to the output: a key derived from input key i keeps src = i. */
#ifndef RT_CORE_CURVES_H
#define RT_CORE_CURVES_H

#include <stddef.h>
#include <stdint.h>

enum rt_interp {
	RT_INTERP_CONSTANT = 0,	/* stepped: value holds until the next key */
	RT_INTERP_LINEAR,
	RT_INTERP_BEZIER,
	RT_INTERP_OTHER,	/* easing families (sine, elastic, ...): moved
				 * like bezier, handles scaled */
};

enum rt_handle {
	RT_HANDLE_FREE = 0,
	RT_HANDLE_ALIGNED,
	RT_HANDLE_VECTOR,
	RT_HANDLE_AUTO,
	RT_HANDLE_AUTO_CLAMPED,
};

struct rt_key {
	double		t;		/* frame */
	double		v;
	double		hl[2];		/* left handle, absolute [frame, value] */
	double		hr[2];		/* right handle */
	enum rt_interp	interp;		/* of the segment leaving this key */
	enum rt_handle	hl_type;
	enum rt_handle	hr_type;
	int32_t		src;		/* input key index, -1 if none */
};

struct rt_curve {
	char		*name;		/* owned, e.g. "location Z" */
	struct rt_key	*keys;		/* n_keys, t strictly increasing */
	size_t		n_keys;
	int		retime;		/* 0: passed through untouched */
	int32_t		src;		/* input curve index */
};

struct rt_curveset {
	double		fps;		/* animation frames per second */
	struct rt_curve	*curves;
	size_t		n;
};

/* Checks keys strictly increasing and finite, and n_keys >= 1. On failure
 * *ret_curve / *ret_key name the first offender. 0, RT_ENOKEYS, RT_EORDER,
 * RT_ENONFINITE. */
int rt_curveset_validate(const struct rt_curveset *s, size_t *ret_curve,
			 size_t *ret_key);

int rt_curveset_copy(const struct rt_curveset *src, struct rt_curveset *dst);
void rt_curveset_clear(struct rt_curveset *s);

/* 1 when the key's tangent is smooth: handle types aligned/auto/auto-clamped
 * on both sides, or both handle vectors anti-parallel within 1e-3 rad. */
int rt_key_is_smooth(const struct rt_key *k);

/* Sorted, unique key times of the retimed channels, with how many channels
 * hold each (snap targets). *ret_times and *ret_count malloc'd. */
int rt_curveset_key_times(const struct rt_curveset *s, double **ret_times,
			  size_t **ret_count, size_t *ret_n);

/* §5 edits on every retimed channel, times in animation frames; edit
 * boundaries f0, f1 are first snapped to the nearest key times.
 * Repeat [f0, f1]: the keys in (f0, f1] are inserted again after f1, the
 * later keys shift by f1 - f0; the key at f1 takes the right handle and
 * interpolation of the key at f0, so the copy continues the curve as the
 * segment's start did (a ball bounces once more).
 * Remove (f0, f1]: those keys go, later keys shift back by f1 - f0, and the
 * key at f0 takes the right side of the key at f1.
 * Crop after f0 / before f1: keys past f0 (before f1) go; the kept keys
 * keep their times (the timeline is cut, not moved).
 * On success *ret_shift_f (may be NULL) gets the shift applied after f1. */
int rt_curveset_repeat(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f);
int rt_curveset_remove(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f);
int rt_curveset_crop_after(struct rt_curveset *s, double f0);
int rt_curveset_crop_before(struct rt_curveset *s, double f1);

#endif
