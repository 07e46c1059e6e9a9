/* plot.c: rt_plot_write(), the figure a user looks at first after a
 * correspondence. Panels:
 *   (a) both z-scored signals, reference above, new take below, on one time
 *       scale so a slanted join means a timing change; matched impulses
 *       joined peak to peak and numbered, unmatched ones marked in red with
 *       what was done about them;
 *   (b) the cost map C(x, y) = |ref[x] - new[y]| with its colour scale, the
 *       DTW path, the matched impulses circled and the two end anchors;
 *   (c) ΔE along the path with the threshold and the accepted impulses;
 *   (d) when curves are given: each retimed channel before (grey) and after
 *       (coloured) over animation frames, keys, matched keys with arrows
 *       showing how far they moved, new impulse frames;
 *   a table: the matches (seconds, frames, shift, ΔE), unmatched impulses
 *   and what was done, the warp after snapping with its tangent scales.
 * Drawn with cairo on an image surface (.png) or an SVG surface (.svg).
 *
 * Layout, in device units (PNG pixels = SVG points), RT_PLOT_WIDTH x
 * RT_PLOT_HEIGHT: a title bar; a left column with (a), (c), (d) stacked; a
 * right column with (b) above the table. Without curves, (a) and (c) share
 * the left column. Every panel is a "card": a title row, a legend row, then
 * its axes.
 *
 * Costs: O(n_ref + n_new + n_path + keys + figure pixels) time and memory.
 * Series longer than twice an axes' width in pixels are drawn as a min/max
 * envelope per pixel column, which keeps every spike; the path is thinned
 * to points at least half a pixel apart. The cost map is a raster of one
 * pixel per device pixel of its axes (~460 x 460, 4 bytes each, plus two
 * doubles per row and column); a pixel covering a block of cells shows the
 * block's maximum of C, exact without visiting the cells: max |a - b| over
 * a block = max(max a - min b, max b - min a). The maximum (not the mean)
 * is what keeps the one-sample-wide bars that make the passages visible.
 * No N x M table is ever built; a 36000 x 36000 case costs two O(n) scans
 * more than a 600 x 600 one. Labels of dense matches are thinned so they
 * never overlap (see struct lane). */
#include <cairo.h>
#include <cairo-svg.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "base/rt_cleanup.h"
#include "client/retimectl/plot.h"
#include "formats/result_json.h"

/* ---- colours: one meaning each, the same in every panel ---- */
struct rgb {
	double r, g, b;
};

static const struct rgb COL_INK = { 0.13, 0.15, 0.18 };
static const struct rgb COL_MUTED = { 0.42, 0.45, 0.50 };
static const struct rgb COL_GRID = { 0.91, 0.92, 0.94 };
static const struct rgb COL_CARD = { 0.84, 0.86, 0.89 };
static const struct rgb COL_REF = { 0.16, 0.41, 0.69 };	/* reference */
static const struct rgb COL_NEW = { 0.86, 0.42, 0.10 };	/* new take */
static const struct rgb COL_MATCH = { 0.13, 0.56, 0.32 };	/* matched */
static const struct rgb COL_UNM = { 0.80, 0.12, 0.15 };	/* unmatched */
static const struct rgb COL_BEFORE = { 0.66, 0.68, 0.71 };	/* pre-retime */
static const struct rgb COL_DE = { 0.25, 0.28, 0.45 };		/* ΔE trace */

/* Curve colours (after retiming), chosen away from the green of matches and
 * the red of unmatched impulses. */
static const struct rgb CURVE_COLS[] = {
	{ 0.16, 0.41, 0.69 }, { 0.55, 0.27, 0.68 }, { 0.86, 0.42, 0.10 },
	{ 0.09, 0.60, 0.65 }, { 0.75, 0.24, 0.53 }, { 0.45, 0.36, 0.20 },
};

/* Viridis at nine stops: perceptually even, dark = cheap, bright = costly,
 * readable in greyscale and by most colour-blind viewers. */
static const struct rgb VIRIDIS[] = {
	{ 68 / 255., 1 / 255., 84 / 255. },
	{ 71 / 255., 44 / 255., 122 / 255. },
	{ 59 / 255., 81 / 255., 139 / 255. },
	{ 44 / 255., 113 / 255., 142 / 255. },
	{ 33 / 255., 144 / 255., 141 / 255. },
	{ 39 / 255., 173 / 255., 129 / 255. },
	{ 92 / 255., 200 / 255., 99 / 255. },
	{ 170 / 255., 220 / 255., 50 / 255. },
	{ 253 / 255., 231 / 255., 37 / 255. },
};
#define N_VIRIDIS RT_ARRAY_SIZE(VIRIDIS)
#define N_CURVE_COLS RT_ARRAY_SIZE(CURVE_COLS)

#define FONT_SANS "DejaVu Sans"
#define FONT_MONO "DejaVu Sans Mono"
#define MAX_STRIPS 6		/* curve channels drawn at most */
#define MAX_TABLE_ROWS 64

/* ---- geometry ---- */
struct box {
	double x, y, w, h;
};

/* Data ranges [x0, x1] x [y0, y1] mapped onto a device box, y up. */
struct axes {
	struct box b;
	double x0, x1, y0, y1;
};

struct fig {
	cairo_t *cr;
	const struct rt_plot_input *in;
	const struct rt_corr *c;
	double font_px;		/* current font size, for text alignment */
	double fps;		/* animation frames per second, 0: no curves */
	double thr;		/* ΔE threshold */
};

struct layout {
	struct box head, sig, de, curves, cost, table;
	int has_curves;
};

/* Marker and legend swatch styles; the HALO ones are white on a dark rim,
 * as drawn over the cost map. */
enum marker { MK_DOT, MK_RING, MK_SQUARE, MK_TRI_DOWN, MK_TRI_UP, MK_LINE,
	      MK_DASH, MK_THIN, MK_HALO_LINE, MK_HALO_RING, MK_HALO_SQUARE };

static double px(const struct axes *a, double x)
{
	return a->b.x + (x - a->x0) / (a->x1 - a->x0) * a->b.w;
}

static double py(const struct axes *a, double y)
{
	return a->b.y + a->b.h - (y - a->y0) / (a->y1 - a->y0) * a->b.h;
}

static struct box inset(struct box b, double l, double t, double r, double bt)
{
	return (struct box){ b.x + l, b.y + t, fmax(b.w - l - r, 1.0),
			     fmax(b.h - t - bt, 1.0) };
}

/* A usable range: finite and not empty, so px()/py() never divide by 0. */
static void fix_range(double *lo, double *hi)
{
	if (!isfinite(*lo) || !isfinite(*hi) || *lo > *hi) {
		*lo = 0.0;
		*hi = 1.0;
	}
	if (*hi - *lo <= 1e-9 * fmax(1.0, fabs(*lo))) {
		double half = fmax(0.5, fabs(*lo) * 0.1);
		*lo -= half;
		*hi += half;
	}
}

static void pad_range(double *lo, double *hi, double frac)
{
	double d = (*hi - *lo) * frac;
	*lo -= d;
	*hi += d;
}

/* ---- series helpers ---- */
static double srate(const struct rt_series *s)
{
	return s->rate_hz > 0 && isfinite(s->rate_hz) ? s->rate_hz : 1.0;
}

static double st(const struct rt_series *s, double i)
{
	return s->t0_s + i / srate(s);
}

static int series_ok(const struct rt_series *s)
{
	return s->v && s->n > 0;
}

static void series_minmax(const struct rt_series *s, double *lo, double *hi)
{
	*lo = INFINITY;
	*hi = -INFINITY;
	for (size_t i = 0; series_ok(s) && i < s->n; i++) {
		*lo = fmin(*lo, s->v[i]);
		*hi = fmax(*hi, s->v[i]);
	}
}

/* The path cell of a match: its path_index when valid, else its indices. */
static void match_cell(const struct rt_corr *c, const struct rt_match *m,
		       double *x, double *y)
{
	if (c->path && m->path_index < c->n_path) {
		*x = c->path[m->path_index].x;
		*y = c->path[m->path_index].y;
	} else {
		*x = (double)m->ref_index;
		*y = (double)m->new_index;
	}
}

/* ---- drawing primitives ---- */
static void set_rgb(cairo_t *cr, const struct rgb *c, double alpha)
{
	cairo_set_source_rgba(cr, c->r, c->g, c->b, alpha);
}

static void font(struct fig *f, const char *face, double size, int bold)
{
	cairo_select_font_face(f->cr, face, CAIRO_FONT_SLANT_NORMAL,
			       bold ? CAIRO_FONT_WEIGHT_BOLD
				    : CAIRO_FONT_WEIGHT_NORMAL);
	cairo_set_font_size(f->cr, size);
	f->font_px = size;
}

static double text_w(struct fig *f, const char *s)
{
	cairo_text_extents_t e;

	cairo_text_extents(f->cr, s, &e);
	return e.x_advance;
}

/* Text anchored at (x, y): ax, ay are fractions of its box (0 left/top,
 * 0.5 centre, 1 right/bottom). The box height is the cap height, the same
 * for every string, so labels in a row share one baseline. */
static void text_at(struct fig *f, double x, double y, double ax, double ay,
		    const char *s)
{
	double cap = 0.73 * f->font_px;

	cairo_move_to(f->cr, x - text_w(f, s) * ax, y + cap * (1.0 - ay));
	cairo_show_text(f->cr, s);
}

/* Text rotated a quarter turn counter-clockwise, centred on (x, y). */
static void text_up(struct fig *f, double x, double y, const char *s)
{
	cairo_save(f->cr);
	cairo_translate(f->cr, x, y);
	cairo_rotate(f->cr, -M_PI / 2);
	text_at(f, 0, 0, 0.5, 0.5, s);
	cairo_restore(f->cr);
}

