/* synth_eval.c: scoring of rt_correspond() on synthetic cases (see
 * synth_eval.h for the rules).
 *
 * Layout: predictions are copied into a small array of (ref, new) sample
 * indices on the original timelines, with flags; truth and predictions are
 * paired greedily by distance with O(P * T) candidate lists (a case holds
 * a few tens of impulses at most). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/rt_err.h"
#include "core/correspond.h"
#include "synth/synth_eval.h"

/* A splice (repeat or removal) joins two impulses' halves into one hybrid
 * over the cross-fade; a match just after it may stand for either side,
 * so a predicted reference time maps back to up to PRED_ALTS originals. */
#define PRED_ALTS 4

struct pred {
	long	ref[PRED_ALTS];	/* original reference sample candidates */
	size_t	n_ref;
	long	new_;
	int	repeat;		/* a repeat pair (§5 handling), not scored */
	int	used;
};

struct cand {
	size_t	p;
	size_t	t;
	long	d;		/* max of both axes' distances */
};

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static long labs_diff(size_t a, long b)
{
	long d = (long)a - b;

	return d < 0 ? -d : d;
}

/* Candidate set of original times, one edit undone: after a splice at
 * ts the content sits len later (repeat: earlier) in the original, but
 * within win of ts it may still be the impulse before the splice. */
static size_t undo_splice(double *t, size_t n, double ts, double shift,
			  double win)
{
	size_t m = n;

	for (size_t i = 0; i < n; i++) {
		if (!(t[i] > ts))
			continue;
		if (t[i] - ts <= win && m < PRED_ALTS)
			t[m++] = t[i];
		t[i] += shift;
	}
	return m;
}

/* Edited reference time -> original candidates, undoing edits last first.
 * CROP_BEFORE: correspond.h says the edited timeline starts at the same
 * t0_s (the cut must be added back); core/counts.c instead advances the
 * edited series' t0_s, so times already carry the cut. The final
 * reference's t0_s (ours is 0) tells which one ran. */
static size_t ref_time_back(const struct rt_corr *c, double t, double win,
			    double *ret)
{
	int cut_in_times = fabs(c->ref_norm.t0_s) > 1e-9;
	size_t n = 1;

	ret[0] = t;
	for (size_t i = c->n_edits; i-- > 0;) {
		const struct rt_edit *e = &c->edits[i];
		double len = e->t1_s - e->t0_s;

		if (e->kind == RT_EDIT_CROP_BEFORE && !cut_in_times)
			for (size_t k = 0; k < n; k++)
				ret[k] += len;
		else if (e->kind == RT_EDIT_REPEAT)
			n = undo_splice(ret, n, e->t1_s, -len, win);
		else if (e->kind == RT_EDIT_REMOVE)
			n = undo_splice(ret, n, e->t0_s, len, win);
	}
	return n;
}

static int has_repeat(const struct rt_corr *c)
{
	for (size_t i = 0; i < c->n_edits; i++)
		if (c->edits[i].kind == RT_EDIT_REPEAT)
			return 1;
	return 0;
}

static int is_new_extra(const struct synth_case *sc, long new_index)
{
	for (size_t i = 0; i < sc->n_extra; i++)
		if (sc->extra[i].take == SYNTH_NEW &&
		    labs_diff(sc->extra[i].index, new_index) <= SYNTH_EXTRA_TOL)
			return 1;
	return 0;
}

static void collect_preds(const struct synth_case *sc,
			  const struct rt_corr *c, const struct rt_params *par,
			  struct pred *p)
{
	int repeated = has_repeat(c);
	double win = (double)(par->blend_samples + 4) / sc->rate_hz;

	for (size_t i = 0; i < c->n_pairs; i++) {
		double t[PRED_ALTS];

		p[i] = (struct pred){ .new_ = (long)c->pairs[i].new_index };
		p[i].n_ref = ref_time_back(c, c->pairs[i].ref_t_s, win, t);
		for (size_t k = 0; k < p[i].n_ref; k++)
			p[i].ref[k] = lround(t[k] * sc->rate_hz);
		p[i].repeat = repeated && is_new_extra(sc, p[i].new_);
	}
}

/* Distance of a prediction to a true pair: max over both axes, the best
 * of the reference candidates. */
static long pred_dist(const struct pred *p, const struct synth_truth *t)
{
	long dy = labs_diff(t->new_index, p->new_), best = -1;

	for (size_t k = 0; k < p->n_ref; k++) {
		long dx = labs_diff(t->ref_index, p->ref[k]);
		long d = dx > dy ? dx : dy;

		if (best < 0 || d < best)
			best = d;
	}
	return best;
}

static int cmp_cand(const void *a, const void *b)
{
	const struct cand *x = a, *y = b;

	if (x->d != y->d)
		return (x->d > y->d) - (x->d < y->d);
	if (x->t != y->t)
		return (x->t > y->t) - (x->t < y->t);
	return (x->p > y->p) - (x->p < y->p);
}

