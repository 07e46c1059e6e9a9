/* bench_synth.c: the synthetic benchmark cases, each run in a child
 * (bench.h): rt_correspond() against one plain forward DTW pass over the
 * same N x M table, and the naive per-cell ΔE against the exact one.
 *
 * Inputs come from the accuracy generator (tests/synth/synth_gen.h): a
 * take of N samples with impulses every 0.6-2 s, local tempo changes,
 * SNR 12-30, so the path, the candidate count and the §5 pass behave as on
 * real takes. Costs: plain pass O(NM) time, O(M) memory; the naive method
 * O(L * NM) for a path of L cells, hence the sampling above a budget. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "core/correspond.h"
#include "core/dtw.h"
#include "core/signal.h"
#include "synth/synth_eval.h"
#include "synth/synth_gen.h"

int bench_synth_case(size_t n, uint64_t seed, struct synth_case *c)
{
	struct synth_config cfg;

	synth_family_config(SYNTH_BASE, &cfg);
	cfg.tempo_min = cfg.tempo_max = 1.0;
	cfg.local_tempo = 0.3;
	cfg.n_ref_fixed = n;
	cfg.n_new_fixed = n;
	return synth_generate(&cfg, seed, c);
}

/* z-scored copies: the table rt_correspond() builds internally. */
static int zscored(const double *v, size_t n, double **ret)
{
	double *z = malloc(n * sizeof(*z));

	if (!z)
		return -ENOMEM;
	memcpy(z, v, n * sizeof(*z));
	rt_signal_zscore(z, n);
	*ret = z;
	return 0;
}

static void series_of(const struct synth_case *c, struct rt_series *a,
		      struct rt_series *b)
{
	*a = (struct rt_series){ .rate_hz = c->rate_hz, .v = c->ref,
				 .n = c->n_ref };
	*b = (struct rt_series){ .rate_hz = c->rate_hz, .v = c->new_,
				 .n = c->n_new };
}

/* Does the final path pass within 2 samples of each true pair (new-take
 * distance in the truth's reference column)? Only meaningful on an
 * unedited reference. This is the band's own error: a band in the wrong
 * place cannot find the impulse whatever the peak selection does. */
static size_t path_on_truth(const struct rt_corr *c, const struct synth_case *sc)
{
	size_t hit = 0, k = 0;

	if (c->n_edits)
		return SIZE_MAX;
	for (size_t t = 0; t < sc->n_truth; t++) {
		size_t x = sc->truth[t].ref_index, y = sc->truth[t].new_index;
		int near = 0;

		while (k < c->n_path && c->path[k].x < x)
			k++;
		for (size_t j = k; j < c->n_path && c->path[j].x == x; j++)
			near |= (c->path[j].y > y ? c->path[j].y - y :
				 y - c->path[j].y) <= SYNTH_TOL;
		hit += near;
	}
	return hit;
}

static void keep_pairs(const struct rt_corr *c, struct bench_size_res *r)
{
	r->n_pairs = c->n_pairs < BENCH_MAX_PAIRS ? c->n_pairs : BENCH_MAX_PAIRS;
	for (size_t i = 0; i < r->n_pairs; i++) {
		r->pair_ref[i] = (uint32_t)c->pairs[i].ref_index;
		r->pair_new[i] = (uint32_t)c->pairs[i].new_index;
	}
	r->banded = c->banded;
	r->rounds = c->rounds;
	r->dtw_cost = c->dtw_cost;
}

/* One repetition: a plain pass then the correspondence, back to back. */
static int one_rep(const struct synth_case *c, const double *za,
		   const double *zb, const struct rt_params *p,
		   double *plain_s, double *corr_s, struct bench_size_res *r)
{
	struct rt_series a, b;
	struct rt_corr *corr = NULL;
	volatile double sink;
	double t0 = bench_now_s();
	int rc;

	sink = rt_dtw_plain_cost(za, c->n_ref, zb, c->n_new);
	(void)sink;
	*plain_s = bench_now_s() - t0;
	series_of(c, &a, &b);
	t0 = bench_now_s();
	rc = rt_correspond(&a, &b, p, &corr);
	*corr_s = bench_now_s() - t0;
	if (rc < 0) {
		fprintf(stderr, "bench: rt_correspond(N=%zu): %d\n", c->n_ref, rc);
		return rc;
	}
	keep_pairs(corr, r);
	r->path_on_truth = path_on_truth(corr, c);
	rt_corr_free(corr);
	return 0;
}

static void summarize(struct bench_size_res *r, double *plain, double *corr,
		      size_t reps)
{
	double ratio[BENCH_MAX_REPS];

	for (size_t i = 0; i < reps; i++)
		ratio[i] = corr[i] / plain[i];
	r->ratio_min = bench_min(ratio, reps);
	r->ratio_max = bench_max(ratio, reps);
	r->ratio = bench_median(ratio, reps);
	r->plain_s = bench_median(plain, reps);
	r->corr_s = bench_median(corr, reps);
}

/* Accuracy of the timed run, so a fast but wrong band shows. */
static void score_case(const struct synth_case *c, const struct rt_params *p,
		       struct bench_size_res *r)
{
	struct synth_score s = { 0 };

