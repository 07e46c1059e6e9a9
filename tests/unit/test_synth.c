/* test_synth.c: keeps the correspondence honest on synthetic pairs with
 * known ground truth (tests/synth/): per scenario family, a handful of
 * seeds must reach the recall, precision and extra-impulse figures below.
 *
 * The floors are what the default parameters measured on these seeds,
 * minus a small margin (see docs/accuracy.md for the full report on 50
 * seeds): a change that loses impulses fails here; a change that finds
 * more should raise them. Seeds 1..SEEDS of each family, the same cases as
 * the first seeds of the report. Also the live preview's holding of weak
 * matches on low-SNR seeds (core/preview.h). Cost: ~220 correspondences
 * of a few hundred samples squared, well under a second. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <cmocka.h>

#include "base/rt_cleanup.h"
#include "core/correspond.h"
#include "core/params.h"
#include "core/preview.h"
#include "synth/synth_eval.h"
#include "synth/synth_gen.h"

#define SEEDS 12

struct floor {
	enum synth_family family;
	double	recall;
	double	precision;
	double	extra_right;	/* share of extras reported on the right take */
};

/* Measured on seeds 1..12 with the default parameters (issue 12:
 * hypotheses on impulse candidates decide the unmatched impulses, matches
 * at the instant both takes peak, noise-relative evidence), then lowered
 * by 0.05 and rounded down to 0.05: about one impulse of slack per
 * family. Measured (recall / precision / extras right): base .985/.985,
 * tempo_local 1/1, snr8 .889/.970, snr4 .422/.692, amplitude .984/1,
 * broad 1/1, close 1/1, extra_new_end 1/1/18 of 18, extra_ref_end
 * .917/.917/14 of 17, extra_new_mid .982/1/12 of 12, extra_ref_mid
 * .970/.956/10 of 12, mixed .855/.930/2 of 5, same_new_end 1/1/12 of 12,
 * same_ref_end 1/.985/12 of 12, same_new_mid 1/.984/10 of 12,
 * same_ref_mid .949/.966/11 of 12, two_extras .944/.932/22 of 24,
 * miss_plus_extra .972/.986/24 of 24. */
static const struct floor floors[] = {
	{ SYNTH_BASE,          0.90, 0.90, 0 },
	{ SYNTH_TEMPO_LOCAL,   0.95, 0.95, 0 },
	{ SYNTH_SNR8,          0.80, 0.90, 0 },
	{ SYNTH_SNR4,          0.35, 0.60, 0 },
	{ SYNTH_AMPLITUDE,     0.90, 0.95, 0 },
	{ SYNTH_BROAD,         0.95, 0.95, 0 },
	{ SYNTH_CLOSE,         0.95, 0.95, 0 },
	{ SYNTH_EXTRA_NEW_END, 0.95, 0.95, 0.95 },
	{ SYNTH_EXTRA_REF_END, 0.85, 0.85, 0.75 },
	{ SYNTH_EXTRA_NEW_MID, 0.90, 0.95, 0.95 },
	{ SYNTH_EXTRA_REF_MID, 0.90, 0.90, 0.75 },
	{ SYNTH_MIXED,         0.80, 0.85, 0.35 },
	{ SYNTH_SAME_NEW_END,  0.95, 0.95, 0.95 },
	{ SYNTH_SAME_REF_END,  0.95, 0.90, 0.95 },
	{ SYNTH_SAME_NEW_MID,  0.95, 0.90, 0.75 },
	{ SYNTH_SAME_REF_MID,  0.85, 0.90, 0.85 },
	{ SYNTH_TWO_EXTRAS,    0.85, 0.85, 0.85 },
	{ SYNTH_MISS_PLUS_EXTRA, 0.90, 0.90, 0.95 },
};