/* Text on a white pad, for labels drawn over data. */
static void text_pad(struct fig *f, double x, double y, double ax, double ay,
		     const char *s, const struct rgb *col)
{
	double w = text_w(f, s), h = 0.73 * f->font_px;
	double l = x - w * ax, t = y - h * ay;

	cairo_set_source_rgba(f->cr, 1, 1, 1, 0.85);
	cairo_rectangle(f->cr, l - 3, t - 3, w + 6, h + 6);
	cairo_fill(f->cr);
	set_rgb(f->cr, col, 1);
	text_at(f, x, y, ax, ay, s);
}

/* Labels of successive matches: one is drawn only when it clears the last
 * one drawn (matches come in time order, so that is the one it could hit),
 * so forty matches stay legible; their markers are always drawn. */
struct lane {
	double x0, y0, x1, y1;
	int used;
};

static int lane_clear(struct fig *f, struct lane *l, double x, double y,
		      double ax, double ay, const char *s)
{
	double w = text_w(f, s) + 6, h = 0.73 * f->font_px + 6;
	double bx = x - w * ax, by = y - h * ay;

	if (l->used && bx < l->x1 + 3 && bx + w > l->x0 - 3 &&
	    by < l->y1 + 1 && by + h > l->y0 - 1)
		return 0;
	*l = (struct lane){ bx, by, bx + w, by + h, 1 };
	return 1;
}

static void marker(cairo_t *cr, enum marker m, double x, double y, double r)
{
	switch (m) {
	case MK_DOT:
		cairo_new_sub_path(cr);
		cairo_arc(cr, x, y, r, 0, 2 * M_PI);
		cairo_fill(cr);
		break;
	case MK_RING:
		cairo_new_sub_path(cr);
		cairo_arc(cr, x, y, r, 0, 2 * M_PI);
		cairo_stroke(cr);
		break;
	case MK_SQUARE:
		cairo_rectangle(cr, x - r, y - r, 2 * r, 2 * r);
		cairo_stroke(cr);
		break;
	case MK_TRI_DOWN:
	case MK_TRI_UP: {
		double d = m == MK_TRI_DOWN ? 1 : -1;

		cairo_move_to(cr, x - r, y - r * d);
		cairo_line_to(cr, x + r, y - r * d);
		cairo_line_to(cr, x, y + r * 0.8 * d);
		cairo_close_path(cr);
		cairo_fill(cr);
		break;
	}
	default:
		break;
	}
}

static void dashed(cairo_t *cr, int on)
{
	static const double d[] = { 5.0, 4.0 };

	cairo_set_dash(cr, d, on ? 2 : 0, 0);
}

static void vline(cairo_t *cr, double x, double top, double bottom)
{
	cairo_move_to(cr, x, top);
	cairo_line_to(cr, x, bottom);
	cairo_stroke(cr);
}

static void clip_box(cairo_t *cr, struct box b)
{
	cairo_rectangle(cr, b.x, b.y, b.w, b.h);
	cairo_clip(cr);
}

/* A white ring with a dark rim, visible on every colour of the map. */
static void halo_marker(cairo_t *cr, enum marker m, double x, double y,
			double r)
{
	cairo_set_source_rgba(cr, 0, 0, 0, 0.7);
	cairo_set_line_width(cr, 4.2);
	marker(cr, m, x, y, r);
	cairo_set_source_rgb(cr, 1, 1, 1);
	cairo_set_line_width(cr, 2.2);
	marker(cr, m, x, y, r);
}

static void legend_swatch(cairo_t *cr, double x, double y, enum marker m)
{
	switch (m) {
	case MK_LINE:
	case MK_DASH:
	case MK_THIN:
		cairo_set_line_width(cr, m == MK_THIN ? 1.2 : 2.2);
		dashed(cr, m == MK_DASH);
		cairo_move_to(cr, x, y);
		cairo_line_to(cr, x + 22, y);
		cairo_stroke(cr);
		dashed(cr, 0);
		break;
	case MK_HALO_LINE:
		cairo_set_source_rgba(cr, 0, 0, 0, 0.7);
		cairo_set_line_width(cr, 4.5);
		cairo_move_to(cr, x, y);
		cairo_line_to(cr, x + 22, y);
		cairo_stroke(cr);
		cairo_set_source_rgb(cr, 1, 1, 1);
		cairo_set_line_width(cr, 2);
		cairo_move_to(cr, x, y);
		cairo_line_to(cr, x + 22, y);
		cairo_stroke(cr);
		break;
	case MK_HALO_RING:
	case MK_HALO_SQUARE:
		halo_marker(cr, m == MK_HALO_RING ? MK_RING : MK_SQUARE, x + 11,
			    y, m == MK_HALO_RING ? 6 : 4.5);
		break;
	default:
		cairo_set_line_width(cr, 1.8);
		marker(cr, m, x + 11, y, m == MK_RING ? 5.5 : 4.5);
		break;
	}
}

/* Legend entry at *x on the row y: a swatch in the entry's style, its text;
 * *x advances past it. */
static void legend(struct fig *f, double *x, double y, const struct rgb *col,
		   enum marker m, const char *label)
{
	set_rgb(f->cr, col, 1);
	legend_swatch(f->cr, *x, y, m);
	set_rgb(f->cr, &COL_INK, 1);
	text_at(f, *x + 28, y, 0, 0.5, label);
	*x += 28 + text_w(f, label) + 18;
}

/* ---- ticks and axes ---- */
static double nice_step(double span, int max_ticks)
{
	double raw = span / (max_ticks > 0 ? max_ticks : 1);
	double mag = pow(10.0, floor(log10(raw)));
	double r = raw / mag;

	return mag * (r <= 1 ? 1 : r <= 2 ? 2 : r <= 2.5 ? 2.5 : r <= 5 ? 5 : 10);
}

static void fmt_tick(char *buf, size_t n, double v, double step)
{
	int dec = step >= 1 ? 0 : (int)ceil(-log10(step) - 1e-9);

	if (fabs(v) < step * 1e-6)
		v = 0.0;	/* no "-0" */
	if (step == 2.5 * pow(10.0, floor(log10(step))) && step < 10)
		dec++;	/* 2.5, 7.5 need one more digit */
	snprintf(buf, n, "%.*f", dec < 6 ? dec : 6, v);
}

/* Tick k of a range: the nice steps inside [lo, hi], at most 60. */
static int ticks(double lo, double hi, int max_ticks, double *step,
		 long *k0, long *k1)
{
	*step = nice_step(hi - lo, max_ticks);
	*k0 = (long)ceil(lo / *step - 1e-9);
	*k1 = (long)floor(hi / *step + 1e-9);
	return *k1 - *k0 < 60;
}

/* X ticks with grid lines; labels below the box (top = 0) or above it. */
static void xticks(struct fig *f, const struct axes *a, int max_ticks,
		   int labels_on_top, int labels)
{
	double step;
	long k0, k1;
	char buf[32];

	if (!ticks(a->x0, a->x1, max_ticks, &step, &k0, &k1))
		return;
	font(f, FONT_SANS, 11, 0);
	cairo_set_line_width(f->cr, 1);
	for (long k = k0; k <= k1; k++) {
		double x = px(a, k * step);

		set_rgb(f->cr, &COL_GRID, 1);
		vline(f->cr, x, a->b.y, a->b.y + a->b.h);
		if (!labels)
			continue;
		set_rgb(f->cr, &COL_MUTED, 1);
		fmt_tick(buf, sizeof(buf), k * step, step);
		if (labels_on_top)
			text_at(f, x, a->b.y - 6, 0.5, 1, buf);
		else
			text_at(f, x, a->b.y + a->b.h + 7, 0.5, 0, buf);
	}
}

static void yticks(struct fig *f, const struct axes *a, int max_ticks)
{
	double step;
	long k0, k1;
	char buf[32];

	if (!ticks(a->y0, a->y1, max_ticks, &step, &k0, &k1))
		return;
	font(f, FONT_SANS, 11, 0);
	cairo_set_line_width(f->cr, 1);
	for (long k = k0; k <= k1; k++) {
		double y = py(a, k * step);

		set_rgb(f->cr, k == 0 ? &COL_CARD : &COL_GRID, 1);
		cairo_move_to(f->cr, a->b.x, y);
		cairo_line_to(f->cr, a->b.x + a->b.w, y);
		cairo_stroke(f->cr);
		set_rgb(f->cr, &COL_MUTED, 1);
		fmt_tick(buf, sizeof(buf), k * step, step);
		text_at(f, a->b.x - 7, y, 1, 0.5, buf);
	}
}

static void frame_box(struct fig *f, struct box b)
{
	set_rgb(f->cr, &COL_CARD, 1);
	cairo_set_line_width(f->cr, 1);
	cairo_rectangle(f->cr, b.x + 0.5, b.y + 0.5, b.w - 1, b.h - 1);
	cairo_stroke(f->cr);
}

static void xlabel(struct fig *f, const struct axes *a, const char *s)
{
	font(f, FONT_SANS, 12, 0);
	set_rgb(f->cr, &COL_INK, 1);
	text_at(f, a->b.x + a->b.w / 2, a->b.y + a->b.h + 26, 0.5, 0, s);
}

static void ylabel(struct fig *f, const struct axes *a, double dx,
		   const struct rgb *col, const char *s)
{
	font(f, FONT_SANS, 12, 0);
	set_rgb(f->cr, col, 1);
	text_up(f, a->b.x - dx, a->b.y + a->b.h / 2, s);
}

