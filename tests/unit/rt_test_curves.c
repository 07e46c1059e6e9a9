/* rt_test_curves.c: see rt_test_curves.h. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "formats/signal_csv.h"
#include "rt_test_curves.h"
#include "rt_test_data.h"

struct rt_key rt_test_key(double t, double v, double lx, double ly,
			  double rx, double ry, enum rt_interp in,
			  enum rt_handle type)
{
	return (struct rt_key){
		.t = t, .v = v,
		.hl = { t + lx, v + ly }, .hr = { t + rx, v + ry },
		.interp = in, .hl_type = type, .hr_type = type, .src = -1,
	};
}

void rt_test_curve_init(struct rt_curve *c, const char *name,
			const struct rt_key *k, size_t n, int retime)
{
	c->name = strdup(name);
	c->keys = malloc(n * sizeof(*k));
	assert_non_null(c->name);
	assert_non_null(c->keys);
	memcpy(c->keys, k, n * sizeof(*k));
	c->n_keys = n;
	c->retime = retime;
}

void rt_test_load_series(const char *scene, const char *file,
			 struct rt_series *out)
{
	struct rt_csv_signal sig = { 0 };
	struct rt_fmt_err e = { 0 };
	double rate;

	if (rt_signal_csv_read(rt_test_pair_file(scene, file), NULL, &sig,
			       &e) != 0)
		fail_msg("%s", e.msg);
	assert_int_equal(rt_signal_rate(sig.t_s, sig.n, &rate), 0);
	assert_int_equal(rt_signal_resample(sig.t_s, sig.v, sig.n, sig.t_s[0],
					    sig.t_s[sig.n - 1], rate, out),
			 0);
	assert_int_equal(out->n, sig.n);
	rt_csv_signal_clear(&sig);
}
