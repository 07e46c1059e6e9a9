/* synth_gen.c: the synthetic impulse-pair generator (see synth_gen.h).
 *
 * Layout of a draw: a list of events on the virtual (= reference) timeline,
 * each drawn in the reference, the new take or both; a tempo map of
 * constant-speed segments taking virtual time to new-take time; then each
 * take rendered sample by sample. Costs: O(events + segments) to lay out,
 * O(n_ref + n_new) to render (each impulse touches ~10 sigma samples). */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "synth/synth_gen.h"

/* ---- PRNG: xoshiro256** seeded by splitmix64 (Blackman & Vigna) ---- */

struct rng {
	uint64_t s[4];
};

static uint64_t splitmix64(uint64_t *x)
{
	uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

static void rng_seed(struct rng *r, uint64_t seed)
{
	for (int i = 0; i < 4; i++)
		r->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k)
{
	return (x << k) | (x >> (64 - k));
}

static uint64_t rng_next(struct rng *r)
{
	uint64_t *s = r->s;
	uint64_t out = rotl(s[1] * 5, 7) * 9;
	uint64_t t = s[1] << 17;

	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return out;
}

/* Uniform in [0, 1), 53 bits. */
static double rng_unit(struct rng *r)
{
	return (double)(rng_next(r) >> 11) * 0x1.0p-53;
}

static double rng_range(struct rng *r, double lo, double hi)
{
	return lo + (hi - lo) * rng_unit(r);
}

static double rng_log_range(struct rng *r, double lo, double hi)
{
	return exp(rng_range(r, log(lo), log(hi)));
}

/* Box-Muller; the second variate is dropped so a draw's stream position
 * never depends on earlier calls' parity. */
static double rng_normal(struct rng *r)
{
	double u = 1.0 - rng_unit(r);	/* (0, 1]: log stays finite */
	double v = rng_unit(r);

	return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

static unsigned rng_uint(struct rng *r, unsigned lo, unsigned hi)
{
	return lo + (unsigned)(rng_unit(r) * (double)(hi - lo + 1));
}

uint64_t synth_case_seed(enum synth_family f, uint64_t seed)
{
	uint64_t x = ((uint64_t)f << 40) ^ seed ^ 0x5e7e5e7e5eULL;

	return splitmix64(&x);
}

/* ---- tempo map: new time = scale * integral of speed^-1 ---- */

struct tempo_map {
	double	*t0;	/* segment starts, virtual time; t0[0] = 0 */
	double	*f0;	/* new-take time at each start */
	double	*rate;	/* d(new)/d(virtual) in the segment */
	size_t	n;
	double	scale;	/* applied to f; 1 unless lengths are fixed */
};

static void map_clear(struct tempo_map *m)
{
	free(m->t0);
	free(m->f0);
	free(m->rate);
	memset(m, 0, sizeof(*m));
}

/* Segments up to horizon_s; the speed is the global tempo times a local
 * log-uniform factor, so the map is strictly increasing by construction. */
static int map_build(struct tempo_map *m, struct rng *r,
		     const struct synth_config *cfg, double tempo,
		     double horizon_s)
{
	double seg = cfg->seg_min_s > 0 ? cfg->seg_min_s : 1.0;
	size_t cap = (size_t)(horizon_s / seg) + 2;

	m->t0 = malloc(cap * sizeof(double));
	m->f0 = malloc(cap * sizeof(double));
	m->rate = malloc(cap * sizeof(double));
	m->scale = 1.0;
	if (!m->t0 || !m->f0 || !m->rate)
		return -ENOMEM;
	m->t0[0] = 0;
	m->f0[0] = 0;
	for (m->n = 0; m->n < cap; m->n++) {
		size_t i = m->n;
		double local = cfg->local_tempo > 0 ?
			rng_range(r, -cfg->local_tempo, cfg->local_tempo) : 0;
		double len = rng_range(r, seg, fmax(seg, cfg->seg_max_s));

		m->rate[i] = exp(-local) / tempo;
		if (i + 1 < cap) {
			m->t0[i + 1] = m->t0[i] + len;
			m->f0[i + 1] = m->f0[i] + len * m->rate[i];
		}
	}
	return 0;
}

static size_t map_segment(const struct tempo_map *m, double t)
{
	size_t lo = 0, hi = m->n;

	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;

		if (m->t0[mid] <= t)
			lo = mid;
		else
			hi = mid;
	}
	return lo;
}

static double map_fwd(const struct tempo_map *m, double t)
{
	size_t i = map_segment(m, t);

	return m->scale * (m->f0[i] + (t - m->t0[i]) * m->rate[i]);
}

/* Smallest virtual t with map_fwd(t) >= y (unscaled map, scale 1). */
static double map_inv(const struct tempo_map *m, double y)
{
	size_t lo = 0, hi = m->n;

	while (hi - lo > 1) {
		size_t mid = (lo + hi) / 2;

		if (m->f0[mid] <= y)
			lo = mid;
		else
			hi = mid;
	}
	return m->t0[lo] + (y - m->f0[lo]) / m->rate[lo];
}

/* ---- events ---- */

struct event {
	double	t_s;		/* virtual = reference time */
	int	in_ref;
	int	in_new;
	int	at_end;
	double	sign;
	double	amp_ref;	/* magnitudes */
	double	amp_new;
	double	w_ref;
	double	w_new;
	double	skew;
};

struct layout {
	struct event *ev;
	size_t	n;
	size_t	cap;
};

static int layout_push(struct layout *l, int in_ref, int in_new, int at_end)
{
	if (l->n == l->cap) {
		size_t cap = l->cap ? 2 * l->cap : 16;
		struct event *ev = realloc(l->ev, cap * sizeof(*ev));

		if (!ev)
			return -ENOMEM;
		l->ev = ev;
		l->cap = cap;
	}
	l->ev[l->n++] = (struct event){ .in_ref = in_ref, .in_new = in_new,
					 .at_end = at_end };
	return 0;
}

/* Shape and size of one gesture: the same sign and skew in both takes,
 * amplitude and width allowed to differ between them. */
static void draw_looks(struct event *e, struct rng *r,
		       const struct synth_config *cfg)
{
	double spread = fmax(cfg->amp_spread, 1.0);
	double ratio = fmax(cfg->amp_ratio, 1.0);
	double wj = cfg->width_jitter;

	e->sign = rng_unit(r) < 0.5 ? -1.0 : 1.0;
	e->amp_ref = rng_log_range(r, 1.0 / spread, spread);
	e->amp_new = e->amp_ref * rng_log_range(r, 1.0 / ratio, ratio);
	e->w_ref = rng_range(r, cfg->width_min, cfg->width_max);
	e->w_new = e->w_ref * (wj > 0 ? exp(rng_range(r, -wj, wj)) : 1.0);
	e->w_new = fmax(e->w_new, 0.8);
	e->skew = rng_range(r, -1.0, 1.0);
}

/* Which events exist, in order: shared ones, mid extras in distinct
 * slots between shared impulses, end extras after the last shared one. */
static int lay_out_kinds(struct layout *l, struct rng *r, unsigned n_shared,
			 const struct synth_extras *x)
{
	unsigned n_mid = x->ref_mid + x->new_mid;
	unsigned slot_take[64] = { 0 };	/* 1 = ref extra, 2 = new extra */
	int rc;

	if (n_mid > 0 && (n_shared < n_mid + 1 || n_shared > 64))
		return -EINVAL;
	for (unsigned k = 0; k < n_mid; k++) {
		unsigned s;

		do
			s = rng_uint(r, 1, n_shared - 1);
		while (slot_take[s]);
		slot_take[s] = k < x->ref_mid ? 1 : 2;
	}
	for (unsigned i = 0; i < n_shared; i++) {
		if (i < 64 && slot_take[i]) {
			rc = layout_push(l, slot_take[i] == 1, slot_take[i] == 2, 0);
			if (rc < 0)
				return rc;
		}
		rc = layout_push(l, 1, 1, 0);
		if (rc < 0)
			return rc;
	}
	for (unsigned k = 0; k < x->ref_end + x->new_end; k++) {
		rc = layout_push(l, k < x->ref_end, k >= x->ref_end, 1);
		if (rc < 0)
			return rc;
	}
	return 0;
}

/* Next event time: a drawn gap, stretched until the new take's gap is at
 * least gap_min too (a fast new take would squeeze it otherwise). */
static double next_time(const struct tempo_map *m, struct rng *r,
			const struct synth_config *cfg, double t)
{
	double g = rng_log_range(r, cfg->gap_min_s, cfg->gap_max_s);
	double t_new_min = map_inv(m, map_fwd(m, t) + cfg->gap_min_s);

	return fmax(t + g, t_new_min);
}

/* The height of the shared event nearest before (dir -1) or after (+1)
 * event i in one take, or 0 when there is none. */
static double shared_amp(const struct layout *l, size_t i, int dir,
			 int take_new)
{
	for (size_t j = i; dir < 0 ? j-- > 0 : ++j < l->n;)
		if (l->ev[j].in_ref && l->ev[j].in_new)
			return take_new ? l->ev[j].amp_new : l->ev[j].amp_ref;
	return 0;
}

/* An extra as high as its neighbours: the geometric mean of the shared
 * ones around it in its own take (the one before, at an end). */
static void level_extras(struct layout *l)
{
	for (size_t i = 0; i < l->n; i++) {
		struct event *e = &l->ev[i];
		int tn = e->in_new;
		double a, b;

		if (e->in_ref && e->in_new)
			continue;
		a = shared_amp(l, i, -1, tn);
		b = shared_amp(l, i, +1, tn);
		a = a > 0 && b > 0 ? sqrt(a * b) : fmax(a, b);
		if (a > 0)
			e->amp_ref = e->amp_new = a;
	}
}

static void place_events(struct layout *l, const struct tempo_map *m,
			 struct rng *r, const struct synth_config *cfg)
{
	double t = rng_range(r, cfg->lead_min_s, cfg->lead_max_s);

	/* The new take's lead is mapped time; keep it >= lead_min as well. */
	t = fmax(t, map_inv(m, cfg->lead_min_s));
	for (size_t i = 0; i < l->n; i++) {
		if (i > 0)
			t = next_time(m, r, cfg, t);
		l->ev[i].t_s = t;
		draw_looks(&l->ev[i], r, cfg);
	}
}

/* Benchmarks: shared impulses fill a reference of exactly n_ref_fixed
 * samples; the map is scaled so the new take has exactly n_new_fixed. */
static int place_fixed(struct layout *l, const struct tempo_map *m,
		       struct rng *r, const struct synth_config *cfg)
{
	double t_end = (double)(cfg->n_ref_fixed - 1) / SYNTH_RATE_HZ;
	double t = rng_range(r, cfg->lead_min_s, cfg->lead_max_s);
	int rc;

	while (t < t_end - cfg->tail_max_s) {
		rc = layout_push(l, 1, 1, 0);
		if (rc < 0)
			return rc;
		l->ev[l->n - 1].t_s = t;
		draw_looks(&l->ev[l->n - 1], r, cfg);
		t = next_time(m, r, cfg, t);
	}
	return l->n > 0 ? 0 : -EINVAL;
}

/* ---- rendering ---- */

/* Ricker wavelet plus skew times the (negated) first derivative of a
 * Gaussian: a sharp main lobe with one or two side lobes, as in the real
 * takes (e.g. -3.8 -2.9 4.4 -5.9 3.1 around a bounce). u in sigmas. */
static double shape(double u, double skew)
{
	double g = exp(-0.5 * u * u);

	return (1.0 - u * u) * g - skew * u * g;
}

/* A camera integrates over the frame interval: each sample is the shape
 * averaged over its sample period (BOX_TAPS points). Without this a lobe
 * narrower than a sample could fall between samples and vanish, which the
 * real takes never show. x in samples from the centre. */
#define BOX_TAPS 8

static double sampled(double x, double sigma, double skew)
{
	double sum = 0;

	for (int j = 0; j < BOX_TAPS; j++)
		sum += shape((x + ((double)j + 0.5) / BOX_TAPS - 0.5) / sigma,
			     skew);
	return sum / BOX_TAPS;
}

/* Peak of the sampled shape over all sub-sample phases, so amp is the
 * largest value a sample can take. */
static double sampled_peak(double sigma, double skew)
{
	double peak = 0;

	for (double x = -2.0 * sigma - 1.0; x <= 2.0 * sigma + 1.0; x += 0.02)
		peak = fmax(peak, fabs(sampled(x, sigma, skew)));
	return peak;
}

static void render_impulse(double *v, size_t n, double rate_hz, double t_s,
			   double amp, double width, double skew)
{
	double sigma = 0.5 * width;	/* main lobe spans ±sigma */
	double c = t_s * rate_hz;
	double a = amp / sampled_peak(sigma, skew);
	double reach = 5.0 * sigma + 2.0;
	long lo = (long)floor(c - reach), hi = (long)ceil(c + reach);

	for (long k = lo < 0 ? 0 : lo; k <= hi && k < (long)n; k++)
		v[k] += a * sampled((double)k - c, sigma, skew);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* Noise is half white, half AR(1) (rho 0.85) by variance: the real
 * baselines wander slowly around the impulses, not only jitter. */
static void add_noise(double *v, size_t n, double sigma, struct rng *r)
{
	const double rho = 0.85;
	double ar = rng_normal(r);

	for (size_t k = 0; k < n; k++) {
		ar = rho * ar + sqrt(1.0 - rho * rho) * rng_normal(r);
		v[k] += sigma * sqrt(0.5) * (rng_normal(r) + ar);
	}
}

static size_t to_index(double t_s, double rate_hz, size_t n)
{
	double k = floor(t_s * rate_hz + 0.5);

	if (k < 0)
		return 0;
	return k >= (double)n ? n - 1 : (size_t)k;
}

/* Renders one take; sigma of the noise from the median drawn amplitude. */
static int render_take(const struct layout *l, const struct tempo_map *m,
		       enum synth_take take, double snr, size_t n,
		       struct rng *r, double **ret)
{
	double *v = calloc(n, sizeof(double));
	double *amps = malloc((l->n + 1) * sizeof(double));
	size_t na = 0;

	if (!v || !amps) {
		free(v);
		free(amps);
		return -ENOMEM;
	}
	for (size_t i = 0; i < l->n; i++) {
		const struct event *e = &l->ev[i];
		int here = take == SYNTH_REF ? e->in_ref : e->in_new;
		double t = take == SYNTH_REF ? e->t_s : map_fwd(m, e->t_s);
		double a = take == SYNTH_REF ? e->amp_ref : e->amp_new;
		double w = take == SYNTH_REF ? e->w_ref : e->w_new;

		if (!here)
			continue;
		render_impulse(v, n, SYNTH_RATE_HZ, t, e->sign * a, w, e->skew);
		amps[na++] = a;
	}
	qsort(amps, na, sizeof(double), cmp_double);
	add_noise(v, n, (na ? amps[na / 2] : 1.0) / snr, r);
	free(amps);
	*ret = v;
	return 0;
}

/* ---- ground truth ---- */

static size_t count_shared(const struct layout *l)
{
	size_t k = 0;

	for (size_t i = 0; i < l->n; i++)
		k += l->ev[i].in_ref && l->ev[i].in_new;
	return k;
}

static void fill_truth(struct synth_case *c, const struct layout *l,
		       const struct tempo_map *m)
{
	size_t k = 0;

	for (size_t i = 0; i < l->n; i++) {
		const struct event *e = &l->ev[i];
		double tn = map_fwd(m, e->t_s);

		if (!(e->in_ref && e->in_new))
			continue;
		c->truth[k++] = (struct synth_truth){
			.ref_index = to_index(e->t_s, c->rate_hz, c->n_ref),
			.new_index = to_index(tn, c->rate_hz, c->n_new),
			.ref_t_s = e->t_s,
			.new_t_s = tn,
			.width = e->w_ref,
			.amp_ratio = e->amp_new / e->amp_ref,
		};
	}
}

/* Brackets in the other take: the neighbouring shared impulses (or the
 * take's ends) between which the missing counterpart would lie. */
static void extra_bracket(struct synth_extra *x, const struct layout *l,
			  const struct tempo_map *m, size_t i,
			  const struct synth_case *c)
{
	enum synth_take other = x->take == SYNTH_REF ? SYNTH_NEW : SYNTH_REF;
	size_t n_other = other == SYNTH_REF ? c->n_ref : c->n_new;
	double lo_t = 0, hi_t = (double)(n_other - 1) / c->rate_hz;

	for (size_t j = i; j-- > 0;) {
		if (l->ev[j].in_ref && l->ev[j].in_new) {
			lo_t = other == SYNTH_REF ? l->ev[j].t_s :
				map_fwd(m, l->ev[j].t_s);
			break;
		}
	}
	for (size_t j = i + 1; j < l->n; j++) {
		if (l->ev[j].in_ref && l->ev[j].in_new) {
			hi_t = other == SYNTH_REF ? l->ev[j].t_s :
				map_fwd(m, l->ev[j].t_s);
			break;
		}
	}
	x->other_lo = to_index(lo_t, c->rate_hz, n_other);
	x->other_hi = to_index(hi_t, c->rate_hz, n_other);
}

static void fill_extras(struct synth_case *c, const struct layout *l,
			const struct tempo_map *m)
{
	size_t k = 0;

	for (size_t i = 0; i < l->n; i++) {
		const struct event *e = &l->ev[i];
		struct synth_extra *x;

		if (e->in_ref && e->in_new)
			continue;
		x = &c->extra[k++];
		x->take = e->in_ref ? SYNTH_REF : SYNTH_NEW;
		x->t_s = x->take == SYNTH_REF ? e->t_s : map_fwd(m, e->t_s);
		x->index = to_index(x->t_s, c->rate_hz,
				    x->take == SYNTH_REF ? c->n_ref : c->n_new);
		x->at_end = e->at_end;
		extra_bracket(x, l, m, i, c);
	}
}

/* ---- the draw ---- */

/* Last event time in a take, virtual timeline for the ref, new time else. */
static double last_time(const struct layout *l, const struct tempo_map *m,
			enum synth_take take)
{
	for (size_t i = l->n; i-- > 0;) {
		if (take == SYNTH_REF && l->ev[i].in_ref)
			return l->ev[i].t_s;
		if (take == SYNTH_NEW && l->ev[i].in_new)
			return map_fwd(m, l->ev[i].t_s);
	}
	return 0;
}

static void take_lengths(struct synth_case *c, const struct layout *l,
			 struct tempo_map *m, const struct synth_config *cfg,
			 struct rng *r)
{
	double tail_ref = rng_range(r, cfg->tail_min_s, cfg->tail_max_s);
	double tail_new = rng_range(r, cfg->tail_min_s, cfg->tail_max_s);

	if (cfg->n_ref_fixed) {
		double t_ref = (double)(cfg->n_ref_fixed - 1) / c->rate_hz;
		double t_new = (double)(cfg->n_new_fixed - 1) / c->rate_hz;

		m->scale = t_new / map_fwd(m, t_ref);
		c->n_ref = cfg->n_ref_fixed;
		c->n_new = cfg->n_new_fixed;
		return;
	}
	c->n_ref = (size_t)((last_time(l, m, SYNTH_REF) + tail_ref) *
			    c->rate_hz) + 1;
	c->n_new = (size_t)((last_time(l, m, SYNTH_NEW) + tail_new) *
			    c->rate_hz) + 1;
}

static double horizon_s(const struct synth_config *cfg)
{
	double n_ev = cfg->n_max + cfg->extras.ref_end + cfg->extras.new_end +
		      cfg->extras.ref_mid + cfg->extras.new_mid + 2;

	if (cfg->n_ref_fixed)
		return 4.0 * (double)cfg->n_ref_fixed / SYNTH_RATE_HZ + 60.0;
	/* A gap may be stretched by up to 1/min speed; be generous. */
	return 4.0 * (n_ev * cfg->gap_max_s + cfg->lead_max_s +
		      cfg->tail_max_s) / fmin(cfg->tempo_min, 1.0) + 30.0;
}

static int check_config(const struct synth_config *cfg)
{
	if (!(cfg->gap_min_s > 0 && cfg->gap_max_s >= cfg->gap_min_s) ||
	    !(cfg->tempo_min > 0 && cfg->tempo_max >= cfg->tempo_min) ||
	    !(cfg->snr_min > 0 && cfg->snr_max >= cfg->snr_min) ||
	    !(cfg->width_min > 0 && cfg->width_max >= cfg->width_min) ||
	    (!cfg->n_ref_fixed && (cfg->n_min < 1 || cfg->n_max < cfg->n_min)) ||
	    (cfg->n_ref_fixed && cfg->n_new_fixed < 2))
		return -EINVAL;
	return 0;
}

static int alloc_truth(struct synth_case *c, const struct layout *l)
{
	c->n_truth = count_shared(l);
	c->n_extra = l->n - c->n_truth;
	c->truth = calloc(c->n_truth + 1, sizeof(*c->truth));
	c->extra = calloc(c->n_extra + 1, sizeof(*c->extra));
	return c->truth && c->extra ? 0 : -ENOMEM;
}

static int draw(const struct synth_config *cfg, struct rng *r,
		struct synth_case *c, struct layout *l, struct tempo_map *m)
{
	unsigned n_shared = rng_uint(r, cfg->n_min, cfg->n_max);
	int rc;

	c->tempo = rng_log_range(r, cfg->tempo_min, cfg->tempo_max);
	c->snr_ref = rng_log_range(r, cfg->snr_min, cfg->snr_max);
	c->snr_new = rng_log_range(r, cfg->snr_min, cfg->snr_max);
	rc = map_build(m, r, cfg, c->tempo, horizon_s(cfg));
	if (rc < 0)
		return rc;
	if (cfg->n_ref_fixed) {
		rc = place_fixed(l, m, r, cfg);
	} else {
		rc = lay_out_kinds(l, r, n_shared, &cfg->extras);
		if (rc == 0)
			place_events(l, m, r, cfg);
		if (rc == 0 && cfg->same_height)
			level_extras(l);
	}
	if (rc < 0)
		return rc;
	take_lengths(c, l, m, cfg, r);
	rc = alloc_truth(c, l);
	if (rc == 0)
		rc = render_take(l, m, SYNTH_REF, c->snr_ref, c->n_ref, r, &c->ref);
	if (rc == 0)
		rc = render_take(l, m, SYNTH_NEW, c->snr_new, c->n_new, r, &c->new_);
	if (rc < 0)
		return rc;
	fill_truth(c, l, m);
	fill_extras(c, l, m);
	return 0;
}

int synth_generate(const struct synth_config *cfg, uint64_t seed,
		   struct synth_case *ret)
{
	struct synth_case c = { .seed = seed, .rate_hz = SYNTH_RATE_HZ };
	struct layout l = { 0 };
	struct tempo_map m = { 0 };
	struct rng r;
	int rc = check_config(cfg);

	if (rc < 0)
		return rc;
	rng_seed(&r, seed);
	rc = draw(cfg, &r, &c, &l, &m);
	free(l.ev);
	map_clear(&m);
	if (rc < 0) {
		synth_case_clear(&c);
		return rc;
	}
	*ret = c;
	return 0;
}

void synth_case_clear(struct synth_case *c)
{
	if (!c)
		return;
	free(c->ref);
	free(c->new_);
	free(c->truth);
	free(c->extra);
	memset(c, 0, sizeof(*c));
}

/* ---- families ---- */

static const struct {
	const char *name;
	const char *what;
} families[SYNTH_N_FAMILIES] = {
	[SYNTH_BASE] = { "base", "global tempo 0.5-2x, SNR 12-30, width 1-3, "
		"amplitude ratio 0.8-1.25, gaps 0.6-2 s, 3-8 impulses" },
	[SYNTH_TEMPO_LOCAL] = { "tempo_local", "base + local tempo changes "
		"(speed x e^U(-0.4,0.4) per 0.8-2.5 s segment)" },
	[SYNTH_SNR8] = { "snr8", "base at SNR 8 (peak / noise std)" },
	[SYNTH_SNR4] = { "snr4", "base at SNR 4" },
	[SYNTH_AMPLITUDE] = { "amplitude", "base + new/ref amplitude ratio "
		"0.3-3x per impulse" },
	[SYNTH_BROAD] = { "broad", "base with main lobes 4-6 samples wide" },
	[SYNTH_CLOSE] = { "close", "gaps 0.3-0.6 s in both takes, tempo "
		"0.7-1.4x" },
	[SYNTH_EXTRA_NEW_END] = { "extra_new_end", "base + 1-2 impulses "
		"only in the new take, after the last shared one" },
	[SYNTH_EXTRA_REF_END] = { "extra_ref_end", "base + 1-2 impulses "
		"only in the reference, after the last shared one" },
	[SYNTH_EXTRA_NEW_MID] = { "extra_new_mid", "base + 1 impulse only "
		"in the new take, between two shared ones" },
	[SYNTH_EXTRA_REF_MID] = { "extra_ref_mid", "base + 1 impulse only "
		"in the reference, between two shared ones" },
	[SYNTH_MIXED] = { "mixed", "local tempo, SNR 6-30, width 1-6, "
		"amplitude ratio 0.5-2, gaps 0.4-2 s, one extra anywhere "
		"half the time" },
	[SYNTH_SAME_NEW_END] = { "same_new_end", "base + 1 impulse only in "
		"the new take after the last shared one, as high as its "
		"neighbours" },
	[SYNTH_SAME_REF_END] = { "same_ref_end", "the same in the reference" },
	[SYNTH_SAME_NEW_MID] = { "same_new_mid", "base + 1 impulse only in "
		"the new take between two shared ones, as high as its "
		"neighbours" },
	[SYNTH_SAME_REF_MID] = { "same_ref_mid", "the same in the reference" },
	[SYNTH_TWO_EXTRAS] = { "two_extras", "base + 2 impulses only in one "
		"take (drawn), between shared ones" },
	[SYNTH_MISS_PLUS_EXTRA] = { "miss_plus_extra", "base + 1 impulse "
		"only in the reference and 1 only in the new take, between "
		"shared ones" },
};

const char *synth_family_name(enum synth_family f)
{
	return f < SYNTH_N_FAMILIES ? families[f].name : "?";
}

const char *synth_family_what(enum synth_family f)
{
	return f < SYNTH_N_FAMILIES ? families[f].what : "?";
}

enum synth_family synth_family_by_name(const char *name)
{
	for (int f = 0; f < SYNTH_N_FAMILIES; f++)
		if (strcmp(families[f].name, name) == 0)
			return (enum synth_family)f;
	return SYNTH_N_FAMILIES;
}

static void base_config(struct synth_config *c)
{
	*c = (struct synth_config){
		.n_min = 3, .n_max = 8,
		.gap_min_s = 0.6, .gap_max_s = 2.0,
		.tempo_min = 0.5, .tempo_max = 2.0,
		.local_tempo = 0,
		.seg_min_s = 0.8, .seg_max_s = 2.5,
		.snr_min = 12, .snr_max = 30,
		.width_min = 1, .width_max = 3,
		.width_jitter = 0.2,
		.amp_ratio = 1.25,
		.amp_spread = 1.6,
		.lead_min_s = 0.3, .lead_max_s = 1.0,
		.tail_min_s = 0.3, .tail_max_s = 1.0,
	};
}

void synth_family_config(enum synth_family f, struct synth_config *c)
{
	base_config(c);
	switch (f) {
	case SYNTH_TEMPO_LOCAL:
		c->local_tempo = 0.4;
		break;
	case SYNTH_SNR8:
		c->snr_min = c->snr_max = 8;
		break;
	case SYNTH_SNR4:
		c->snr_min = c->snr_max = 4;
		break;
	case SYNTH_AMPLITUDE:
		c->amp_ratio = 3.0;
		break;
	case SYNTH_BROAD:
		c->width_min = 4;
		c->width_max = 6;
		break;
	case SYNTH_CLOSE:
		c->gap_min_s = 0.3;
		c->gap_max_s = 0.6;
		c->tempo_min = 0.7;
		c->tempo_max = 1.4;
		c->n_min = 4;
		c->n_max = 10;
		break;
	case SYNTH_EXTRA_NEW_END:
		c->extras.new_end = 1;
		break;
	case SYNTH_EXTRA_REF_END:
		c->extras.ref_end = 1;
		break;
	case SYNTH_EXTRA_NEW_MID:
		c->extras.new_mid = 1;
		break;
	case SYNTH_EXTRA_REF_MID:
		c->extras.ref_mid = 1;
		break;
	case SYNTH_SAME_NEW_END:
		c->extras.new_end = 1;
		c->same_height = 1;
		break;
	case SYNTH_SAME_REF_END:
		c->extras.ref_end = 1;
		c->same_height = 1;
		break;
	case SYNTH_SAME_NEW_MID:
		c->extras.new_mid = 1;
		c->same_height = 1;
		break;
	case SYNTH_SAME_REF_MID:
		c->extras.ref_mid = 1;
		c->same_height = 1;
		break;
	case SYNTH_TWO_EXTRAS:
		c->n_min = 4;
		break;
	case SYNTH_MISS_PLUS_EXTRA:
		c->extras.ref_mid = 1;
		c->extras.new_mid = 1;
		c->n_min = 4;
		break;
	case SYNTH_MIXED:
		c->local_tempo = 0.4;
		c->snr_min = 6;
		c->width_max = 6;
		c->amp_ratio = 2.0;
		c->gap_min_s = 0.4;
		break;
	default:
		break;
	}
}

/* End families draw one or two extras; mixed draws whether and where. */
static void family_extras(enum synth_family f, uint64_t seed,
			  struct synth_config *c)
{
	struct rng r;
	unsigned *slot[4] = { &c->extras.ref_end, &c->extras.new_end,
			      &c->extras.ref_mid, &c->extras.new_mid };

	rng_seed(&r, seed ^ 0xe7a5ULL);
	if (f == SYNTH_EXTRA_NEW_END)
		c->extras.new_end = rng_uint(&r, 1, 2);
	else if (f == SYNTH_EXTRA_REF_END)
		c->extras.ref_end = rng_uint(&r, 1, 2);
	else if (f == SYNTH_TWO_EXTRAS && rng_unit(&r) < 0.5)
		c->extras.ref_mid = 2;
	else if (f == SYNTH_TWO_EXTRAS)
		c->extras.new_mid = 2;
	else if (f == SYNTH_MIXED && rng_unit(&r) < 0.5)
		*slot[rng_uint(&r, 0, 3)] = 1;
}

const char synth_stress_what[] = "tempo_local with speed x e^U(-0.7,0.7) "
	"per 0.5-1.5 s segment (pace changes up to 2x either way; the "
	"authors' retimings change pace 2-2.7x between gestures)";

void synth_stress_config(struct synth_config *c)
{
	synth_family_config(SYNTH_TEMPO_LOCAL, c);
	c->local_tempo = 0.7;
	c->seg_min_s = 0.5;
	c->seg_max_s = 1.5;
}

int synth_generate_family(enum synth_family f, uint64_t seed,
			  struct synth_case *ret)
{
	struct synth_config cfg;
	uint64_t s = synth_case_seed(f, seed);

	if (f >= SYNTH_N_FAMILIES)
		return -EINVAL;
	synth_family_config(f, &cfg);
	family_extras(f, s, &cfg);
	return synth_generate(&cfg, s, ret);
}
