/* test_synth_video.c: the capture issue's acceptance on synthetic videos:
 * "the detected impulse times match ground truth within 1 frame".
 *
 * Each clip is a recorded take (.rtv) written by tests/gen/gen-video with
 * its ground truth (.json): the committed ones under fixtures/synth/ and
 * fixtures/demo/, and bigger ones that `make` generates into
 * $RT_BUILD/fixtures/synth/ (tests/gen/fixtures.sh). Every frame goes
 * through the live pipeline at its default setting (analysis/analyser.h:
 * TurboJPEG or YUYV decode to 256 wide, DIS fine per ROI, central
 * differences on timestamps), then impulses are detected on s_mag of the
 * hand's ROI (the whole frame for one hand, each half for two) by
 * detect(): local maxima of |s| above both K_NOISE robust noise scales and
 * REL of the ROI's largest |s|, the strongest kept within SEP_S (method.md
 * §4's 0.25 s) of each other. The noise scale is the smaller of the MAD of
 * s and that of its first differences (see noise_sigma()): smooth hand
 * motion cancels in a difference, so the latter measures the noise even in
 * a clip that never stops moving, the former where flicker dominates. REL
 * is there because DIS measures slow motion (returns, preparations) with
 * bumps far above the noise: on 58 random clips (tests/gen/README.md) the
 * strongest was 0.2 of the ROI's largest |s| but one (0.26), while the
 * weakest impulse measured 0.34 (an open next to snaps).
 *
 * Asserted per clip, for each hand's ROI: every true impulse detected
 * within one frame (|t_detected - t_true| <= 1 / fps; a sample is dated at
 * its pair's midpoint, so the two pairs around the stop sit at -+0.5
 * frame), no spurious detection; for two hands, each hand's impulses stay
 * out of the other half (the other ROI's |s| there below CROSS_MAX of the
 * hand's own peak). The whole frame of a two-hand clip, where each hand
 * is diluted by the other's motion, is reported, not asserted. Also: the
 * generator is deterministic (two runs, same bytes).
 *
 * Cost: decode + flow of ~3500 frames, 320x180 to 1280x720: ~5 s. Set
 * RT_SYNTH_VIDEO_DUMP=DIR to write each clip's signals as CSV there. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "capture/extract.h"
#include "capture/rtv.h"

#define K_NOISE		5.0	/* threshold, robust noise scales */
#define REL		0.25	/* threshold, share of the largest |s| */
#define SEP_S		0.25	/* strongest peak kept within this */
#define CROSS_MAX	0.25	/* other ROI's |s| / own peak, two hands */
#define MAX_IMP		256

struct truth {
	double		fps;
	uint64_t	frames;
	int		width, height;
	size_t		n;
	struct {
		double	t;
		int64_t	frame;
		char	hand[8];
		char	kind[8];
	} imp[MAX_IMP];
};

struct clip {
	const char	*dir;	/* NULL: $RT_BUILD/fixtures/synth */
	const char	*name;
};

static const struct clip clips[] = {
	{ "fixtures/synth", "one_hand" },
	{ "fixtures/synth", "two_hands" },
	{ "fixtures/demo", "ref" },
	{ "fixtures/demo", "new" },
	{ NULL, "one_320_mjpeg" },
	{ NULL, "one_320_yuyv" },
	{ NULL, "two_320_mjpeg" },
	{ NULL, "one_640_noisy" },
	{ NULL, "two_640_noisy_yuyv" },
	{ NULL, "one_1280_5994" },
	{ NULL, "two_1280_mjpeg" },
	{ NULL, "taps_close" },
};

static const char *clip_path(const struct clip *c, const char *ext)
{
	static char path[4096];
	const char *build = getenv("RT_BUILD");

	if (c->dir)
		snprintf(path, sizeof(path), "%s/%s.%s", c->dir, c->name, ext);
	else
		snprintf(path, sizeof(path), "%s/fixtures/synth/%s.%s",
			 build && *build ? build : "build", c->name, ext);
	return path;
}

/* ---- ground truth ---- */

