/* test_preview.c: the live match preview (core/preview.h): a take against
 * itself matches every reference impulse at its own index, a spike in a
 * gesture's suppression window hiding none after it; a delayed copy
 * gives ahead_s = -delay; an extra impulse is reported unmatched; a gesture
 * matching only at a large pace change is ambiguous, and matched after
 * all when the next gesture is explained only by it, or when the take
 * ends after a next one that both readings match; a short lead-in is
 * not taken for the tempo; refused samples change nothing;
 * nothing is allocated per sample; ΔE equals the naive recomputation with
 * the cell (or its 3x3 square) blocked. */
#include <errno.h>
#include <malloc.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "core/dtw.h"
#include "core/params.h"
#include "core/preview.h"
#include "core/signal.h"
#include "rt_test_data.h"

#define RATE	60.0
#define N	600
#define MAX_EV	1024

static const size_t spikes[] = { 40, 110, 170, 260, 330, 420, 500, 560 };
#define N_SPIKES (sizeof(spikes) / sizeof(spikes[0]))

/* Noise plus the spikes above (amplitudes varying a little), shifted
 * later by delay samples; extra adds one more spike there (0 = none). */
static void take(double *v, size_t n, size_t delay, size_t extra)
{
	rt_test_noise(v, n, 0.1);
	for (size_t i = 0; i < N_SPIKES; i++)
		rt_test_spike(v, n, spikes[i] + delay, 1.0 + 0.1 * (double)(i % 3));
	if (extra)
		rt_test_spike(v, n, extra, 1.1);
}

/* Two takes of N samples, noise seeded seed and seed + 1, and kr spikes
 * at at_ref, kn at at_new, the i-th the same height in both. */
static void two_takes(double *ref, double *new_, const size_t *at_ref,
		      size_t kr, const size_t *at_new, size_t kn,
		      unsigned seed)
{
	rt_test_seed(seed);
	rt_test_noise(ref, N, 0.1);
	rt_test_seed(seed + 1);
	rt_test_noise(new_, N, 0.1);
	for (size_t i = 0; i < kr; i++)
		rt_test_spike(ref, N, at_ref[i], 1.0 + 0.1 * (double)(i % 3));
	for (size_t i = 0; i < kn; i++)
		rt_test_spike(new_, N, at_new[i], 1.0 + 0.1 * (double)(i % 3));
}

struct run {
	struct rt_preview_event ev[MAX_EV];
	size_t n;
};

static void collect(struct run *r, const struct rt_preview_event *ev, int n)
{
	assert_true(n >= 0);
	assert_true(r->n + (size_t)n <= MAX_EV);
	memcpy(r->ev + r->n, ev, (size_t)n * sizeof(*ev));
	r->n += (size_t)n;
}

/* Feeds v (at t = i / RATE) and finishes. */
static void replay(rt_preview *pv, const double *v, size_t n, struct run *r)
{
	struct rt_preview_event ev[128];

	assert_true(rt_preview_max_events(pv) <= 128);
	r->n = 0;
	for (size_t i = 0; i < n; i++)
		collect(r, ev, rt_preview_push(pv, (double)i / RATE, &v[i], 1,
					       ev, 128));
	collect(r, ev, rt_preview_finish(pv, ev, 128));
}

static rt_preview *make(const double *ref, size_t n,
			const struct rt_preview_params *pp)
{
	struct rt_series s = { .t0_s = 0, .rate_hz = RATE, .v = (double *)ref,
			       .n = n };
	struct rt_params p;
	rt_preview *pv = NULL;

	rt_params_default(&p);
	assert_int_equal(rt_preview_new(&s, &p, pp, &pv), 0);
	return pv;
}

/* two_takes, the new take previewed against the reference into *r. */
static void preview_takes(const size_t *at_ref, size_t kr,
			  const size_t *at_new, size_t kn, unsigned seed,
			  struct run *r)
{
	static double ref[N], new_[N];
	rt_preview *pv;

	two_takes(ref, new_, at_ref, kr, at_new, kn, seed);
	pv = make(ref, N, NULL);
	replay(pv, new_, N, r);
	rt_preview_free(pv);
}

static int dist_le(size_t a, size_t b, size_t d)
{
	return (a > b ? a - b : b - a) <= d;
}

