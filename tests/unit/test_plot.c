/* test_plot.c: rt_plot_write() on hand-built correspondences and curves
 * (no rt_correspond: the figure must not depend on the matcher). Checks the
 * files appear, PNGs decode to RT_PLOT_WIDTH x RT_PLOT_HEIGHT and are not
 * blank (overall and in the cost-map panel), bad extensions and NULLs give
 * -EINVAL, an unwritable path -EIO, degenerate inputs draw without
 * crashing, and a 20000 x 20000 case renders in bounded time and memory.
 *
 * Fixtures: a 3 s reference at 60 Hz with three impulses and a 3.3 s new
 * take with the same three earlier plus one extra (handled by a repeat);
 * a straight-segment DTW path through the matches; a synthetic ΔE with a
 * bump at each match; a bouncing-ball curve set and its warped copy.
 * RT_PLOT_OUT=dir keeps the sample figures there for a human to look at. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <cairo.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "client/retimectl/plot.h"

#define FPS 60.0
#define FRAME_AT_T0 3.0

static char tmpdir[256];

/* ---- fixture: signals ---- */

/* Deterministic noise in [-1, 1]. */
static double noise(uint32_t *s)
{
	*s = *s * 1664525u + 1013904223u;
	return (double)(*s >> 8) / (double)(1u << 23) - 1.0;
}

static void zscore(double *v, size_t n)
{
	double m = 0, q = 0;

	for (size_t i = 0; i < n; i++)
		m += v[i];
	m /= (double)n;
	for (size_t i = 0; i < n; i++)
		q += (v[i] - m) * (v[i] - m);
	q = sqrt(q / (double)n);
	for (size_t i = 0; i < n; i++)
		v[i] = q > 0 ? (v[i] - m) / q : 0;
}

/* A z-scored impulse signal: a sharp spike with a small negative rebound at
 * each impulse time, over a little noise. */
static void make_series(struct rt_series *s, size_t n, const double *imp,
			size_t n_imp, uint32_t seed)
{
	s->t0_s = 1.0 / FPS;
	s->rate_hz = FPS;
	s->n = n;
	s->gap = NULL;
	s->v = calloc(n ? n : 1, sizeof(double));
	assert_non_null(s->v);
	for (size_t i = 0; i < n; i++) {
		double t = s->t0_s + (double)i / FPS;

		s->v[i] = 0.05 * noise(&seed);
		for (size_t k = 0; k < n_imp; k++) {
			double d = (t - imp[k]) / 0.018;
			double e = (t - imp[k] - 0.05) / 0.03;
			s->v[i] += exp(-d * d) - 0.25 * exp(-e * e);
		}
	}
	if (n)
		zscore(s->v, n);
}

static size_t t_index(const struct rt_series *s, double t)
{
	double i = round((t - s->t0_s) * s->rate_hz);

	return i < 0 ? 0 : (size_t)i < s->n ? (size_t)i : s->n - 1;
}

/* ---- fixture: path and ΔE ---- */

/* Appends the straight DTW steps from the path's last cell to (x, y): the
 * longer axis advances one per step, so every step is (1,0), (0,1), (1,1). */
static void path_to(struct rt_cell *p, size_t *n, uint32_t x, uint32_t y)
{
	struct rt_cell a = p[*n - 1];
	long dx = (long)x - a.x, dy = (long)y - a.y;
	long len = dx > dy ? dx : dy;

	for (long s = 1; s <= len; s++) {
		p[*n].x = a.x + (uint32_t)lround((double)s * dx / len);
		p[*n].y = a.y + (uint32_t)lround((double)s * dy / len);
		(*n)++;
	}
}

