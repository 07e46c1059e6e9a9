/* accuracy_signal.c: `make accuracy-signal`, the acceptance measurement of
 * issue 6 for the live impulse signal, written as docs/accuracy-signal.md.
 *
 * For each real clip (the .mp4 files of $RT_SHARED/data/videos, 1280x720
 * HEVC), every frame is decoded once into memory (gray), then extracted
 * through the same code as `retimectl signal` (capture/extract.h) at several settings
 * (flow preset x analysis size). The reference is DIS MEDIUM at the full
 * 1280x720. Per setting, clip and ROI (whole frame, left half, right half):
 * the Pearson correlation of s_mag (d/dt of the mean flow magnitude) with
 * the reference's, and whether the reference's largest impulses (up to 5,
 * each at least 30 % of the largest, 3 samples apart) fall on the same
 * frames ±1 in the setting's signal (a local maximum of |s| of the same
 * sign, at least 30 % of its own largest). The targets: mean r >= 0.95,
 * every clip and ROI >= 0.9, every impulse found.
 *
 * For information, the authors' stored measures (<clip>.signals.csv:
 * Farneback at full resolution over their crop) are correlated too: their
 * d/dt of the mean magnitude against our s_mag over the same crop.
 *
 * Layout: one clip's frames at a time (about 110 MB); each extraction
 * writes a table. Costs: DIS MEDIUM at 1280x720 is ~140 ms a frame on one
 * core, so the reference dominates (about 90 s for the five clips);
 * --farneback adds the authors' flow at full size (slower still).
 * Exit status: 0 when the report is written (with --check: 1 when the
 * default setting misses a target), 2 on a usage or data error. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "accuracy_signal/acc_metrics.h"
#include "accuracy_signal/acc_run.h"
#include "base/rt_err.h"
#include "capture/extract.h"
#include "core/signal.h"
#include "synth/synth_machine.h"
#include "vision/flow.h"
#include "vision/video.h"

const char *const acc_clip_names[ACC_N_CLIPS] = {
	"plat", "poing", "close_startup", "far_startup", "sec",
};
const char *const acc_roi_label[ACC_N_ROI] = { "full", "left", "right" };
static const char *const roi_column[ACC_N_ROI] = { "s_mag", "s_mag_left",
						   "s_mag_right" };

struct clip {
	uint8_t	*pix;		/* n frames of w * h */
	int64_t	*ts_us;
	size_t	n;
	uint32_t w;
	uint32_t h;
	double	fps;
	struct acc_authors authors;
};

/* ---- clips ---- */

static int clip_grow(struct clip *c, size_t *cap)
{
	size_t n = *cap ? 2 * *cap : 128;
	uint8_t *p = realloc(c->pix, n * (size_t)c->w * c->h);
	int64_t *t;

	if (p)
		c->pix = p;
	t = realloc(c->ts_us, n * sizeof(*t));
	if (t)
		c->ts_us = t;
	if (!p || !t)
		return -ENOMEM;
	*cap = n;
	return 0;
}

static int clip_load(const char *path, struct clip *c)
{
	const struct rt_gray *img;
	rt_video *v = NULL;
	size_t cap = 0;
	int64_t ts;
	int r = rt_video_open(path, &v);

	if (r < 0)
		return r;
	c->w = rt_video_width(v);
	c->h = rt_video_height(v);
	c->fps = rt_video_fps(v);
	while ((r = rt_video_next(v, &img, &ts)) == 0) {
		size_t sz = (size_t)c->w * c->h;

		if (c->n == cap && (r = clip_grow(c, &cap)) < 0)
			break;
		memcpy(c->pix + c->n * sz, img->data, sz);
		c->ts_us[c->n++] = ts;
	}
	rt_video_free(v);
	return r == -EPIPE ? 0 : r;
}

static void clip_clear(struct clip *c)
{
	free(c->pix);
	free(c->ts_us);
	acc_authors_clear(&c->authors);
	memset(c, 0, sizeof(*c));
}

struct feed {
	const struct clip *c;
	size_t		i;
	size_t		step;	/* 1 = every frame; 2 = every other (half rate) */
};

static int feed_next(void *ctx, struct rt_frame *f)
{
	struct feed *fd = ctx;
	const struct clip *c = fd->c;
	size_t sz = (size_t)c->w * c->h;

	if (fd->i >= c->n)
		return -EPIPE;
	*f = (struct rt_frame){ .data = c->pix + fd->i * sz, .size = sz,
				.width = c->w, .height = c->h, .stride = c->w,
				.fmt = RT_PIX_GRAY, .ts_us = c->ts_us[fd->i],
				.sequence = (uint32_t)fd->i };
	fd->i += fd->step;
	return 0;
}