static size_t matches(const struct run *r)
{
	size_t m = 0;

	for (size_t i = 0; i < r->n; i++)
		m += r->ev[i].kind == RT_PREVIEW_MATCH;
	return m;
}

static void identical_take_matches_every_impulse_at_its_index(void **state)
{
	(void)state;
	static double ref[N];
	static struct run r;
	rt_preview *pv;

	rt_test_seed(19);
	take(ref, N, 0, 0);
	pv = make(ref, N, NULL);
	replay(pv, ref, N, &r);
	assert_int_equal(matches(&r), N_SPIKES);
	for (size_t i = 0, k = 0; i < r.n; i++) {
		const struct rt_preview_event *e = &r.ev[i];

		assert_int_equal(e->kind, RT_PREVIEW_MATCH);
		assert_int_equal(e->ref_index, spikes[k]);
		assert_int_equal(e->new_index, spikes[k]);
		assert_true(fabs(e->ahead_s) < 1e-12);
		assert_true(e->delta_e > 2 && e->confidence > 0 &&
			    e->confidence < 1);
		/* Settled once the suppression window after it has passed. */
		assert_int_equal(e->emitted_at, spikes[k] + 15);
		k++;
	}
	rt_preview_free(pv);
}

/* A take against itself whose gesture at 100 has a smaller spike 14
 * samples after it, in its suppression window, and one more 18 after it
 * (semantic_ball's 336, 350, 354): the one at 114 is the first gesture's,
 * so it hides nothing; 118 is a gesture of its own and is matched at its
 * own index, not on 114's larger lobe. */
static void spike_in_a_gestures_window_hides_nothing(void **state)
{
	(void)state;
	static const size_t at[] = { 100, 118, 220, 340 };
	static double ref[N];
	static struct run r;
	rt_preview *pv;

	rt_test_seed(23);
	rt_test_noise(ref, N, 0.1);
	rt_test_spike(ref, N, 100, 1.2);
	rt_test_spike(ref, N, 114, 1.0);
	rt_test_spike(ref, N, 118, 0.9);
	rt_test_spike(ref, N, 220, 1.1);
	rt_test_spike(ref, N, 340, 1.0);
	pv = make(ref, N, NULL);
	replay(pv, ref, N, &r);
	assert_int_equal(r.n, 4);
	for (size_t i = 0; i < r.n; i++) {
		assert_int_equal(r.ev[i].kind, RT_PREVIEW_MATCH);
		assert_int_equal(r.ev[i].ref_index, at[i]);
		assert_int_equal(r.ev[i].new_index, at[i]);
	}
	rt_preview_free(pv);
}

static void delayed_copy_runs_behind_by_the_delay(void **state)
{
	(void)state;
	static double ref[N], new_[N + 30];
	static struct run r;
	const size_t d = 24;
	rt_preview *pv;

	rt_test_seed(20);
	take(ref, N, 0, 0);
	rt_test_seed(21);
	take(new_, N + 30, d, 0);
	pv = make(ref, N, NULL);
	replay(pv, new_, N + 30, &r);
	assert_true(matches(&r) >= N_SPIKES - 1);
	for (size_t i = 0; i < r.n; i++) {
		const struct rt_preview_event *e = &r.ev[i];

		assert_int_equal(e->kind, RT_PREVIEW_MATCH);
		assert_int_equal(e->new_index, e->ref_index + d);
		assert_true(fabs(e->ahead_s + (double)d / RATE) < 1e-9);
	}
	rt_preview_free(pv);
}

static void extra_impulse_is_unmatched(void **state)
{
	(void)state;
	static double ref[N], new_[N];
	static struct run r;
	size_t unmatched = 0, at = 0;
	rt_preview *pv;

	rt_test_seed(22);
	take(ref, N, 0, 0);
	rt_test_seed(23);
	take(new_, N, 0, 190);
	pv = make(ref, N, NULL);
	replay(pv, new_, N, &r);
	for (size_t i = 0; i < r.n; i++)
		if (r.ev[i].kind == RT_PREVIEW_UNMATCHED) {
			unmatched++;
			at = r.ev[i].new_index;
			assert_true(r.ev[i].confidence > 0.5);
		} else {
			assert_int_equal(r.ev[i].new_index, r.ev[i].ref_index);
		}
	assert_int_equal(unmatched, 1);
	assert_true(at >= 189 && at <= 191);
	/* The impulse after an extra as high as the others may go unmatched
	 * (not mismatched): shifting the alignment by one impulse costs
	 * little there, ΔE is small (method.md §4, "where the global
	 * alternative fails"). */
	assert_true(matches(&r) >= N_SPIKES - 1);
	rt_preview_free(pv);
}

