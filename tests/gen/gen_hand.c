/* gen_hand.c: the hand shape, its texture and its blurred rendering
 * (gen_hand.h).
 *
 * Layout: per pose a struct geom (the six capsules in hand units and the
 * screen transform) is built once; per pixel, hand_eval() maps the pixel to
 * hand units, takes the union of the palm box and the capsules, and shades
 * the nearest part. Costs per pixel and sub-sample: 7 distance functions,
 * then (inside only) 3 noise lookups. */
#include <math.h>
#include <string.h>

#include "gen/gen_hand.h"
#include "gen/gen_rng.h"

enum { N_FINGERS = 4, THUMB = 4, ARM = 5, N_SEGS = 6, PALM = 6 };

struct seg {
	double	bx, by;		/* base */
	double	dx, dy;		/* unit direction */
	double	len;		/* current length */
	double	full;		/* length when fully open (texture scale) */
	double	r;
};

struct geom {
	struct seg	s[N_SEGS];
	double		ca, sa, inv, cx, cy, scale;
	int		mirror;
};

/* Right hand, palm towards the camera: thumb on -x, index next to it. */
static const double finger_x[N_FINGERS] = { -0.33, -0.11, 0.11, 0.33 };
static const double finger_len[N_FINGERS] = { 0.95, 1.05, 0.98, 0.78 };
static const double finger_r[N_FINGERS] = { 0.105, 0.115, 0.11, 0.095 };
static const double finger_fan[N_FINGERS] = { -0.20, -0.05, 0.10, 0.26 };

static void set_seg(struct seg *g, double bx, double by, double ang,
		    double len, double full, double r)
{
	g->bx = bx;
	g->by = by;
	g->dx = sin(ang);
	g->dy = cos(ang);
	g->len = len;
	g->full = full;
	g->r = r;
}

static void geom_build(const struct gen_pose *p, struct geom *g)
{
	double sp = p->spread < 0 ? 0 : p->spread > 1 ? 1 : p->spread;
	double lf = 0.32 + 0.68 * sp, fan = 0.2 + 0.8 * sp;

	for (int i = 0; i < N_FINGERS; i++)
		set_seg(&g->s[i], finger_x[i], 0.42, finger_fan[i] * fan,
			finger_len[i] * lf, finger_len[i], finger_r[i]);
	set_seg(&g->s[THUMB], -0.38, -0.12, -(0.35 + 0.65 * sp),
		0.62 * (0.6 + 0.4 * sp), 0.62, 0.14);
	set_seg(&g->s[ARM], 0, -0.3, M_PI, 9.0, 9.0, 0.40);
	g->ca = cos(p->angle);
	g->sa = sin(p->angle);
	g->inv = 1.0 / p->scale;
	g->scale = p->scale;
	g->cx = p->cx;
	g->cy = p->cy;
	g->mirror = p->mirror < 0 ? -1 : 1;
}

/* Screen pixel (x right, y down) to hand units (x across, y up). */
static void to_hand(const struct geom *g, double px, double py,
		    double *lx, double *ly)
{
	double X = px - g->cx, Y = g->cy - py;

	*lx = (X * g->ca + Y * g->sa) * g->inv * g->mirror;
	*ly = (-X * g->sa + Y * g->ca) * g->inv;
}

static void to_screen(const struct geom *g, double lx, double ly,
		      double *px, double *py)
{
	double X = lx * g->mirror * g->scale, Y = ly * g->scale;

	*px = g->cx + X * g->ca - Y * g->sa;
	*py = g->cy - (X * g->sa + Y * g->ca);
}

/* Capsule distance; *t along the segment (0..len), *across signed. */
static double seg_sdf(const struct seg *s, double x, double y, double *t,
		      double *across)
{
	double qx = x - s->bx, qy = y - s->by;
	double a = qx * s->dx + qy * s->dy;

	a = a < 0 ? 0 : a > s->len ? s->len : a;
	*t = a;
	*across = qx * s->dy - qy * s->dx;
	qx -= a * s->dx;
	qy -= a * s->dy;
	return sqrt(qx * qx + qy * qy) - s->r;
}

static double palm_sdf(double x, double y)
{
	double qx = fabs(x) - 0.5 + 0.2, qy = fabs(y) - 0.55 + 0.2;

	double ox = qx > 0 ? qx : 0, oy = qy > 0 ? qy : 0;

	return sqrt(ox * ox + oy * oy) + (qx > qy ? (qx < 0 ? qx : 0) : (qy < 0 ? qy : 0)) - 0.2;
}

