/* test_correspond.c: the whole correspondence on the authors' real pairs
 * (../shared/data/pairs, compared with their expected.json), on synthetic
 * pairs with extra or missing impulses, and the band against the full grid. */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "core/correspond.h"
#include "core/signal.h"
#include "rt_test_curves.h"
#include "rt_test_data.h"

struct scene_run {
	struct rt_series ref;
	struct rt_series new_;
	struct rt_corr	*c;
	json_t		*run;	/* expected.json runs[0], borrowed from doc */
	json_t		*doc;
};

static void run_scene(const char *scene, const struct rt_params *p,
		      struct scene_run *s)
{
	json_error_t je;

	memset(s, 0, sizeof(*s));
	rt_test_load_series(scene, "ref.csv", &s->ref);
	rt_test_load_series(scene, "new.csv", &s->new_);
	s->doc = json_load_file(rt_test_pair_file(scene, "expected.json"), 0,
				&je);
	if (!s->doc)
		fail_msg("expected.json: %s", je.text);
	s->run = json_array_get(json_object_get(s->doc, "runs"), 0);
	assert_non_null(s->run);
	assert_int_equal(rt_correspond(&s->ref, &s->new_, p, &s->c), 0);
}

static void scene_clear(struct scene_run *s)
{
	rt_corr_free(s->c);
	rt_series_clear(&s->ref);
	rt_series_clear(&s->new_);
	json_decref(s->doc);
}

/* A pair of ours within tol samples of (rt, nt) on both axes, or -1. */
static long find_pair(const struct rt_corr *c, double rate, double rt,
		      double nt, double tol)
{
	for (size_t i = 0; i < c->n_pairs; i++)
		if (fabs(c->pairs[i].ref_t_s - rt) * rate <= tol &&
		    fabs(c->pairs[i].new_t_s - nt) * rate <= tol)
			return (long)i;
	return -1;
}

/* Our impulses that the authors' run did not report, with the reason the
 * difference is deliberate; every other pair must be theirs within 2
 * frames on both axes. */
struct extra {
	const char	*scene;
	double		ref_t;
	double		new_t;
	const char	*why;
};

static const struct extra known_extras[] = {
	{ "bouncing_ball_retiming", 1.0677, 1.0690,
	  "a real contact: curves.json has the vector (contact) key at frame "
	  "68 = 1.08 s; the authors' area test read the previous cell's "
	  "area (0.27 %) instead of the cell's neighbourhood minimum. The "
	  "path cell is (1.0344, 1.0344) (frame 65); both takes peak on one "
	  "lobe two samples later (frame 67, issue 12's impulse instants)" },
	{ "semantic_ball", 4.2209, 5.9226,
	  "the sixth gesture: curves.json keys location X at frames 48, 66, "
	  "139, 167, 228 and 246, and the authors' five interior matches sit "
	  "3-6 frames from the first five; this one (frame 253, both takes "
	  "7-18 noise levels high: 11.5, 7.3 and 13.3, 16.9 within two "
	  "samples) is the sixth, its ΔE 1.70 under the threshold at SNR 16 "
	  "(issue 12's rescue tier)" },
};

static int is_known_extra(const char *scene, const struct rt_match *m,
			  double rate)
{
	for (size_t i = 0; i < sizeof(known_extras) / sizeof(known_extras[0]);
	     i++) {
		const struct extra *x = &known_extras[i];

		if (!strcmp(x->scene, scene) &&
		    fabs(m->ref_t_s - x->ref_t) * rate <= 2 &&
		    fabs(m->new_t_s - x->new_t) * rate <= 2)
			return 1;
	}
	return 0;
}