static double thread_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* Extracts c at setting s with the acceptance ROIs plus the authors'
 * crop; *ret_ms: thread CPU per frame. */
static int extract(const struct clip *c, const struct acc_setting *s,
		   size_t step, struct rt_extract_table *t, double *ret_ms)
{
	struct rt_extract_opts o;
	struct rt_extract_source src = { RT_PIX_GRAY, c->w, c->h,
					  c->fps / (double)step, 0 };
	struct feed fd = { c, 0, step };
	const struct acc_authors *a = &c->authors;
	double t0;
	int r;

	rt_extract_opts_default(&o);
	o.preset = s->preset;
	o.width = s->w;
	o.height = s->h;
	o.n_rois = 3;
	o.rois[0] = (struct rt_roi){ "left", 0, 0, 0.5, 1 };
	o.rois[1] = (struct rt_roi){ "right", 0.5, 0, 0.5, 1 };
	o.rois[2] = (struct rt_roi){ "crop", (double)a->x1 / c->w,
				     (double)a->y1 / c->h,
				     (double)(a->x2 - a->x1) / c->w,
				     (double)(a->y2 - a->y1) / c->h };
	t0 = thread_ms();
	r = rt_extract_frames(feed_next, &fd, &src, &o, t);
	*ret_ms = (thread_ms() - t0) / (double)(c->n / step);
	return r;
}

/* ---- metrics ---- */

static int column(const struct rt_extract_table *t, const char *name,
		  double *out)
{
	int k = rt_extract_table_column(t, name);

	if (k < 0)
		return k;
	for (size_t i = 0; i < t->n; i++)
		out[i] = t->v[i * t->n_cols + (size_t)k];
	return 0;
}

static size_t argmax_abs(const double *v, size_t n)
{
	size_t b = 0;

	for (size_t i = 1; i < n; i++)
		if (fabs(v[i]) > fabs(v[b]))
			b = i;
	return b;
}

static void compare_roi(const double *ref, const double *cand, size_t n,
			const struct rt_extract_table *t, size_t roi,
			struct acc_result *res)
{
	size_t idx[ACC_MAX_IMPULSES];
	size_t m = acc_impulses(ref, n, ACC_IMPULSE_REL, ACC_IMPULSE_SEP,
				ACC_MAX_IMPULSES, idx);

	res->r[roi] = acc_pearson(ref, cand, n);
	res->n_imp[roi] = m;
	res->hits[roi] = 0;
	for (size_t k = 0; k < m; k++) {
		int hit = acc_impulse_hit(ref, cand, n, idx[k], ACC_TOL_FRAMES,
					  ACC_IMPULSE_SHARE);

		if (!hit)
			res->missed[roi][k - res->hits[roi]] = (int)t->frame[idx[k]];
		res->hits[roi] += (size_t)hit;
	}
	res->top_ref[roi] = (int)t->frame[argmax_abs(ref, n)];
	res->top_cand[roi] = (int)t->frame[argmax_abs(cand, n)];
}

/* In place, [1 2 1] / 4 (ends kept): the "small temporal smoothing" that
 * method.md allows if it measurably helps. */
static void smooth121(double *v, size_t n)
{
	double prev = n ? v[0] : 0;

	for (size_t i = 1; i + 1 < n; i++) {
		double cur = v[i];

		v[i] = 0.25 * prev + 0.5 * cur + 0.25 * v[i + 1];
		prev = cur;
	}
}

/* Our crop s_mag against the derivative of the authors' mean magnitude
 * over their rows (row k: frames k -> k+1, like our sample k). */
static void compare_authors(const struct clip *c,
			    const struct rt_extract_table *t,
			    const double *crop, struct acc_result *res)
{
	const struct acc_authors *a = &c->authors;
	double *ts = calloc(a->n, sizeof(double));
	double *d = calloc(a->n, sizeof(double));
	double *da = calloc(a->n, sizeof(double));
	double *ours = calloc(a->n, sizeof(double));
	double rms_a = 0, rms_o = 0, px = a->x2 - a->x1;
	size_t m = 0;

	res->r_authors = NAN;
	res->rms_ratio = NAN;
	for (size_t i = 0; ts && d && da && ours && i < a->n; i++)
		ts[i] = a->frame[i] / a->fps;
	if (!ts || !d || !da || !ours ||
	    rt_signal_derivative(ts, a->mag, a->n, d) < 0)
		goto out;
	for (size_t i = 0; i < a->n; i++)
		for (size_t j = 0; j < t->n; j++)
			if (t->frame[j] == (uint64_t)a->frame[i]) {
				/* widths/s^2 -> px/frame per second */
				ours[m] = crop[j] * px / c->fps;
				da[m] = d[i];
				m++;
				break;
			}
	for (size_t i = 0; i < m; i++) {
		rms_a += da[i] * da[i];
		rms_o += ours[i] * ours[i];
	}
	if (m >= 3) {
		res->r_authors = acc_pearson(da, ours, m);
		res->rms_ratio = rms_a > 0 ? sqrt(rms_o / rms_a) : NAN;
	}
out:
	free(ts);
	free(d);
	free(da);
	free(ours);
}