static void mul3(double c[3], double k)
{
	c[0] *= k;
	c[1] *= k;
	c[2] *= k;
}

static void tint(double c[3], const double to[3], double k)
{
	for (int i = 0; i < 3; i++)
		c[i] += (to[i] - c[i]) * k;
}

/* Skin along a finger or thumb: stretched with its length (texture
 * coordinate = fraction of the current length times the full length). */
static void shade_finger(const struct gen_skin *sk, const struct seg *s,
			 int id, double t, double across, double scale,
			 double c[3])
{
	static const double nail[3] = { 246, 208, 200 };
	double u = s->len > 0 ? t / s->len : 0, v = u * s->full;
	double k = 0.86 + 0.28 * gen_fbm(across * 6 + id * 3.1, v * 6,
					 gen_octaves(6 / scale, 3), sk->seed);
	double crease = fmax(0.03, 1.2 / scale);	/* at least ~1 pixel */

	memcpy(c, sk->tone, sizeof(double) * 3);
	for (int j = 1; j <= 2; j++) {
		double cu = j == 1 ? 0.45 : 0.72;
		k *= 1 - 0.35 * exp(-pow((u - cu) * s->full / crease, 2));
	}
	mul3(c, k);
	if (u > 0.82 && fabs(across) < 0.6 * s->r)
		tint(c, nail, 0.55);
}

static void shade_palm(const struct gen_skin *sk, double x, double y,
		       double scale, double c[3])
{
	double k = 0.86 + 0.28 * gen_fbm(x * 5, y * 5, gen_octaves(5 / scale, 3),
					 sk->seed + 17);
	double l1 = y - (0.12 + 0.35 * x * x), l2 = y + 0.1 + 0.3 * x;
	double w = pow(fmax(0.02, 1.0 / scale), 2);	/* line width^2 */

	k *= 1 - 0.3 * exp(-l1 * l1 / (2 * w)) - 0.25 * exp(-l2 * l2 / (1.5 * w));
	memcpy(c, sk->tone, sizeof(double) * 3);
	mul3(c, k);
}

static void shade_arm(const struct gen_skin *sk, double t, double across,
		      double scale, double c[3])
{
	/* the weave only where its threads are 3 pixels or more */
	double weave = scale / 11 >= 3 ? 0.06 : 0;

	if (t < 1.2) {
		shade_palm(sk, across, -t, scale, c);
		return;
	}
	memcpy(c, sk->sleeve, sizeof(double) * 3);
	mul3(c, (0.75 + 0.35 * gen_fbm(across * 2, t * 1.5,
				       gen_octaves(2 / scale, 3), sk->seed + 29)) *
		(1 + (sin(across * 70) * sin(t * 70) > 0 ? weave : -weave)));
}

/* Quick rejection, before the distance functions: beyond the fingertips
 * and thumb, or below the palm and beside the forearm (most of the
 * bounding box). Margins include the anti-aliasing pixel. */
static int outside(const struct geom *g, double x, double y)
{
	double m = 1.0 / g->scale;

	if (fabs(x) > 1.15 + m || y > 1.75 + m)
		return 1;
	return y < -0.6 - m && fabs(x) > 0.40 + m;
}

/* Colour and coverage of the hand at a pixel centre; 0 coverage outside. */
static double hand_eval(const struct gen_skin *sk, const struct geom *g,
			double px, double py, double c[3])
{
	double x, y, best, t = 0, ac = 0, bt = 0, ba = 0;
	int owner = PALM;

	to_hand(g, px, py, &x, &y);
	if (outside(g, x, y))
		return 0;
	best = palm_sdf(x, y);
	for (int i = 0; i < N_SEGS; i++) {
		double d = seg_sdf(&g->s[i], x, y, &t, &ac);
		if (d < best) {
			best = d;
			owner = i;
			bt = t;
			ba = ac;
		}
	}
	if (0.5 - best * g->scale <= 0)
		return 0;
	if (owner == PALM)
		shade_palm(sk, x, y, g->scale, c);
	else if (owner == ARM)
		shade_arm(sk, bt, ba, g->scale, c);
	else
		shade_finger(sk, &g->s[owner], owner, bt, ba, g->scale, c);
	/* darker towards each part's own edge: fingers stay apart visually */
	mul3(c, (0.68 + 0.32 * gen_smoothstep(0, 0.09, -best)) *
		(1 + 0.08 * y / 2 - 0.06 * x));
	return fmin(0.5 - best * g->scale, 1.0);
}