/* A card: rounded outline, bold title at the top left. Returns the inner
 * box below the title row. */
static struct box card(struct fig *f, struct box outer, const char *title)
{
	struct box b = inset(outer, 8, 8, 8, 8);
	double r = 8;

	cairo_new_sub_path(f->cr);
	cairo_arc(f->cr, b.x + b.w - r, b.y + r, r, -M_PI / 2, 0);
	cairo_arc(f->cr, b.x + b.w - r, b.y + b.h - r, r, 0, M_PI / 2);
	cairo_arc(f->cr, b.x + r, b.y + b.h - r, r, M_PI / 2, M_PI);
	cairo_arc(f->cr, b.x + r, b.y + r, r, M_PI, 3 * M_PI / 2);
	cairo_close_path(f->cr);
	set_rgb(f->cr, &COL_CARD, 1);
	cairo_set_line_width(f->cr, 1);
	cairo_stroke(f->cr);
	font(f, FONT_SANS, 15, 1);
	set_rgb(f->cr, &COL_INK, 1);
	text_at(f, b.x + 14, b.y + 14, 0, 0, title);
	return b;
}

static void no_data(struct fig *f, struct box b, const char *what)
{
	font(f, FONT_SANS, 13, 0);
	set_rgb(f->cr, &COL_MUTED, 1);
	text_at(f, b.x + b.w / 2, b.y + b.h / 2, 0.5, 0.5, what);
}

/* Polyline of v[i] at x = t0 + i * dt, values clipped to clip_hi (for ΔE's
 * +inf). More than two samples per pixel column: a min/max envelope per
 * column instead, O(n) and never losing a spike. */
static void path_series(cairo_t *cr, const struct axes *a, const double *v,
			size_t n, double t0, double dt, double clip_hi)
{
	int envelope = (double)n > 2 * a->b.w;
	double col = NAN, lo = 0, hi = 0;

	for (size_t i = 0; i < n; i++) {
		double x = px(a, t0 + (double)i * dt);
		double y = py(a, fmin(v[i], clip_hi));

		if (!envelope) {
			if (i == 0)
				cairo_move_to(cr, x, y);
			else
				cairo_line_to(cr, x, y);
			continue;
		}
		if (floor(x) != col) {
			if (!isnan(col)) {
				cairo_line_to(cr, col, lo);
				cairo_line_to(cr, col, hi);
			} else {
				cairo_move_to(cr, floor(x), y);
			}
			col = floor(x);
			lo = hi = y;
		}
		lo = fmax(lo, y);	/* device y grows downward */
		hi = fmin(hi, y);
	}
	if (envelope && !isnan(col)) {
		cairo_line_to(cr, col, lo);
		cairo_line_to(cr, col, hi);
	}
}

/* ---- labels for what was done ---- */
static void edit_label(const struct rt_edit *e, char *buf, size_t n)
{
	switch (e->kind) {
	case RT_EDIT_REPEAT:
		snprintf(buf, n, "ref %.2f–%.2f s repeated", e->t0_s, e->t1_s);
		break;
	case RT_EDIT_REMOVE:
		snprintf(buf, n, "ref %.2f–%.2f s removed", e->t0_s, e->t1_s);
		break;
	case RT_EDIT_CROP_AFTER:
		snprintf(buf, n, "ref cropped after %.2f s", e->t0_s);
		break;
	case RT_EDIT_CROP_BEFORE:
		snprintf(buf, n, "ref cropped before %.2f s", e->t1_s);
		break;
	default:
		snprintf(buf, n, "ref edited");
		break;
	}
}

static void action_label(const struct rt_corr *c, const struct rt_unmatched *u,
			 char *buf, size_t n)
{
	if (!c->edits || u->edit >= c->n_edits)
		snprintf(buf, n, "left unmatched");
	else
		edit_label(&c->edits[u->edit], buf, n);
}

static const char *take_name(enum rt_take t)
{
	return t == RT_TAKE_REF ? "reference" : "new take";
}

/* ======== (a) signals ======== */

/* Shared x range of both takes, each in its own time base: a vertical join
 * then means "same time", a slant a timing change. */
static void signals_xrange(const struct rt_corr *c, double *lo, double *hi)
{
	const struct rt_series *s[2] = { &c->ref_norm, &c->new_norm };

	*lo = INFINITY;
	*hi = -INFINITY;
	for (int i = 0; i < 2; i++) {
		if (!series_ok(s[i]))
			continue;
		*lo = fmin(*lo, st(s[i], 0));
		*hi = fmax(*hi, st(s[i], (double)(s[i]->n - 1)));
	}
	for (size_t i = 0; i < c->n_unmatched && c->unmatched; i++) {
		*lo = fmin(*lo, c->unmatched[i].t_s);
		*hi = fmax(*hi, c->unmatched[i].t_s);
	}
	fix_range(lo, hi);
	pad_range(lo, hi, 0.01);
}

static void signal_axes(const struct rt_series *s, struct box b, double x0,
			double x1, struct axes *a)
{
	double lo, hi;

	series_minmax(s, &lo, &hi);
	lo = fmin(lo, 0.0);
	hi = fmax(hi, 0.0);
	fix_range(&lo, &hi);
	pad_range(&lo, &hi, 0.08);
	*a = (struct axes){ b, x0, x1, lo, hi };
}

static void draw_signal(struct fig *f, const struct axes *a,
			const struct rt_series *s, const struct rgb *col)
{
	cairo_save(f->cr);
	clip_box(f->cr, a->b);
	set_rgb(f->cr, col, 1);
	cairo_set_line_width(f->cr, 1.6);
	cairo_set_line_join(f->cr, CAIRO_LINE_JOIN_ROUND);
	if (s->n == 1)
		marker(f->cr, MK_DOT, px(a, st(s, 0)), py(a, s->v[0]), 3);
	else
		path_series(f->cr, a, s->v, s->n, s->t0_s, 1.0 / srate(s),
			    INFINITY);
	cairo_stroke(f->cr);
	cairo_restore(f->cr);
}

/* Device point of sample idx of s (time t_s if idx is out of range). */
static void peak_point(const struct axes *a, const struct rt_series *s,
		       size_t idx, double t_s, double *x, double *y)
{
	int in = series_ok(s) && idx < s->n;

	*x = px(a, in ? st(s, (double)idx) : t_s);
	*y = in ? py(a, s->v[idx]) : a->b.y + a->b.h / 2;
}

static void draw_joins(struct fig *f, const struct axes *ra,
		       const struct axes *na)
{
	const struct rt_corr *c = f->c;
	cairo_t *cr = f->cr;
	struct lane lane = { 0 };
	char buf[24];

	for (size_t k = 0; c->pairs && k < c->n_pairs; k++) {
		const struct rt_match *m = &c->pairs[k];
		double x0, y0, x1, y1, gy, lx;

		peak_point(ra, &c->ref_norm, m->ref_index, m->ref_t_s, &x0, &y0);
		peak_point(na, &c->new_norm, m->new_index, m->new_t_s, &x1, &y1);
		set_rgb(cr, &COL_MATCH, 0.75);
		cairo_set_line_width(cr, 1.8);
		cairo_move_to(cr, x0, y0);
		cairo_line_to(cr, x1, y1);
		cairo_stroke(cr);
		set_rgb(cr, &COL_MATCH, 1);
		marker(cr, MK_DOT, x0, y0, 4);
		marker(cr, MK_DOT, x1, y1, 4);
		/* The number sits where the join crosses the middle of the gap
		 * (the join always spans it: y1 - y0 >= the gap). */
		gy = ra->b.y + ra->b.h + (na->b.y - ra->b.y - ra->b.h) / 2;
		snprintf(buf, sizeof(buf), "#%zu", k + 1);
		font(f, FONT_SANS, 11, 1);
		lx = x0 + (x1 - x0) * (gy - y0) / (y1 - y0);
		if (lane_clear(f, &lane, lx, gy, 0.5, 0.5, buf))
			text_pad(f, lx, gy, 0.5, 0.5, buf, &COL_MATCH);
	}
}

/* Reference edits: a repeat shades the repeated copy on the edited
 * timeline, a removal or crop marks its cut. Later edits' shifts of earlier
 * times are not undone: each is drawn at the times it was applied at. */
static void draw_edits(struct fig *f, const struct axes *ra)
{
	const struct rt_corr *c = f->c;
	char buf[96];

	for (size_t i = 0; c->edits && i < c->n_edits; i++) {
		const struct rt_edit *e = &c->edits[i];
		double x0 = e->kind == RT_EDIT_CROP_BEFORE ? e->t1_s : e->t0_s;

		cairo_save(f->cr);
		clip_box(f->cr, ra->b);
		if (e->kind == RT_EDIT_REPEAT) {
			double a = px(ra, e->t1_s);
			double b = px(ra, 2 * e->t1_s - e->t0_s);
			set_rgb(f->cr, &COL_UNM, 0.08);
			cairo_rectangle(f->cr, a, ra->b.y, b - a, ra->b.h);
			cairo_fill(f->cr);
			x0 = e->t1_s;
		}
		set_rgb(f->cr, &COL_UNM, 0.6);
		cairo_set_line_width(f->cr, 1);
		dashed(f->cr, 1);
		vline(f->cr, px(ra, x0), ra->b.y, ra->b.y + ra->b.h);
		dashed(f->cr, 0);
		cairo_restore(f->cr);
		if (e->kind == RT_EDIT_REPEAT)	/* the shaded copy */
			snprintf(buf, sizeof(buf), "repeat of %.2f–%.2f s",
				 e->t0_s, e->t1_s);
		else
			edit_label(e, buf, sizeof(buf));
		font(f, FONT_SANS, 10, 0);
		set_rgb(f->cr, &COL_UNM, 1);
		text_at(f, px(ra, x0) + 4, ra->b.y + ra->b.h - 6, 0, 1, buf);
	}
}