	synth_eval_case(c, p, &s);
	r->n_truth = s.n_true;
	r->n_correct = s.n_correct;
	r->n_pred = s.n_pred;
}

int bench_size_child(const void *varg, void *out)
{
	const struct bench_size_arg *arg = varg;
	struct bench_size_res *r = out;
	double plain[BENCH_MAX_REPS], corr[BENCH_MAX_REPS];
	double *za = NULL, *zb = NULL;
	struct synth_case c;
	struct rt_params p;
	size_t reps = arg->reps < BENCH_MAX_REPS ? arg->reps : BENCH_MAX_REPS;
	int rc;

	rt_params_default(&p);
	if (arg->full_max_cells)
		p.full_max_cells = arg->full_max_cells;
	if (arg->no_fix)
		p.fix_counts = 0;
	rc = bench_synth_case(arg->n, arg->seed, &c);
	if (rc < 0)
		return rc;
	rc = zscored(c.ref, c.n_ref, &za);
	if (rc == 0)
		rc = zscored(c.new_, c.n_new, &zb);
	for (size_t i = 0; rc == 0 && i < reps; i++)
		rc = one_rep(&c, za, zb, &p, &plain[i], &corr[i], r);
	if (rc == 0) {
		r->n = arg->n;
		r->reps = reps;
		summarize(r, plain, corr, reps);
		score_case(&c, &p, r);
	}
	free(za);
	free(zb);
	synth_case_clear(&c);
	return rc;
}

/* ---- naive per-cell ΔE ---- */

/* Recomputes ΔE for path cells k = 0, step, 2 step, ... (step 1 within
 * budget), timing them; compares with the exact values. */
static void naive_cells(const double *za, const double *zb, size_t n,
			const struct rt_cell *path, const double *exact,
			double e_p, size_t step, struct bench_naive_res *r)
{
	double t0 = bench_now_s();

	for (size_t k = 0; k < r->path_len; k += step) {
		double blocked = rt_dtw_naive_blocked_cost(za, n, zb, n, path[k]);
		double d = blocked - e_p;

		r->cells_run++;
		if (isfinite(blocked) && isfinite(exact[k]))
			r->max_abs_diff = fmax(r->max_abs_diff,
					       fabs(fmax(d, 0.0) - exact[k]));
	}
	r->naive_s = (bench_now_s() - t0) * (double)r->path_len /
		     (double)r->cells_run;
	r->extrapolated = step > 1;
}

static int naive_run(const struct synth_case *c, const double *za,
		     const double *zb, double budget_s,
		     struct bench_naive_res *r)
{
	const struct rt_cell *path;
	rt_dtw *d = NULL;
	double *exact = NULL, t0 = bench_now_s(), per_cell;
	size_t step;
	int rc = rt_dtw_new(za, c->n_ref, zb, c->n_new, NULL, NULL, &d);

	if (rc < 0)
		return rc;
	r->path_len = rt_dtw_path(d, &path);
	exact = malloc(r->path_len * sizeof(*exact));
	rc = exact ? rt_dtw_delta_e(d, exact) : -ENOMEM;
	r->exact_s = bench_now_s() - t0;
	if (rc == 0) {
		/* One naive cell costs about one plain pass. */
		per_cell = r->plain_s;
		step = 1;
		if (per_cell * (double)r->path_len > budget_s)
			step = (size_t)ceil(per_cell * (double)r->path_len /
					    budget_s);
		naive_cells(za, zb, c->n_ref, path, exact, rt_dtw_cost(d), step, r);
	}
	free(exact);
	rt_dtw_free(d);
	return rc;
}

static double time_corr(const struct synth_case *c)
{
	struct rt_series a, b;
	struct rt_corr *corr = NULL;
	struct rt_params p;
	double t0;

	rt_params_default(&p);
	series_of(c, &a, &b);
	t0 = bench_now_s();
	if (rt_correspond(&a, &b, &p, &corr) < 0)
		return -1;
	t0 = bench_now_s() - t0;
	rt_corr_free(corr);
	return t0;
}

int bench_naive_child(const void *varg, void *out)
{
	const struct bench_naive_arg *arg = varg;
	struct bench_naive_res *r = out;
	double *za = NULL, *zb = NULL, t0;
	struct synth_case c;
	int rc = bench_synth_case(arg->n, arg->seed, &c);

	if (rc < 0)
		return rc;
	r->n = arg->n;
	rc = zscored(c.ref, c.n_ref, &za);
	if (rc == 0)
		rc = zscored(c.new_, c.n_new, &zb);
	if (rc == 0) {
		double plain[3], corr[3];

		/* Medians of 3: the first pass also pays the page faults. */
		for (int i = 0; i < 3; i++) {
			volatile double sink;

			t0 = bench_now_s();
			sink = rt_dtw_plain_cost(za, c.n_ref, zb, c.n_new);
			(void)sink;
			plain[i] = bench_now_s() - t0;
			corr[i] = time_corr(&c);
		}
		r->plain_s = bench_median(plain, 3);
		r->corr_s = bench_median(corr, 3);
		rc = naive_run(&c, za, zb, arg->budget_s, r);
	}
	free(za);
	free(zb);
	synth_case_clear(&c);
	return rc;
}