static void check_scene(const char *scene)
{
	struct rt_params p;
	struct scene_run s;
	json_t *m, *kept;
	size_t n, first, last;
	double rate;
	int *used;

	rt_params_default(&p);
	run_scene(scene, &p, &s);
	rate = s.ref.rate_hz;
	m = json_object_get(s.run, "matches_t_[ref,new]");
	kept = json_object_get(s.run, "endpoint_matches_kept");
	n = json_array_size(m);
	first = json_is_true(json_object_get(kept, "first")) ? 1 : 0;
	last = json_is_true(json_object_get(kept, "last")) ? n - 1 : n;
	used = calloc(s.c->n_pairs + 1, sizeof(*used));
	for (size_t i = first; i < last; i++) {
		double rt = json_real_value(json_array_get(json_array_get(m, i), 0));
		double nt = json_real_value(json_array_get(json_array_get(m, i), 1));
		long k = find_pair(s.c, rate, rt, nt, 2.0);

		if (k < 0)
			fail_msg("%s: authors' impulse (%.4f, %.4f) not found",
				 scene, rt, nt);
		used[k] = 1;
	}
	for (size_t i = 0; i < sizeof(known_extras) / sizeof(known_extras[0]);
	     i++)
		if (!strcmp(known_extras[i].scene, scene) &&
		    find_pair(s.c, rate, known_extras[i].ref_t,
			      known_extras[i].new_t, 2.0) < 0)
			fail_msg("%s: the known extra (%.4f, %.4f) is gone: "
				 "update known_extras", scene,
				 known_extras[i].ref_t, known_extras[i].new_t);
	for (size_t k = 0; k < s.c->n_pairs; k++)
		if (!used[k] && !is_known_extra(scene, &s.c->pairs[k], rate))
			fail_msg("%s: unexpected impulse (%.4f, %.4f) ΔE %.3f",
				 scene, s.c->pairs[k].ref_t_s,
				 s.c->pairs[k].new_t_s, s.c->pairs[k].delta_e);
	/* anchors are the path's end points, in the files' time base */
	assert_true(fabs(s.c->anchors[0].ref_t_s - s.ref.t0_s) < 1e-9);
	assert_true(fabs(s.c->anchors[0].new_t_s - s.new_.t0_s) < 1e-9);
	free(used);
	scene_clear(&s);
}

static void scene_retiming(void **st)
{
	(void)st;
	check_scene("bouncing_ball_retiming");
}

static void scene_samenumber(void **st)
{
	(void)st;
	check_scene("bouncing_ball_samenumber");
}

static void scene_semantic(void **st)
{
	(void)st;
	check_scene("semantic_ball");
}

static void scene_x2(void **st)
{
	(void)st;
	check_scene("bouncing_ball_x2");
}

static void scene_plus1(void **st)
{
	(void)st;
	check_scene("bouncing_ball_plus1_pretty");
}

/* The one-more-bounce scene: the bar is found on the new take, the last
 * reference segment (between its last two matched impulses, as the
 * authors did) is repeated and reported. */
static void plus1_repeats_last_segment(void **st)
{
	(void)st;
	struct rt_params p;
	struct scene_run s;

	rt_params_default(&p);
	run_scene("bouncing_ball_plus1_pretty", &p, &s);
	assert_int_equal(s.c->n_edits, 1);
	assert_int_equal(s.c->edits[0].kind, RT_EDIT_REPEAT);
	assert_true(fabs(s.c->edits[0].t0_s - 5.6056) < 0.02);
	assert_true(fabs(s.c->edits[0].t1_s - 8.1248) < 0.02);
	assert_int_equal(s.c->n_unmatched, 1);
	assert_int_equal(s.c->unmatched[0].take, RT_TAKE_NEW);
	assert_int_equal(s.c->unmatched[0].edit, 0);
	assert_true(s.c->unmatched[0].t_s > 11.5 &&
		    s.c->unmatched[0].t_s < 12.5);
	assert_int_equal(s.c->rounds, 2);
	assert_true(s.c->ref_norm.n > s.ref.n);	/* the reference grew */
	scene_clear(&s);

	/* without count handling the extra bounce stays unmatched */
	p.fix_counts = 0;
	run_scene("bouncing_ball_plus1_pretty", &p, &s);
	assert_int_equal(s.c->n_edits, 0);
	assert_int_equal(s.c->rounds, 1);
	scene_clear(&s);
}

/* method.md §4: on bouncing_ball_x2 the strict per-cell area test loses a
 * true impulse (a two-cell passage); the neighbourhood minimum keeps it. */