/* An unmatched impulse: a dashed line through its take's axes, a triangle
 * on the edge facing the gap and, in the gap beside it, which take it is in
 * and what was done (the gap's middle holds the join numbers). */
static void draw_unmatched(struct fig *f, const struct axes *ra,
			   const struct axes *na)
{
	const struct rt_corr *c = f->c;
	char act[96], buf[140];

	for (size_t i = 0; c->unmatched && i < c->n_unmatched; i++) {
		const struct rt_unmatched *u = &c->unmatched[i];
		int is_ref = u->take == RT_TAKE_REF;
		const struct axes *a = is_ref ? ra : na;
		double x = px(a, u->t_s);
		double edge = is_ref ? a->b.y + a->b.h : a->b.y;

		set_rgb(f->cr, &COL_UNM, 0.9);
		cairo_set_line_width(f->cr, 1.4);
		dashed(f->cr, 1);
		vline(f->cr, x, a->b.y, a->b.y + a->b.h);
		dashed(f->cr, 0);
		marker(f->cr, is_ref ? MK_TRI_UP : MK_TRI_DOWN, x,
		       edge + (is_ref ? -6 : 6), 6);
		action_label(c, u, act, sizeof(act));
		snprintf(buf, sizeof(buf), "unmatched (%s): %s",
			 take_name(u->take), act);
		font(f, FONT_SANS, 11, 1);
		int right = x + text_w(f, buf) + 10 > a->b.x + a->b.w;
		text_pad(f, right ? x - 10 : x + 10, edge + (is_ref ? 4 : -4),
			 right ? 1 : 0, is_ref ? 0 : 1, buf, &COL_UNM);
	}
}

static void signals_legend(struct fig *f, struct box b)
{
	double x = b.x + 14, y = b.y + 44;

	font(f, FONT_SANS, 12, 0);
	legend(f, &x, y, &COL_REF, MK_LINE, "reference take");
	legend(f, &x, y, &COL_NEW, MK_LINE, "new take");
	legend(f, &x, y, &COL_MATCH, MK_LINE, "matched impulses #k");
	legend(f, &x, y, &COL_UNM, MK_TRI_DOWN, "unmatched impulse");
}

static void panel_signals(struct fig *f, struct box outer)
{
	const struct rt_corr *c = f->c;
	struct box b = card(f, outer, "(a) Impulse signals: matched impulses, reference to new take");
	struct box in = inset(b, 72, 84, 20, 52);
	double gap = 58, h = (in.h - gap) / 2, x0, x1;
	struct axes ra, na;

	signals_legend(f, b);
	if (!series_ok(&c->ref_norm) && !series_ok(&c->new_norm)) {
		no_data(f, in, "no signal samples");
		return;
	}
	signals_xrange(c, &x0, &x1);
	signal_axes(&c->ref_norm, (struct box){ in.x, in.y, in.w, h }, x0, x1,
		    &ra);
	signal_axes(&c->new_norm, (struct box){ in.x, in.y + h + gap, in.w, h },
		    x0, x1, &na);
	xticks(f, &ra, 12, 1, 1);
	xticks(f, &na, 12, 0, 1);
	yticks(f, &ra, 4);
	yticks(f, &na, 4);
	frame_box(f, ra.b);
	frame_box(f, na.b);
	ylabel(f, &ra, 48, &COL_REF, "reference (z-score)");
	ylabel(f, &na, 48, &COL_NEW, "new take (z-score)");
	xlabel(f, &na, "time (s), each take in its own time base");
	draw_edits(f, &ra);
	if (series_ok(&c->ref_norm))
		draw_signal(f, &ra, &c->ref_norm, &COL_REF);
	if (series_ok(&c->new_norm))
		draw_signal(f, &na, &c->new_norm, &COL_NEW);
	draw_joins(f, &ra, &na);
	draw_unmatched(f, &ra, &na);
}

/* ======== (b) cost map ======== */

/* Per-block minimum and maximum of s over nb equal blocks of its samples:
 * block i covers [i*n/nb, (i+1)*n/nb), or the one sample i*n/nb when
 * blocks are smaller than a sample (nb > n). */
static void block_minmax(const struct rt_series *s, size_t nb, double *lo,
			 double *hi)
{
	for (size_t i = 0; i < nb; i++) {
		size_t a = i * s->n / nb, e = (i + 1) * s->n / nb;

		lo[i] = INFINITY;
		hi[i] = -INFINITY;
		for (size_t k = a; k < (e > a ? e : a + 1); k++) {
			lo[i] = fmin(lo[i], s->v[k]);
			hi[i] = fmax(hi[i], s->v[k]);
		}
	}
}

static uint32_t viridis(double t)
{
	double u = fmin(fmax(isfinite(t) ? t : 1.0, 0.0), 1.0) * (N_VIRIDIS - 1);
	size_t i = (size_t)u < N_VIRIDIS - 1 ? (size_t)u : N_VIRIDIS - 2;
	double w = u - (double)i;
	const struct rgb *a = &VIRIDIS[i], *b = &VIRIDIS[i + 1];
	uint32_t r = (uint32_t)lround(255 * (a->r + (b->r - a->r) * w));
	uint32_t g = (uint32_t)lround(255 * (a->g + (b->g - a->g) * w));
	uint32_t bl = (uint32_t)lround(255 * (a->b + (b->b - a->b) * w));

	return 0xff000000u | r << 16 | g << 8 | bl;
}

/* Fills the iw x ih raster (row 0 = top = last new-take block) with the
 * block maxima of C scaled by cmax. */
static void fill_cost(cairo_surface_t *img, const double *alo,
		      const double *ahi, size_t iw, const double *blo,
		      const double *bhi, size_t ih, double cmax)
{
	unsigned char *data = cairo_image_surface_get_data(img);
	int stride = cairo_image_surface_get_stride(img);

	for (size_t j = 0; j < ih; j++) {
		uint32_t *row = (uint32_t *)(data + (ih - 1 - j) * (size_t)stride);

		for (size_t i = 0; i < iw; i++) {
			double cmx = fmax(ahi[i] - blo[j], bhi[j] - alo[i]);
			row[i] = viridis(cmx / cmax);
		}
	}
	cairo_surface_mark_dirty(img);
}

/* The raster for (b), one pixel per device pixel: a pixel shows its cell,
 * or the maximum over its block of cells when the series are longer than
 * the axes are wide/high. Always at device resolution, because an SVG
 * viewer would blur a small raster scaled up. *ret_cmax: max of C. */
static int cost_raster(const struct rt_corr *c, size_t w_px, size_t h_px,
		       cairo_surface_t **ret, double *ret_cmax)
{
	size_t iw = w_px ? w_px : 1, ih = h_px ? h_px : 1;
	double *buf = malloc(2 * (iw + ih) * sizeof(*buf));
	double lo_a, hi_a, lo_b, hi_b, cmax;
	cairo_surface_t *img;

	if (!buf)
		return -ENOMEM;
	block_minmax(&c->ref_norm, iw, buf, buf + iw);
	block_minmax(&c->new_norm, ih, buf + 2 * iw, buf + 2 * iw + ih);
	series_minmax(&c->ref_norm, &lo_a, &hi_a);
	series_minmax(&c->new_norm, &lo_b, &hi_b);
	cmax = fmax(hi_a - lo_b, hi_b - lo_a);
	if (!(cmax > 0) || !isfinite(cmax))
		cmax = 1.0;
	img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)iw, (int)ih);
	if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
		cairo_surface_destroy(img);
		free(buf);
		return -ENOMEM;
	}
	cairo_surface_flush(img);
	fill_cost(img, buf, buf + iw, iw, buf + 2 * iw, buf + 2 * iw + ih, ih,
		  cmax);
	free(buf);
	*ret = img;
	*ret_cmax = cmax;
	return 0;
}

static void paint_raster(cairo_t *cr, struct box b, cairo_surface_t *img)
{
	int iw = cairo_image_surface_get_width(img);
	int ih = cairo_image_surface_get_height(img);

	cairo_save(cr);
	cairo_translate(cr, b.x, b.y);
	cairo_scale(cr, b.w / iw, b.h / ih);
	cairo_set_source_surface(cr, img, 0, 0);
	/* Crisp cells should the box not be whole pixels. */
	cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
	cairo_rectangle(cr, 0, 0, iw, ih);
	cairo_fill(cr);
	cairo_restore(cr);
}

static void colour_bar(struct fig *f, const struct axes *a, double cmax)
{
	struct box bar = { a->b.x + a->b.w + 16, a->b.y, 16, a->b.h };
	cairo_pattern_t *g = cairo_pattern_create_linear(0, bar.y + bar.h, 0,
							 bar.y);
	struct axes sa = { bar, 0, 1, 0, cmax };
	double step;
	long k0, k1;
	char buf[32];

	for (size_t i = 0; i < N_VIRIDIS; i++)
		cairo_pattern_add_color_stop_rgb(g, (double)i / (N_VIRIDIS - 1),
						 VIRIDIS[i].r, VIRIDIS[i].g,
						 VIRIDIS[i].b);
	cairo_rectangle(f->cr, bar.x, bar.y, bar.w, bar.h);
	cairo_set_source(f->cr, g);
	cairo_fill(f->cr);
	cairo_pattern_destroy(g);
	frame_box(f, bar);
	font(f, FONT_SANS, 11, 0);
	set_rgb(f->cr, &COL_MUTED, 1);
	if (ticks(0, cmax, 6, &step, &k0, &k1))
		for (long k = k0; k <= k1; k++) {
			fmt_tick(buf, sizeof(buf), k * step, step);
			text_at(f, bar.x + bar.w + 5, py(&sa, k * step), 0, 0.5,
				buf);
		}
	font(f, FONT_SANS, 12, 0);
	set_rgb(f->cr, &COL_INK, 1);
	text_up(f, bar.x + bar.w + 44, bar.y + bar.h / 2,
		"cost C = |ref − new| (std units)");
}