static void load_truth(const char *path, struct truth *t)
{
	json_error_t err;
	json_t *root = json_load_file(path, 0, &err), *imps, *v;
	json_int_t frames;
	size_t i;

	if (!root)
		fail_msg("%s:%d: %s (run make check: it generates the "
			 "synthetic fixtures)", path, err.line, err.text);
	memset(t, 0, sizeof(*t));
	assert_int_equal(json_unpack(root, "{s:F, s:I, s:i, s:i, s:o}",
				     "fps", &t->fps, "frames", &frames,
				     "width", &t->width, "height", &t->height,
				     "impulses", &imps), 0);
	assert_true(frames > 1);
	t->frames = (uint64_t)frames;
	assert_true(json_array_size(imps) <= MAX_IMP);
	json_array_foreach(imps, i, v) {
		const char *hand, *kind;
		json_int_t frame;
		assert_int_equal(json_unpack(v, "{s:F, s:I, s:s, s:s}", "t",
					     &t->imp[i].t, "frame", &frame,
					     "hand", &hand, "kind", &kind), 0);
		t->imp[i].frame = frame;
		snprintf(t->imp[i].hand, sizeof(t->imp[i].hand), "%s", hand);
		snprintf(t->imp[i].kind, sizeof(t->imp[i].kind), "%s", kind);
		/* the truth's own consistency: t is the frame's timestamp */
		assert_true(fabs(t->imp[i].t - frame / t->fps) < 1e-5);
	}
	t->n = json_array_size(imps);
	json_decref(root);
}

/* ---- the pipeline ---- */

static int next_frame(void *ctx, struct rt_frame *ret)
{
	return rt_rtv_next(ctx, ret);
}

static void extract(const char *path, const struct truth *tr,
		    struct rt_extract_table *tab)
{
	struct rt_extract_opts o;
	struct rt_extract_source src;
	const struct rt_rtv_header *h;
	rt_rtv_reader *r = NULL;
	int rc = rt_rtv_open(path, &r);

	if (rc < 0)
		fail_msg("%s: %s", path, rt_strerror(rc));
	h = rt_rtv_header(r);
	assert_int_equal(h->n_frames, tr->frames);
	assert_int_equal(h->width, tr->width);
	assert_int_equal(h->height, tr->height);
	assert_true(fabs((double)h->fps_num / h->fps_den - tr->fps) < 1e-6);
	src = (struct rt_extract_source){ .fmt = h->fmt, .width = h->width,
					  .height = h->height,
					  .fps = tr->fps };
	rt_extract_opts_default(&o);
	rc = rt_extract_frames(next_frame, r, &src, &o, tab);
	rt_rtv_close(r);
	if (rc < 0)
		fail_msg("%s: extraction: %s", path, rt_strerror(rc));
	assert_int_equal(tab->n, tr->frames - 1);
	assert_int_equal(tab->info.skipped, 0);
}

/* ---- detection ---- */

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* 1.4826 x the median absolute deviation of v[0..n) (w: scratch). */
static double mad(double *w, size_t n)
{
	double med;

	qsort(w, n, sizeof(*w), cmp_double);
	med = w[n / 2];
	for (size_t i = 0; i < n; i++)
		w[i] = fabs(w[i] - med);
	qsort(w, n, sizeof(*w), cmp_double);
	return 1.4826 * w[n / 2];
}

/* Robust noise scale: the smaller of the MAD of s and the MAD of its
 * first differences / sqrt 2 (each holds two samples' noise). The first
 * counts continuous motion as noise, the second lamp flicker (a 3-frame
 * beat at 60 fps, anti-correlated from sample to sample): each is right
 * where the other overestimates. */
static double noise_sigma(const double *v, size_t n)
{
	double *w = malloc(n * sizeof(*w)), a, b;

	assert_non_null(w);
	assert_true(n >= 3);
	memcpy(w, v, n * sizeof(*w));
	a = mad(w, n);
	for (size_t i = 0; i + 1 < n; i++)
		w[i] = v[i + 1] - v[i];
	b = mad(w, n - 1) / sqrt(2.0);
	free(w);
	return fmin(a, b);
}