/* A faint reference impulse before the first gesture, left out of the
 * new take: every gesture is matched to its own reference impulse.
 * Judging each one only against the reference impulse the tempo so far
 * projects it to paired every gesture with the impulse before its own. */
static void faint_left_out_impulse_is_passed_over(void **state)
{
	(void)state;
	static double ref[N], new_[N];
	static struct run r;
	rt_preview *pv;

	rt_test_seed(24);
	take(ref, N, 0, 0);
	rt_test_spike(ref, N, 15, 0.35);
	rt_test_seed(25);
	take(new_, N, 0, 0);
	pv = make(ref, N, NULL);
	replay(pv, new_, N, &r);
	for (size_t i = 0; i < r.n; i++) {
		assert_int_equal(r.ev[i].kind, RT_PREVIEW_MATCH);
		assert_int_equal(r.ev[i].ref_index, r.ev[i].new_index);
	}
	assert_int_equal(matches(&r), N_SPIKES);
	rt_preview_free(pv);
}

/* The new take's first gesture comes more than 4x sooner than the
 * reference's (a short lead-in), the gestures after it at the same
 * spacing: every one is matched to its own reference impulse. Taken as
 * the tempo, that 4x sent the second gesture past its own impulse. */
static void short_lead_in_is_no_tempo(void **state)
{
	(void)state;
	static const size_t at[] = { 80, 200, 300, 420, 520 };
	static struct run r;
	const size_t lead = 65;
	size_t at_new[5];

	for (size_t i = 0; i < 5; i++)
		at_new[i] = at[i] - lead;
	preview_takes(at, 5, at_new, 5, 26, &r);
	for (size_t i = 0; i < r.n; i++) {
		assert_int_equal(r.ev[i].kind, RT_PREVIEW_MATCH);
		assert_int_equal(r.ev[i].ref_index, r.ev[i].new_index + lead);
	}
	assert_int_equal(matches(&r), 5);
}

/* The new take's third gesture comes 2.5x sooner than the reference's
 * (a retiming, as the authors' real takes do): matching it needs a pace
 * change past the prior, which an extra gesture would need too. It is
 * reported ambiguous, offering its own reference impulse; "no
 * counterpart" was wrong there. */
static void pace_change_is_ambiguous(void **state)
{
	(void)state;
	static const size_t at_ref[] = { 100, 220, 340 };
	static const size_t at_new[] = { 100, 220, 268 };
	static struct run r;
	size_t amb = 0;

	preview_takes(at_ref, 3, at_new, 3, 28, &r);
	for (size_t i = 0; i < r.n; i++) {
		const struct rt_preview_event *e = &r.ev[i];

		assert_int_not_equal(e->kind, RT_PREVIEW_UNMATCHED);
		if (e->kind == RT_PREVIEW_MATCH) {
			assert_int_equal(e->ref_index, e->new_index);
			assert_true(isnan(e->tempo_change));
			continue;
		}
		amb++;
		assert_true(e->new_index >= 267 && e->new_index <= 269);
		assert_true(e->ref_index >= 339 && e->ref_index <= 341);
		assert_true(fabs(e->tempo_change - 120.0 / 48.0) < 0.1);
		assert_true(e->delta_e > 2 && e->confidence > 0.5);
	}
	assert_int_equal(matches(&r), 2);
	assert_int_equal(amb, 1);
}

/* As above, and the fourth gesture comes back to the reference's pace
 * (142 samples after the third, 120 in the reference): read as an extra,
 * the third would leave reference impulse 340 unplayed, the fourth matched
 * past it; read as the pace change, both match. The third is matched
 * after all when the fourth settles (resolved, sent just before the
 * fourth's match, later than the suppression window), and the preview
 * goes on from it. */