static void cell_xy(const struct rt_corr *c, const struct axes *a, double x,
		    double y, double *dx, double *dy)
{
	*dx = px(a, st(&c->ref_norm, x));
	*dy = py(a, st(&c->new_norm, y));
}

/* The DTW path, skipping points closer than half a pixel to the last one
 * drawn: at most ~2 points per pixel of path length whatever n_path is. */
static void draw_path(struct fig *f, const struct axes *a)
{
	const struct rt_corr *c = f->c;
	double lx = -1e9, ly = -1e9, x, y;

	if (!c->path || c->n_path == 0)
		return;
	for (size_t k = 0; k < c->n_path; k++) {
		cell_xy(c, a, c->path[k].x, c->path[k].y, &x, &y);
		if (k && k + 1 < c->n_path && fabs(x - lx) < 0.5 &&
		    fabs(y - ly) < 0.5)
			continue;
		if (k == 0)
			cairo_move_to(f->cr, x, y);
		else
			cairo_line_to(f->cr, x, y);
		lx = x;
		ly = y;
	}
	cairo_set_source_rgba(f->cr, 1, 1, 1, 0.95);
	cairo_set_line_width(f->cr, 1.8);
	cairo_stroke(f->cr);
}

static void draw_cost_marks(struct fig *f, const struct axes *a)
{
	const struct rt_corr *c = f->c;
	double x, y, cx, cy;
	struct lane lane = { 0 };
	char buf[24];

	for (int i = 0; i < 2; i++) {
		cell_xy(c, a, (double)c->anchors[i].ref_index,
			(double)c->anchors[i].new_index, &x, &y);
		halo_marker(f->cr, MK_SQUARE, x, y, 5);
	}
	font(f, FONT_SANS, 11, 1);
	for (size_t k = 0; c->pairs && k < c->n_pairs; k++) {
		match_cell(c, &c->pairs[k], &cx, &cy);
		cell_xy(c, a, cx, cy, &x, &y);
		halo_marker(f->cr, MK_RING, x, y, 8);
	}
	/* Labels after all rings, so no ring covers a label. */
	for (size_t k = 0; c->pairs && k < c->n_pairs; k++) {
		match_cell(c, &c->pairs[k], &cx, &cy);
		cell_xy(c, a, cx, cy, &x, &y);
		snprintf(buf, sizeof(buf), "#%zu", k + 1);
		if (lane_clear(f, &lane, x + 12, y - 12, 0, 0.5, buf))
			text_pad(f, x + 12, y - 12, 0, 0.5, buf, &COL_MATCH);
	}
}

static void cost_legend(struct fig *f, struct box b)
{
	double x = b.x + 14, y = b.y + 44;

	font(f, FONT_SANS, 12, 0);
	legend(f, &x, y, &COL_INK, MK_HALO_LINE, "DTW path");
	legend(f, &x, y, &COL_INK, MK_HALO_RING, "matched impulse #k");
	legend(f, &x, y, &COL_INK, MK_HALO_SQUARE, "path ends (anchors)");
}

/* The square axes of (b), in whole pixels so raster pixels meet device
 * pixels. */
static struct axes cost_axes(const struct rt_corr *c, struct box in)
{
	double side = floor(fmin(in.w, in.h));
	struct axes a = { { floor(in.x + (in.w - side) / 2), floor(in.y), side,
			    side },
			  st(&c->ref_norm, -0.5),
			  st(&c->ref_norm, (double)c->ref_norm.n - 0.5),
			  st(&c->new_norm, -0.5),
			  st(&c->new_norm, (double)c->new_norm.n - 0.5) };

	return a;
}

static int panel_cost(struct fig *f, struct box outer)
{
	const struct rt_corr *c = f->c;
	struct box b = card(f, outer, "(b) Cost map with the DTW path");
	struct box in = inset(b, 70, 66, 90, 50);
	cairo_surface_t *img = NULL;
	double cmax;
	struct axes a;
	int r;

	cost_legend(f, b);
	if (!series_ok(&c->ref_norm) || !series_ok(&c->new_norm)) {
		no_data(f, in, "no cost map: a take has no samples");
		return 0;
	}
	a = cost_axes(c, in);
	r = cost_raster(c, (size_t)a.b.w, (size_t)a.b.h, &img, &cmax);
	if (r < 0)
		return r;
	/* Ticks first: their grid lines then sit under the raster, which
	 * hides them, and only the labels show. */
	xticks(f, &a, 6, 0, 1);
	yticks(f, &a, 6);
	paint_raster(f->cr, a.b, img);
	cairo_surface_destroy(img);
	frame_box(f, a.b);
	colour_bar(f, &a, cmax);
	xlabel(f, &a, "reference time (s)");
	ylabel(f, &a, 46, &COL_INK, "new take time (s)");
	cairo_save(f->cr);
	clip_box(f->cr, inset(a.b, -10, -10, -10, -10));
	draw_path(f, &a);
	draw_cost_marks(f, &a);
	cairo_restore(f->cr);
	return 0;
}

/* ======== (c) ΔE along the path ======== */
static double de_top(const struct rt_corr *c, double thr)
{
	double m = thr;

	for (size_t k = 0; k < c->n_path; k++)
		if (isfinite(c->path_delta_e[k]))
			m = fmax(m, c->path_delta_e[k]);
	return m * 1.12;
}

static void de_marks(struct fig *f, const struct axes *a)
{
	const struct rt_corr *c = f->c;
	struct lane lane = { 0 };
	char buf[24];

	/* The end points have no alternative path: ΔE = +inf, clipped. Drawn
	 * first, so a match's label near an end covers it. */
	font(f, FONT_SANS, 10, 0);
	set_rgb(f->cr, &COL_MUTED, 1);
	if (!isfinite(c->path_delta_e[0]))
		text_at(f, px(a, 0) + 4, a->b.y + 4, 0, 0, "∞ (path start)");
	if (c->n_path > 1 && !isfinite(c->path_delta_e[c->n_path - 1]))
		text_at(f, px(a, (double)c->n_path - 1) - 4, a->b.y + 4, 1, 0,
			"∞ (path end)");
	font(f, FONT_SANS, 11, 1);
	for (size_t k = 0; c->pairs && k < c->n_pairs; k++) {
		const struct rt_match *m = &c->pairs[k];
		double x, y;

		if (m->path_index >= c->n_path)
			continue;	/* not on this path: nowhere to mark */
		x = px(a, (double)m->path_index);
		y = py(a, fmin(c->path_delta_e[m->path_index], a->y1));
		set_rgb(f->cr, &COL_MATCH, 1);
		marker(f->cr, MK_DOT, x, y, 5);
		snprintf(buf, sizeof(buf), "#%zu", k + 1);
		if (lane_clear(f, &lane, x, y - 9, 0.5, 1, buf))
			text_pad(f, x, y - 9, 0.5, 1, buf, &COL_MATCH);
	}
}

static void de_threshold(struct fig *f, const struct axes *a)
{
	char buf[48];
	double y = py(a, f->thr);

	set_rgb(f->cr, &COL_UNM, 0.9);
	cairo_set_line_width(f->cr, 1.4);
	dashed(f->cr, 1);
	cairo_move_to(f->cr, a->b.x, y);
	cairo_line_to(f->cr, a->b.x + a->b.w, y);
	cairo_stroke(f->cr);
	dashed(f->cr, 0);
	snprintf(buf, sizeof(buf), "threshold ΔE = %g", f->thr);
	font(f, FONT_SANS, 11, 0);
	text_pad(f, a->b.x + a->b.w - 6, y - 5, 1, 1, buf, &COL_UNM);
}

static void de_legend(struct fig *f, struct box b)
{
	double x = b.x + 14, y = b.y + 44;

	font(f, FONT_SANS, 12, 0);
	legend(f, &x, y, &COL_DE, MK_LINE, "ΔE per path cell");
	legend(f, &x, y, &COL_UNM, MK_DASH, "threshold");
	legend(f, &x, y, &COL_MATCH, MK_DOT, "accepted impulse #k");
}

static void panel_de(struct fig *f, struct box outer)
{
	const struct rt_corr *c = f->c;
	struct box b = card(f, outer, "(c) ΔE along the path: cost of avoiding each cell");
	struct box in = inset(b, 72, 66, 20, 50);
	struct axes a;

	de_legend(f, b);
	if (!c->path_delta_e || c->n_path == 0) {
		no_data(f, in, "no DTW path");
		return;
	}
	a = (struct axes){ in, 0, (double)(c->n_path > 1 ? c->n_path - 1 : 1),
			   0, de_top(c, f->thr) };
	xticks(f, &a, 10, 0, 1);
	yticks(f, &a, 4);
	frame_box(f, a.b);
	xlabel(f, &a, "position along the DTW path (cells, start to end)");
	ylabel(f, &a, 48, &COL_INK, "ΔE (std units)");
	cairo_save(f->cr);
	clip_box(f->cr, a.b);
	set_rgb(f->cr, &COL_DE, 1);
	cairo_set_line_width(f->cr, 1.3);
	path_series(f->cr, &a, c->path_delta_e, c->n_path, 0, 1, a.y1);
	cairo_stroke(f->cr);
	cairo_restore(f->cr);
	de_threshold(f, &a);
	de_marks(f, &a);
}

