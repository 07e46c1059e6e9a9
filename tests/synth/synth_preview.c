/* synth_preview.c: the live preview replayed and scored against the final
 * correspondence (synth_preview.h for the rules).
 *
 * Layout: the final pairs as (ref, new) sample positions on the original
 * timelines, the preview's events in a growing array; matching is
 * O(events * pairs), a take holding tens of impulses. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/rt_err.h"
#include "core/correspond.h"
#include "synth/synth_eval.h"
#include "synth/synth_pairs.h"
#include "synth/synth_preview.h"

struct events {
	struct rt_preview_event *v;
	size_t	n;
	size_t	cap;
};

static double cpu_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int keep(struct events *e, const struct rt_preview_event *ev, int n)
{
	if (e->n + (size_t)n > e->cap) {
		size_t cap = 2 * (e->n + (size_t)n) + 16;
		struct rt_preview_event *t = realloc(e->v, cap * sizeof(*t));

		if (!t)
			return -ENOMEM;
		e->v = t;
		e->cap = cap;
	}
	memcpy(e->v + e->n, ev, (size_t)n * sizeof(*ev));
	e->n += (size_t)n;
	return 0;
}

/* Feeds new_ sample by sample; *e gets every event. */
static int replay(const struct rt_series *ref, const struct rt_series *new_,
		  const struct rt_params *p, const struct rt_preview_params *pp,
		  struct events *e, struct synth_preview_score *acc)
{
	rt_preview *pv = NULL;
	struct rt_preview_event *buf = NULL;
	size_t cap;
	double t0;
	int r = rt_preview_new(ref, p, pp, &pv);

	if (r < 0)
		return r;
	cap = rt_preview_max_events(pv);
	buf = malloc(cap * sizeof(*buf));
	r = buf ? 0 : -ENOMEM;
	t0 = cpu_s();
	for (size_t i = 0; r >= 0 && i < new_->n; i++) {
		r = rt_preview_push(pv, new_->t0_s + (double)i / new_->rate_hz,
				    &new_->v[i], 1, buf, cap);
		if (r > 0)
			r = keep(e, buf, r);
	}
	if (r >= 0)
		r = rt_preview_finish(pv, buf, cap);
	acc->push_s += cpu_s() - t0;
	acc->samples += new_->n;
	if (r > 0)
		r = keep(e, buf, r);
	free(buf);
	rt_preview_free(pv);
	return r < 0 ? r : 0;
}

static int near(double a, double b, double tol)
{
	return fabs(a - b) <= tol + 1e-9;
}

static int add_latency(struct synth_preview_score *acc, double s)
{
	if (acc->n_lat == acc->cap_lat) {
		size_t cap = 2 * acc->cap_lat + 64;
		double *t = realloc(acc->lat, cap * sizeof(*t));

		if (!t)
			return -ENOMEM;
		acc->lat = t;
		acc->cap_lat = cap;
	}
	acc->lat[acc->n_lat++] = s;
	return 0;
}

/* The final correspondence reports a new-take extra unmatched near n. */
static int final_extra(const struct rt_corr *c, double n)
{
	for (size_t j = 0; c && j < c->n_unmatched; j++)
		if (c->unmatched[j].take == RT_TAKE_NEW &&
		    near(n, (double)c->unmatched[j].index, SYNTH_EXTRA_TOL))
			return 1;
	return 0;
}

/* Pairs that hold a new-take extra, no correspondence of gestures
 * (online an extra so far): a pair whose new impulse the final
 * correspondence itself reports unmatched (the §5 handling pairs an extra
 * on a repeated reference segment, before or after the gesture it
 * repeats); and of a reference impulse paired twice with neither
 * reported, the later pairs. */
static void mark_repeats(const struct rt_corr *c, const double *fr,
			 const double *fn, char *rep)
{
	size_t np = c ? c->n_pairs : 0;

	for (size_t i = 0; i < np; i++) {
		int self = final_extra(c, fn[i]), any = self, earlier = 0;

		for (size_t j = 0; j < np && !any; j++)
			if (j != i && near(fr[j], fr[i], SYNTH_TOL)) {
				any |= final_extra(c, fn[j]);
				earlier |= j < i;
			}
		rep[i] = (char)(self || (!any && earlier));
	}
}

/* An ambiguous event offers a pair: the final correspondence makes it
 * (a final pair within SYNTH_TOL on both axes, repeat pairs apart), or
 * leaves its new impulse an extra (unmatched or a repeat pair's). */
static void score_ambiguous(const struct rt_corr *c, const double *fr,
			    const double *fn, const char *rep,
			    const struct rt_preview_event *m,
			    struct synth_preview_score *acc)
{
	size_t np = c ? c->n_pairs : 0;
	int pair = 0, extra = final_extra(c, (double)m->new_index);