static int compare(const struct clip *c, const struct rt_extract_table *ref,
		   const struct rt_extract_table *t, int smooth,
		   struct acc_result *res)
{
	size_t n = t->n;
	double *a = calloc(n, sizeof(double)), *b = calloc(n, sizeof(double));
	int r = a && b && ref->n == n ? 0 : -ENOMEM;

	for (size_t k = 0; r == 0 && k < ACC_N_ROI; k++) {
		r = column(ref, roi_column[k], a);
		if (r == 0)
			r = column(t, roi_column[k], b);
		if (r == 0 && smooth)
			smooth121(b, n);
		if (r == 0)
			compare_roi(a, b, n, t, k, res);
	}
	if (r == 0 && (r = column(t, "s_mag_crop", b)) == 0) {
		if (smooth)
			smooth121(b, n);
		compare_authors(c, t, b, res);
	}
	free(a);
	free(b);
	return r;
}

/* ---- the run ---- */

static int same_setting(const struct acc_setting *a,
			const struct acc_setting *b)
{
	return a->preset == b->preset && a->w == b->w && a->h == b->h &&
	       a->smooth == b->smooth;
}

/* Appends a setting unless it is already listed (the default is also one
 * of the alternatives). */
static void add_setting(struct acc_run *R, enum rt_flow_preset p, uint32_t w,
			uint32_t h, int smooth)
{
	struct acc_setting s = { p, w, h, smooth };

	for (size_t i = 0; i < R->n_set; i++)
		if (same_setting(&R->set[i], &s))
			return;
	if (R->n_set < ACC_MAX_SETTINGS)
		R->set[R->n_set++] = s;
}

/* The default first; then the low-cost setting (ULTRAFAST at 320x180,
 * issue 6's default),
 * smoothing, the presets at a few sizes, and last the reference itself
 * (not extracted again: it feeds the authors' table and self-checks the
 * metrics, r = 1). */
static void settings(struct acc_run *R, int farneback)
{
	const uint32_t dw = RT_EXTRACT_DEFAULT_WIDTH;

	R->def = 0;
	add_setting(R, RT_EXTRACT_DEFAULT_PRESET, dw, dw * 9 / 16, 0);
	add_setting(R, RT_EXTRACT_DEFAULT_PRESET, dw, dw * 9 / 16, 1);
	add_setting(R, RT_ANALYSIS_LOWCOST_PRESET, RT_ANALYSIS_LOWCOST_WIDTH,
		    RT_ANALYSIS_LOWCOST_WIDTH * 9 / 16, 0);
	add_setting(R, RT_ANALYSIS_LOWCOST_PRESET, RT_ANALYSIS_LOWCOST_WIDTH,
		    RT_ANALYSIS_LOWCOST_WIDTH * 9 / 16, 1);
	add_setting(R, RT_FLOW_DIS_ULTRAFAST, 160, 90, 0);
	add_setting(R, RT_FLOW_DIS_ULTRAFAST, 640, 360, 0);
	add_setting(R, RT_FLOW_DIS_ULTRAFAST, 1280, 720, 0);
	add_setting(R, RT_FLOW_DIS_FAST, 320, 180, 0);
	add_setting(R, RT_FLOW_DIS_FAST, 640, 360, 0);
	add_setting(R, RT_FLOW_DIS_MEDIUM, 320, 180, 0);
	add_setting(R, RT_FLOW_DIS_MEDIUM, 256, 144, 0);
	add_setting(R, RT_FLOW_DIS_FINE, 160, 90, 0);
	add_setting(R, RT_FLOW_DIS_FINE, 192, 108, 0);
	add_setting(R, RT_FLOW_DIS_FINE, 224, 126, 0);
	add_setting(R, RT_FLOW_DIS_FINE, 256, 144, 0);
	add_setting(R, RT_FLOW_DIS_FINE, 320, 180, 0);
	add_setting(R, RT_FLOW_FARNEBACK, farneback ? 1280 : 320,
		    farneback ? 720 : 180, 0);
	add_setting(R, RT_FLOW_DIS_MEDIUM, 1280, 720, 0);
}

static void clip_info(const struct clip *c, const struct rt_extract_table *ref,
		      struct acc_clip_info *ci)
{
	const struct acc_authors *a = &c->authors;