static void check_family(void **state)
{
	const struct floor *fl = *state;
	struct synth_score s = { 0 };
	struct rt_params p;
	double extra_right;

	rt_params_default(&p);
	assert_int_equal(synth_eval_family(fl->family, 1, SEEDS, &p, &s), 0);
	extra_right = s.n_extra ? (double)s.extra_right / (double)s.n_extra : 1;
	print_message("%-14s recall %.3f (>= %.2f) precision %.3f (>= %.2f) "
		      "extras right %zu/%zu (>= %.2f), failed runs %zu\n",
		      synth_family_name(fl->family), synth_recall(&s),
		      fl->recall, synth_precision(&s), fl->precision,
		      s.extra_right, s.n_extra, fl->extra_right, s.runs_failed);
	assert_int_equal(s.runs_failed, 0);
	assert_true(synth_recall(&s) >= fl->recall);
	assert_true(synth_precision(&s) >= fl->precision);
	assert_true(extra_right >= fl->extra_right);
}

/* The generator itself: deterministic, and its truth is consistent. */
static void generator_is_deterministic(void **state)
{
	struct synth_case a, b;

	(void)state;
	for (int f = 0; f < SYNTH_N_FAMILIES; f++) {
		assert_int_equal(synth_generate_family(f, 7, &a), 0);
		assert_int_equal(synth_generate_family(f, 7, &b), 0);
		assert_int_equal(a.n_ref, b.n_ref);
		assert_int_equal(a.n_new, b.n_new);
		assert_memory_equal(a.ref, b.ref, a.n_ref * sizeof(double));
		assert_memory_equal(a.new_, b.new_, a.n_new * sizeof(double));
		assert_true(a.n_truth >= 3);
		for (size_t i = 0; i < a.n_truth; i++) {
			assert_true(a.truth[i].ref_index < a.n_ref);
			assert_true(a.truth[i].new_index < a.n_new);
			if (i > 0) {
				/* monotone tempo map, >= 0.3 s apart */
				assert_true(a.truth[i].ref_index >=
					    a.truth[i - 1].ref_index + 17);
				assert_true(a.truth[i].new_index >=
					    a.truth[i - 1].new_index + 17);
			}
		}
		synth_case_clear(&a);
		synth_case_clear(&b);
	}
}

/* Extras land where the family says, in the take it says. */
static void extras_where_asked(void **state)
{
	static const struct {
		enum synth_family f;
		enum synth_take take;
		int at_end;
	} want[] = {
		{ SYNTH_EXTRA_NEW_END, SYNTH_NEW, 1 },
		{ SYNTH_EXTRA_REF_END, SYNTH_REF, 1 },
		{ SYNTH_EXTRA_NEW_MID, SYNTH_NEW, 0 },
		{ SYNTH_EXTRA_REF_MID, SYNTH_REF, 0 },
	};
	struct synth_case c;

	(void)state;
	for (size_t k = 0; k < sizeof(want) / sizeof(want[0]); k++) {
		assert_int_equal(synth_generate_family(want[k].f, 3, &c), 0);
		assert_true(c.n_extra >= 1);
		for (size_t i = 0; i < c.n_extra; i++) {
			const struct synth_extra *x = &c.extra[i];
			size_t last = want[k].take == SYNTH_REF ?
				c.truth[c.n_truth - 1].ref_index :
				c.truth[c.n_truth - 1].new_index;

			assert_int_equal(x->take, want[k].take);
			assert_int_equal(x->at_end, want[k].at_end);
			if (want[k].at_end)
				assert_true(x->index > last);
			else
				assert_true(x->index < last);
		}
		synth_case_clear(&c);
	}
}

/* snr8 seed 26: noise makes the free DTW path cheaper one impulse over
 * (it pairs 1 of 6 true pairs); the hypothesis pairs every clear
 * impulse, so it stands, and the pass guided by its pairs finds all 6.
 * With those two mechanisms off the shifted path is what comes out. */
static void low_snr_shifted_path_is_guided(void **state)
{
	struct synth_case c;
	struct synth_score on = { 0 }, off = { 0 };
	struct rt_params p;

	(void)state;
	assert_int_equal(synth_generate_family(SYNTH_SNR8, 26, &c), 0);
	rt_params_default(&p);
	assert_int_equal(synth_eval_case(&c, &p, &on), 0);
	p.guide_radius_s = 0;
	p.hyp_sure_sigmas = 0;
	assert_int_equal(synth_eval_case(&c, &p, &off), 0);
	assert_int_equal(on.n_correct, c.n_truth);
	assert_int_equal(on.n_pred, c.n_truth);
	assert_true(off.n_correct <= 2);
	synth_case_clear(&c);
}

