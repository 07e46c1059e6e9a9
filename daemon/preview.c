/* preview.c: the live match preview of the recording take (preview.h):
 * the reference's column resampled at its own rate (the grid the core
 * aligns on), core/preview.h's object, and its events turned into
 * notifications for the `match` subscribers.
 *
 * Layout: one struct per recording: the core object (its memory fixed at
 * take.start, (4 w + 18) W doubles, ~1.5 MB at 60 Hz with the ± 20 s
 * band), an event buffer of rt_preview_max_events, counts. Costs per
 * sample: rt_preview_push's O(W) (W <= 2 band_s rate + 1 reference
 * cells: ~30 us median, under 1 ms at worst, docs/benchmarks.md), plus one
 * JSON line per settled event; nothing allocated but those lines. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define RT_LOG_TAG "preview"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "core/hypotheses.h"
#include "core/preview.h"
#include "core/signal.h"
#include "daemon/preview.h"
#include "formats/fmt_common.h"

struct rtd_preview {
	rt_preview	*pv;
	struct rt_preview_event *ev;
	size_t		cap;
	char		ref_id[RTD_ID_MAX];
	char		column[RT_EXTRACT_NAME_MAX];
	size_t		col;		/* in the new take's rows */
	size_t		ref_impulses;	/* the reference's candidates */
	size_t		matches;
	size_t		unmatched;
	size_t		ambiguous;
	int		stopped;	/* refused a sample, or ended */
};

/* "a column of take ID: s s_mag ..." for a -32602's expected. */
static int no_column(const char (*names)[RT_EXTRACT_NAME_MAX], size_t n,
		     const char *what, struct rt_rpc_err *err)
{
	char expected[RTD_MAX_COLS * RT_EXTRACT_NAME_MAX + 96];
	size_t k = (size_t)snprintf(expected, sizeof(expected),
				    "a column of %s:", what);

	for (size_t i = 0; i < n && k < sizeof(expected); i++)
		k += (size_t)snprintf(expected + k, sizeof(expected) - k, " %s",
				      names[i]);
	return rt_rpc_err_param(err, "preview_column", expected);
}

/* The core does not say how many impulses it found in the reference;
 * the same call it makes (rt_hyp_candidates on the z-scored series, the
 * suppression window) counts them for "3 of 5" displays. */
static size_t count_impulses(const struct rt_series *ref,
			     const struct rt_params *p)
{
	double *z = malloc(ref->n * sizeof(double)), h, noise;
	struct rt_imp *m = NULL;
	size_t n = 0, w = (size_t)lround(p->suppress_s * ref->rate_hz);

	if (!z)
		return 0;
	memcpy(z, ref->v, ref->n * sizeof(double));
	rt_signal_zscore(z, ref->n);
	if (rt_hyp_candidates(z, ref->n, w ? w : 1, p, &m, &n, &h, &noise) < 0)
		n = 0;
	free(m);
	free(z);
	return n;
}

/* The reference's column on a uniform grid at its own rate, from its
 * first to its last sample (as the correspondence's grid, which takes the
 * faster of the two takes' rates: the same for takes of one camera). */
static int ref_series(const struct rtd_signals *s, size_t c,
		      struct rt_series *ret)
{
	double *v = malloc((s->n ? s->n : 1) * sizeof(double)), rate;
	int r;

	if (!v)
		return -ENOMEM;
	for (size_t i = 0; i < s->n; i++)
		v[i] = s->v[i * s->n_cols + c];
	r = rt_signal_rate(s->t, s->n, &rate);
	if (r == 0)
		r = rt_signal_resample(s->t, v, s->n, s->t[0], s->t[s->n - 1],
				       rate, ret);
	free(v);
	return r;
}

int rtd_preview_new(const struct rtd_take *ref, const char *column,
		    const struct rt_params *p, struct rtd_preview **ret,
		    struct rt_rpc_err *err)
{
	struct rt_series grid = { 0 };
	struct rtd_preview *pv;
	char what[RTD_ID_MAX + 16];
	int c = rtd_signals_column(ref->sig, column), r;

	snprintf(what, sizeof(what), "take %s", ref->meta.id);
	if (c < 0)
		return no_column((const char (*)[RT_EXTRACT_NAME_MAX])ref->sig->names,
				 ref->sig->n_cols, what, err);
	pv = calloc(1, sizeof(*pv));
	if (!pv)
		return -ENOMEM;
	snprintf(pv->ref_id, sizeof(pv->ref_id), "%s", ref->meta.id);
	snprintf(pv->column, sizeof(pv->column), "%s", column);
	r = ref_series(ref->sig, (size_t)c, &grid);
	if (r == 0)
		r = rt_preview_new(&grid, p, NULL, &pv->pv);
	if (r == 0) {
		pv->ref_impulses = count_impulses(&grid, p);
		pv->cap = rt_preview_max_events(pv->pv);
		pv->ev = calloc(pv->cap, sizeof(*pv->ev));
		r = pv->ev ? 0 : -ENOMEM;
	}
	rt_series_clear(&grid);
	if (r < 0) {
		rtd_preview_free(pv);
		if (r == -ENOMEM)
			return r;
		rt_rpc_err_msg(err, r == -EINVAL ? RT_EINPUT : r,
			       "preview_ref: take %s cannot be previewed against: %s",
			       ref->meta.id, rt_strerror(r));
		rt_rpc_err_data(err, "field", json_string("preview_ref"));
		return r == -EINVAL ? RT_EINPUT : r;
	}
	*ret = pv;
	return 0;
}

void rtd_preview_free(struct rtd_preview *pv)
{
	if (!pv)
		return;
	rt_preview_free(pv->pv);
	free(pv->ev);
	free(pv);
}