/* ======== (d) curves ======== */

/* Blender draws a segment whose handles overlap in time with both handles
 * shortened by one factor (BKE_fcurve_correct_bezpart), so the curve stays
 * a function of time; do the same so the figure shows what the DCC shows.
 * The Bezier is in (frame, value), so cairo_curve_to on these control
 * points, through the affine axes map, is exact. */
static void bezier_controls(const struct rt_key *k0, const struct rt_key *k1,
			    double c1[2], double c2[2])
{
	double h1t = k0->t - k0->hr[0], h1v = k0->v - k0->hr[1];
	double h2t = k1->t - k1->hl[0], h2v = k1->v - k1->hl[1];
	double len = k1->t - k0->t, sum = fabs(h1t) + fabs(h2t);
	double fac = sum > len && sum > 0 ? len / sum : 1.0;

	c1[0] = k0->t - fac * h1t;
	c1[1] = k0->v - fac * h1v;
	c2[0] = k1->t - fac * h2t;
	c2[1] = k1->v - fac * h2v;
}

/* The segment k0 -> k1 by k0's interpolation. RT_INTERP_OTHER (easing
 * families) is drawn as its bezier handles: close, not exact. */
static void path_segment(cairo_t *cr, const struct axes *a,
			 const struct rt_key *k0, const struct rt_key *k1)
{
	double c1[2], c2[2];

	switch (k0->interp) {
	case RT_INTERP_CONSTANT:
		cairo_line_to(cr, px(a, k1->t), py(a, k0->v));
		cairo_line_to(cr, px(a, k1->t), py(a, k1->v));
		break;
	case RT_INTERP_LINEAR:
		cairo_line_to(cr, px(a, k1->t), py(a, k1->v));
		break;
	default:
		bezier_controls(k0, k1, c1, c2);
		cairo_curve_to(cr, px(a, c1[0]), py(a, c1[1]), px(a, c2[0]),
			       py(a, c2[1]), px(a, k1->t), py(a, k1->v));
		break;
	}
}

/* The whole curve across the axes, held constant before the first and after
 * the last key (Blender's default extrapolation). */
static void draw_curve(struct fig *f, const struct axes *a,
		       const struct rt_curve *c, const struct rgb *col,
		       double width, double key_r)
{
	cairo_t *cr = f->cr;

	if (!c->keys || c->n_keys == 0)
		return;
	cairo_move_to(cr, a->b.x, py(a, c->keys[0].v));
	cairo_line_to(cr, px(a, c->keys[0].t), py(a, c->keys[0].v));
	for (size_t i = 0; i + 1 < c->n_keys; i++)
		path_segment(cr, a, &c->keys[i], &c->keys[i + 1]);
	cairo_line_to(cr, a->b.x + a->b.w, py(a, c->keys[c->n_keys - 1].v));
	set_rgb(cr, col, 1);
	cairo_set_line_width(cr, width);
	cairo_stroke(cr);
	for (size_t i = 0; i < c->n_keys; i++)
		marker(cr, MK_DOT, px(a, c->keys[i].t), py(a, c->keys[i].v),
		       key_r);
}

/* Value range of a Bezier segment: sampled, since its control points can
 * lie far outside the curve (long handles) and would squash the strip. */
static void bezier_vrange(const struct rt_key *k0, const struct rt_key *k1,
			  double *lo, double *hi)
{
	double c1[2], c2[2];

	bezier_controls(k0, k1, c1, c2);
	for (int i = 1; i < 32; i++) {
		double u = i / 32.0, w = 1 - u;
		double v = w * w * w * k0->v + 3 * w * w * u * c1[1] +
			   3 * w * u * u * c2[1] + u * u * u * k1->v;

		*lo = fmin(*lo, v);
		*hi = fmax(*hi, v);
	}
}

/* Value range of a curve as drawn. */
static void curve_vrange(const struct rt_curve *c, double *lo, double *hi)
{
	for (size_t i = 0; c && c->keys && i < c->n_keys; i++) {
		const struct rt_key *k = &c->keys[i];

		*lo = fmin(*lo, k->v);
		*hi = fmax(*hi, k->v);
		if (i + 1 < c->n_keys && k->interp != RT_INTERP_CONSTANT &&
		    k->interp != RT_INTERP_LINEAR)
			bezier_vrange(k, &c->keys[i + 1], lo, hi);
	}
}

static void curve_trange(const struct rt_curve *c, double *lo, double *hi)
{
	if (c && c->keys && c->n_keys) {
		*lo = fmin(*lo, c->keys[0].t);
		*hi = fmax(*hi, c->keys[c->n_keys - 1].t);
	}
}

/* The after-retiming curve for before curve i: same name, else same index. */
static const struct rt_curve *after_of(const struct fig *f, size_t i)
{
	const struct rt_curveset *bs = f->in->before;
	const struct rt_curveset *as;

	if (!f->in->after)
		return NULL;
	as = &f->in->after->curves;
	for (size_t j = 0; as->curves && j < as->n; j++)
		if (as->curves[j].name && bs->curves[i].name &&
		    !strcmp(as->curves[j].name, bs->curves[i].name))
			return &as->curves[j];
	return as->curves && i < as->n ? &as->curves[i] : NULL;
}

/* 1 when the curve's value changes at all: a flat channel says nothing. */
static int curve_varies(const struct rt_curve *c)
{
	for (size_t i = 1; c->keys && i < c->n_keys; i++)
		if (c->keys[i].v != c->keys[0].v)
			return 1;
	return 0;
}

static int size_cmp(const void *a, const void *b)
{
	size_t x = *(const size_t *)a, y = *(const size_t *)b;

	return (x > y) - (x < y);
}

/* Which curves get a strip, at most max: retimed and varying first, then
 * retimed flat ones, then the rest; shown in their file order. */
static size_t pick_curves(const struct rt_curveset *s, size_t *idx,
			  size_t max)
{
	size_t n = 0;

	for (int rank = 0; rank < 4; rank++)
		for (size_t i = 0; s->curves && i < s->n && n < max; i++) {
			const struct rt_curve *c = &s->curves[i];
			int r = (c->retime ? 0 : 2) + !curve_varies(c);

			if (r == rank)
				idx[n++] = i;
		}
	qsort(idx, n, sizeof(*idx), size_cmp);
	return n;
}

/* Blender data paths made short: pose.bones["Ball"].location Z reads
 * "Ball: location Z". */
static void short_name(const char *name, char *buf, size_t n)
{
	const char *end = name ? strstr(name, "].") : NULL;

	if (!name) {
		snprintf(buf, n, "curve");
	} else if (!strncmp(name, "pose.bones[", 11) && end) {
		const char *b = name + 11;
		int len = (int)(end - b);

		if (len >= 2 && (*b == '"' || *b == '\'')) {
			b++;
			len -= 2;
		}
		snprintf(buf, n, "%.*s: %s", len, b, end + 2);
	} else {
		snprintf(buf, n, "%s", name);
	}
}

static double new_frame(const struct fig *f, double t_s)
{
	return f->in->new_frame_at_t0 + t_s * f->fps;
}

/* Frame range over the shown curves, before and after, and the impulses. */
static void curves_frange(const struct fig *f, const size_t *idx, size_t n,
			  double *lo, double *hi)
{
	*lo = INFINITY;
	*hi = -INFINITY;
	for (size_t s = 0; s < n; s++) {
		curve_trange(&f->in->before->curves[idx[s]], lo, hi);
		curve_trange(after_of(f, idx[s]), lo, hi);
	}
	for (size_t k = 0; f->c->pairs && k < f->c->n_pairs; k++) {
		*lo = fmin(*lo, new_frame(f, f->c->pairs[k].new_t_s));
		*hi = fmax(*hi, new_frame(f, f->c->pairs[k].new_t_s));
	}
	fix_range(lo, hi);
	pad_range(lo, hi, 0.03);
}

static const struct rt_key *key_at(const struct rt_curve *c, double t)
{
	for (size_t i = 0; c && c->keys && i < c->n_keys; i++)
		if (fabs(c->keys[i].t - t) < 1e-3)
			return &c->keys[i];
	return NULL;
}

/* Matched keys: ringed before and after, joined by an arrow showing how far
 * the warp moved them (values never change, so the arrow is level). */
static void draw_matched_keys(struct fig *f, const struct axes *a,
			      const struct rt_curve *bc,
			      const struct rt_curve *ac)
{
	const struct rt_retime_out *o = f->in->after;
	cairo_t *cr = f->cr;

	for (size_t j = 0; o && o->warp && j < o->n; j++) {
		const struct rt_key *kb = key_at(bc, o->warp[j].ref_f);
		const struct rt_key *ka = key_at(ac, o->warp[j].new_f);

		cairo_set_line_width(cr, 1.8);
		if (kb && ka && fabs(px(a, ka->t) - px(a, kb->t)) > 12) {
			double x0 = px(a, kb->t), x1 = px(a, ka->t);
			double y = py(a, ka->v), d = x1 > x0 ? -1 : 1;

			set_rgb(cr, &COL_MATCH, 0.6);
			cairo_set_line_width(cr, 1.3);
			cairo_move_to(cr, x0 - 6 * d, y);
			cairo_line_to(cr, x1 + 8 * d, y);
			cairo_stroke(cr);
			cairo_move_to(cr, x1 + 7 * d, y);
			cairo_line_to(cr, x1 + 13 * d, y - 4);
			cairo_line_to(cr, x1 + 13 * d, y + 4);
			cairo_close_path(cr);
			cairo_fill(cr);
		}
		set_rgb(cr, &COL_MATCH, 1);
		if (kb)
			marker(cr, MK_RING, px(a, kb->t), py(a, kb->v), 4.5);
		if (ka)
			marker(cr, MK_RING, px(a, ka->t), py(a, ka->v), 6);
	}
}

