/* correspond_int.h: internals shared by correspond.c and counts.c. */
#ifndef RT_CORE_CORRESPOND_INT_H
#define RT_CORE_CORRESPOND_INT_H

#include "core/correspond.h"
#include "core/hypotheses.h"

/* A high-cost cell on the path, far from any accepted peak. */
struct rt_bar {
	size_t		path_index;
	size_t		x;
	size_t		y;
	double		cost;
	enum rt_take	take;	/* which take holds the extra impulse */
};

/* Bars of a pass (c->path, c->pairs, on the normalized a and b). */
int rt_counts_find_bars(const struct rt_corr *c, const double *a, size_t na,
		 const double *b, size_t nb, const struct rt_params *p,
		 struct rt_bar **ret, size_t *ret_n);

/* The edit that balances one bar, in ref's time base; -ENOENT if none
 * applies (too few matched impulses around it). */
int rt_counts_plan_edit(const struct rt_corr *c, const struct rt_bar *bar,
		 const struct rt_series *ref, struct rt_edit *ret);

/* The edit for one unmatched impulse of a hypothesis (hypotheses.h):
 * a new-take extra repeats the reference segment spanning it (as
 * rt_counts_plan_edit); a reference extra between pairs is cut out from midway
 * after the previous reference impulse (paired or not) to midway before
 * the next; at an end the reference is cropped midway between its last
 * (first) pair and the first (last) extra there. -ENOENT if no edit
 * applies (too few pairs). */
int rt_plan_hyp_edit(const struct rt_hyp *h, size_t k,
		     const struct rt_series *ref, struct rt_edit *ret);

/* Applies an edit to a raw reference series, cross-fading blend samples
 * at a splice. */
int rt_counts_series_edit(struct rt_series *s, const struct rt_edit *e,
		   size_t blend);

#endif