struct peak {
	size_t	i;
	double	a;	/* |s| */
};

static int cmp_peak_desc(const void *a, const void *b)
{
	const struct peak *x = a, *y = b;

	return (x->a < y->a) - (x->a > y->a);
}

static int cmp_peak_index(const void *a, const void *b)
{
	const struct peak *x = a, *y = b;

	return (x->i > y->i) - (x->i < y->i);
}

static double max_abs(const double *v, size_t n)
{
	double m = 0;

	for (size_t i = 0; i < n; i++)
		m = fmax(m, fabs(v[i]));
	return m;
}

/* Local maxima of |v| above the threshold, then the strongest first, each
 * suppressing the others within sep samples; returned in time order. */
static size_t detect(const double *v, size_t n, double thr, size_t sep,
		     struct peak *out, size_t max)
{
	struct peak *cand = malloc(n * sizeof(*cand));
	size_t nc = 0, no = 0;

	assert_non_null(cand);
	for (size_t i = 0; i < n; i++) {
		double a = fabs(v[i]);
		if (a > thr && (i == 0 || a >= fabs(v[i - 1])) &&
		    (i + 1 == n || a > fabs(v[i + 1])))
			cand[nc++] = (struct peak){ i, a };
	}
	qsort(cand, nc, sizeof(*cand), cmp_peak_desc);
	for (size_t c = 0; c < nc && no < max; c++) {
		int clear = 1;
		for (size_t j = 0; j < no && clear; j++)
			clear = (cand[c].i > out[j].i ? cand[c].i - out[j].i :
				 out[j].i - cand[c].i) > sep;
		if (clear)
			out[no++] = cand[c];
	}
	free(cand);
	qsort(out, no, sizeof(*out), cmp_peak_index);
	return no;
}

/* ---- scoring ---- */

struct score {
	size_t	n_true, hit, missed, spurious;
	double	err_sum, err_max;	/* |timing error|, frames */
	double	sigma, top;		/* noise scale, largest |s| */
	double	weakest;		/* smallest true peak / top */
	double	strongest_false;	/* largest local max away from truth / top */
	char	errs[512];		/* signed errors, for the report */
};

static int hand_in_roi(const char *hand, const char *roi)
{
	return !strcmp(roi, "full") || !strcmp(hand, roi);
}

/* Index of the detection matching true time t (within one frame), or -1. */
static long match(const struct rt_extract_table *tab, const struct peak *p,
		  size_t np, double t, double fps)
{
	long best = -1;
	double be = 1.0 + 1e-6;

	for (size_t j = 0; j < np; j++) {
		double e = fabs(tab->t_s[p[j].i] - t) * fps;
		if (e <= be) {
			be = e;
			best = (long)j;
		}
	}
	return best;
}

/* The largest local maximum of |v| farther than sep from every truth. */
static double strongest_false(const double *v, const struct rt_extract_table *tab,
			      const struct truth *tr, const char *roi, size_t sep)
{
	double worst = 0;

	for (size_t i = 1; i + 1 < tab->n; i++) {
		double a = fabs(v[i]);
		int near = 0;
		if (a < fabs(v[i - 1]) || a <= fabs(v[i + 1]))
			continue;
		for (size_t k = 0; k < tr->n && !near; k++)
			near = hand_in_roi(tr->imp[k].hand, roi) &&
			       fabs(tab->t_s[i] - tr->imp[k].t) * tr->fps <= sep;
		if (!near)
			worst = fmax(worst, a);
	}
	return worst;
}

static void score_roi(const struct rt_extract_table *tab, const double *v,
		      const struct truth *tr, const char *roi,
		      struct score *s)
{
	size_t sep = (size_t)lround(SEP_S * tr->fps), np;
	struct peak p[MAX_IMP * 2];
	int used[MAX_IMP * 2] = { 0 };
	size_t len = 0;

