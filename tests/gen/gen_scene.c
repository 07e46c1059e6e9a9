/* gen_scene.c: the desk-and-wall background (gen_scene.h).
 *
 * Layout: the wall and desk are per-pixel shaders over the whole frame;
 * objects are axis-aligned rounded rectangles in frame-height units, each
 * filled by its own shader (object-local u, v in [0, 1]) and blended with
 * an anti-aliased edge. Drawn back to front: wall, wall objects, desk,
 * desk objects. Costs: one pass for wall and desk (3 fbm octaves a pixel),
 * then each object's own box. */
#include <math.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "gen/gen_rng.h"
#include "gen/gen_scene.h"

struct obj;
typedef void (*shade_fn)(const struct obj *o, double u, double v,
			 double out[3], double *alpha);

struct obj {
	double		x0, y0, x1, y1;	/* frame-height units */
	double		radius;		/* corner rounding, same units */
	double		c1[3], c2[3];	/* main and accent colours */
	uint32_t	seed;
	double		px;		/* pixels per frame-height unit */
	shade_fn	shade;
};

/* Signed distance to a rounded box, negative inside (units of h). */
static double box_sdf(const struct obj *o, double x, double y)
{
	double hx = (o->x1 - o->x0) / 2, hy = (o->y1 - o->y0) / 2;
	double qx = fabs(x - (o->x0 + hx)) - hx + o->radius;
	double qy = fabs(y - (o->y0 + hy)) - hy + o->radius;
	double ox = fmax(qx, 0), oy = fmax(qy, 0);

	return sqrt(ox * ox + oy * oy) + fmin(fmax(qx, qy), 0) - o->radius;
}

static void paint(struct gen_image *im, const struct obj *o)
{
	double s = im->h, px = 1.0 / s;
	int xa = (int)floor(o->x0 * s) - 1, xb = (int)ceil(o->x1 * s) + 1;
	int ya = (int)floor(o->y0 * s) - 1, yb = (int)ceil(o->y1 * s) + 1;

	xa = xa < 0 ? 0 : xa;
	ya = ya < 0 ? 0 : ya;
	xb = xb > im->w ? im->w : xb;
	yb = yb > im->h ? im->h : yb;
	for (int y = ya; y < yb; y++) {
		for (int x = xa; x < xb; x++) {
			double fx = (x + 0.5) * px, fy = (y + 0.5) * px;
			double cov = 0.5 - box_sdf(o, fx, fy) * s, c[3], a = 1;

			if (cov <= 0)
				continue;
			o->shade(o, (fx - o->x0) / (o->x1 - o->x0),
				 (fy - o->y0) / (o->y1 - o->y0), c, &a);
			gen_blend(im, x, y, c, fmin(cov, 1.0) * a);
		}
	}
}

static void mix3(const double a[3], const double b[3], double t, double o[3])
{
	for (int i = 0; i < 3; i++)
		o[i] = a[i] + (b[i] - a[i]) * t;
}

static void scale3(double c[3], double k)
{
	for (int i = 0; i < 3; i++)
		c[i] *= k;
}

/* ---- object shaders ---- */

/* Monitor: bezel, then a dark screen with rows of bright "text" dashes. */
static void shade_monitor(const struct obj *o, double u, double v,
			  double out[3], double *alpha)
{
	double bez = 0.04;
	int row = (int)floor(v * 14), col = (int)floor(u * 12);
	double on = gen_hash2(col, row, o->seed);
	double inrow = fmod(v * 14, 1.0);

	(void)alpha;
	memcpy(out, o->c1, sizeof(double) * 3);
	if (u < bez || u > 1 - bez || v < bez * 1.6 || v > 1 - bez * 1.6)
		return;
	mix3(o->c1, o->c2, 0.25 + 0.1 * v, out);
	if (row % 2 == 0 && inrow > 0.2 && inrow < 0.8 && on > 0.35 &&
	    u < 0.2 + 0.8 * gen_hash2(row, 7, o->seed)) {
		double k = 0.55 + 0.45 * gen_hash2(col, row, o->seed + 1);
		mix3(out, o->c2, k, out);
	}
}

/* Poster or sticky note: a paper colour with a few coloured blocks. */
static void shade_poster(const struct obj *o, double u, double v,
			 double out[3], double *alpha)
{
	int bx = (int)floor(u * 3), by = (int)floor(v * 4);
	double h = gen_hash2(bx, by, o->seed);

	(void)alpha;
	memcpy(out, o->c1, sizeof(double) * 3);
	if (h > 0.55 && fmod(u * 3, 1) > 0.12 && fmod(v * 4, 1) > 0.12)
		mix3(o->c1, o->c2, 0.4 + h * 0.6, out);
	scale3(out, 0.92 + 0.1 * gen_fbm(u * 9, v * 9,
					 gen_octaves(9 / ((o->x1 - o->x0) * o->px), 2),
					 o->seed + 3));
}

/* Cylinder-like shading across u, for the cup and the bottle. */
static double cylinder(double u)
{
	double x = 2 * u - 1;

	return 0.72 + 0.28 * sqrt(fmax(0, 1 - x * x)) +
	       0.12 * exp(-pow((u - 0.3) / 0.06, 2));	/* highlight */
}

