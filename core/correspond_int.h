/* correspond_int.h: internals shared by correspond.c and counts.c. */
#ifndef RT_CORE_CORRESPOND_INT_H
#define RT_CORE_CORRESPOND_INT_H

#include "core/correspond.h"

/* A high-cost cell on the path, far from any accepted peak. */
struct rt_bar {
	size_t		path_index;
	size_t		x;
	size_t		y;
	double		cost;
	enum rt_take	take;	/* which take holds the extra impulse */
};

/* Bars of a pass (c->path, c->pairs, on the normalized a and b). */
int rt_find_bars(const struct rt_corr *c, const double *a, size_t na,
		 const double *b, size_t nb, const struct rt_params *p,
		 struct rt_bar **ret, size_t *ret_n);

/* The edit that balances one bar, in ref's time base; -ENOENT if none
 * applies (too few matched impulses around it). */
int rt_plan_edit(const struct rt_corr *c, const struct rt_bar *bar,
		 const struct rt_series *ref, struct rt_edit *ret);

/* Applies an edit to a raw reference series, cross-fading blend samples
 * at a splice. */
int rt_series_edit(struct rt_series *s, const struct rt_edit *e,
		   size_t blend);

#endif