int rtd_preview_bind(struct rtd_preview *pv,
		     const char (*names)[RT_EXTRACT_NAME_MAX], size_t n,
		     struct rt_rpc_err *err)
{
	for (size_t i = 0; i < n; i++)
		if (!strcmp(names[i], pv->column)) {
			pv->col = i;
			return 0;
		}
	return no_column(names, n, "the new take (its rois)", err);
}

const char *rtd_preview_ref_id(const struct rtd_preview *pv)
{
	return pv->ref_id;
}

json_t *rtd_preview_json(const struct rtd_preview *pv)
{
	return json_pack("{s:s,s:s,s:I}", "ref", pv->ref_id, "column",
			 pv->column, "ref_impulses", (json_int_t)pv->ref_impulses);
}

static void send_event(struct rtd *d, struct rtd_preview *pv,
		       const char *take_id, const struct rt_preview_event *e)
{
	static const char *const method[] = {
		[RT_PREVIEW_MATCH] = "event.match",
		[RT_PREVIEW_UNMATCHED] = "event.match_unmatched",
		[RT_PREVIEW_AMBIGUOUS] = "event.match_ambiguous",
	};
	size_t *count[] = {
		[RT_PREVIEW_MATCH] = &pv->matches,
		[RT_PREVIEW_UNMATCHED] = &pv->unmatched,
		[RT_PREVIEW_AMBIGUOUS] = &pv->ambiguous,
	};
	int match = e->kind != RT_PREVIEW_UNMATCHED;
	json_t *o;

	(*count[e->kind])++;
	if (e->resolved && pv->ambiguous)
		pv->ambiguous--;	/* the same gesture, now a match */
	o = json_pack("{s:s,s:s,s:o,s:o,s:I,s:I,s:o,s:o,s:o,s:I,s:I,s:I,s:I}",
		      "take", take_id, "ref", pv->ref_id,
		      "ref_t", rt_json_number(e->ref_t_s),
		      "new_t", rt_json_number(e->new_t_s),
		      "ref_index", (json_int_t)e->ref_index,
		      "new_index", (json_int_t)e->new_index,
		      "confidence", rt_json_number(e->confidence),
		      "ahead_s", rt_json_number(e->ahead_s),
		      "settled_t", rt_json_number(e->emitted_t_s),
		      "matches", (json_int_t)pv->matches,
		      "unmatched", (json_int_t)pv->unmatched,
		      "ambiguous", (json_int_t)pv->ambiguous,
		      "ref_impulses", (json_int_t)pv->ref_impulses);
	if (o && match) {
		json_object_set_new(o, "delta_e", rt_json_number(e->delta_e));
		json_object_set_new(o, "area_pct", rt_json_number(e->area_pct));
	}
	if (o && e->kind == RT_PREVIEW_AMBIGUOUS)
		json_object_set_new(o, "tempo_change",
				    rt_json_number(e->tempo_change));
	if (o && e->resolved)
		json_object_set_new(o, "resolved", json_true());
	rtd_event_match(d, method[e->kind], o);
}

/* The candidates the end cut short, and a held match, sent. */
static void finish(struct rtd *d, struct rtd_preview *pv, const char *take_id)
{
	int n = rt_preview_finish(pv->pv, pv->ev, pv->cap);

	for (int i = 0; i < n; i++)
		send_event(d, pv, take_id, &pv->ev[i]);
}

/* rt_preview_push's refusals, said for people. */
static const char *refusal(int e)
{
	if (e == -ERANGE)
		return "a hole of over 1 s in the samples (the camera stalled) or a value far out of range";
	return rt_strerror(e);
}

/* error < 0: the sample at t it refused. */
static void send_stopped(struct rtd *d, struct rtd_preview *pv,
			 const char *take_id, const char *reason, int error,
			 double t)
{
	json_t *o = json_pack("{s:s,s:s,s:s,s:I,s:I,s:I,s:I}", "take",
			      take_id, "ref", pv->ref_id, "reason", reason,
			      "matches", (json_int_t)pv->matches,
			      "unmatched", (json_int_t)pv->unmatched,
			      "ambiguous", (json_int_t)pv->ambiguous,
			      "ref_impulses", (json_int_t)pv->ref_impulses);

	if (o && error) {
		json_object_set_new(o, "message", json_string(refusal(error)));
		json_object_set_new(o, "t", rt_json_number(t));
	}
	pv->stopped = 1;
	rtd_event_match(d, "event.match_stopped", o);
}

void rtd_preview_feed(struct rtd *d, struct rtd_preview *pv,
		      const char *take_id, double t, const double *row)
{
	int n;

	if (pv->stopped)
		return;
	n = rt_preview_push(pv->pv, t, &row[pv->col], 1, pv->ev, pv->cap);
	if (n < 0) {
		/* The recording goes on without it: a preview is a hint. What
		 * it has seen is decided first (a refused sample changes
		 * nothing): a held match is not lost. */
		rt_log(LOG_WARNING, "take %s: the match preview refused the sample at t = %.3f s (%s): preview stopped, the take records on",
		       take_id, t, refusal(n));
		finish(d, pv, take_id);
		send_stopped(d, pv, take_id, "error", n, t);
		return;
	}
	for (int i = 0; i < n; i++)
		send_event(d, pv, take_id, &pv->ev[i]);
}

void rtd_preview_end(struct rtd *d, struct rtd_preview *pv,
		     const char *take_id)
{
	if (pv->stopped)
		return;
	finish(d, pv, take_id);
	send_stopped(d, pv, take_id, "ended", 0, 0);
}