/* Every pair under the ΔE threshold is a rescued one, says so, and the
 * result warns; on these low-SNR seeds the rescue tier is used. */
static void rescued_pairs_are_flagged(void **state)
{
	struct rt_params p;
	size_t rescued = 0;

	(void)state;
	rt_params_default(&p);
	for (uint64_t seed = 1; seed <= SEEDS; seed++) {
		struct synth_case c;
		struct rt_series a, b;
		struct rt_corr *r;

		assert_int_equal(synth_generate_family(SYNTH_SNR8, seed, &c), 0);
		a = (struct rt_series){ .rate_hz = c.rate_hz, .v = c.ref,
					.n = c.n_ref };
		b = (struct rt_series){ .rate_hz = c.rate_hz, .v = c.new_,
					.n = c.n_new };
		assert_int_equal(rt_correspond(&a, &b, &p, &r), 0);
		for (size_t i = 0; i < r->n_pairs; i++) {
			const struct rt_match *m = &r->pairs[i];

			assert_int_equal(m->rescued, !(m->delta_e > p.delta_e_min));
			assert_true(!m->rescued || (m->de_margin < 0 &&
				    m->delta_e > p.rescue_delta_e));
		}
		assert_int_equal(!!(r->warnings & RT_CORR_WARN_RESCUED),
				 rt_corr_n_rescued(r) > 0);
		rescued += rt_corr_n_rescued(r);
		rt_corr_free(r);
		synth_case_clear(&c);
	}
	assert_true(rescued > 0);
}

/* Replays case c through the live preview (hold_rel as given) into ev;
 * returns the event count. */
static size_t preview_case(const struct synth_case *c, double hold_rel,
			   struct rt_preview_event *ev, size_t cap)
{
	struct rt_series a = { .rate_hz = c->rate_hz, .v = c->ref,
			       .n = c->n_ref };
	struct rt_preview_params pp;
	struct rt_params p;
	struct rt_preview_event buf[128];
	rt_preview *pv;
	size_t n = 0;
	int k;

	rt_params_default(&p);
	rt_preview_params_default(&pp);
	pp.hold_rel = hold_rel;
	assert_int_equal(rt_preview_new(&a, &p, &pp, &pv), 0);
	assert_true(rt_preview_max_events(pv) <= 128);
	for (size_t i = 0; i <= c->n_new; i++) {
		k = i < c->n_new ?
			rt_preview_push(pv, (double)i / c->rate_hz, &c->new_[i],
					1, buf, 128) :
			rt_preview_finish(pv, buf, 128);
		assert_true(k >= 0 && n + (size_t)k <= cap);
		memcpy(ev + n, buf, (size_t)k * sizeof(*buf));
		n += (size_t)k;
	}
	rt_preview_free(pv);
	return n;
}

static size_t on_truth(const struct synth_case *c,
		       const struct rt_preview_event *ev, size_t n)
{
	size_t hit = 0;

	for (size_t k = 0; k < n; k++)
		for (size_t i = 0; ev[k].kind == RT_PREVIEW_MATCH &&
				   i < c->n_truth; i++)
			if (labs((long)ev[k].ref_index - (long)c->truth[i].ref_index) <= 2 &&
			    labs((long)ev[k].new_index - (long)c->truth[i].new_index) <= 2) {
				hit++;
				break;
			}
	return hit;
}

/* snr8 seed 46: a noise peak at new 58 passes the tests weakly (ΔE 2.02)
 * against the first reference impulse; sent at once, it left the gesture
 * at 90 no impulse to match and the take no match on truth of 8. Held, it
 * is replaced by that gesture's stronger match, and 5 of 8 are found. */