/* Greedy one-to-one pairing within tol; truth_hit[t] gets the distance
 * (or stays -1). Returns the number paired. */
static size_t pair_up(const struct synth_case *sc, struct pred *p, size_t np,
		      long *truth_hit, long tol, struct cand *cand)
{
	size_t nc = 0, paired = 0;

	for (size_t i = 0; i < np; i++) {
		for (size_t t = 0; t < sc->n_truth; t++) {
			long d = pred_dist(&p[i], &sc->truth[t]);

			if (!p[i].used && !p[i].repeat && truth_hit[t] < 0 &&
			    d <= tol)
				cand[nc++] = (struct cand){ i, t, d };
		}
	}
	qsort(cand, nc, sizeof(*cand), cmp_cand);
	for (size_t k = 0; k < nc; k++) {
		if (p[cand[k].p].used || truth_hit[cand[k].t] >= 0)
			continue;
		p[cand[k].p].used = 1;
		truth_hit[cand[k].t] = cand[k].d;
		paired++;
	}
	return paired;
}

static int width_stratum(double w)
{
	return w <= 2.0 ? 0 : w <= 4.0 ? 1 : 2;
}

static int ratio_stratum(double r)
{
	return r < 0.5 ? 0 : r <= 2.0 ? 1 : 2;
}

/* Pairs: correct, near misses, errors and strata. Returns 1 when every
 * true pair was found and every scored prediction was correct. */
static int score_pairs(const struct synth_case *sc, struct pred *p,
		       size_t np, struct synth_score *s)
{
	size_t nt = sc->n_truth, n_scored = 0, correct, near;
	long *hit = malloc((nt + 1) * sizeof(long));
	long *near_hit = malloc((nt + 1) * sizeof(long));
	struct cand *cand = malloc((np * nt + 1) * sizeof(*cand));
	int ok = 0;

	if (!hit || !near_hit || !cand)
		goto out;
	for (size_t t = 0; t < nt; t++)
		hit[t] = near_hit[t] = -1;
	for (size_t i = 0; i < np; i++)
		n_scored += !p[i].repeat;
	correct = pair_up(sc, p, np, hit, SYNTH_TOL, cand);
	for (size_t t = 0; t < nt; t++) {
		int ws = width_stratum(sc->truth[t].width);
		int rs = ratio_stratum(sc->truth[t].amp_ratio);

		s->width_true[ws]++;
		s->ratio_true[rs]++;
		if (hit[t] < 0)
			continue;
		s->width_hit[ws]++;
		s->ratio_hit[rs]++;
		s->err_sum += (double)hit[t];
		s->err_max = fmax(s->err_max, (double)hit[t]);
		near_hit[t] = 0;	/* taken: not a near-miss candidate */
	}
	near = pair_up(sc, p, np, near_hit, SYNTH_NEAR_TOL, cand);
	for (size_t t = 0; t < nt; t++)
		if (hit[t] < 0 && near_hit[t] >= 0)
			s->near_err_sum += (double)near_hit[t];
	s->n_true += nt;
	s->n_pred += n_scored;
	s->n_correct += correct;
	s->n_near += near;
	ok = correct == nt && correct == n_scored;
out:
	free(hit);
	free(near_hit);
	free(cand);
	return ok;
}

static void count_repeat_pairs(const struct pred *p, size_t np,
			       struct synth_score *s)
{
	for (size_t i = 0; i < np; i++)
		s->repeat_pairs += p[i].repeat;
}

static enum synth_take take_of(enum rt_take t)
{
	return t == RT_TAKE_REF ? SYNTH_REF : SYNTH_NEW;
}

/* Unmatched entry u used to explain extra x (same take, close by). */
static int explains_right(const struct rt_unmatched *u,
			  const struct synth_extra *x)
{
	return take_of(u->take) == x->take &&
	       labs_diff(x->index, (long)u->index) <= SYNTH_EXTRA_TOL;
}

/* ... or, reported on the other take, inside the stretch it belongs to. */
static int explains_wrong(const struct rt_unmatched *u,
			  const struct synth_extra *x)
{
	return take_of(u->take) != x->take && u->index >= x->other_lo &&
	       u->index <= x->other_hi;
}

static size_t claim(const struct rt_corr *c, const struct synth_extra *x,
		    uint8_t *used,
		    int (*fits)(const struct rt_unmatched *,
				const struct synth_extra *))
{
	for (size_t i = 0; i < c->n_unmatched; i++) {
		if (!used[i] && fits(&c->unmatched[i], x)) {
			used[i] = 1;
			return 1;
		}
	}
	return 0;
}

/* Extras: right take, wrong take, missed; leftovers are spurious.
 * Returns 1 when all extras were right and nothing was spurious. */
