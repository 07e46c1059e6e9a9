/* test_synth.c: keeps the correspondence honest on synthetic pairs with
 * known ground truth (tests/synth/): per scenario family, a handful of
 * seeds must reach the recall, precision and extra-impulse figures below.
 *
 * The floors are what the default parameters measured on these seeds,
 * minus a small margin (see docs/accuracy.md for the full report on 50
 * seeds): a change that loses impulses fails here; a change that finds
 * more should raise them. Seeds 1..SEEDS of each family, the same cases as
 * the first seeds of the report. Cost: ~220 correspondences of a few
 * hundred samples squared, well under a second. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <sys/resource.h>
#include <cmocka.h>

#include "core/params.h"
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
 * at the instant both takes peak), then lowered by 0.05 and rounded down
 * to 0.05: about one impulse of slack per family. Measured (recall /
 * precision / extras right): base .985/.985, tempo_local .987/.987, snr8
 * .833/.909, snr4 .328/.538, amplitude .952/1, broad 1/1, close .940/1,
 * extra_new_end .984/1/18 of 18, extra_ref_end .900/.885/14 of 17,
 * extra_new_mid .982/1/12 of 12, extra_ref_mid .970/.956/10 of 12, mixed
 * .790/.875/2 of 5, same_new_end .969/.954/12 of 12, same_ref_end
 * 1/.985/12 of 12, same_new_mid 1/.969/10 of 12, same_ref_mid
 * .949/.949/11 of 12, two_extras .931/.944/22 of 24, miss_plus_extra
 * .944/.985/24 of 24. */
static const struct floor floors[] = {
	{ SYNTH_BASE,          0.90, 0.90, 0 },
	{ SYNTH_TEMPO_LOCAL,   0.90, 0.90, 0 },
	{ SYNTH_SNR8,          0.75, 0.85, 0 },
	{ SYNTH_SNR4,          0.25, 0.45, 0 },
	{ SYNTH_AMPLITUDE,     0.90, 0.95, 0 },
	{ SYNTH_BROAD,         0.95, 0.95, 0 },
	{ SYNTH_CLOSE,         0.85, 0.95, 0 },
	{ SYNTH_EXTRA_NEW_END, 0.90, 0.95, 0.95 },
	{ SYNTH_EXTRA_REF_END, 0.85, 0.80, 0.75 },
	{ SYNTH_EXTRA_NEW_MID, 0.90, 0.95, 0.95 },
	{ SYNTH_EXTRA_REF_MID, 0.90, 0.90, 0.75 },
	{ SYNTH_MIXED,         0.70, 0.80, 0.35 },
	{ SYNTH_SAME_NEW_END,  0.90, 0.90, 0.95 },
	{ SYNTH_SAME_REF_END,  0.95, 0.90, 0.95 },
	{ SYNTH_SAME_NEW_MID,  0.95, 0.90, 0.75 },
	{ SYNTH_SAME_REF_MID,  0.85, 0.85, 0.85 },
	{ SYNTH_TWO_EXTRAS,    0.85, 0.85, 0.85 },
	{ SYNTH_MISS_PLUS_EXTRA, 0.85, 0.90, 0.95 },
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
	struct CMUnitTest tests[3 + sizeof(floors) / sizeof(floors[0])];
	size_t n = 0;

	tests[n++] = (struct CMUnitTest)cmocka_unit_test(
		generator_is_deterministic);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(extras_where_asked);
	tests[n++] = (struct CMUnitTest)cmocka_unit_test(ten_minute_takes);
	for (size_t i = 0; i < sizeof(floors) / sizeof(floors[0]); i++) {
		struct CMUnitTest t = cmocka_unit_test_prestate(check_family,
								(void *)&floors[i]);

		t.name = synth_family_name(floors[i].family);
		tests[n++] = t;
	}
	return cmocka_run_group_tests(tests, NULL, NULL);
}