static void shade_cup(const struct obj *o, double u, double v,
		      double out[3], double *alpha)
{
	(void)alpha;
	memcpy(out, o->c1, sizeof(double) * 3);
	if (v > 0.35 && v < 0.65 && u > 0.25 && u < 0.75) {
		/* printed logo: a checker patch */
		int q = ((int)floor(u * 16) + (int)floor(v * 16)) & 1;
		mix3(o->c1, o->c2, q ? 0.9 : 0.3, out);
	}
	scale3(out, cylinder(u) * (v < 0.06 ? 0.8 : 1.0));
}

static void shade_bottle(const struct obj *o, double u, double v,
			 double out[3], double *alpha)
{
	memcpy(out, o->c1, sizeof(double) * 3);
	*alpha = 0.55;		/* plastic: the wall shows through */
	if (v > 0.45 && v < 0.7) {
		mix3(o->c1, o->c2, 1.0, out);
		*alpha = 1;
		if (fmod(u * 7 + v * 3, 1) < 0.3)
			scale3(out, 1.15);
	}
	scale3(out, cylinder(u));
}

/* A stack of books: horizontal bands, each its own colour and spine text. */
static void shade_books(const struct obj *o, double u, double v,
			double out[3], double *alpha)
{
	int band = (int)floor(v * 4);
	double h = gen_hash2(band, 1, o->seed), in = fmod(v * 4, 1);

	(void)alpha;
	mix3(o->c1, o->c2, h, out);
	if (in < 0.08 || in > 0.92)
		scale3(out, 0.55);
	else if (in > 0.4 && in < 0.6 && fmod(u * 20, 1) < 0.6 &&
		 gen_hash2((int)floor(u * 20), band, o->seed) > 0.4)
		scale3(out, 1.35);
}

static void shade_keyboard(const struct obj *o, double u, double v,
			   double out[3], double *alpha)
{
	double ku = fmod(u * 15, 1), kv = fmod(v * 5, 1);

	(void)alpha;
	memcpy(out, o->c1, sizeof(double) * 3);
	if (ku > 0.12 && ku < 0.9 && kv > 0.15 && kv < 0.85) {
		mix3(o->c1, o->c2, 0.35 + 0.2 * (1 - kv), out);
		if (gen_hash2((int)floor(u * 15), (int)floor(v * 5),
			      o->seed) > 0.7 && fabs(ku - 0.5) < 0.1 &&
		    fabs(kv - 0.5) < 0.1)
			mix3(out, o->c2, 1, out);	/* legend */
	}
}

/* ---- wall and desk ---- */

struct room {
	double	px;	/* pixels per frame-height unit */
	double	desk_y;
	double	wall[3], wood[3];
	double	lamp_x, lamp_y;
	uint32_t seed;
};

static void shade_wall(const struct room *r, double x, double y, double c[3])
{
	double d2 = pow(x - r->lamp_x, 2) + pow(y - r->lamp_y, 2);
	double b = 0.72 + 0.35 * exp(-d2 / 0.6);

	b *= 0.93 + 0.1 * gen_fbm(x * 6, y * 6, gen_octaves(6 / r->px, 2),
				  r->seed);
	b *= 0.97 + 0.05 * gen_fbm(x * 90, y * 90, gen_octaves(90 / r->px, 1),
				   r->seed + 5);
	b *= 1 - 0.25 * exp(-(r->desk_y - y) / 0.02);	/* contact shadow */
	memcpy(c, r->wall, sizeof(double) * 3);
	scale3(c, b);
}

static void shade_desk(const struct room *r, double x, double y, double c[3])
{
	double warp = 3.0 * gen_fbm(x * 1.5, y * 6, 3, r->seed + 11);
	/* grain stripes fade out where they would be finer than 3 pixels */
	double grain = 0.5 + 0.5 * sin((y * 35 + warp) * 2 * M_PI) *
				 gen_smoothstep(2.5, 4.0, r->px / 35);
	double b = 0.86 + 0.12 * grain;

	b *= 0.94 + 0.1 * gen_fbm(x * 40, y * 4, gen_octaves(40 / r->px, 2),
				  r->seed + 13);
	b *= 0.9 + 0.2 * (y - r->desk_y);	/* nearer is brighter */
	if (y - r->desk_y < 0.012)
		b *= 1.2;			/* the lit front edge */
	memcpy(c, r->wood, sizeof(double) * 3);
	scale3(c, b);
}

static void paint_room(struct gen_image *im, const struct room *r)
{
	for (int y = 0; y < im->h; y++) {
		double fy = (y + 0.5) / im->h;
		for (int x = 0; x < im->w; x++) {
			double fx = (x + 0.5) / im->h, c[3];
			uint8_t *p = im->rgb + ((size_t)y * im->w + x) * 3;

			if (fy < r->desk_y)
				shade_wall(r, fx, fy, c);
			else
				shade_desk(r, fx, fy, c);
			for (int i = 0; i < 3; i++)
				p[i] = gen_clamp8(c[i]);
		}
	}
}

