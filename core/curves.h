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
	int		no_amplitude;	/* 1: values never scaled (amplitude.h) */
	int32_t		src;		/* input curve index */
};

struct rt_curveset {
	double		fps;		/* animation frames per second */
	struct rt_curve	*curves;
	size_t		n;
};

/* Checks, on every channel, keys strictly increasing and finite (time,
 * value, both handles), and n_keys >= 1. On failure *ret_curve / *ret_key
 * (either may be NULL) name the first offender. 0, RT_ENOKEYS, RT_EORDER,
 * RT_ENONFINITE, -EINVAL (s NULL). */
int rt_curveset_validate(const struct rt_curveset *s, size_t *ret_curve,
			 size_t *ret_key);

/* Deep copy into *dst (its old content is not freed). 0 or -ENOMEM, *dst
 * untouched on failure. */
int rt_curveset_copy(const struct rt_curveset *src, struct rt_curveset *dst);
/* Frees everything and zeroes *s; a zeroed set or NULL is fine. */
void rt_curveset_clear(struct rt_curveset *s);

/* 1 when the key's tangent is smooth. Default (strict = 0), what an
 * animator means: both handle types aligned, auto or auto-clamped, or the
 * two handle vectors anti-parallel within 1e-3 rad; a handle sitting on its
 * key has no direction and makes the key broken.
 * strict = 1 is the authors' test, which reproduces their tangent scales on
 * all their scenes (tests/unit/test_retime.c): handles anti-parallel to
 * double rounding (|sin| <= 1e-12), types ignored. Their handles are Blender
 * float32, so a tangent aligned by type but off the axes is 3e-11..2e-8 rad
 * from collinear and counted broken (every key of semantic_ball): a slip we
 * keep only behind params.smooth_strict, for comparison. */
int rt_key_is_smooth(const struct rt_key *k, int strict);

/* Value of a curve at frame f: bezier segments solved for f in time
 * (bisection: the segment's time is monotone once handles are clamped to
 * the segment, as DCCs do), linear, constant; the end keys' values
 * outside the keys. O(log keys + 60). */
double rt_curve_eval(const struct rt_curve *c, double f);

/* Sorted, unique key times of the retimed channels, with how many channels
 * hold each (snap targets). *ret_times and *ret_count malloc'd; both NULL
 * with *ret_n = 0 when no retimed channel has keys. 0 or -ENOMEM. */
int rt_curveset_key_times(const struct rt_curveset *s, double **ret_times,
			  size_t **ret_count, size_t *ret_n);

/* §5 edits on every retimed channel, times in animation frames; channels
 * with retime = 0 are left alone. Edit boundaries f0, f1 are first snapped
 * to the nearest key times of the retimed channels (rt_curveset_key_times;
 * ties to the key held by more channels, then to the earlier).
 * Repeat [f0, f1]: the keys in (f0, f1] are inserted again after f1, the
 * later keys shift by f1 - f0; the key at f1 takes the right handle (as a
 * vector from its point), its type and the interpolation of the key at f0,
 * so the copy continues the curve as the segment's start did (a ball
 * bounces once more). Copies are real keys and keep the src of the key
 * they copy; the copy of the key at f1 keeps that key's own right side.
 * Remove (f0, f1]: those keys go, later keys shift back by f1 - f0, and the
 * key at f0 takes the right side of the key at f1.
 * A channel without keys on both boundaries has its keys copied or removed
 * and shifted the same way, without the hand-over of the right side.
 * Crop after f0 / before f1: keys past f0 (before f1) go; the kept keys
 * keep their times (the timeline is cut, not moved).
 * On success *ret_shift_f (may be NULL) gets the signed shift applied to
 * the keys after f1: f1 - f0 for a repeat, -(f1 - f0) for a removal.
 * Returns 0; -EINVAL when f0 or f1 is not finite or they snap to f0 >= f1;
 * RT_ENOKEYS when no retimed channel has keys, or the edit would leave a
 * retimed channel without any; the rt_curveset_validate codes; -ENOMEM.
 * On failure the set is unchanged. Keys stay strictly increasing. */
int rt_curveset_repeat(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f);
int rt_curveset_remove(struct rt_curveset *s, double f0, double f1,
		       double *ret_shift_f);
int rt_curveset_crop_after(struct rt_curveset *s, double f0);
int rt_curveset_crop_before(struct rt_curveset *s, double f1);

#endif
