/* bench_preview.c: the live match preview (core/preview.h) fed a synthetic
 * new take sample by sample against a reference of the same length: CPU
 * time of every rt_preview_push (CLOCK_THREAD_CPUTIME_ID around the call,
 * the clock read included), its median, 99th percentile and maximum, the
 * object's memory and how many matches land on the generator's truth.
 * Cost: one preview run, O(n W); the per-sample times take 8 n bytes. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench/bench.h"
#include "core/params.h"
#include "core/preview.h"
#include "synth/synth_eval.h"
#include "synth/synth_gen.h"

static double cpu_now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static size_t dist(size_t u, size_t v)
{
	return u > v ? u - v : v - u;
}

static void count(const struct synth_case *c, const struct rt_preview_event *e,
		  int n, struct bench_preview_res *r)
{
	for (int k = 0; k < n; k++) {
		if (e[k].kind != RT_PREVIEW_MATCH) {
			r->unmatched += e[k].kind == RT_PREVIEW_UNMATCHED;
			r->ambiguous += e[k].kind == RT_PREVIEW_AMBIGUOUS;
			continue;
		}
		r->matches++;
		if (e[k].resolved && r->ambiguous)
			r->ambiguous--;	/* that gesture is a match now */
		for (size_t i = 0; i < c->n_truth; i++)
			if (dist(e[k].ref_index, c->truth[i].ref_index) <= SYNTH_TOL &&
			    dist(e[k].new_index, c->truth[i].new_index) <= SYNTH_TOL) {
				r->on_truth++;
				break;
			}
	}
}

static int run(const struct synth_case *c, const struct bench_preview_arg *a,
	       struct bench_preview_res *r, double *us)
{
	struct rt_series ref = { .rate_hz = c->rate_hz, .v = c->ref,
				 .n = c->n_ref };
	struct rt_preview_params pp;
	struct rt_preview_event ev[256];
	struct rt_params p;
	rt_preview *pv;
	double sum = 0;
	int k;

	rt_params_default(&p);
	rt_preview_params_default(&pp);
	pp.band_s = a->band_s;
	k = rt_preview_new(&ref, &p, &pp, &pv);
	if (k < 0)
		return k;
	if (rt_preview_max_events(pv) > 256) {
		rt_preview_free(pv);
		return -E2BIG;
	}
	r->mem_bytes = rt_preview_memory(pv);
	for (size_t i = 0; i < c->n_new; i++) {
		double t0 = cpu_now_s();

		k = rt_preview_push(pv, (double)i / c->rate_hz, &c->new_[i], 1,
				    ev, 256);
		us[i] = 1e6 * (cpu_now_s() - t0);
		sum += us[i];
		if (k < 0)
			break;
		count(c, ev, k, r);
	}
	if (k >= 0) {
		k = rt_preview_finish(pv, ev, 256);
		if (k >= 0)
			count(c, ev, k, r);
	}
	rt_preview_free(pv);
	r->mean_us = sum / (double)c->n_new;
	return k < 0 ? k : 0;
}

int bench_preview_child(const void *arg, void *out)
{
	const struct bench_preview_arg *a = arg;
	struct bench_preview_res *r = out;
	struct synth_case c;
	double *us;
	int rc = bench_synth_case(a->n, a->seed, &c);

	if (rc < 0)
		return rc;
	memset(r, 0, sizeof(*r));
	r->n = a->n;
	r->band_s = a->band_s;
	r->n_truth = c.n_truth;
	us = malloc(c.n_new * sizeof(*us));
	rc = us ? run(&c, a, r, us) : -ENOMEM;
	if (rc == 0) {
		r->max_us = bench_max(us, c.n_new);
		r->med_us = bench_median(us, c.n_new);	/* sorts */
		r->p99_us = us[(size_t)(0.99 * (double)(c.n_new - 1))];
	}
	free(us);
	synth_case_clear(&c);
	return rc;
}