static void draw_strip(struct fig *f, struct axes *a, size_t ci, size_t s,
		       int bottom)
{
	const struct rt_curve *bc = &f->in->before->curves[ci];
	const struct rt_curve *ac = after_of(f, ci);
	const struct rgb *col = &CURVE_COLS[s % N_CURVE_COLS];
	double lo = INFINITY, hi = -INFINITY;
	char name[128];

	curve_vrange(bc, &lo, &hi);
	curve_vrange(ac, &lo, &hi);
	fix_range(&lo, &hi);
	pad_range(&lo, &hi, 0.1);
	a->y0 = lo;
	a->y1 = hi;
	xticks(f, a, 12, 0, bottom);
	yticks(f, a, a->b.h > 120 ? 4 : 3);
	frame_box(f, a->b);
	cairo_save(f->cr);
	clip_box(f->cr, a->b);
	draw_curve(f, a, bc, &COL_BEFORE, 1.2, 2.2);
	if (ac)
		draw_curve(f, a, ac, col, 2.2, 3.2);
	draw_matched_keys(f, a, bc, ac);
	cairo_restore(f->cr);
	short_name(bc->name, name, sizeof(name));
	font(f, FONT_SANS, 12, 1);
	text_pad(f, a->b.x + 8, a->b.y + 8, 0, 0, name, ac ? col : &COL_INK);
}

/* Vertical markers at the new take's impulse frames, across all strips. */
static void impulse_frames(struct fig *f, const struct axes *a, double top,
			   double bottom)
{
	struct lane lane = { 0 };
	char buf[24];

	for (size_t k = 0; f->c->pairs && k < f->c->n_pairs; k++) {
		double x = px(a, new_frame(f, f->c->pairs[k].new_t_s));

		if (x < a->b.x || x > a->b.x + a->b.w)
			continue;
		set_rgb(f->cr, &COL_MATCH, 0.55);
		cairo_set_line_width(f->cr, 1.2);
		dashed(f->cr, 1);
		vline(f->cr, x, top, bottom);
		dashed(f->cr, 0);
		snprintf(buf, sizeof(buf), "#%zu", k + 1);
		font(f, FONT_SANS, 11, 1);
		set_rgb(f->cr, &COL_MATCH, 1);
		if (lane_clear(f, &lane, x, top - 5, 0.5, 1, buf))
			text_at(f, x, top - 5, 0.5, 1, buf);
	}
}

static void curves_legend(struct fig *f, struct box b)
{
	double x = b.x + 14, y = b.y + 44;

	font(f, FONT_SANS, 12, 0);
	legend(f, &x, y, &COL_BEFORE, MK_THIN, "before");
	if (f->in->after)
		legend(f, &x, y, &CURVE_COLS[0], MK_LINE, "after retiming");
	legend(f, &x, y, &COL_INK, MK_DOT, "key");
	if (f->in->after)
		legend(f, &x, y, &COL_MATCH, MK_RING, "matched key, moved →");
	legend(f, &x, y, &COL_MATCH, MK_DASH, "new impulse #k");
}

static void panel_curves(struct fig *f, struct box outer)
{
	struct box b = card(f, outer, "(d) Animation curves, before and after retiming");
	struct box in = inset(b, 72, 84, 20, 50);
	size_t idx[MAX_STRIPS], max = (size_t)fmax(1, floor(in.h / 50));
	size_t n = pick_curves(f->in->before, idx, max < MAX_STRIPS ? max : MAX_STRIPS);
	double gap = 10, h, x0, x1;
	char buf[64];

	curves_legend(f, b);
	if (n == 0) {
		no_data(f, in, "no curves");
		return;
	}
	h = (in.h - gap * (double)(n - 1)) / (double)n;
	curves_frange(f, idx, n, &x0, &x1);
	for (size_t s = 0; s < n; s++) {
		struct axes a = { { in.x, in.y + (double)s * (h + gap), in.w, h },
				  x0, x1, 0, 1 };
		draw_strip(f, &a, idx[s], s, s + 1 == n);
		if (s + 1 == n) {
			impulse_frames(f, &a, in.y, in.y + in.h);
			snprintf(buf, sizeof(buf), "animation frame (at %.3g fps)",
				 f->fps);
			xlabel(f, &a, buf);
		}
	}
	if (f->in->before->n > n) {
		snprintf(buf, sizeof(buf), "+%zu more curves not shown",
			 f->in->before->n - n);
		font(f, FONT_SANS, 11, 0);
		set_rgb(f->cr, &COL_MUTED, 1);
		text_at(f, b.x + b.w - 14, b.y + 14, 1, 0, buf);
	}
}

/* ======== table of matches ======== */

/* A table row: cells right-aligned at the column edges xs[] (numbers line
 * up whatever the font), the first left-aligned. Returns the next row's y. */
static double table_cells(struct fig *f, double x, double y, const double *xs,
			  const char *const *cells, size_t n,
			  const struct rgb *col)
{
	set_rgb(f->cr, col, 1);
	for (size_t i = 0; i < n; i++)
		text_at(f, x + xs[i], y, i ? 1 : 0, 0, cells[i]);
	return y + 17;
}

static double table_line(struct fig *f, double x, double y, const char *s,
			 const struct rgb *col)
{
	set_rgb(f->cr, col, 1);
	text_at(f, x, y, 0, 0, s);
	return y + 17;
}

static double table_heading(struct fig *f, double x, double y, const char *s)
{
	font(f, FONT_SANS, 13, 1);
	return table_line(f, x, y + 6, s, &COL_INK) + 4;
}

/* Match columns: seconds and animation frames with curves, seconds only
 * without (no frame rate to convert with). */
static const double PAIR_COLS[] = { 0, 92, 150, 240, 298, 380, 450 };
static const double PAIR_COLS_S[] = { 0, 110, 230, 350, 450 };

static double table_pair_row(struct fig *f, double x, double y, size_t k)
{
	const struct rt_match *m = &f->c->pairs[k];
	double rf = f->in->ref_frame_at_t0 + m->ref_t_s * f->fps;
	double nf = f->in->new_frame_at_t0 + m->new_t_s * f->fps;
	char s[7][32];
	const char *cells[7];

	snprintf(s[0], 32, "#%zu", k + 1);
	snprintf(s[1], 32, "%.3f", m->ref_t_s);
	snprintf(s[2], 32, "%.1f", rf);
	snprintf(s[3], 32, "%.3f", m->new_t_s);
	snprintf(s[4], 32, "%.1f", nf);
	snprintf(s[5], 32, "%+.1f", nf - rf);
	snprintf(s[6], 32, "%.2f%s", m->delta_e, m->rescued ? "*" : "");
	if (f->fps > 0) {
		for (int i = 0; i < 7; i++)
			cells[i] = s[i];
		return table_cells(f, x, y, PAIR_COLS, cells, 7, &COL_MATCH);
	}
	snprintf(s[5], 32, "%+.3f", m->new_t_s - m->ref_t_s);
	cells[0] = s[0];
	cells[1] = s[1];
	cells[2] = s[3];
	cells[3] = s[5];
	cells[4] = s[6];
	return table_cells(f, x, y, PAIR_COLS_S, cells, 5, &COL_MATCH);
}

static double table_pairs(struct fig *f, double x, double y, double bottom)
{
	static const char *const head[] = { "", "ref (s)", "frame", "new (s)",
					    "frame", "shift (f)", "ΔE" };
	static const char *const head_s[] = { "", "ref (s)", "new (s)",
					      "shift (s)", "ΔE" };
	const struct rt_corr *c = f->c;
	char line[64];

	font(f, FONT_SANS, 11.5, 1);
	if (f->fps > 0)
		y = table_cells(f, x, y, PAIR_COLS, head, 7, &COL_MUTED);
	else
		y = table_cells(f, x, y, PAIR_COLS_S, head_s, 5, &COL_MUTED);
	font(f, FONT_SANS, 11.5, 0);
	for (size_t k = 0; c->pairs && k < c->n_pairs; k++) {
		if (y > bottom && k + 1 < c->n_pairs) {
			snprintf(line, sizeof(line), "… %zu more",
				 c->n_pairs - k);
			return table_line(f, x, y, line, &COL_MUTED);
		}
		y = table_pair_row(f, x, y, k);
	}
	if (!c->pairs || !c->n_pairs)
		y = table_line(f, x, y, "none: no passage passed the tests",
			       &COL_MUTED);
	return y;
}

static const double WARP_COLS[] = { 0, 110, 200, 290, 370, 450 };

/* The warp after snapping, with the tangent scales: what the animator's
 * keys went through. */