static void ambiguous_settled_by_next_gesture(void **state)
{
	(void)state;
	static const size_t at_ref[] = { 100, 220, 340, 460 };
	static const size_t at_new[] = { 100, 220, 268, 410 };
	static struct run r;
	size_t m = 0, amb = 0;

	preview_takes(at_ref, 4, at_new, 4, 28, &r);
	for (size_t i = 0; i < r.n; i++) {
		const struct rt_preview_event *e = &r.ev[i];

		if (e->kind == RT_PREVIEW_AMBIGUOUS) {
			amb++;
			assert_int_equal(m, 2);
			assert_false(e->resolved);
			continue;
		}
		assert_int_equal(e->kind, RT_PREVIEW_MATCH);
		assert_true(m < 4);
		assert_true(dist_le(e->ref_index, at_ref[m], 1));
		assert_true(dist_le(e->new_index, at_new[m], 1));
		assert_int_equal(e->resolved, m == 2);
		if (m == 2) {
			assert_true(isnan(e->tempo_change));
			assert_true(e->emitted_at >= at_new[3] + 15);
			assert_int_equal(r.ev[i + 1].emitted_at, e->emitted_at);
		}
		m++;
	}
	assert_int_equal(m, 4);
	assert_int_equal(amb, 1);
}

/* After the ambiguous third gesture the fourth matches under both
 * readings: reference impulse 340 read as an extra, 460 read as the pace
 * change (a tie). Its match waits. The take ends there: the pace change
 * wins (the extra reading would leave 460 unplayed too), the third
 * resolved, then the fourth at 460, both sent at the end. A fifth
 * gesture that the extra reading matches (500 to 460): that reading
 * stands, the fourth at 340 sent when the fifth settles. A fifth that
 * neither matches (an extra tap at the end, the reference having no
 * fifth impulse): it waits too, and the end gives the pace change, the
 * fifth unmatched. */
static void tie_waits_for_the_take_end(void **state)
{
	(void)state;
	static const size_t at_ref[] = { 100, 220, 340, 460, 560 };
	static const size_t at_new[] = { 100, 220, 268, 380, 500 };
	static const size_t tap_new[] = { 100, 220, 268, 380, 480 };
	static struct run r;
	const struct rt_preview_event *e;

	preview_takes(at_ref, 4, at_new, 4, 28, &r);
	assert_int_equal(r.n, 5);
	assert_int_equal(r.ev[2].kind, RT_PREVIEW_AMBIGUOUS);
	for (size_t i = 3; i < 5; i++) {
		e = &r.ev[i];
		assert_int_equal(e->kind, RT_PREVIEW_MATCH);
		assert_int_equal(e->resolved, i == 3);
		assert_true(dist_le(e->ref_index, at_ref[i - 1], 1));
		assert_true(dist_le(e->new_index, at_new[i - 1], 1));
		assert_int_equal(e->emitted_at, N - 1);
	}
	preview_takes(at_ref, 5, at_new, 5, 28, &r);
	assert_int_equal(r.n, 5);
	for (size_t i = 3; i < 5; i++) {
		e = &r.ev[i];
		assert_int_equal(e->kind, RT_PREVIEW_MATCH);
		assert_false(e->resolved);
		assert_true(dist_le(e->new_index, at_new[i], 1));
		assert_true(dist_le(e->ref_index, at_ref[i - 1], 1));
		assert_true(e->emitted_at >= at_new[4] + 15);
	}
	preview_takes(at_ref, 4, tap_new, 5, 28, &r);
	assert_int_equal(r.n, 6);
	assert_true(r.ev[3].resolved && dist_le(r.ev[3].ref_index, 340, 1));
	assert_true(r.ev[4].kind == RT_PREVIEW_MATCH &&
		    dist_le(r.ev[4].ref_index, 460, 1) &&
		    dist_le(r.ev[4].new_index, 380, 1));
	assert_true(r.ev[5].kind == RT_PREVIEW_UNMATCHED &&
		    dist_le(r.ev[5].new_index, 480, 1));
	for (size_t i = 3; i < 6; i++)
		assert_int_equal(r.ev[i].emitted_at, N - 1);
}