/* ΔE: a low floor, a bump at each match, +inf at the two ends. */
static void make_delta_e(struct rt_corr *c)
{
	c->path_delta_e = malloc(c->n_path * sizeof(double));
	assert_non_null(c->path_delta_e);
	for (size_t k = 0; k < c->n_path; k++) {
		double v = 0.4 + 0.3 * sin((double)k * 0.21);

		for (size_t j = 0; j < c->n_pairs; j++) {
			double d = fabs((double)k - (double)c->pairs[j].path_index);
			v += (6.0 + 3.0 * (double)j) * exp(-d / 1.5);
		}
		c->path_delta_e[k] = v;
	}
	c->path_delta_e[0] = INFINITY;
	c->path_delta_e[c->n_path - 1] = INFINITY;
	for (size_t j = 0; j < c->n_pairs; j++)
		c->pairs[j].delta_e = c->path_delta_e[c->pairs[j].path_index];
}

static void set_match(struct rt_corr *c, struct rt_match *m, size_t x,
		      size_t y, size_t path_index)
{
	m->ref_index = x;
	m->new_index = y;
	m->ref_t_s = c->ref_norm.t0_s + (double)x / c->ref_norm.rate_hz;
	m->new_t_s = c->new_norm.t0_s + (double)y / c->new_norm.rate_hz;
	m->path_index = path_index;
	m->area_pct = 0.01;
}

/* Path through the matches (ref_t[k], new_t[k]); records path_index. */
static void make_path(struct rt_corr *c, const double *ref_t,
		      const double *new_t, size_t n)
{
	size_t np = 1;

	c->path = malloc((c->ref_norm.n + c->new_norm.n) * sizeof(*c->path));
	c->pairs = calloc(n ? n : 1, sizeof(*c->pairs));
	assert_non_null(c->path);
	assert_non_null(c->pairs);
	c->path[0] = (struct rt_cell){ 0, 0 };
	for (size_t k = 0; k < n; k++) {
		size_t x = t_index(&c->ref_norm, ref_t[k]);
		size_t y = t_index(&c->new_norm, new_t[k]);

		path_to(c->path, &np, (uint32_t)x, (uint32_t)y);
		set_match(c, &c->pairs[k], x, y, np - 1);
	}
	path_to(c->path, &np, (uint32_t)c->ref_norm.n - 1,
		(uint32_t)c->new_norm.n - 1);
	c->n_path = np;
	c->n_pairs = n;
	set_match(c, &c->anchors[0], 0, 0, 0);
	set_match(c, &c->anchors[1], c->ref_norm.n - 1, c->new_norm.n - 1,
		  np - 1);
	make_delta_e(c);
}

static void corr_free(struct rt_corr *c)
{
	if (!c)
		return;
	free(c->pairs);
	free(c->unmatched);
	free(c->edits);
	free(c->ref_norm.v);
	free(c->new_norm.v);
	free(c->path);
	free(c->path_delta_e);
	free(c);
}

static const double REF_IMP[] = { 0.55, 1.30, 2.05 };
static const double NEW_IMP[] = { 0.40, 1.05, 1.95, 2.70 };

/* The typical case: three matches, the new take's fourth impulse extra,
 * handled by repeating the reference's last segment. */
static struct rt_corr *corr_typical(void)
{
	struct rt_corr *c = calloc(1, sizeof(*c));

	assert_non_null(c);
	make_series(&c->ref_norm, 180, REF_IMP, 3, 1);
	make_series(&c->new_norm, 198, NEW_IMP, 4, 2);
	c->n_ref = c->ref_norm.n;
	c->n_new = c->new_norm.n;
	make_path(c, REF_IMP, NEW_IMP, 3);
	c->edits = calloc(1, sizeof(*c->edits));
	c->unmatched = calloc(1, sizeof(*c->unmatched));
	assert_non_null(c->edits);
	assert_non_null(c->unmatched);
	c->edits[0] = (struct rt_edit){ RT_EDIT_REPEAT, 1.30, 2.05 };
	c->n_edits = 1;
	c->unmatched[0] = (struct rt_unmatched){
		.take = RT_TAKE_NEW, .t_s = NEW_IMP[3],
		.index = t_index(&c->new_norm, NEW_IMP[3]), .cost = 9.1,
		.edit = 0, .margin = NAN,
	};
	c->n_unmatched = 1;
	c->rounds = 2;
	c->dtw_cost = 41.7;
	return c;
}