	acc->n_ambiguous++;
	for (size_t i = 0; i < np; i++) {
		int b = near((double)m->new_index, fn[i], SYNTH_TOL);

		pair |= !rep[i] && b &&
			near((double)m->ref_index, fr[i], SYNTH_TOL);
		extra |= rep[i] && b;
	}
	acc->n_ambiguous_pair += (size_t)pair;
	acc->n_ambiguous_extra += (size_t)(!pair && extra);
}

static int score(const struct rt_corr *c, const struct rt_series *ref,
		 const struct rt_series *new_, const struct events *e,
		 struct synth_preview_score *acc)
{
	size_t np = c ? c->n_pairs : 0;
	double *fr = malloc((np + 1) * sizeof(double));
	double *fn = malloc((np + 1) * sizeof(double));
	char *rep = calloc(np + 1, 1);
	double rate = ref->rate_hz;
	int r = fr && fn && rep ? 0 : -ENOMEM;

	for (size_t i = 0; r == 0 && i < np; i++) {
		double t = rt_corr_ref_time_original(c, c->pairs[i].ref_t_s,
						     c->n_edits);

		fr[i] = (t - ref->t0_s) * rate;
		fn[i] = (c->pairs[i].new_t_s - new_->t0_s) * rate;
	}
	if (r == 0)
		mark_repeats(c, fr, fn, rep);
	for (size_t i = 0; r == 0 && i < np; i++) {
		const struct rt_preview_event *best = NULL;

		if (rep[i]) {
			int seen = 0;

			acc->n_repeat++;
			for (size_t k = 0; k < e->n; k++)
				seen |= e->v[k].kind != RT_PREVIEW_MATCH &&
					near((double)e->v[k].new_index, fn[i],
					     SYNTH_EXTRA_TOL);
			acc->n_repeat_unmatched += (size_t)seen;
			continue;	/* a match agreeing with it is counted
					 * below, as agreeing */
		}
		acc->n_final++;
		for (size_t k = 0; k < e->n && !best; k++)
			if (e->v[k].kind == RT_PREVIEW_MATCH &&
			    near((double)e->v[k].ref_index, fr[i], SYNTH_TOL) &&
			    near((double)e->v[k].new_index, fn[i], SYNTH_TOL))
				best = &e->v[k];
		if (best) {
			acc->n_found++;
			r = add_latency(acc, best->emitted_t_s -
						     (new_->t0_s + fn[i] / rate));
		}
	}
	for (size_t k = 0; r == 0 && k < e->n; k++) {
		const struct rt_preview_event *m = &e->v[k];
		int both = 0, one = 0;

		if (m->kind == RT_PREVIEW_AMBIGUOUS) {
			score_ambiguous(c, fr, fn, rep, m, acc);
			continue;
		}
		if (m->kind == RT_PREVIEW_UNMATCHED) {
			int right = 0;

			acc->n_unmatched++;
			for (size_t j = 0; c && j < c->n_unmatched; j++)
				right |= c->unmatched[j].take == RT_TAKE_NEW &&
					 near((double)m->new_index,
					      (double)c->unmatched[j].index,
					      SYNTH_EXTRA_TOL);
			acc->n_unmatched_right += (size_t)right;
			continue;
		}
		acc->n_preview++;
		for (size_t i = 0; i < np; i++) {
			int a = near((double)m->ref_index, fr[i], SYNTH_TOL);
			int b = near((double)m->new_index, fn[i], SYNTH_TOL);

			both |= a && b;
			/* A repeat pair's reference impulse has its gesture's
			 * pair elsewhere; its new impulse, an extra, has none. */
			one |= rep[i] ? b && !a : a != b;
		}
		acc->n_agree += (size_t)both;
		acc->n_resolved += (size_t)m->resolved;
		acc->n_resolved_agree += (size_t)(m->resolved && both);
		acc->n_contra += (size_t)(!both && one);
		acc->n_other += (size_t)(!both && !one);
	}
	for (size_t j = 0; c && j < c->n_unmatched; j++)
		acc->n_final_unmatched += c->unmatched[j].take == RT_TAKE_NEW;
	free(fr);
	free(fn);
	free(rep);
	return r;
}

int synth_preview_replay(const struct rt_series *ref,
			 const struct rt_series *new_,
			 const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc)
{
	struct rt_params dp;
	struct rt_corr *c = NULL;
	struct events e = { 0 };
	int r;

	/* The final correspondence is always the default one: the preview
	 * is judged against what the supervisor will get. */
	rt_params_default(&dp);
	acc->cases++;
	r = rt_correspond(ref, new_, &dp, &c);
	if (r == RT_ENOMATCH) {
		acc->refused++;
		c = NULL;
	} else if (r < 0) {
		acc->failed++;
		return r;
	}
	r = replay(ref, new_, p, pp, &e, acc);
	if (r == 0)
		r = score(c, ref, new_, &e, acc);
	if (r < 0)
		acc->failed++;
	free(e.v);
	rt_corr_free(c);
	return r;
}