static double table_warp(struct fig *f, double x, double y, double bottom)
{
	static const char *const head[] = { "", "ref frame", "new frame",
					    "on a key", "λ−", "λ+" };
	const struct rt_retime_out *o = f->in->after;
	char s[6][32];
	const char *cells[6];

	font(f, FONT_SANS, 11.5, 1);
	y = table_cells(f, x, y, WARP_COLS, head, 6, &COL_MUTED);
	font(f, FONT_SANS, 11.5, 0);
	for (size_t j = 0; j < o->n && y <= bottom; j++) {
		snprintf(s[0], 32, "%zu", j + 1);
		snprintf(s[1], 32, "%.1f", o->warp[j].ref_f);
		snprintf(s[2], 32, "%.1f", o->warp[j].new_f);
		snprintf(s[3], 32, "%s", o->snapped && o->snapped[j] ? "yes" : "no");
		snprintf(s[4], 32, "%.3f", o->lambda_left ? o->lambda_left[j] : 0);
		snprintf(s[5], 32, "%.3f", o->lambda_right ? o->lambda_right[j] : 0);
		for (int i = 0; i < 6; i++)
			cells[i] = s[i];
		if (!o->lambda_left || !o->lambda_right)
			cells[4] = cells[5] = "–";
		y = table_cells(f, x, y, WARP_COLS, cells, 6, &COL_INK);
	}
	return y;
}

static double table_unmatched(struct fig *f, double x, double y,
			      double bottom)
{
	const struct rt_corr *c = f->c;
	char act[96], line[200];

	font(f, FONT_SANS, 11.5, 0);
	for (size_t i = 0; c->unmatched && i < c->n_unmatched; i++) {
		const struct rt_unmatched *u = &c->unmatched[i];

		if (y > bottom)
			break;
		action_label(c, u, act, sizeof(act));
		if (isfinite(u->margin))
			snprintf(line, sizeof(line),
				 "%s impulse at %.3f s: %s (margin %.2f)",
				 take_name(u->take), u->t_s, act, u->margin);
		else
			snprintf(line, sizeof(line), "%s impulse at %.3f s: %s",
				 take_name(u->take), u->t_s, act);
		y = table_line(f, x, y, line, &COL_UNM);
	}
	return y;
}

/* The result's warnings (formats/result_json.h), as retimectl prints
 * them. */
static double table_warnings(struct fig *f, double x, double y,
			     double bottom)
{
	char w[8][RT_WARN_LEN];
	size_t n = rt_corr_warnings(f->c, w, 8);

	if (!n)
		return y;
	y = table_heading(f, x, y, "Warnings");
	font(f, FONT_SANS, 10.5, 0);
	for (size_t i = 0; i < n && y <= bottom; i++)
		y = table_line(f, x, y, w[i], &COL_UNM);
	return y;
}

static void table_footer(struct fig *f, double x, double y)
{
	const struct rt_corr *c = f->c;
	char line[200];

	snprintf(line, sizeof(line),
		 "DTW cost %.1f · %zu pass%s · %s · %zu × %zu samples",
		 c->dtw_cost, c->rounds, c->rounds == 1 ? "" : "es",
		 c->banded ? "banded grid" : "full grid", c->ref_norm.n,
		 c->new_norm.n);
	font(f, FONT_SANS, 11, 0);
	set_rgb(f->cr, &COL_MUTED, 1);
	text_at(f, x, y, 0, 1, line);
}

static void panel_table(struct fig *f, struct box outer)
{
	const struct rt_corr *c = f->c;
	struct box b = card(f, outer, "Matched impulses");
	double x = b.x + 16, y = b.y + 44, bottom = b.y + b.h - 34;
	int warp = f->in->after && f->in->after->warp && f->in->after->n;

	y = table_pairs(f, x, y, warp ? b.y + b.h * 0.45 : bottom - 60);
	y = table_heading(f, x, y, c->n_unmatched ? "Unmatched impulses"
						  : "No unmatched impulse");
	y = table_unmatched(f, x, y, warp ? b.y + b.h * 0.6 : bottom);
	y = table_warnings(f, x, y, warp ? b.y + b.h * 0.65 : bottom);
	if (warp) {
		y = table_heading(f, x, y, "Warp and tangent scales");
		table_warp(f, x, y, bottom);
	}
	table_footer(f, x, b.y + b.h - 14);
}

/* ======== figure ======== */
static void header(struct fig *f, struct box b)
{
	const struct rt_corr *c = f->c;
	char line[256];

	font(f, FONT_SANS, 20, 1);
	set_rgb(f->cr, &COL_INK, 1);
	text_at(f, b.x + 16, b.y + 16, 0, 0,
		f->in->title ? f->in->title : "retimed: impulse correspondence");
	snprintf(line, sizeof(line),
		 "%zu matched impulse%s, %zu unmatched  ·  reference %.2f s, "
		 "new take %.2f s at %.2f Hz",
		 c->n_pairs, c->n_pairs == 1 ? "" : "s", c->n_unmatched,
		 (double)c->ref_norm.n / srate(&c->ref_norm),
		 (double)c->new_norm.n / srate(&c->new_norm),
		 srate(&c->ref_norm));
	font(f, FONT_SANS, 13, 0);
	set_rgb(f->cr, &COL_MUTED, 1);
	text_at(f, b.x + 16, b.y + 46, 0, 0, line);
}

/* The cost map wants a square: the right column is as wide as it needs for
 * one of ~460 px with its tick labels and colour bar. */
static void layout_make(struct layout *L, int has_curves)
{
	const double W = RT_PLOT_WIDTH, H = RT_PLOT_HEIGHT, top = 68;
	const double lw = 960, rw = W - lw, cost_h = 600;

	L->has_curves = has_curves;
	L->head = (struct box){ 0, 0, W, top };
	if (has_curves) {
		L->sig = (struct box){ 0, top, lw, 410 };
		L->de = (struct box){ 0, top + 410, lw, 220 };
		L->curves = (struct box){ 0, top + 630, lw, H - top - 630 };
	} else {
		L->sig = (struct box){ 0, top, lw, 660 };
		L->de = (struct box){ 0, top + 660, lw, H - top - 660 };
	}
	L->cost = (struct box){ lw, top, rw, cost_h };
	L->table = (struct box){ lw, top + cost_h, rw, H - top - cost_h };
}

static double pick_fps(const struct rt_plot_input *in)
{
	if (in->before && in->before->fps > 0 && isfinite(in->before->fps))
		return in->before->fps;
	if (in->after && in->after->curves.fps > 0 &&
	    isfinite(in->after->curves.fps))
		return in->after->curves.fps;
	return in->before ? 60.0 : 0.0;
}

static int draw_figure(cairo_t *cr, const struct rt_plot_input *in)
{
	struct fig f = { cr, in, in->corr, 12, pick_fps(in),
			 in->delta_e_min > 0 ? in->delta_e_min : 2.0 };
	struct layout L;
	int r;

	layout_make(&L, in->before != NULL);
	cairo_set_source_rgb(cr, 1, 1, 1);
	cairo_paint(cr);
	cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
	header(&f, L.head);
	panel_signals(&f, L.sig);
	panel_de(&f, L.de);
	if (L.has_curves)
		panel_curves(&f, L.curves);
	r = panel_cost(&f, L.cost);
	panel_table(&f, L.table);
	return r;
}

/* ---- output ---- */
enum out_kind { OUT_NONE, OUT_PNG, OUT_SVG };

static enum out_kind out_kind(const char *path)
{
	const char *dot = strrchr(path, '.');
	const char *slash = strrchr(path, '/');

	if (!dot || (slash && dot < slash) || dot == path ||
	    (slash && dot == slash + 1))
		return OUT_NONE;
	if (!strcasecmp(dot, ".png"))
		return OUT_PNG;
	if (!strcasecmp(dot, ".svg"))
		return OUT_SVG;
	return OUT_NONE;
}

static int status_err(cairo_status_t s)
{
	if (s == CAIRO_STATUS_SUCCESS)
		return 0;
	return s == CAIRO_STATUS_NO_MEMORY ? -ENOMEM : -EIO;
}

/* Draws onto surface s, then finishes it (the SVG is written then). */
static int render(cairo_surface_t *s, const struct rt_plot_input *in)
{
	cairo_t *cr = cairo_create(s);
	int r = draw_figure(cr, in);

	if (!r)
		r = status_err(cairo_status(cr));
	cairo_destroy(cr);
	return r;
}

/* PNG: drawn in memory, written at the end; a failed write unlinks what it
 * may have left, an earlier failure leaves the path untouched. */
static int write_png(const char *path, const struct rt_plot_input *in)
{
	cairo_surface_t *s = cairo_image_surface_create(
		CAIRO_FORMAT_RGB24, RT_PLOT_WIDTH, RT_PLOT_HEIGHT);
	int r = cairo_surface_status(s) ? -ENOMEM : 0;

	if (!r)
		r = render(s, in);
	if (!r && cairo_surface_write_to_png(s, path) != CAIRO_STATUS_SUCCESS) {
		unlink(path);
		r = -EIO;
	}
	cairo_surface_destroy(s);
	return r;
}

/* SVG: cairo writes the file as it goes (it is truncated at creation), so
 * any failure after creation unlinks it. */
static int write_svg(const char *path, const struct rt_plot_input *in)
{
	cairo_surface_t *s = cairo_svg_surface_create(path, RT_PLOT_WIDTH,
						      RT_PLOT_HEIGHT);
	int r = cairo_surface_status(s) ? -EIO : 0;

	if (r) {
		cairo_surface_destroy(s);
		return r;
	}
	r = render(s, in);
	cairo_surface_finish(s);
	if (!r && cairo_surface_status(s) != CAIRO_STATUS_SUCCESS)
		r = -EIO;
	cairo_surface_destroy(s);
	if (r)
		unlink(path);
	return r;
}

int rt_plot_write(const char *path, const struct rt_plot_input *in)
{
	enum out_kind k;

	if (!path || !in || !in->corr)
		return -EINVAL;
	k = out_kind(path);
	if (k == OUT_NONE)
		return -EINVAL;
	return k == OUT_PNG ? write_png(path, in) : write_svg(path, in);
}