static int score_extras(const struct synth_case *sc, const struct rt_corr *c,
			struct synth_score *s)
{
	uint8_t *used = calloc(c->n_unmatched + 1, 1);
	uint8_t *right = calloc(sc->n_extra + 1, 1);
	size_t n_right = 0, spurious = 0;

	if (!used || !right) {
		free(used);
		free(right);
		return 0;
	}
	for (size_t k = 0; k < sc->n_extra; k++) {
		right[k] = (uint8_t)claim(c, &sc->extra[k], used, explains_right);
		n_right += right[k];
	}
	for (size_t k = 0; k < sc->n_extra; k++) {
		if (right[k])
			continue;
		if (claim(c, &sc->extra[k], used, explains_wrong))
			s->extra_wrong_take++;
		else
			s->extra_missed++;
	}
	for (size_t i = 0; i < c->n_unmatched; i++)
		spurious += !used[i];
	s->n_extra += sc->n_extra;
	s->extra_right += n_right;
	s->unmatched_spurious += spurious;
	s->cases_spurious += spurious > 0;
	free(used);
	free(right);
	return n_right == sc->n_extra && spurious == 0;
}

static int score(const struct synth_case *sc, const struct rt_corr *c,
		 const struct rt_params *par, struct synth_score *s)
{
	struct pred *p = calloc(c->n_pairs + 1, sizeof(*p));
	int pairs_ok, extras_ok;

	if (!p)
		return -ENOMEM;
	collect_preds(sc, c, par, p);
	count_repeat_pairs(p, c->n_pairs, s);
	pairs_ok = score_pairs(sc, p, c->n_pairs, s);
	extras_ok = score_extras(sc, c, s);
	s->perfect += pairs_ok && extras_ok;
	free(p);
	return 0;
}

int synth_eval_case(const struct synth_case *sc, const struct rt_params *p,
		    struct synth_score *acc)
{
	struct rt_series ref = { .t0_s = 0, .rate_hz = sc->rate_hz,
				 .v = sc->ref, .n = sc->n_ref };
	struct rt_series new_ = { .t0_s = 0, .rate_hz = sc->rate_hz,
				  .v = sc->new_, .n = sc->n_new };
	struct rt_corr *c = NULL;
	double t0 = now_s();
	int rc = rt_correspond(&ref, &new_, p, &c);

	acc->seconds += now_s() - t0;
	acc->cases++;
	if (rc < 0) {
		/* A failed run found nothing: its truth counts as missed. A
		 * refusal (no impulse pair at all) is an answer, not a
		 * failure of the harness. */
		if (rc == RT_ENOMATCH)
			acc->runs_refused++;
		else
			acc->runs_failed++;
		acc->n_true += sc->n_truth;
		acc->n_extra += sc->n_extra;
		acc->extra_missed += sc->n_extra;
		return rc == RT_ENOMATCH ? 0 : rc;
	}
	rc = score(sc, c, p, acc);
	rt_corr_free(c);
	return rc;
}

int synth_eval_family(enum synth_family f, uint64_t seed0, size_t n_seeds,
		      const struct rt_params *p, struct synth_score *acc)
{
	for (size_t i = 0; i < n_seeds; i++) {
		struct synth_case sc;
		int rc = synth_generate_family(f, seed0 + i, &sc);

		if (rc < 0)
			return rc;
		rc = synth_eval_case(&sc, p, acc);
		synth_case_clear(&sc);
		if (rc == -ENOMEM)
			return rc;
	}
	return 0;
}

void synth_score_add(struct synth_score *a, const struct synth_score *s)
{
	a->cases += s->cases;
	a->runs_failed += s->runs_failed;
	a->runs_refused += s->runs_refused;
	a->n_true += s->n_true;
	a->n_pred += s->n_pred;
	a->n_correct += s->n_correct;
	a->n_near += s->n_near;
	a->err_sum += s->err_sum;
	a->err_max = fmax(a->err_max, s->err_max);
	a->near_err_sum += s->near_err_sum;
	a->repeat_pairs += s->repeat_pairs;
	a->n_extra += s->n_extra;
	a->extra_right += s->extra_right;
	a->extra_wrong_take += s->extra_wrong_take;
	a->extra_missed += s->extra_missed;
	a->unmatched_spurious += s->unmatched_spurious;
	a->cases_spurious += s->cases_spurious;
	a->perfect += s->perfect;
	a->seconds += s->seconds;
	for (int k = 0; k < SYNTH_STRATA; k++) {
		a->width_true[k] += s->width_true[k];
		a->width_hit[k] += s->width_hit[k];
		a->ratio_true[k] += s->ratio_true[k];
		a->ratio_hit[k] += s->ratio_hit[k];
	}
}

double synth_precision(const struct synth_score *s)
{
	return s->n_pred ? (double)s->n_correct / (double)s->n_pred : 1.0;
}

double synth_recall(const struct synth_score *s)
{
	return s->n_true ? (double)s->n_correct / (double)s->n_true : 1.0;
}