static void garbage_is_refused_without_harm(void **state)
{
	(void)state;
	static double ref[N];
	static struct run clean, dirty;
	struct rt_preview_event ev[128];
	double nan = NAN, inf = INFINITY, huge = 1e300, big = 1e9, two[2];
	rt_preview *pv;

	rt_test_seed(24);
	take(ref, N, 0, 0);
	pv = make(ref, N, NULL);
	replay(pv, ref, N, &clean);
	rt_preview_free(pv);

	pv = make(ref, N, NULL);
	dirty.n = 0;
	for (size_t i = 0; i < N; i++) {
		double t = (double)i / RATE;

		if (i == 100) {
			assert_int_equal(rt_preview_push(pv, t, &nan, 1, ev, 128),
					 RT_ENONFINITE);
			assert_int_equal(rt_preview_push(pv, t, &inf, 1, ev, 128),
					 RT_ENONFINITE);
			assert_int_equal(rt_preview_push(pv, NAN, &ref[i], 1, ev,
							 128), RT_ENONFINITE);
			assert_int_equal(rt_preview_push(pv, t, &huge, 1, ev, 128),
					 -ERANGE);
			assert_int_equal(rt_preview_push(pv, t, &big, 1, ev, 128),
					 -ERANGE);
			assert_int_equal(rt_preview_push(pv, t - 1, &ref[i], 1,
							 ev, 128), RT_EORDER);
			assert_int_equal(rt_preview_push(pv, t + 5, &ref[i], 1,
							 ev, 128), -ERANGE);
			assert_int_equal(rt_preview_push(pv, t, &ref[i], 0, ev,
							 128), -EINVAL);
			assert_int_equal(rt_preview_push(pv, t, &ref[i], 1, ev,
							 1), -EINVAL);
		}
		/* A second column is ignored by the default params. */
		two[0] = ref[i];
		two[1] = nan;
		collect(&dirty, ev, rt_preview_push(pv, t, two, 2, ev, 128));
	}
	collect(&dirty, ev, rt_preview_finish(pv, ev, 128));
	assert_int_equal(rt_preview_push(pv, 100, &ref[0], 1, ev, 128), -EINVAL);
	assert_int_equal(dirty.n, clean.n);
	assert_memory_equal(dirty.ev, clean.ev, clean.n * sizeof(clean.ev[0]));
	rt_preview_free(pv);
}

static void memory_is_fixed_at_creation(void **state)
{
	(void)state;
	static double ref[3600];
	struct rt_preview_event ev[128];
	struct rt_preview_params pp;
	struct mallinfo2 before, after;
	rt_preview *pv;
	size_t mem;

	rt_test_seed(25);
	rt_test_noise(ref, 3600, 0.1);
	for (size_t i = 30; i + 2 < 3600; i += 47)
		rt_test_spike(ref, 3600, i, 1);
	rt_preview_params_default(&pp);
	pv = make(ref, 3600, &pp);
	mem = rt_preview_memory(pv);
	/* (4 w + 18) W doubles, W the band (2 * 20 s * 60 + 1 = 2401), w 15,
	 * plus the ring's bands, the path and the reference: about 1.6 MiB. */
	assert_true(mem > 78 * 2401 * sizeof(double));
	assert_true(mem < 78 * 2401 * sizeof(double) + 200 * 1024);
	before = mallinfo2();
	/* Three times the reference: the path runs off its end and stays. */
	for (size_t i = 0; i < 3 * 3600; i++) {
		double v = ref[i % 3600];

		assert_true(rt_preview_push(pv, (double)i / RATE, &v, 1, ev,
					    128) >= 0);
	}
	after = mallinfo2();
	assert_int_equal(after.uordblks, before.uordblks);
	assert_int_equal(rt_preview_memory(pv), mem);
	assert_int_equal(rt_preview_rows(pv), 3 * 3600);
	rt_preview_free(pv);
}

/* ΔE against one DTW per blocked cell from (0, 0) to the path's end,
 * on the z values the preview costs with: norm_prior_s = 0 makes them the
 * plain running z-score, recomputed here. */