/* ---- fixture: curves ---- */
static double ref_frame(double t)
{
	return FRAME_AT_T0 + t * FPS;
}

static void key_set(struct rt_key *k, double t, double v, double hw,
		    enum rt_interp interp)
{
	*k = (struct rt_key){ .t = t, .v = v, .interp = interp, .src = -1 };
	k->hl[0] = t - hw;
	k->hl[1] = v;
	k->hr[0] = t + hw;
	k->hr[1] = v;
	k->hl_type = k->hr_type = RT_HANDLE_AUTO_CLAMPED;
}

static void curve_alloc(struct rt_curve *c, const char *name, size_t n)
{
	c->name = strdup(name);
	c->keys = calloc(n, sizeof(*c->keys));
	c->n_keys = n;
	c->retime = 1;
	assert_non_null(c->name);
	assert_non_null(c->keys);
}

/* Ball height: on the ground (sharp, vector handles) at each impulse, at
 * its apex halfway between. */
static void curve_ball(struct rt_curve *c)
{
	size_t n = 0;

	curve_alloc(c, "location Z", 7);
	key_set(&c->keys[n++], 1, 1.7, 4, RT_INTERP_BEZIER);
	for (size_t k = 0; k < 3; k++) {
		double f = ref_frame(REF_IMP[k]);
		struct rt_key *g = &c->keys[n++];

		key_set(g, f, 0.0, 4, RT_INTERP_BEZIER);
		g->hl[1] = g->hr[1] = 0.6;	/* V-shaped contact */
		g->hl_type = g->hr_type = RT_HANDLE_VECTOR;
		if (k < 2) {
			double fn = ref_frame(REF_IMP[k + 1]);
			key_set(&c->keys[n++], (f + fn) / 2, 1.3 - 0.3 * k,
				(fn - f) / 6, RT_INTERP_BEZIER);
		}
	}
	key_set(&c->keys[n++], ref_frame(2.6), 0.9, 6, RT_INTERP_BEZIER);
	c->n_keys = n;
}

/* Squash: linear, and a stepped sprite channel, and a one-key channel. */
static void curve_squash(struct rt_curve *c)
{
	curve_alloc(c, "scale Z", 6);
	for (size_t k = 0; k < 3; k++) {
		double f = ref_frame(REF_IMP[k]);
		key_set(&c->keys[2 * k], f - 4, 1.0, 1, RT_INTERP_LINEAR);
		key_set(&c->keys[2 * k + 1], f, 0.7, 1, RT_INTERP_LINEAR);
	}
}

static void curve_steps(struct rt_curve *c)
{
	curve_alloc(c, "sprite frame", 4);
	for (size_t k = 0; k < 3; k++)
		key_set(&c->keys[k], ref_frame(REF_IMP[k]), (double)k, 1,
			RT_INTERP_CONSTANT);
	key_set(&c->keys[3], ref_frame(2.5), 0, 1, RT_INTERP_CONSTANT);
}

static void curveset_make(struct rt_curveset *s, int with_one_key)
{
	s->fps = FPS;
	s->n = with_one_key ? 4 : 3;
	s->curves = calloc(s->n, sizeof(*s->curves));
	assert_non_null(s->curves);
	curve_ball(&s->curves[0]);
	curve_squash(&s->curves[1]);
	curve_steps(&s->curves[2]);
	if (with_one_key) {
		curve_alloc(&s->curves[3], "rotation", 1);
		key_set(&s->curves[3].keys[0], 20, 0.3, 3, RT_INTERP_BEZIER);
	}
}

static void curveset_free(struct rt_curveset *s)
{
	for (size_t i = 0; s->curves && i < s->n; i++) {
		free(s->curves[i].name);
		free(s->curves[i].keys);
	}
	free(s->curves);
	s->curves = NULL;
}