	*ci = (struct acc_clip_info){ .x1 = a->x1, .x2 = a->x2, .y1 = a->y1,
				      .y2 = a->y2, .start = a->start,
				      .stop = a->stop, .n_frames = c->n,
				      .n_samples = ref->n,
				      .gaps = ref->info.gaps, .fps = c->fps,
				      .ref_ms = ci->ref_ms };
}

/* The reference setting is not extracted twice: its row compares the
 * reference table with itself. */
static int run_settings(struct acc_run *R, size_t ci, const struct clip *c,
			const struct acc_setting *ref_set,
			const struct rt_extract_table *ref)
{
	int r = 0;

	for (size_t s = 0; r == 0 && s < R->n_set; s++) {
		struct rt_extract_table t = { 0 };
		struct acc_result *res = &R->res[ci][s];

		if (same_setting(&R->set[s], ref_set)) {
			res->ms_per_frame = R->clip[ci].ref_ms;
			r = compare(c, ref, ref, 0, res);
			continue;
		}
		r = extract(c, &R->set[s], R->step, &t, &res->ms_per_frame);
		if (r == 0)
			r = compare(c, ref, &t, R->set[s].smooth, res);
		rt_extract_table_clear(&t);
	}
	return r;
}

static int run_clip(struct acc_run *R, size_t ci)
{
	char path[4096], err[256];
	struct clip c = { 0 };
	struct rt_extract_table ref = { 0 };
	const struct acc_setting ref_set = { RT_FLOW_DIS_MEDIUM, 1280, 720, 0 };
	int r;

	snprintf(path, sizeof(path), "%s/%s.signals.csv", R->dir,
		 acc_clip_names[ci]);
	if (acc_authors_read(path, &c.authors, err, sizeof(err)) < 0) {
		fprintf(stderr, "accuracy-signal: %s: %s\n", path, err);
		return -EINVAL;
	}
	snprintf(path, sizeof(path), "%s/%s.mp4", R->dir, acc_clip_names[ci]);
	r = clip_load(path, &c);
	if (r == 0 && (c.w != 1280 || c.h != 720))
		r = RT_EINPUT;
	if (r == 0)
		r = extract(&c, &ref_set, R->step, &ref, &R->clip[ci].ref_ms);
	if (r == 0) {
		clip_info(&c, &ref, &R->clip[ci]);
		fprintf(stderr, "accuracy-signal: %s: %zu frames, reference %.1f ms/frame\n",
			acc_clip_names[ci], c.n, R->clip[ci].ref_ms);
		r = run_settings(R, ci, &c, &ref_set, &ref);
	}
	if (r < 0)
		fprintf(stderr, "accuracy-signal: %s: %s\n", path, rt_strerror(r));
	rt_extract_table_clear(&ref);
	clip_clear(&c);
	return r;
}

static int usage(void)
{
	fprintf(stderr,
		"usage: accuracy_signal [--videos DIR] [--report FILE.md] [--farneback]\n"
		"                       [--step N] [--check]\n"
		"  DIR defaults to $RT_SHARED/data/videos (RT_SHARED: ../shared);\n"
		"  --farneback: the authors' flow at 1280x720 instead of 320x180 (slow);\n"
		"  --step N: every Nth frame only (N = 2: the clips at 15 fps);\n"
		"  --check: exit 1 when the default setting misses a target\n");
	return 2;
}

int main(int argc, char **argv)
{
	static struct acc_run R;
	static char dir[4096];
	const char *shared = getenv("RT_SHARED");
	int farneback = 0, check = 0, pass;
	size_t len = 0;

	snprintf(dir, sizeof(dir), "%s/data/videos",
		 shared && *shared ? shared : "../shared");
	R.dir = dir;
	R.step = 1;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--videos") && i + 1 < argc)
			R.dir = argv[++i];
		else if (!strcmp(argv[i], "--report") && i + 1 < argc)
			R.report = argv[++i];
		else if (!strcmp(argv[i], "--farneback"))
			farneback = 1;
		else if (!strcmp(argv[i], "--check"))
			check = 1;
		else if (!strcmp(argv[i], "--step") && i + 1 < argc &&
			 atoi(argv[i + 1]) >= 1 && atoi(argv[i + 1]) <= 4)
			R.step = (size_t)atoi(argv[++i]);
		else
			return usage();
	}
	for (int i = 0; i < argc && len < sizeof(R.cmd); i++)
		len += (size_t)snprintf(R.cmd + len, sizeof(R.cmd) - len, "%s%s",
					i ? " " : "", argv[i]);
	settings(&R, farneback);
	for (size_t ci = 0; ci < ACC_N_CLIPS; ci++)
		if (run_clip(&R, ci) < 0)
			return 2;
	pass = acc_report_write(&R);
	if (pass < 0)
		return 2;
	return check && !pass ? 1 : 0;
}