static void delta_e_is_the_naive_blocked_cost(void **state)
{
	(void)state;
	enum { NR = 90, NN = 70 };
	double ref[NR], raw[NN], za[NR], zb[NN], mean = 0, m2 = 0;
	struct rt_preview_event ev[128];
	struct rt_preview_params pp;
	size_t end, checked = 0;
	double ahead;
	rt_preview *pv;

	rt_test_seed(26);
	rt_test_noise(ref, NR, 0.3);
	rt_test_spike(ref, NR, 20, 2);
	rt_test_spike(ref, NR, 55, 1.5);
	rt_test_noise(raw, NN, 0.3);
	rt_test_spike(raw, NN, 18, 2);
	rt_test_spike(raw, NN, 47, 1.4);
	memcpy(za, ref, sizeof(za));
	rt_signal_zscore(za, NR);
	rt_preview_params_default(&pp);
	pp.norm_prior_s = 0;
	pp.band_s = 0;
	pv = make(ref, NR, &pp);
	for (size_t i = 0; i < NN; i++) {
		double d = raw[i] - mean, sd;

		mean += d / (double)(i + 1);
		m2 += d * (raw[i] - mean);
		sd = sqrt(m2 / (double)(i + 1));
		zb[i] = sd > 0 ? (raw[i] - mean) / sd : 0;
		assert_true(rt_preview_push(pv, (double)i / RATE, &raw[i], 1,
					    ev, 128) >= 0);
	}
	assert_int_equal(rt_preview_position(pv, &end, &ahead), 0);
	for (size_t h = 0; h < 2; h++)
		for (size_t y = NN - 12; y < NN - 1; y++)
			for (size_t x = 0; x <= end; x++) {
				struct rt_cell c = { (uint32_t)x, (uint32_t)y };
				double de, naive;

				if (rt_preview_delta_e(pv, x, y, h, &de) < 0)
					continue;
				naive = (h ? rt_dtw_naive_blocked_square(za, end + 1,
						zb, NN, c, h)
					   : rt_dtw_naive_blocked_cost(za, end + 1,
						zb, NN, c)) -
					rt_dtw_plain_cost(za, end + 1, zb, NN);
				if (isinf(naive))
					assert_true(isinf(de));
				else
					assert_true(fabs(de - fmax(0, naive)) < 1e-9);
				checked++;
			}
	assert_true(checked >= 20);
	assert_int_equal(rt_preview_delta_e(pv, end + 5, NN - 3, 0, &ahead),
			 -EINVAL);
	assert_int_equal(rt_preview_delta_e(pv, end, NN - 3, 2, &ahead),
			 -EINVAL);
	rt_preview_free(pv);
}

static void refuses_bad_creation(void **state)
{
	(void)state;
	double v[4] = { 0, 1, NAN, 0 };
	struct rt_series s = { .rate_hz = RATE, .v = v, .n = 1 };
	struct rt_params p;
	struct rt_preview_params pp;
	rt_preview *pv = NULL;
	size_t x;
	double a;

	rt_params_default(&p);
	assert_int_equal(rt_preview_new(&s, &p, NULL, &pv), RT_ESHORT);
	s.n = 4;
	assert_int_equal(rt_preview_new(&s, &p, NULL, &pv), RT_ENONFINITE);
	v[2] = 0;
	s.rate_hz = 0;
	assert_int_equal(rt_preview_new(&s, &p, NULL, &pv), -EINVAL);
	s.rate_hz = RATE;
	rt_preview_params_default(&pp);
	pp.resolve_conf = NAN;
	assert_int_equal(rt_preview_new(&s, &p, &pp, &pv), -EINVAL);
	pp.resolve_conf = 1.5;
	assert_int_equal(rt_preview_new(&s, &p, &pp, &pv), -EINVAL);
	pp.hold_rel = INFINITY;
	pp.resolve_conf = 0.5;
	assert_int_equal(rt_preview_new(&s, &p, &pp, &pv), -EINVAL);
	assert_int_equal(rt_preview_new(&s, &p, NULL, &pv), 0);
	assert_int_equal(rt_preview_position(pv, &x, &a), -EAGAIN);
	rt_preview_free(pv);
	rt_preview_free(NULL);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(identical_take_matches_every_impulse_at_its_index),
		cmocka_unit_test(spike_in_a_gestures_window_hides_nothing),
		cmocka_unit_test(delayed_copy_runs_behind_by_the_delay),
		cmocka_unit_test(extra_impulse_is_unmatched),
		cmocka_unit_test(pace_change_is_ambiguous),
		cmocka_unit_test(ambiguous_settled_by_next_gesture),
		cmocka_unit_test(tie_waits_for_the_take_end),
		cmocka_unit_test(faint_left_out_impulse_is_passed_over),
		cmocka_unit_test(short_lead_in_is_no_tempo),
		cmocka_unit_test(garbage_is_refused_without_harm),
		cmocka_unit_test(memory_is_fixed_at_creation),
		cmocka_unit_test(delta_e_is_the_naive_blocked_cost),
		cmocka_unit_test(refuses_bad_creation),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