static double warp(const struct rt_frame_pair *w, size_t n, double f,
		   double *slope)
{
	size_t i = 0;

	while (i + 2 < n && f > w[i + 1].ref_f)
		i++;
	*slope = (w[i + 1].new_f - w[i].new_f) / (w[i + 1].ref_f - w[i].ref_f);
	return w[i].new_f + (f - w[i].ref_f) * *slope;
}

/* The retimed copy: key times warped, handle times scaled by the slope. */
static void retime_make(const struct rt_curveset *in,
			const struct rt_corr *c, struct rt_retime_out *o)
{
	double sl;

	o->n = c->n_pairs;
	o->warp = calloc(o->n, sizeof(*o->warp));
	assert_non_null(o->warp);
	o->snapped = calloc(o->n, sizeof(*o->snapped));
	o->lambda_left = calloc(o->n, sizeof(double));
	o->lambda_right = calloc(o->n, sizeof(double));
	assert_non_null(o->snapped);
	assert_non_null(o->lambda_left);
	assert_non_null(o->lambda_right);
	for (size_t k = 0; k < o->n; k++)
		o->warp[k] = (struct rt_frame_pair){
			ref_frame(c->pairs[k].ref_t_s),
			FRAME_AT_T0 + c->pairs[k].new_t_s * FPS
		};
	for (size_t k = 0; k < o->n; k++) {
		o->snapped[k] = 1;
		warp(o->warp, o->n, o->warp[k].ref_f - 0.5, &o->lambda_left[k]);
		warp(o->warp, o->n, o->warp[k].ref_f + 0.5, &o->lambda_right[k]);
	}
	o->curves.fps = in->fps;
	o->curves.n = in->n;
	o->curves.curves = calloc(in->n, sizeof(struct rt_curve));
	assert_non_null(o->curves.curves);
	for (size_t i = 0; i < in->n; i++) {
		struct rt_curve *d = &o->curves.curves[i];

		curve_alloc(d, in->curves[i].name, in->curves[i].n_keys);
		for (size_t j = 0; j < d->n_keys; j++) {
			struct rt_key *k = &d->keys[j];

			*k = in->curves[i].keys[j];
			k->t = warp(o->warp, o->n, k->t, &sl);
			k->hl[0] = k->t + (in->curves[i].keys[j].hl[0] -
					   in->curves[i].keys[j].t) * sl;
			k->hr[0] = k->t + (in->curves[i].keys[j].hr[0] -
					   in->curves[i].keys[j].t) * sl;
		}
	}
}

static void retime_free(struct rt_retime_out *o)
{
	free(o->warp);
	free(o->snapped);
	free(o->lambda_left);
	free(o->lambda_right);
	curveset_free(&o->curves);
}

/* ---- checks ---- */
static void path_in(char *buf, size_t n, const char *name)
{
	snprintf(buf, n, "%s/%s", tmpdir, name);
}

/* Pixel variance of a box of the image, grey levels 0..255. */
static double box_variance(cairo_surface_t *img, int x0, int y0, int w, int h)
{
	unsigned char *d = cairo_image_surface_get_data(img);
	int stride = cairo_image_surface_get_stride(img);
	double s = 0, q = 0, n = (double)w * h;

	for (int y = y0; y < y0 + h; y++)
		for (int x = x0; x < x0 + w; x++) {
			uint32_t p = *(uint32_t *)(d + (size_t)y * stride + 4 * x);
			double g = ((p >> 16 & 255) + (p >> 8 & 255) + (p & 255)) / 3.0;
			s += g;
			q += g * g;
		}
	return q / n - (s / n) * (s / n);
}

/* Decodes the PNG, checks its size and that it is not blank. */
static void check_png(const char *path)
{
	cairo_surface_t *img = cairo_image_surface_create_from_png(path);

	assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
	assert_int_equal(cairo_image_surface_get_width(img), RT_PLOT_WIDTH);
	assert_int_equal(cairo_image_surface_get_height(img), RT_PLOT_HEIGHT);
	cairo_surface_flush(img);
	assert_true(box_variance(img, 0, 0, RT_PLOT_WIDTH, RT_PLOT_HEIGHT) >
		    50.0);
	cairo_surface_destroy(img);
}