/* Screen bounding box of the hand, clipped to the image. */
static void hand_bbox(const struct geom *g, const struct gen_image *im,
		      int box[4])
{
	static const double cx[4] = { -1.1, 1.1, -1.1, 1.1 };
	static const double cy[4] = { 1.8, 1.8, -9.5, -9.5 };
	double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;

	for (int i = 0; i < 4; i++) {
		double px, py;
		to_screen(g, cx[i], cy[i], &px, &py);
		x0 = fmin(x0, px);
		x1 = fmax(x1, px);
		y0 = fmin(y0, py);
		y1 = fmax(y1, py);
	}
	box[0] = (int)fmax(0, floor(x0));
	box[1] = (int)fmax(0, floor(y0));
	box[2] = (int)fmin(im->w, ceil(x1) + 1);
	box[3] = (int)fmin(im->h, ceil(y1) + 1);
}

static void render_pixel(struct gen_image *im, const struct gen_skin *s,
			 const struct geom *g, int n, int x, int y)
{
	double acc[3] = { 0, 0, 0 }, a = 0, c[3];

	for (int j = 0; j < n; j++) {
		double cov = hand_eval(s, &g[j], x + 0.5, y + 0.5, c);
		for (int i = 0; i < 3; i++)
			acc[i] += cov * c[i];
		a += cov;
	}
	if (a <= 0)
		return;
	for (int i = 0; i < 3; i++)
		acc[i] /= a;
	gen_blend(im, x, y, acc, a / n);
}

#define MAX_SUB 16

void gen_hand_render(struct gen_image *im, const struct gen_skin *s,
		     const struct gen_pose *poses, int n)
{
	struct geom g[MAX_SUB];
	int box[4] = { im->w, im->h, 0, 0 };

	n = n < 1 ? 1 : n > MAX_SUB ? MAX_SUB : n;
	for (int j = 0; j < n; j++) {
		int b[4];
		geom_build(&poses[j], &g[j]);
		hand_bbox(&g[j], im, b);
		box[0] = b[0] < box[0] ? b[0] : box[0];
		box[1] = b[1] < box[1] ? b[1] : box[1];
		box[2] = b[2] > box[2] ? b[2] : box[2];
		box[3] = b[3] > box[3] ? b[3] : box[3];
	}
	for (int y = box[1]; y < box[3]; y++)
		for (int x = box[0]; x < box[2]; x++)
			render_pixel(im, s, g, n, x, y);
}

double gen_pose_distance(const struct gen_pose *a, const struct gen_pose *b)
{
	struct geom ga, gb;
	double worst = 0;

	geom_build(a, &ga);
	geom_build(b, &gb);
	for (int i = 0; i <= N_SEGS; i++) {
		/* segment tips, and the palm centre (i == N_SEGS) */
		double lxa = 0, lya = 0, lxb = 0, lyb = 0, xa, ya, xb, yb;
		if (i < ARM) {
			lxa = ga.s[i].bx + ga.s[i].dx * ga.s[i].len;
			lya = ga.s[i].by + ga.s[i].dy * ga.s[i].len;
			lxb = gb.s[i].bx + gb.s[i].dx * gb.s[i].len;
			lyb = gb.s[i].by + gb.s[i].dy * gb.s[i].len;
		}
		to_screen(&ga, lxa, lya, &xa, &ya);
		to_screen(&gb, lxb, lyb, &xb, &yb);
		worst = fmax(worst, hypot(xa - xb, ya - yb));
	}
	return worst;
}

void gen_skin_draw(struct gen_skin *s, uint64_t seed)
{
	static const double tones[][3] = {
		{ 232, 186, 158 }, { 214, 164, 128 }, { 176, 124, 92 },
		{ 240, 200, 176 }, { 128, 86, 62 },
	};
	static const double sleeves[][3] = {
		{ 40, 60, 110 }, { 60, 60, 64 }, { 150, 40, 40 }, { 200, 200, 196 },
	};
	struct gen_rng g;

	gen_rng_seed(&g, seed ^ 0x5a11dULL);
	memcpy(s->tone, tones[gen_rng_next(&g) % 5], sizeof(s->tone));
	memcpy(s->sleeve, sleeves[gen_rng_next(&g) % 4], sizeof(s->sleeve));
	s->seed = (uint32_t)gen_rng_next(&g);
}
