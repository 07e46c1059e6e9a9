/* gen_motion.c: gesture timelines and poses (see gen_motion.h for the
 * definition of the ground truth).
 *
 * Layout: a gesture is a scalar profile q(t) (0 at rest, q0 at the start
 * state, 1 at the stop) times a per-kind effect vector (pixels, radians,
 * spread). A pose is the rest pose plus the sway plus the sum of every
 * gesture's effect. Costs: O(gestures) per pose. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen/gen_motion.h"

/* Per kind: start state q0, wind-up (s), and the effect of q = 1:
 * displacement (frame heights, screen y down), rotation, spread, scale. */
struct kind_info {
	const char	*name;
	double		q0, windup;
	double		dx, dy, angle, spread, scale;
};

static const struct kind_info kinds[GEN_N_KINDS] = {
	/* tap: lift, fall (constant acceleration) onto the desk, stop */
	[GEN_TAP] = { "tap", -0.5, 0.18, 0.004, 0.14, -0.05, 0, 0 },
	/* snap: short counter-motion, fast flick sideways, stop; little
	 * rotation, since the forearm turns with the hand about the palm and
	 * DIS answers a large sweep of it with spurious bumps (README.md) */
	[GEN_SNAP] = { "snap", -0.2, 0.07, 0.06, 0.015, 0.05, 0, 0 },
	/* open: close the fist slowly, then spread the fingers and grow fast
	 * (0.67 -> 1.11 of the size: a fast scale change), stop */
	[GEN_OPEN] = { "open", -3.0, 0.12, 0, -0.004, 0, 0.16, 0.11 },
};

#define PREP_S		0.35
#define PRE_HOLD_S	0.02
#define HOLD_S		0.03
/* A wind-up takes at most this share of the time since the previous
 * impulse: fast tapping uses short strokes, and the time left keeps the
 * return gentle (its acceleration grows as 1 / duration^2). */
#define WINDUP_SHARE	0.3
#define RET_S		0.40
#define MIN_EASE_S	0.10	/* shortest preparation or return */

const char *gen_kind_name(enum gen_kind k)
{
	return k < GEN_N_KINDS ? kinds[k].name : "unknown";
}

int gen_kind_parse(const char *s, enum gen_kind *ret)
{
	for (int k = 0; k < GEN_N_KINDS; k++) {
		if (strcmp(s, kinds[k].name) == 0) {
			*ret = (enum gen_kind)k;
			return 0;
		}
	}
	return -EINVAL;
}

const char *gen_side_name(enum gen_side s)
{
	return s == GEN_LEFT ? "left" : s == GEN_RIGHT ? "right" : "full";
}

void gen_track_init(struct gen_track *tr, enum gen_side side, int w, int h,
		    struct gen_rng *rng)
{
	double two = side != GEN_FULL;

	memset(tr, 0, sizeof(*tr));
	tr->side = side;
	tr->frame_h = h;
	tr->rest.cx = w * (side == GEN_LEFT ? gen_rng_range(rng, 0.23, 0.27) :
			   side == GEN_RIGHT ? gen_rng_range(rng, 0.73, 0.77) :
			   gen_rng_range(rng, 0.45, 0.6));
	tr->rest.cy = h * gen_rng_range(rng, 0.38, 0.46);
	tr->rest.scale = h * (two ? 0.24 : 0.30) * gen_rng_range(rng, 0.92, 1.08);
	tr->rest.angle = gen_rng_range(rng, -0.12, 0.12);
	tr->rest.spread = 0.82;
	tr->rest.mirror = side == GEN_LEFT ? -1 : 1;
	/* a hand held up is never still: ~1 % of the height at 0.3-0.7 Hz */
	tr->sway_amp = h * 0.006;
	for (int i = 0; i < 2; i++) {
		tr->sway_f[i] = gen_rng_range(rng, 0.3, 0.7);
		tr->sway_ph[i] = gen_rng_range(rng, 0, 2 * M_PI);
	}
}

int gen_track_add(struct gen_track *tr, int64_t frame, enum gen_kind kind,
		  struct gen_rng *rng)
{
	struct gen_gesture *g;

	if (tr->n >= GEN_MAX_GESTURES)
		return -ENOSPC;
	if (kind >= GEN_N_KINDS || frame < 0)
		return -EINVAL;
	g = &tr->g[tr->n++];
	memset(g, 0, sizeof(*g));
	g->frame = frame;
	g->kind = kind;
	g->amp = gen_rng_range(rng, 0.8, 1.2);
	g->dir = gen_rng_unit(rng) < 0.5 ? -1 : 1;
	return 0;
}