/* The cost-map panel (right column, top) carries an image, not white. */
static void check_cost_panel(const char *path)
{
	cairo_surface_t *img = cairo_image_surface_create_from_png(path);

	assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
	cairo_surface_flush(img);
	assert_true(box_variance(img, 1150, 200, 300, 300) > 200.0);
	cairo_surface_destroy(img);
}

static long file_size(const char *path)
{
	struct stat s;

	return stat(path, &s) == 0 ? (long)s.st_size : -1;
}

/* Writes in->... to name in the temp dir (and RT_PLOT_OUT when set). */
static void write_ok(const struct rt_plot_input *in, const char *name)
{
	char p[512];
	const char *keep = getenv("RT_PLOT_OUT");

	path_in(p, sizeof(p), name);
	assert_int_equal(rt_plot_write(p, in), 0);
	assert_true(file_size(p) > 1000);
	if (strstr(name, ".png"))
		check_png(p);
	if (keep && *keep) {
		snprintf(p, sizeof(p), "%s/%s", keep, name);
		assert_int_equal(rt_plot_write(p, in), 0);
	}
}

/* ---- tests ---- */
static void test_png_svg(void **state)
{
	struct rt_corr *c = corr_typical();
	struct rt_curveset before = { 0 };
	struct rt_retime_out after = { 0 };
	struct rt_plot_input in = { .corr = c, .before = &before,
				    .after = &after,
				    .title = "bouncing ball (synthetic)",
				    .ref_frame_at_t0 = FRAME_AT_T0,
				    .new_frame_at_t0 = FRAME_AT_T0 };
	char p[512];
	FILE *fp;
	char head[6] = { 0 };

	(void)state;
	curveset_make(&before, 0);
	retime_make(&before, c, &after);
	write_ok(&in, "full.png");
	path_in(p, sizeof(p), "full.png");
	check_cost_panel(p);
	write_ok(&in, "full.svg");
	path_in(p, sizeof(p), "full.svg");
	fp = fopen(p, "r");
	assert_non_null(fp);
	assert_int_equal(fread(head, 1, 5, fp), 5);
	fclose(fp);
	assert_string_equal(head, "<?xml");
	in.before = NULL;
	in.after = NULL;
	write_ok(&in, "signals_only.png");
	retime_free(&after);
	curveset_free(&before);
	corr_free(c);
}

static void test_bad_extension(void **state)
{
	struct rt_corr *c = corr_typical();
	struct rt_plot_input in = { .corr = c };
	const char *bad[] = { "plot.jpg", "plot", "plot.png.txt", ".png",
			      "plot.pn", "dir.png/plot" };
	char p[512];

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		path_in(p, sizeof(p), bad[i]);
		assert_int_equal(rt_plot_write(p, &in), -EINVAL);
		assert_int_equal(access(p, F_OK), -1);
	}
	path_in(p, sizeof(p), "upper.PNG");
	assert_int_equal(rt_plot_write(p, &in), 0);
	check_png(p);
	assert_int_equal(rt_plot_write(NULL, &in), -EINVAL);
	assert_int_equal(rt_plot_write(p, NULL), -EINVAL);
	in.corr = NULL;
	assert_int_equal(rt_plot_write(p, &in), -EINVAL);
	corr_free(c);
}

static void test_unwritable(void **state)
{
	struct rt_corr *c = corr_typical();
	struct rt_plot_input in = { .corr = c };
	char p[512];

	(void)state;
	path_in(p, sizeof(p), "no/such/dir/plot.png");
	assert_int_equal(rt_plot_write(p, &in), -EIO);
	path_in(p, sizeof(p), "no/such/dir/plot.svg");
	assert_int_equal(rt_plot_write(p, &in), -EIO);
	corr_free(c);
}

/* No pairs, no path, no unmatched; then one sample each; then no samples;
 * curves with one key and no after. None may crash; all draw. */
