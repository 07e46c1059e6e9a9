/* bench_real.c: rt_correspond() timed on the authors' real pairs
 * ($RT_SHARED/data/pairs/<scene>/{ref,new}[_K].csv), beside the time their
 * Python took (expected.json runs[K].authors_seconds_for_correspondence).
 *
 * Each take is read with formats/signal_csv.h, put on a uniform grid at the
 * reference's rate (core/signal.h), then timed: median of reps runs, with
 * one plain DTW pass over the same table for scale. Cost per scene: reps
 * correspondences of a few hundred samples squared; milliseconds. */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "core/correspond.h"
#include "core/dtw.h"
#include "core/signal.h"
#include "synth/synth_pairs.h"

/* runs[k] of expected.json: the authors' seconds and interior peaks. */
static void load_expected(const char *path, size_t k, struct bench_real_res *r)
{
	json_error_t err;
	json_t *root = json_load_file(path, 0, &err);
	json_t *run = json_array_get(json_object_get(root, "runs"), k);
	json_t *s = json_object_get(run, "authors_seconds_for_correspondence");
	json_t *p = json_object_get(run, "n_interior_peaks");

	r->authors_s = json_is_number(s) ? json_number_value(s) : -1;
	r->authors_peaks = json_is_integer(p) ? (long)json_integer_value(p) : -1;
	json_decref(root);
}

static double time_plain(const struct rt_series *a, const struct rt_series *b)
{
	double *za = malloc(a->n * sizeof(double));
	double *zb = malloc(b->n * sizeof(double));
	volatile double sink;
	double t0;

	if (!za || !zb) {
		free(za);
		free(zb);
		return -1;
	}
	memcpy(za, a->v, a->n * sizeof(double));
	memcpy(zb, b->v, b->n * sizeof(double));
	rt_signal_zscore(za, a->n);
	rt_signal_zscore(zb, b->n);
	t0 = bench_now_s();
	sink = rt_dtw_plain_cost(za, a->n, zb, b->n);
	(void)sink;
	t0 = bench_now_s() - t0;
	free(za);
	free(zb);
	return t0;
}

static int time_pair(const struct rt_series *a, const struct rt_series *b,
		     size_t reps, struct bench_real_res *r)
{
	double corr[BENCH_MAX_REPS], plain[BENCH_MAX_REPS];
	struct rt_params p;

	rt_params_default(&p);
	reps = reps < BENCH_MAX_REPS ? reps : BENCH_MAX_REPS;
	for (size_t i = 0; i < reps; i++) {
		struct rt_corr *c = NULL;
		double t0 = bench_now_s();
		int rc = rt_correspond(a, b, &p, &c);

		corr[i] = bench_now_s() - t0;
		if (rc < 0)
			return rc;
		r->n_pairs = c->n_pairs;
		rt_corr_free(c);
		plain[i] = time_plain(a, b);
	}
	r->reps = reps;
	r->corr_s = bench_median(corr, reps);
	r->plain_s = bench_median(plain, reps);
	return 0;
}

/* ref.csv/new.csv is run 0; ref_K.csv/new_K.csv is run K-1. */
static int bench_one(const char *dir, const char *scene, const char *suffix,
		     size_t run, size_t reps, struct bench_real_res *r)
{
	char ref[4096], new_[4096], exp[4096];
	struct rt_series a = { 0 }, b = { 0 };
	double rate = 0;
	int rc;

	snprintf(ref, sizeof(ref), "%s/%s/ref%s.csv", dir, scene, suffix);
	snprintf(new_, sizeof(new_), "%s/%s/new%s.csv", dir, scene, suffix);
	snprintf(exp, sizeof(exp), "%s/%s/expected.json", dir, scene);
	snprintf(r->scene, sizeof(r->scene), "%s", scene);
	snprintf(r->file, sizeof(r->file), "ref%s.csv", suffix);
	load_expected(exp, run, r);
	rc = synth_pairs_load(ref, 0, &a, &rate);
	if (rc == 0)
		rc = synth_pairs_load(new_, rate, &b, NULL);
	if (rc == 0) {
		r->n_ref = a.n;
		r->n_new = b.n;
		rc = time_pair(&a, &b, reps, r);
	}
	r->error = rc;
	rt_series_clear(&a);
	rt_series_clear(&b);
	return rc;
}

static int exists(const char *dir, const char *scene, const char *suffix)
{
	char path[4096];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s/ref%s.csv", dir, scene, suffix);
	f = fopen(path, "r");
	if (f)
		fclose(f);
	return f != NULL;
}

/* Appends the runs of one scene (ref.csv, or ref_1.csv, ref_2.csv, ...). */
static size_t bench_scene(const char *dir, const char *scene, size_t reps,
			  struct bench_real_res *rows, size_t cap)
{
	size_t n = 0;

	if (exists(dir, scene, "") && n < cap)
		bench_one(dir, scene, "", 0, reps, &rows[n++]);
	for (unsigned k = 1; k < 10 && n < cap; k++) {
		char suffix[8];

		snprintf(suffix, sizeof(suffix), "_%u", k);
		if (!exists(dir, scene, suffix))
			break;
		bench_one(dir, scene, suffix, k - 1, reps, &rows[n++]);
	}
	return n;
}

int bench_real_pairs(const char *shared_dir, size_t reps,
		     struct bench_real_res **ret, size_t *ret_n)
{
	char dir[1024];	/* + scene (<= 255) + file name fits paths of 4096 */
	char **scenes = NULL;
	size_t ns = 0, n = 0, cap;
	struct bench_real_res *rows;

	snprintf(dir, sizeof(dir), "%s/data/pairs", shared_dir);
	if (synth_pairs_scenes(dir, &scenes, &ns) < 0)
		return -1;
	cap = 10 * ns + 1;
	rows = calloc(cap, sizeof(*rows));
	for (size_t i = 0; rows && i < ns; i++)
		n += bench_scene(dir, scenes[i], reps, rows + n, cap - n);
	for (size_t i = 0; i < ns; i++)
		free(scenes[i]);
	free(scenes);
	if (!rows)
		return -1;
	*ret = rows;
	*ret_n = n;
	return 0;
}
