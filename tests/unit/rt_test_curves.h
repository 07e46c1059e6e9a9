/* rt_test_curves.h: what the unit tests of the retiming build their inputs
 * from: keys and channels by hand, and the authors' takes as series. */
#ifndef RT_TEST_CURVES_H
#define RT_TEST_CURVES_H

#include <stddef.h>

#include "core/curves.h"
#include "core/signal.h"

/* A key from its point and its handles relative to it (src -1). */
struct rt_key rt_test_key(double t, double v, double lx, double ly,
			  double rx, double ry, enum rt_interp in,
			  enum rt_handle type);

/* c as a channel of its own copies of name and k[0..n); fails the test
 * when out of memory. */
void rt_test_curve_init(struct rt_curve *c, const char *name,
			const struct rt_key *k, size_t n, int retime);

/* $RT_SHARED/data/pairs/<scene>/<file> as a uniform series at its own
 * estimated rate over its span, one sample per row; fails the test when
 * it cannot. */
void rt_test_load_series(const char *scene, const char *file,
			 struct rt_series *out);

#endif