static void test_degenerate(void **state)
{
	struct rt_corr *c = calloc(1, sizeof(*c));
	struct rt_curveset before = { 0 }, empty = { .fps = 0 };
	struct rt_plot_input in = { .corr = c, .before = &before };

	(void)state;
	assert_non_null(c);
	curveset_make(&before, 1);
	make_series(&c->ref_norm, 50, REF_IMP, 0, 3);
	make_series(&c->new_norm, 70, NEW_IMP, 0, 4);
	write_ok(&in, "no_pairs.png");
	free(c->ref_norm.v);
	free(c->new_norm.v);
	make_series(&c->ref_norm, 1, REF_IMP, 0, 5);
	make_series(&c->new_norm, 1, NEW_IMP, 0, 6);
	c->path = calloc(1, sizeof(*c->path));
	c->path_delta_e = calloc(1, sizeof(double));
	c->path_delta_e[0] = INFINITY;
	c->n_path = 1;
	write_ok(&in, "one_sample.png");
	free(c->ref_norm.v);
	free(c->new_norm.v);
	c->ref_norm = (struct rt_series){ 0 };
	c->new_norm = (struct rt_series){ 0 };
	in.before = &empty;
	write_ok(&in, "no_samples.png");
	write_ok(&in, "no_samples.svg");
	curveset_free(&before);
	corr_free(c);
}

static double now_s(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* 20000 x 20000 samples (a full table would be 3.2 GB): bounded time and
 * resident memory. */
static void test_huge(void **state)
{
	enum { N = 20000, NIMP = 40 };
	struct rt_corr *c = calloc(1, sizeof(*c));
	double ref_t[NIMP], new_t[NIMP], t0;
	struct rusage ru0, ru1;
	struct rt_plot_input in = { .corr = c };
	char p[512];

	(void)state;
	assert_non_null(c);
	for (int k = 0; k < NIMP; k++) {
		ref_t[k] = 3.0 + k * 8.0;
		new_t[k] = 2.0 + k * 8.1;
	}
	make_series(&c->ref_norm, N, ref_t, NIMP, 7);
	make_series(&c->new_norm, N, new_t, NIMP, 8);
	make_path(c, ref_t, new_t, NIMP);
	getrusage(RUSAGE_SELF, &ru0);
	t0 = now_s();
	path_in(p, sizeof(p), "huge.png");
	assert_int_equal(rt_plot_write(p, &in), 0);
	path_in(p, sizeof(p), "huge.svg");
	assert_int_equal(rt_plot_write(p, &in), 0);
	assert_true(now_s() - t0 < 20.0);
	getrusage(RUSAGE_SELF, &ru1);
	assert_true(ru1.ru_maxrss - ru0.ru_maxrss < 512 * 1024);	/* KiB */
	path_in(p, sizeof(p), "huge.png");
	check_png(p);
	check_cost_panel(p);
	write_ok(&in, "huge.png");	/* and a copy for RT_PLOT_OUT */
	corr_free(c);
}

/* Under SANITIZE=1: fontconfig (behind cairo's toy text API) keeps a few
 * allocations LeakSanitizer calls lost even after cairo's caches are reset
 * (FcFini would free them, but needs fontconfig linked in). They are
 * fontconfig's, not the plot's: suppress exactly that library. */
const char *__lsan_default_suppressions(void);
__attribute__((used)) const char *__lsan_default_suppressions(void)
{
	return "leak:libfontconfig.so\n";
}

static int setup(void **state)
{
	(void)state;
	snprintf(tmpdir, sizeof(tmpdir), "%s/rt_plot_XXXXXX",
		 getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
	return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[300];

	(void)state;
	cairo_debug_reset_static_data();	/* for leak checkers */
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", tmpdir);
	return system(cmd) == 0 ? 0 : -1;
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_png_svg),
		cmocka_unit_test(test_bad_extension),
		cmocka_unit_test(test_unwritable),
		cmocka_unit_test(test_degenerate),
		cmocka_unit_test(test_huge),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