static void x2_needs_neighbourhood_area(void **st)
{
	(void)st;
	struct rt_params p;
	struct scene_run s;

	rt_params_default(&p);
	run_scene("bouncing_ball_x2", &p, &s);
	assert_true(find_pair(s.c, s.ref.rate_hz, 2.9029, 1.4681, 2) >= 0);
	scene_clear(&s);
	p.area_use_neighbours = 0;
	run_scene("bouncing_ball_x2", &p, &s);
	assert_true(find_pair(s.c, s.ref.rate_hz, 2.9029, 1.4681, 2) < 0);
	scene_clear(&s);
}

/* ---- synthetic pairs with known ground truth ---- */

#define RATE 60.0

static void make_series(struct rt_series *s, size_t n, const double *at_s,
			const double *amp, size_t n_imp)
{
	*s = (struct rt_series){ .t0_s = 0, .rate_hz = RATE, .n = n };
	s->v = malloc(n * sizeof(double));
	rt_test_noise(s->v, n, 0.2);
	for (size_t i = 0; i < n_imp; i++)
		rt_test_spike(s->v, n, (size_t)lround(at_s[i] * RATE), amp[i]);
}

static void check_pairs(const struct rt_corr *c, const double *ref_t,
			const double *new_t, size_t n)
{
	if (c->n_pairs != n) {
		for (size_t i = 0; i < c->n_pairs; i++)
			print_message("  got (%.3f, %.3f)\n", c->pairs[i].ref_t_s,
				      c->pairs[i].new_t_s);
		fail_msg("%zu pairs, expected %zu", c->n_pairs, n);
	}
	for (size_t i = 0; i < n; i++)
		if (find_pair(c, RATE, ref_t[i], new_t[i], 1.0) < 0)
			fail_msg("pair (%.3f, %.3f) missing", ref_t[i], new_t[i]);
}

static const double amp5[] = { 8, 7, 9, 6, 8, 7 };