static void pick(struct gen_rng *g, const double (*pal)[3], int n, double c[3])
{
	int i = (int)(gen_rng_unit(g) * n);

	for (int k = 0; k < 3; k++)
		c[k] = pal[i][k] * gen_rng_range(g, 0.9, 1.08);
}

static const double walls[][3] = {
	{ 196, 188, 170 }, { 150, 160, 172 }, { 212, 204, 190 }, { 120, 132, 138 },
};
static const double woods[][3] = {
	{ 205, 168, 118 }, { 222, 196, 156 }, { 170, 122, 80 },
};
static const double vivid[][3] = {
	{ 200, 40, 40 }, { 40, 90, 190 }, { 230, 190, 40 }, { 40, 150, 80 },
	{ 150, 60, 160 }, { 240, 120, 30 },
};

static void place(struct gen_image *im, struct gen_rng *g, struct obj *o,
		  double x, double y_bottom, double w, double h)
{
	o->x0 = x;
	o->x1 = x + w;
	o->y1 = y_bottom;
	o->y0 = y_bottom - h;
	o->seed = (uint32_t)gen_rng_next(g);
	o->px = im->h;
	paint(im, o);
}

static void paint_wall_objects(struct gen_image *im, struct gen_rng *g,
			       double desk_y, double aspect)
{
	struct obj mon = { .radius = 0.006, .c1 = { 28, 30, 36 },
			   .c2 = { 190, 210, 235 }, .shade = shade_monitor };
	struct obj stand = { .radius = 0.004, .c1 = { 38, 38, 42 },
			     .c2 = { 60, 60, 66 }, .shade = shade_poster };
	double mx = gen_rng_range(g, 0.25, 0.6) * aspect;

	for (int i = 0; i < 3; i++) {
		struct obj p = { .radius = 0.004, .shade = shade_poster };
		double w = gen_rng_range(g, 0.12, 0.3);

		p.c1[0] = p.c1[1] = p.c1[2] = gen_rng_range(g, 215, 245);
		pick(g, vivid, (int)RT_ARRAY_SIZE(vivid), p.c2);
		place(im, g, &p, gen_rng_range(g, 0, aspect - w),
		      gen_rng_range(g, 0.18, desk_y - 0.15), w,
		      w * gen_rng_range(g, 0.7, 1.4));
	}
	place(im, g, &stand, mx + 0.2, desk_y + 0.02, 0.06, 0.2);
	place(im, g, &mon, mx, desk_y - 0.14, 0.46, 0.3);
}

static void paint_desk_objects(struct gen_image *im, struct gen_rng *g,
			       double desk_y, double aspect)
{
	struct obj cup = { .radius = 0.01, .c1 = { 236, 234, 228 },
			   .shade = shade_cup };
	struct obj bottle = { .radius = 0.015, .c1 = { 190, 215, 230 },
			      .shade = shade_bottle };
	struct obj books = { .radius = 0.003, .shade = shade_books };
	struct obj kbd = { .radius = 0.01, .c1 = { 22, 22, 26 },
			   .c2 = { 120, 120, 130 }, .shade = shade_keyboard };

	pick(g, vivid, (int)RT_ARRAY_SIZE(vivid), cup.c2);
	pick(g, vivid, (int)RT_ARRAY_SIZE(vivid), bottle.c2);
	pick(g, vivid, (int)RT_ARRAY_SIZE(vivid), books.c1);
	pick(g, vivid, (int)RT_ARRAY_SIZE(vivid), books.c2);
	place(im, g, &kbd, gen_rng_range(g, 0.3, 0.5) * aspect,
	      desk_y + 0.16, 0.55, 0.09);
	place(im, g, &books, gen_rng_range(g, 0.0, 0.25) * aspect,
	      desk_y + 0.06, 0.3, 0.12);
	place(im, g, &cup, gen_rng_range(g, 0.05, 0.9) * aspect,
	      desk_y + 0.12, 0.13, 0.2);
	place(im, g, &bottle, gen_rng_range(g, 0.0, 0.95) * aspect,
	      desk_y + 0.1, 0.09, 0.42);
}

void gen_scene_render(struct gen_image *im, uint64_t seed,
		      double *ret_desk_y)
{
	struct gen_rng g;
	struct room r;
	double aspect = (double)im->w / im->h;

	gen_rng_seed(&g, seed ^ 0x5ce7e5ce7eULL);
	r.px = im->h;
	r.desk_y = gen_rng_range(&g, 0.56, 0.68);
	r.lamp_x = gen_rng_range(&g, 0, aspect);
	r.lamp_y = gen_rng_range(&g, 0, 0.4);
	r.seed = (uint32_t)gen_rng_next(&g);
	pick(&g, walls, (int)RT_ARRAY_SIZE(walls), r.wall);
	pick(&g, woods, (int)RT_ARRAY_SIZE(woods), r.wood);
	paint_room(im, &r);
	paint_wall_objects(im, &g, r.desk_y, aspect);
	paint_desk_objects(im, &g, r.desk_y, aspect);
	*ret_desk_y = r.desk_y;
}