int gen_track_random(struct gen_track *tr, double fps, double seconds,
		     double min_gap, unsigned kind_mask, struct gen_rng *rng)
{
	enum gen_kind pool[GEN_N_KINDS];
	int n_pool = 0, r;

	for (int k = 0; k < GEN_N_KINDS; k++)
		if (kind_mask & (1u << k))
			pool[n_pool++] = (enum gen_kind)k;
	if (!n_pool || min_gap < GEN_MIN_GAP_S)
		return -EINVAL;
	for (double t = 0.5 + gen_rng_range(rng, 0, 0.3); t < seconds - 0.4;
	     t += min_gap * gen_rng_range(rng, 1.0, 1.6)) {
		enum gen_kind k = pool[(int)(gen_rng_unit(rng) * n_pool)];
		r = gen_track_add(tr, llround(t * fps), k, rng);
		if (r < 0)
			return r;
	}
	return 0;
}

static int cmp_gesture(const void *a, const void *b)
{
	const struct gen_gesture *x = a, *y = b;

	return (x->frame > y->frame) - (x->frame < y->frame);
}

/* Fits the previous gesture's return (NULL before the first gesture) and
 * this one's preparation into the `avail` seconds between them. When both
 * do not fit one after the other they overlap, each shortened to at most
 * `avail`: their sum is then one smooth move from the stop state straight
 * to the next start state, much gentler than two squeezed eases. */
static int fit_eases(double avail, double *ret, double *prep)
{
	if (avail < MIN_EASE_S)
		return -ERANGE;
	if (ret && *ret > avail)
		*ret = avail;
	if (*prep > avail)
		*prep = avail;
	return 0;
}

static void set_phases(struct gen_gesture *g, double gap)
{
	g->prepared = 0;
	g->windup = fmin(kinds[g->kind].windup, WINDUP_SHARE * gap);
	g->pre_hold = PRE_HOLD_S;
	g->hold = HOLD_S;
	g->ret = RET_S;
	g->prep = PREP_S;
}

/* The first gesture: as much preparation as there is time for, or none
 * (already prepared) when there is less than the shortest ease. */
static int fit_first(struct gen_gesture *g, double avail)
{
	if (avail < 0)
		return -ERANGE;
	if (avail < MIN_EASE_S) {
		g->prep = 0;
		g->prepared = 1;
	} else if (g->prep > avail) {
		g->prep = avail;
	}
	return 0;
}

int gen_track_plan(struct gen_track *tr, double fps, size_t *ret_bad)
{
	qsort(tr->g, tr->n, sizeof(tr->g[0]), cmp_gesture);
	/* the first gesture has no previous one to keep its wind-up short */
	for (size_t i = 0; i < tr->n; i++)
		set_phases(&tr->g[i], i ? (tr->g[i].frame - tr->g[i - 1].frame) /
					  fps : INFINITY);
	for (size_t i = 0; i < tr->n; i++) {
		struct gen_gesture *g = &tr->g[i], *p = i ? &tr->g[i - 1] : NULL;
		double start = g->frame / fps - g->windup - g->pre_hold;
		int r = p ? fit_eases(start - (p->frame / fps + p->hold),
				      &p->ret, &g->prep) :
			    fit_first(g, start);

		if (p && (g->frame - p->frame) / fps < GEN_MIN_GAP_S - 1e-9)
			r = -ERANGE;
		if (r < 0) {
			if (ret_bad)
				*ret_bad = i;
			return r;
		}
	}
	return 0;
}

static double ease(double u)
{
	return (1 - cos(M_PI * u)) / 2;
}

/* The gesture's profile q at time t (see gen_motion.h). */
static double profile(const struct gen_gesture *g, double fps, double t)
{
	double q0 = kinds[g->kind].q0, tk = g->frame / fps;
	double w0 = tk - g->windup, p0 = w0 - g->pre_hold - g->prep;

	if (t >= tk + g->hold + g->ret || (t < p0 && !g->prepared))
		return 0;
	if (g->prepared && t < w0)
		return q0;
	if (t < p0 + g->prep)
		return q0 * ease((t - p0) / g->prep);
	if (t < w0)
		return q0;
	if (t < tk) {
		double u = (t - w0) / g->windup;
		return q0 + (1 - q0) * u * u;
	}
	if (t < tk + g->hold)
		return 1;
	return 1 - ease((t - tk - g->hold) / g->ret);
}

void gen_track_pose(const struct gen_track *tr, double fps, double t,
		    struct gen_pose *ret)
{
	struct gen_pose p = tr->rest;
	double h = tr->frame_h, scale = 1;

	p.cx += tr->sway_amp * sin(2 * M_PI * tr->sway_f[0] * t + tr->sway_ph[0]);
	p.cy += tr->sway_amp * sin(2 * M_PI * tr->sway_f[1] * t + tr->sway_ph[1]);
	for (size_t i = 0; i < tr->n; i++) {
		const struct gen_gesture *g = &tr->g[i];
		const struct kind_info *k = &kinds[g->kind];
		double q = profile(g, fps, t) * g->amp;
		if (q == 0)
			continue;
		/* mirrored hands flick the other way by default */
		p.cx += q * k->dx * h * g->dir * tr->rest.mirror;
		p.cy += q * k->dy * h;
		p.angle += q * k->angle * g->dir;
		p.spread += q * k->spread / g->amp;	/* spread has fixed ends */
		scale *= 1 + q * k->scale;
	}
	p.scale *= scale;
	*ret = p;
}