static void tempo_change_same_count(void **st)
{
	(void)st;
	const double rt[] = { 1.0, 2.2, 3.1, 4.5, 5.4 };
	const double nt[] = { 0.8, 2.9, 3.6, 6.1, 6.9 };
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_test_seed(21);
	rt_params_default(&p);
	make_series(&a, 360, rt, amp5, 5);
	make_series(&b, 450, nt, amp5, 5);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	check_pairs(c, rt, nt, 5);
	assert_int_equal(c->n_unmatched, 0);
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

static void extra_in_new_middle_repeats(void **st)
{
	(void)st;
	const double rt[] = { 1.0, 2.0, 3.0, 4.0 };
	const double nt[] = { 1.0, 2.0, 3.0, 4.0, 5.0 };
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_test_seed(5);
	rt_params_default(&p);
	make_series(&a, 300, rt, amp5, 4);
	make_series(&b, 360, nt, amp5, 5);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	assert_true(c->n_edits >= 1);
	assert_int_equal(c->edits[0].kind, RT_EDIT_REPEAT);
	assert_true(c->n_unmatched >= 1);
	assert_int_equal(c->unmatched[0].take, RT_TAKE_NEW);
	assert_int_equal(c->n_pairs, 5);
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

static void extra_in_ref_middle_removes(void **st)
{
	(void)st;
	const double rt[] = { 1.0, 2.0, 2.7, 3.6, 4.6 };
	const double nt[] = { 1.0, 2.0, 3.6, 4.6 };
	const double amp[] = { 8, 7, 7, 9, 6 };
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_test_seed(9);
	rt_params_default(&p);
	make_series(&a, 330, rt, amp, 5);
	make_series(&b, 330, nt, amp5, 4);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	assert_true(c->n_unmatched >= 1);
	assert_int_equal(c->unmatched[0].take, RT_TAKE_REF);
	assert_true(fabs(c->unmatched[0].t_s - 2.7) < 0.1);
	assert_int_equal(c->edits[0].kind, RT_EDIT_REMOVE);
	assert_int_equal(c->n_pairs, 4);
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

static void extra_at_ref_end_crops(void **st)
{
	(void)st;
	const double rt[] = { 1.0, 2.0, 3.0, 4.2 };
	const double nt[] = { 1.2, 2.3, 3.4 };
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_test_seed(13);
	rt_params_default(&p);
	make_series(&a, 300, rt, amp5, 4);
	make_series(&b, 240, nt, amp5, 3);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	assert_true(c->n_edits >= 1);
	assert_int_equal(c->edits[0].kind, RT_EDIT_CROP_AFTER);
	assert_int_equal(c->unmatched[0].take, RT_TAKE_REF);
	check_pairs(c, rt, nt, 3);
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

/* Issue 12: an extra tap as high as the others at the end of the new
 * take. Shifting the whole alignment by one tap costs almost nothing, so
 * the global ΔE alone hid every impulse; the hypothesis on the impulse
 * candidates names the extra, the reference's last segment is repeated,
 * and the shared taps are matched where both takes peak. */
static void same_height_extra_at_end(void **st)
{
	(void)st;
	const double rt[] = { 1.0, 2.3, 3.0, 4.4 };
	const double nt[] = { 0.9, 2.2, 2.9, 4.3, 5.2 };
	const double amp[] = { 7, 7, 7, 7, 7 };
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_test_seed(31);
	rt_params_default(&p);
	make_series(&a, 330, rt, amp, 4);
	make_series(&b, 360, nt, amp, 5);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	assert_int_equal(c->n_unmatched, 1);
	assert_int_equal(c->unmatched[0].take, RT_TAKE_NEW);
	assert_true(fabs(c->unmatched[0].t_s - 5.2) < 0.05);
	assert_true(c->unmatched[0].margin > 0);
	assert_int_equal(c->edits[0].kind, RT_EDIT_REPEAT);
	assert_true(c->warnings & RT_CORR_WARN_COUNTS);
	for (size_t i = 0; i < 4; i++)
		if (find_pair(c, RATE, rt[i], nt[i], 1.0) < 0)
			fail_msg("pair (%.3f, %.3f) missing", rt[i], nt[i]);
	for (size_t i = 0; i < c->n_pairs; i++)
		assert_true(c->pairs[i].de_margin ==
			    c->pairs[i].delta_e - p.delta_e_min);
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

/* 60 s takes: the band around the coarse path gives the same impulses as
 * the full grid (the banded mode's measured error on this case: none). */
static void band_matches_full_on_60s(void **st)
{
	(void)st;
	enum { N = 3600, K = 40 };
	double rt[K], nt[K], amp[K];
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *full = NULL, *band = NULL;

	rt_test_seed(17);
	for (size_t i = 0; i < K; i++) {
		rt[i] = 1.0 + 1.45 * (double)i + 0.3 * rt_test_urand();
		/* tempo drifts from 0.8x to 1.1x */
		nt[i] = rt[i] * (0.8 + 0.3 * rt[i] / 60.0);
		amp[i] = 5 + 4 * rt_test_urand();
	}
	rt_params_default(&p);
	make_series(&a, N, rt, amp, K);
	make_series(&b, N, nt, amp, K);
	assert_int_equal(rt_correspond(&a, &b, &p, &full), 0);
	assert_int_equal(full->banded, 0);
	p.full_max_cells = 1 << 20;
	assert_int_equal(rt_correspond(&a, &b, &p, &band), 0);
	assert_int_equal(band->banded, 1);
	assert_int_equal(band->n_pairs, full->n_pairs);
	for (size_t i = 0; i < full->n_pairs; i++) {
		assert_int_equal(band->pairs[i].ref_index, full->pairs[i].ref_index);
		assert_int_equal(band->pairs[i].new_index, full->pairs[i].new_index);
	}
	assert_true(fabs(band->dtw_cost - full->dtw_cost) < 1e-6);
	assert_true(full->n_pairs >= K - 2);
	rt_corr_free(full);
	rt_corr_free(band);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

/* A new take cut short leaves the path a long horizontal run on one row;
 * blocking any cell of it costs the same, but it is one passage: matches
 * stay strictly increasing on both axes. */
static void matches_strictly_increasing(void **st)
{
	(void)st;
	struct rt_series a, b;
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_params_default(&p);
	rt_test_load_series("bouncing_ball_retiming", "ref.csv", &a);
	rt_test_load_series("bouncing_ball_retiming", "new.csv", &b);
	b.n = 131;	/* t < 2.2 s */
	assert_int_equal(rt_correspond(&a, &b, &p, &c), 0);
	for (size_t i = 1; i < c->n_pairs; i++) {
		assert_true(c->pairs[i].ref_index > c->pairs[i - 1].ref_index);
		assert_true(c->pairs[i].new_index > c->pairs[i - 1].new_index);
	}
	rt_corr_free(c);
	rt_series_clear(&a);
	rt_series_clear(&b);
}

/* rt_signal_resample_pair: the faster take's rate, each over its own
 * span; a forced rate; the limit and a short take name the take. */
static void pair_grid_rate_limit_and_fault(void **st)
{
	double t30[31], v30[31], t60[61], v60[61];
	struct rt_series out[2];
	struct rt_pair_grid g;

	(void)st;
	for (int i = 0; i <= 60; i++) {
		t60[i] = 0.5 + i / 60.0;
		v60[i] = sin(i * 0.3);
		if (i <= 30) {
			t30[i] = i / 30.0;
			v30[i] = cos(i * 0.2);
		}
	}
	struct rt_samples take[2] = { { t30, v30, 31 }, { t60, v60, 61 } };

	assert_int_equal(rt_signal_resample_pair(take, 0, 1000, out, &g), 0);
	assert_true(fabs(g.rate_hz - 60) < 1e-9);
	assert_true(fabs(g.est_hz[0] - 30) < 1e-9);
	assert_int_equal(out[0].n, 61);
	assert_true(fabs(out[0].t0_s) < 1e-12 && fabs(out[1].t0_s - 0.5) < 1e-12);
	assert_int_equal(out[1].n, 61);
	rt_series_clear(&out[0]);
	rt_series_clear(&out[1]);
	assert_int_equal(rt_signal_resample_pair(take, 10, 1000, out, &g), 0);
	assert_int_equal(out[0].n, 11);
	assert_true(g.est_hz[0] == 0 && g.rate_hz == 10);
	rt_series_clear(&out[0]);
	rt_series_clear(&out[1]);
	/* Both 1 s takes at 60 Hz need exactly 61 samples. */
	assert_int_equal(rt_signal_resample_pair(take, 0, 61, out, &g), 0);
	rt_series_clear(&out[0]);
	rt_series_clear(&out[1]);
	assert_int_equal(rt_signal_resample_pair(take, 120, 61, out, &g),
			 RT_ETOOBIG);
	assert_int_equal(g.which, 0);
	assert_int_equal(g.stage, RT_GRID_LIMIT);
	assert_int_equal(g.want, 121);
	take[1].n = 1;
	assert_int_equal(rt_signal_resample_pair(take, 0, 1000, out, &g),
			 RT_ESHORT);
	assert_int_equal(g.which, 1);
	assert_int_equal(g.stage, RT_GRID_RATE);
}

/* A span too long for any grid (1e300 s at 60 Hz: 6e301 samples) is the
 * limit, its count saturated; the count was a double-to-uint64_t cast out
 * of range, undefined (found by fuzz_daemon through an inline signal of
 * correspond). */
static void pair_grid_limit_saturates(void **st)
{
	double tl[3] = { 0, 1e300, 2e300 }, vl[3] = { 0, 1, 0 };
	double t60[61], v60[61];
	struct rt_series out[2];
	struct rt_pair_grid g;

	(void)st;
	for (int i = 0; i <= 60; i++) {
		t60[i] = i / 60.0;
		v60[i] = sin(i * 0.3);
	}
	struct rt_samples take[2] = { { tl, vl, 3 }, { t60, v60, 61 } };

	assert_int_equal(rt_signal_resample_pair(take, 0, 1000, out, &g),
			 RT_ETOOBIG);
	assert_int_equal(g.which, 0);
	assert_int_equal(g.stage, RT_GRID_LIMIT);
	assert_true(g.want == UINT64_MAX);
	/* An infinite forced rate: the same. */
	take[0] = take[1];
	assert_int_equal(rt_signal_resample_pair(take, INFINITY, 1000, out, &g),
			 RT_ETOOBIG);
	assert_true(g.want == UINT64_MAX);
}

static void bad_input_is_an_error(void **st)
{
	(void)st;
	double v[3] = { 0, 1, 0 };
	struct rt_series a = { .rate_hz = 60, .v = v, .n = 3 };
	struct rt_series b = { .rate_hz = 30, .v = v, .n = 3 };
	struct rt_series one = { .rate_hz = 60, .v = v, .n = 1 };
	struct rt_params p;
	struct rt_corr *c = NULL;

	rt_params_default(&p);
	assert_int_equal(rt_correspond(&a, &b, &p, &c), -EINVAL);
	assert_int_equal(rt_correspond(&a, &one, &p, &c), RT_ESHORT);
	assert_null(c);
	/* a flat signal has no impulse: never a silent empty result */
	v[1] = 0;
	assert_int_equal(rt_correspond(&a, &a, &p, &c), RT_ENOMATCH);
	assert_null(c);
}

/* Stamps on an exact 60 Hz or 59.94 Hz grid, printed with 6 decimals (as
 * the authors' CSVs), give exactly the nominal rate, drops or not; stamps
 * off any grid keep the estimate. */
static void rate_snaps_to_nominal(void **st)
{
	(void)st;
	double t[400], rate;
	const double nominal[2] = { 60.0, 60000.0 / 1001.0 };

	for (int k = 0; k < 2; k++) {
		for (size_t i = 0; i < 400; i++)
			t[i] = round((double)(i + (i > 200)) / nominal[k] *
				     1e6) / 1e6;
		assert_int_equal(rt_signal_rate(t, 400, &rate), 0);
		assert_true(rate == nominal[k]);
	}
	for (size_t i = 0; i < 400; i++)
		t[i] = (double)i / 60.003;
	assert_int_equal(rt_signal_rate(t, 400, &rate), 0);
	assert_true(fabs(rate - 60.003) < 1e-9);
}

static int cmp_d(const void *pa, const void *pb)
{
	double x = *(const double *)pa, y = *(const double *)pb;

	return (x > y) - (x < y);
}

/* rt_signal_noise_level's selection against a sort: random values, many
 * ties (a take's quiet stretches are exact zeros), sorted and reversed
 * input, every n from 1 to 64 and a few large ones. */
static void noise_level_is_the_median(void **st)
{
	static double v[4099], a[4099], tmp[4099];
	uint64_t x = 88172645463325252ull;

	(void)st;
	for (size_t n = 1; n < RT_ARRAY_SIZE(v); n = n < 64 ? n + 1 : 2 * n + 1)
		for (int kind = 0; kind < 4; kind++) {
			for (size_t i = 0; i < n; i++) {
				x ^= x << 13;
				x ^= x >> 7;
				x ^= x << 17;
				v[i] = kind == 0 ? (double)(x % 1000) / 7 - 70 :
				       kind == 1 ? (double)(x % 3) :
				       kind == 2 ? (double)i : -(double)i;
				a[i] = fabs(v[i]);
			}
			qsort(a, n, sizeof(*a), cmp_d);
			assert_true(rt_signal_noise_level(v, n, tmp) ==
				    1.4826 * a[n / 2]);
		}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(rate_snaps_to_nominal),
		cmocka_unit_test(noise_level_is_the_median),
		cmocka_unit_test(same_height_extra_at_end),
		cmocka_unit_test(scene_retiming),
		cmocka_unit_test(scene_samenumber),
		cmocka_unit_test(scene_semantic),
		cmocka_unit_test(scene_x2),
		cmocka_unit_test(scene_plus1),
		cmocka_unit_test(plus1_repeats_last_segment),
		cmocka_unit_test(x2_needs_neighbourhood_area),
		cmocka_unit_test(tempo_change_same_count),
		cmocka_unit_test(extra_in_new_middle_repeats),
		cmocka_unit_test(extra_in_ref_middle_removes),
		cmocka_unit_test(extra_at_ref_end_crops),
		cmocka_unit_test(band_matches_full_on_60s),
		cmocka_unit_test(matches_strictly_increasing),
		cmocka_unit_test(pair_grid_rate_limit_and_fault),
		cmocka_unit_test(pair_grid_limit_saturates),
		cmocka_unit_test(bad_input_is_an_error),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