/* f SYNTH_N_FAMILIES: the stress config. */
static int preview_cases(enum synth_family f, uint64_t seed0, size_t n,
			 const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc)
{
	struct synth_config stress;

	synth_stress_config(&stress);
	for (size_t i = 0; i < n; i++) {
		struct synth_case c;
		struct rt_series a, b;
		int r = f < SYNTH_N_FAMILIES ?
			synth_generate_family(f, seed0 + i, &c) :
			synth_generate(&stress, synth_case_seed(f, seed0 + i),
				       &c);

		if (r < 0)
			return r;
		a = (struct rt_series){ .rate_hz = c.rate_hz, .v = c.ref,
					.n = c.n_ref };
		b = (struct rt_series){ .rate_hz = c.rate_hz, .v = c.new_,
					.n = c.n_new };
		r = synth_preview_replay(&a, &b, p, pp, acc);
		synth_case_clear(&c);
		if (r < 0 && r != -ENOMEM && acc->failed)
			continue;	/* counted; the report shows it */
		if (r < 0)
			return r;
	}
	return 0;
}

int synth_preview_family(enum synth_family f, uint64_t seed0, size_t n,
			 const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc)
{
	if (f >= SYNTH_N_FAMILIES)
		return -EINVAL;
	return preview_cases(f, seed0, n, p, pp, acc);
}

int synth_preview_stress(uint64_t seed0, size_t n, const struct rt_params *p,
			 const struct rt_preview_params *pp,
			 struct synth_preview_score *acc)
{
	return preview_cases(SYNTH_N_FAMILIES, seed0, n, p, pp, acc);
}

int synth_preview_scene(const char *dir, const char *scene,
			const struct rt_params *p,
			const struct rt_preview_params *pp,
			struct synth_preview_score *acc)
{
	char ref[4096], new_[4096];
	struct rt_series a = { 0 }, b = { 0 };
	double rate = 0;
	FILE *f;
	int r;

	snprintf(ref, sizeof(ref), "%s/%s/ref.csv", dir, scene);
	snprintf(new_, sizeof(new_), "%s/%s/new.csv", dir, scene);
	f = fopen(ref, "r");
	if (!f)
		return -ENOENT;
	fclose(f);
	r = synth_pairs_load(ref, 0, &a, &rate);
	if (r == 0)
		r = synth_pairs_load(new_, rate, &b, NULL);
	if (r == 0)
		r = synth_preview_replay(&a, &b, p, pp, acc);
	else
		acc->failed++;
	rt_series_clear(&a);
	rt_series_clear(&b);
	return r;
}

void synth_preview_add(struct synth_preview_score *into,
		       const struct synth_preview_score *s)
{
	into->cases += s->cases;
	into->failed += s->failed;
	into->refused += s->refused;
	into->n_final += s->n_final;
	into->n_found += s->n_found;
	into->n_preview += s->n_preview;
	into->n_agree += s->n_agree;
	into->n_contra += s->n_contra;
	into->n_other += s->n_other;
	into->n_unmatched += s->n_unmatched;
	into->n_unmatched_right += s->n_unmatched_right;
	into->n_ambiguous += s->n_ambiguous;
	into->n_ambiguous_pair += s->n_ambiguous_pair;
	into->n_ambiguous_extra += s->n_ambiguous_extra;
	into->n_resolved += s->n_resolved;
	into->n_resolved_agree += s->n_resolved_agree;
	into->n_final_unmatched += s->n_final_unmatched;
	into->n_repeat += s->n_repeat;
	into->n_repeat_unmatched += s->n_repeat_unmatched;
	into->samples += s->samples;
	into->push_s += s->push_s;
	for (size_t i = 0; i < s->n_lat; i++)
		if (add_latency(into, s->lat[i]) < 0)
			break;
}

void synth_preview_clear(struct synth_preview_score *s)
{
	free(s->lat);
	*s = (struct synth_preview_score){ 0 };
}

double synth_preview_found(const struct synth_preview_score *s)
{
	return s->n_final ? (double)s->n_found / (double)s->n_final : 1;
}

double synth_preview_contra(const struct synth_preview_score *s)
{
	return s->n_preview ? (double)s->n_contra / (double)s->n_preview : 0;
}

static int cmp_double(const void *pa, const void *pb)
{
	double a = *(const double *)pa, b = *(const double *)pb;

	return (a > b) - (a < b);
}

double synth_preview_latency(const struct synth_preview_score *s, double q)
{
	double *v;
	double r;

	if (!s->n_lat)
		return NAN;
	v = malloc(s->n_lat * sizeof(*v));
	if (!v)
		return NAN;
	memcpy(v, s->lat, s->n_lat * sizeof(*v));
	qsort(v, s->n_lat, sizeof(*v), cmp_double);
	r = v[(size_t)floor(q * (double)(s->n_lat - 1) + 0.5)];
	free(v);
	return r;
}