	memset(s, 0, sizeof(*s));
	s->sigma = noise_sigma(v, tab->n);
	s->top = max_abs(v, tab->n);
	np = detect(v, tab->n, fmax(K_NOISE * s->sigma, REL * s->top), sep, p,
		    MAX_IMP * 2);
	s->weakest = INFINITY;
	for (size_t k = 0; k < tr->n; k++) {
		long j;
		if (!hand_in_roi(tr->imp[k].hand, roi))
			continue;
		s->n_true++;
		j = match(tab, p, np, tr->imp[k].t, tr->fps);
		if (j < 0 || used[j]) {
			s->missed++;
			print_message("    %s: missed %s %s at %.3f s (frame %lld)\n",
				      roi, tr->imp[k].hand, tr->imp[k].kind,
				      tr->imp[k].t, (long long)tr->imp[k].frame);
			continue;
		}
		used[j] = 1;
		s->hit++;
		double e = (tab->t_s[p[j].i] - tr->imp[k].t) * tr->fps;
		s->err_sum += fabs(e);
		s->err_max = fmax(s->err_max, fabs(e));
		s->weakest = fmin(s->weakest, p[j].a / s->top);
		if (len + 8 < sizeof(s->errs))
			len += (size_t)snprintf(s->errs + len, sizeof(s->errs) - len,
						"%s%+.1f", len ? " " : "", e);
	}
	for (size_t j = 0; j < np; j++) {
		if (used[j])
			continue;
		s->spurious++;
		print_message("    %s: spurious impulse at %.3f s (%.2f of the "
			      "largest |s|)\n", roi, tab->t_s[p[j].i],
			      p[j].a / s->top);
	}
	s->strongest_false = strongest_false(v, tab, tr, roi, sep) / s->top;
}

/* For two hands: around each impulse of one hand with none of the other
 * within SEP_S, the other half's |s| stays a small fraction of the hand's
 * own peak. Returns the largest ratio seen; *ret_n impulses looked at. */
static double crosstalk(const struct rt_extract_table *tab, const double *own,
			const double *other, const struct truth *tr,
			const char *hand, size_t *ret_n)
{
	double worst = 0;

	*ret_n = 0;
	for (size_t k = 0; k < tr->n; k++) {
		double t = tr->imp[k].t, po = 0, pt = 0;
		int alone = 1;
		if (strcmp(tr->imp[k].hand, hand))
			continue;
		for (size_t m = 0; m < tr->n; m++)
			if (strcmp(tr->imp[m].hand, hand) &&
			    fabs(tr->imp[m].t - t) <= SEP_S)
				alone = 0;
		if (!alone)
			continue;
		for (size_t i = 0; i < tab->n; i++) {
			if (fabs(tab->t_s[i] - t) * tr->fps > 2)
				continue;
			po = fmax(po, fabs(own[i]));
			pt = fmax(pt, fabs(other[i]));
		}
		worst = fmax(worst, pt / po);
		(*ret_n)++;
	}
	return worst;
}

static const double *column(const struct rt_extract_table *tab,
			    const char *name, double *buf)
{
	int c = rt_extract_table_column(tab, name);

	assert_true(c >= 0);
	for (size_t i = 0; i < tab->n; i++)
		buf[i] = tab->v[i * tab->n_cols + (size_t)c];
	return buf;
}

static void dump(const struct clip *c, const struct rt_extract_table *tab,
		 const double *cols[3])
{
	const char *dir = getenv("RT_SYNTH_VIDEO_DUMP");
	char path[4096];
	FILE *f;

	if (!dir || !*dir)
		return;
	snprintf(path, sizeof(path), "%s/%s.csv", dir, c->name);
	f = fopen(path, "w");
	assert_non_null(f);
	fprintf(f, "t,frame,s_mag,s_mag_left,s_mag_right\n");
	for (size_t i = 0; i < tab->n; i++)
		fprintf(f, "%.6f,%llu,%.6g,%.6g,%.6g\n", tab->t_s[i],
			(unsigned long long)tab->frame[i], cols[0][i],
			cols[1][i], cols[2][i]);
	fclose(f);
}