static void preview_weak_match_waits(void **state)
{
	static struct rt_preview_event ev[256], ev0[256];
	struct rt_preview_params pp;
	struct synth_case c;
	size_t n, n0, weak = 0;
	struct rt_params p;
	double hold;

	(void)state;
	rt_params_default(&p);
	rt_preview_params_default(&pp);
	hold = pp.hold_rel;
	assert_true(hold > 1);
	assert_int_equal(synth_generate_family(SYNTH_SNR8, 46, &c), 0);
	n = preview_case(&c, hold, ev, 256);
	n0 = preview_case(&c, 0, ev0, 256);
	for (size_t k = 0; k < n; k++)
		assert_false(ev[k].kind == RT_PREVIEW_MATCH &&
			     labs((long)ev[k].new_index - 58) <= 2);
	assert_true(on_truth(&c, ev, n) >= 5);
	assert_true(on_truth(&c, ev0, n0) <= 1);
	synth_case_clear(&c);
	/* A weak match that nothing replaces is sent when the next candidate
	 * settles: after its own suppression window and the next one's. */
	for (uint64_t seed = 1; seed <= 2 * SEEDS; seed++) {
		double w, r;

		assert_int_equal(synth_generate_family(seed % 2 ? SYNTH_SNR8 :
						       SYNTH_SNR4, seed, &c), 0);
		w = p.suppress_s * c.rate_hz;
		r = p.instant_radius_s * c.rate_hz;
		n = preview_case(&c, hold, ev, 256);
		for (size_t k = 0; k < n; k++) {
			double late = (double)ev[k].emitted_at -
				      (double)ev[k].new_index;

			if (ev[k].kind != RT_PREVIEW_MATCH ||
			    ev[k].emitted_at + 1 >= c.n_new)
				continue;
			if (ev[k].delta_e < hold * p.delta_e_min) {
				weak++;
				assert_true(late > 2 * w + 1 - r);
			} else {
				assert_true(late <= w + r);
			}
		}
		synth_case_clear(&c);
	}
	print_message("preview: %zu weak matches sent late\n", weak);
	assert_true(weak > 0);
}

/* A 10-minute pair (36,000 samples each at 60 Hz): the full tables would
 * need ~10 GB; the coarse-to-fine band must keep the memory bounded and
 * find nearly what the full grid finds (the full grid, measured at 7,200
 * samples where it fits, and the band agree exactly there). Measured on
 * seed 1: 488 of 513 true pairs correct, 504 predicted, 135 MiB peak. */
static void ten_minute_takes(void **state)
{
	struct synth_config cfg;
	struct synth_case c;
	struct synth_score s = { 0 };
	struct rt_params p;
	struct rusage ru;

	(void)state;
	synth_family_config(SYNTH_BASE, &cfg);
	cfg.tempo_min = cfg.tempo_max = 1.0;
	cfg.local_tempo = 0.3;
	cfg.n_ref_fixed = cfg.n_new_fixed = 36000;
	assert_int_equal(synth_generate(&cfg, 1, &c), 0);
	rt_params_default(&p);
	p.fix_counts = 0;	/* the band alone: one pass */
	assert_int_equal(synth_eval_case(&c, &p, &s), 0);
	print_message("10 min: %zu of %zu correct, %zu predicted\n",
		      s.n_correct, s.n_true, s.n_pred);
	assert_true(s.n_correct >= s.n_true * 90 / 100);
	assert_true(s.n_correct >= s.n_pred * 90 / 100);
	assert_int_equal(getrusage(RUSAGE_SELF, &ru), 0);
	assert_true(ru.ru_maxrss < 512 * 1024);	/* KiB */
	synth_case_clear(&c);
}

int main(void)
{
	struct CMUnitTest tests[6 + RT_ARRAY_SIZE(floors)];
	size_t n = 0;

	tests[n++] = (struct CMUnitTest)cmocka_unit_test(
		generator_is_deterministic);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(extras_where_asked);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(
		preview_weak_match_waits);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(ten_minute_takes);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(
		low_snr_shifted_path_is_guided);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(
		rescued_pairs_are_flagged);
	for (size_t i = 0; i < sizeof(floors) / sizeof(floors[0]); i++) {
		struct CMUnitTest t = cmocka_unit_test_prestate(check_family,
								(void *)&floors[i]);

		t.name = synth_family_name(floors[i].family);
		tests[n++] = t;
	}
	return cmocka_run_group_tests(tests, NULL, NULL);
}