static void report(const struct clip *c, const char *roi,
		   const struct score *s)
{
	print_message("  %-19s %-5s true %2zu hit %2zu missed %zu spurious %zu"
		      "  |err| mean %.2f max %.2f frames; weakest true %.2f,"
		      " strongest other %.2f of max |s| (%.0f noise sigmas);"
		      " errors %s\n",
		      c->name, roi, s->n_true, s->hit, s->missed, s->spurious,
		      s->hit ? s->err_sum / s->hit : 0, s->err_max,
		      s->hit ? s->weakest : 0, s->strongest_false,
		      s->top / s->sigma, s->errs);
}

static void check_clip(void **state)
{
	const struct clip *c = *state;
	static const char *names[3] = { "s_mag", "s_mag_left", "s_mag_right" };
	struct rt_extract_table tab = { 0 };
	struct score s[3];
	struct truth tr;
	double *buf[3];
	const double *col[3];
	int two, bad = 0;

	load_truth(clip_path(c, "json"), &tr);
	extract(clip_path(c, "rtv"), &tr, &tab);
	for (int i = 0; i < 3; i++) {
		buf[i] = malloc(tab.n * sizeof(double));
		assert_non_null(buf[i]);
		col[i] = column(&tab, names[i], buf[i]);
	}
	dump(c, &tab, col);
	two = tr.n && strcmp(tr.imp[0].hand, "full");
	for (int i = 0; i < 3; i++) {
		const char *roi = i == 0 ? "full" : i == 1 ? "left" : "right";
		int asserted = two ? i > 0 : i == 0;
		if (!asserted && !two)
			continue;
		score_roi(&tab, col[i], &tr, roi, &s[i]);
		report(c, asserted ? roi : "(full)", &s[i]);
		if (asserted)
			bad += s[i].n_true == 0 || s[i].missed || s[i].spurious ||
			       s[i].err_max > 1.0;
	}
	if (two) {
		size_t nl, nr;
		double l = crosstalk(&tab, col[1], col[2], &tr, "left", &nl);
		double r = crosstalk(&tab, col[2], col[1], &tr, "right", &nr);
		print_message("  %-19s crosstalk: right/left at %zu lone left "
			      "impulses %.3f, left/right at %zu lone right %.3f "
			      "(< %.2f)\n", c->name, nl, l, nr, r, CROSS_MAX);
		/* no lone impulse on a side would make the check vacuous */
		bad += !nl || !nr || l >= CROSS_MAX || r >= CROSS_MAX;
	}
	for (int i = 0; i < 3; i++)
		free(buf[i]);
	rt_extract_table_clear(&tab);
	if (bad)
		fail_msg("%s: %d check(s) failed, see above", c->name, bad);
}

/* fixtures.sh renders one_320_mjpeg twice: the bytes must agree. */
static void generator_is_deterministic(void **state)
{
	static const struct clip a = { NULL, "one_320_mjpeg" },
				 b = { NULL, "one_320_mjpeg_again" };
	char pa[4096];
	FILE *fa, *fb;
	int ca, cb;
	long n = 0;

	(void)state;
	snprintf(pa, sizeof(pa), "%s", clip_path(&a, "rtv"));
	fa = fopen(pa, "rb");
	fb = fopen(clip_path(&b, "rtv"), "rb");
	if (!fa || !fb)
		fail_msg("missing %s or its twin (run make check)", pa);
	do {
		ca = getc(fa);
		cb = getc(fb);
		n++;
	} while (ca == cb && ca != EOF);
	fclose(fa);
	fclose(fb);
	if (ca != cb)
		fail_msg("%s: the two renders differ at byte %ld", pa, n - 1);
}

int main(void)
{
	struct CMUnitTest tests[RT_ARRAY_SIZE(clips) + 1];
	size_t n = 0;

	for (size_t i = 0; i < RT_ARRAY_SIZE(clips); i++)
		tests[n++] = (struct CMUnitTest){
			.name = clips[i].name, .test_func = check_clip,
			.initial_state = (void *)&clips[i] };
	tests[n++] = (struct CMUnitTest){ .name = "generator_is_deterministic",
					  .test_func = generator_is_deterministic };
	return _cmocka_run_group_tests("synth_video", tests, n, NULL, NULL);
}
