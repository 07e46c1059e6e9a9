/* gen_video.c: build/tests/gen-video, the synthetic gesture video
 * generator: renders a clip (gen_render.h) to a recorded take (.rtv,
 * capture/rtv.h) of MJPEG or YUYV frames stamped k / fps with sequence
 * numbers k, and writes its ground truth beside it (OUT.json):
 *
 *   { "fps": 60, "fps_num": 60, "fps_den": 1, "width": 320, "height": 180,
 *     "frames": 240, "format": "mjpeg", "hands": 1, "seed": 1,
 *     "truth": "...definition...",
 *     "impulses": [ { "t": 0.75, "frame": 45, "hand": "full",
 *                     "kind": "tap" }, ... ] }
 *
 * See gen_motion.h for what instant an impulse's frame is. Usage: --help.
 * Costs: the frames' rendering and encoding, ~2 ms a frame at 320x180,
 * ~40 ms at 720p, ~70 ms at 1080p; memory: two RGB frames and one encoded frame. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_err.h"
#include "capture/rtv.h"
#include "gen/gen_cli.h"
#include "gen/gen_out.h"
#include "gen/gen_render.h"

struct opts {
	struct gen_config cfg;
	const char	*impulses[2];	/* NULL: random */
	unsigned	kinds;		/* bit mask of enum gen_kind */
	double		min_gap;
	const char	*out;
	const char	*png_dir;
	int		png_every;
	int		scene_set;	/* --scene-seed given */
};

static void usage(FILE *f)
{
	fputs("usage: gen-video [options] -o OUT.rtv   (writes OUT.json too)\n"
	      "  --seed N            the take's randomness (gestures, noise) [1]\n"
	      "  --scene-seed N      the room and the hands' looks  [the seed]\n"
	      "  --size WxH          frame size, W even               [320x180]\n"
	      "  --fps F             60, 59.94, ...                   [60]\n"
	      "  --seconds S         duration                         [4]\n"
	      "  --hands 1|2         one hand (ROI full) or two (left, right) [1]\n"
	      "  --format mjpeg|yuyv                                  [mjpeg]\n"
	      "  --quality Q         JPEG quality                     [85]\n"
	      "  --impulses LIST     impulse times of hand 1 (the left one with\n"
	      "                      --hands 2): \"t[:kind],...\" seconds, kind\n"
	      "                      tap|snap|open; \"\" for none; default random\n"
	      "  --impulses-right LIST   the same for the right hand\n"
	      "  --kinds LIST        kinds drawn for random or unlabeled\n"
	      "                      impulses                         [tap,snap,open]\n"
	      "  --min-gap S         random impulses: smallest gap    [0.6]\n"
	      "  --noise SIGMA       sensor noise, 8-bit levels       [2]\n"
	      "  --flicker A         lamp flicker, relative amplitude [0.02]\n"
	      "  --exposure E        exposure / period (blur), 0 = none [0.5]\n"
	      "  --png DIR           also write frames as DIR/frame_NNNNN.png\n"
	      "  --png-every N       ... every Nth frame              [1]\n", f);
}

static int parse_kinds(const char *s, unsigned *ret)
{
	char buf[128], *save = NULL;
	unsigned mask = 0;

	if (snprintf(buf, sizeof(buf), "%s", s) >= (int)sizeof(buf))
		return -EINVAL;
	for (char *tok = strtok_r(buf, ",", &save); tok;
	     tok = strtok_r(NULL, ",", &save)) {
		enum gen_kind k;
		if (gen_kind_parse(tok, &k) < 0)
			return -EINVAL;
		mask |= 1u << k;
	}
	if (!mask)
		return -EINVAL;
	*ret = mask;
	return 0;
}

static int parse_size(const char *s, int *w, int *h)
{
	char tail;

	if (sscanf(s, "%dx%d%c", w, h, &tail) != 2 || *w < 64 || *h < 36 ||
	    *w > 4096 || *h > 4096 || *w % 2)
		return -EINVAL;
	return 0;
}

static int parse_opt(void *vo, int c, const char *arg)
{
	struct opts *o = vo;
	struct gen_config *g = &o->cfg;
	double v;
	int r = 0;

	switch (c) {
	case 's':
		r = gen_parse_num(arg, 0, 1e15, &v);
		g->seed = (uint64_t)v;
		return r;
	case 'c':
		r = gen_parse_num(arg, 0, 1e15, &v);
		g->scene_seed = (uint64_t)v;
		o->scene_set = 1;
		return r;
	case 'S':
		return parse_size(arg, &g->w, &g->h);
	case 'f':
		return gen_parse_num(arg, 1, 1000, &g->fps);
	case 't':
		return gen_parse_num(arg, 0.1, 36000, &g->seconds);
	case 'H':
		r = gen_parse_num(arg, 1, 2, &v);
		g->hands = (int)v;
		return r || v != g->hands ? -EINVAL : 0;
	case 'F':
		if (strcmp(arg, "mjpeg") && strcmp(arg, "yuyv"))
			return -EINVAL;
		g->fmt = strcmp(arg, "mjpeg") ? RT_PIX_YUYV : RT_PIX_MJPEG;
		return 0;
	case 'q':
		r = gen_parse_num(arg, 1, 100, &v);
		g->quality = (int)v;
		return r;
	case 'i':
	case 'I':
		o->impulses[c == 'I'] = arg;
		return 0;
	case 'k':
		return parse_kinds(arg, &o->kinds);
	case 'g':
		return gen_parse_num(arg, GEN_MIN_GAP_S, 3600, &o->min_gap);
	case 'n':
		return gen_parse_num(arg, 0, 64, &g->noise);
	case 'l':
		return gen_parse_num(arg, 0, 0.5, &g->flicker);
	case 'e':
		return gen_parse_num(arg, 0, 1, &g->exposure);
	case 'p':
		o->png_dir = arg;
		return 0;
	case 'P':
		r = gen_parse_num(arg, 1, 1e9, &v);
		o->png_every = (int)v;
		return r;
	case 'o':
		o->out = arg;
		return 0;
	}
	return -EINVAL;
}

static int parse_args(int argc, char **argv, struct opts *o)
{
	static const struct option lo[] = {
		{ "seed", 1, NULL, 's' }, { "scene-seed", 1, NULL, 'c' },
		{ "size", 1, NULL, 'S' },
		{ "fps", 1, NULL, 'f' }, { "seconds", 1, NULL, 't' },
		{ "hands", 1, NULL, 'H' }, { "format", 1, NULL, 'F' },
		{ "quality", 1, NULL, 'q' }, { "impulses", 1, NULL, 'i' },
		{ "impulses-right", 1, NULL, 'I' }, { "kinds", 1, NULL, 'k' },
		{ "min-gap", 1, NULL, 'g' }, { "noise", 1, NULL, 'n' },
		{ "flicker", 1, NULL, 'l' }, { "exposure", 1, NULL, 'e' },
		{ "png", 1, NULL, 'p' }, { "png-every", 1, NULL, 'P' },
		{ "help", 0, NULL, 'h' }, { NULL, 0, NULL, 0 },
	};
	int ind = gen_getopt(argc, argv, lo, "gen-video", parse_opt, usage, o);

	if (ind < 0)
		return ind;
	if (ind != argc || !o->out) {
		usage(stderr);
		return -EINVAL;
	}
	if (!o->scene_set)
		o->cfg.scene_seed = o->cfg.seed;
	if (o->impulses[1] && o->cfg.hands != 2) {
		fputs("gen-video: --impulses-right needs --hands 2\n", stderr);
		return -EINVAL;
	}
	return 0;
}

/* Draws a kind from the mask (for unlabeled explicit impulses). */
static enum gen_kind draw_kind(unsigned mask, struct gen_rng *rng)
{
	enum gen_kind pool[GEN_N_KINDS];
	int n = 0;

	for (int k = 0; k < GEN_N_KINDS; k++)
		if (mask & (1u << k))
			pool[n++] = (enum gen_kind)k;
	return pool[(int)(gen_rng_unit(rng) * n)];
}

/* "t[:kind],..." into gestures; times snap to the nearest frame. */
static int add_list(struct gen_track *tr, const char *list, double fps,
		    const struct opts *o, struct gen_rng *rng)
{
	char *buf = strdup(list), *save = NULL;
	int r = buf ? 0 : -ENOMEM;

	for (char *tok = buf ? strtok_r(buf, ",", &save) : NULL; tok && !r;
	     tok = strtok_r(NULL, ",", &save)) {
		char *colon = strchr(tok, ':');
		enum gen_kind k = draw_kind(o->kinds, rng);
		double t;
		if (colon)
			*colon = 0;
		if (gen_parse_num(tok, 0, o->cfg.seconds, &t) < 0 ||
		    (colon && gen_kind_parse(colon + 1, &k) < 0)) {
			fprintf(stderr, "gen-video: bad impulse '%s'\n", tok);
			r = -EINVAL;
		} else {
			r = gen_track_add(tr, llround(t * fps), k, rng);
		}
	}
	free(buf);
	return r;
}

static int add_gestures(struct gen_clip *c, const struct opts *o)
{
	struct gen_rng rng;
	int bad_track = 0, r;
	size_t bad = 0;

	gen_rng_seed(&rng, o->cfg.seed ^ 0x1e57ULL);
	for (int i = 0; i < c->n_tracks; i++) {
		r = o->impulses[i] ?
			add_list(&c->track[i], o->impulses[i], c->fps, o, &rng) :
			gen_track_random(&c->track[i], c->fps, o->cfg.seconds,
					 o->min_gap, o->kinds, &rng);
		if (r < 0)
			return r;
	}
	r = gen_clip_plan(c, &bad_track, &bad);
	if (r < 0)
		fprintf(stderr, "gen-video: %s impulse at %.3f s is too close to "
			"the previous one or the start (needs %.2f s)\n",
			gen_side_name(c->track[bad_track].side),
			c->track[bad_track].g[bad].frame / c->fps, GEN_MIN_GAP_S);
	return r;
}

/* ---- ground truth ---- */

struct imp {
	int64_t		frame;
	enum gen_side	side;
	enum gen_kind	kind;
};

static int cmp_imp(const void *a, const void *b)
{
	const struct imp *x = a, *y = b;

	if (x->frame != y->frame)
		return (x->frame > y->frame) - (x->frame < y->frame);
	return (x->side > y->side) - (x->side < y->side);
}

static const char truth_text[] =
	"frame K (t = K / fps, the frame's end-of-exposure timestamp) is the "
	"instant a fast motion stops dead: speed grows over the wind-up and "
	"drops to zero at t_K, so the time derivative of the mean flow peaks "
	"there; in the sampled signal, on the flow pair (K-1,K) or (K,K+1)";

static void write_impulses(FILE *f, const struct gen_clip *c)
{
	struct imp all[2 * GEN_MAX_GESTURES];
	size_t n = 0;

	for (int i = 0; i < c->n_tracks; i++)
		for (size_t j = 0; j < c->track[i].n; j++)
			all[n++] = (struct imp){ c->track[i].g[j].frame,
						 c->track[i].side,
						 c->track[i].g[j].kind };
	qsort(all, n, sizeof(all[0]), cmp_imp);
	for (size_t i = 0; i < n; i++)
		fprintf(f, "%s\n  {\"t\": %.6f, \"frame\": %lld, \"hand\": \"%s\", "
			"\"kind\": \"%s\"}", i ? "," : "",
			all[i].frame / c->fps, (long long)all[i].frame,
			gen_side_name(all[i].side), gen_kind_name(all[i].kind));
}

static int write_json(const char *path, const struct gen_clip *c)
{
	FILE *f = fopen(path, "w");
	int r;

	if (!f)
		return -errno;
	fprintf(f, "{\"fps\": %.10g, \"fps_num\": %u, \"fps_den\": %u, "
		"\"width\": %d, \"height\": %d, \"frames\": %llu,\n"
		" \"format\": \"%s\", \"hands\": %d, \"seed\": %llu, "
		"\"scene_seed\": %llu, "
		"\"noise\": %g, \"flicker\": %g, \"exposure\": %g,\n"
		" \"truth\": \"%s\",\n \"impulses\": [",
		c->fps, c->fps_num, c->fps_den, c->cfg.w, c->cfg.h,
		(unsigned long long)c->n_frames, rt_pixfmt_name(c->cfg.fmt),
		c->cfg.hands, (unsigned long long)c->cfg.seed,
		(unsigned long long)c->cfg.scene_seed, c->cfg.noise,
		c->cfg.flicker, c->cfg.exposure, truth_text);
	write_impulses(f, c);
	fputs("\n]}\n", f);
	r = ferror(f) ? -EIO : 0;
	if (fclose(f) != 0 && !r)
		r = -errno;
	return r;
}

/* ---- frames ---- */

static int write_preview(const struct opts *o, const struct gen_clip *c,
			 uint64_t k)
{
	char path[4096];

	if (!o->png_dir || k % (uint64_t)o->png_every)
		return 0;
	snprintf(path, sizeof(path), "%s/frame_%05llu.png", o->png_dir,
		 (unsigned long long)k);
	return gen_write_png(path, c->frame.rgb, c->frame.w, c->frame.h);
}

static int write_frames(struct gen_clip *c, const struct opts *o,
			rt_rtv_writer *w, struct gen_enc *enc)
{
	for (uint64_t k = 0; k < c->n_frames; k++) {
		struct rt_frame fr = { 0 };
		int r;

		gen_clip_render(c, k);
		if ((r = write_preview(o, c, k)) < 0)
			return r;
		r = gen_enc_rgb(enc, c->frame.rgb, &fr.data, &fr.size);
		if (r < 0)
			return r;
		fr.width = (uint32_t)c->cfg.w;
		fr.height = (uint32_t)c->cfg.h;
		fr.stride = c->cfg.fmt == RT_PIX_YUYV ? 2 * fr.width : 0;
		fr.fmt = c->cfg.fmt;
		fr.ts_us = gen_frame_ts_us(k, c->fps_num, c->fps_den);
		fr.sequence = (uint32_t)k;
		if ((r = rt_rtv_append(w, &fr)) < 0)
			return r;
	}
	return 0;
}

static int write_take(struct gen_clip *c, const struct opts *o)
{
	struct rt_rtv_header h = { .fmt = c->cfg.fmt,
				   .width = (uint32_t)c->cfg.w,
				   .height = (uint32_t)c->cfg.h,
				   .fps_num = c->fps_num,
				   .fps_den = c->fps_den };
	struct gen_enc enc;
	rt_rtv_writer *w = NULL;
	int r = gen_enc_init(&enc, c->cfg.fmt, c->cfg.w, c->cfg.h,
			     c->cfg.quality);

	if (r == 0)
		r = rt_rtv_create(o->out, &h, &w);
	if (r == 0)
		r = write_frames(c, o, w, &enc);
	if (w && r == 0)
		r = rt_rtv_finish(w);
	else if (w)
		rt_rtv_abort(w);
	gen_enc_free(&enc);
	return r;
}

static void json_path(const char *out, char *buf, size_t n)
{
	size_t len = strlen(out);

	if (len > 4 && strcmp(out + len - 4, ".rtv") == 0)
		len -= 4;
	snprintf(buf, n, "%.*s.json", (int)len, out);
}

int main(int argc, char **argv)
{
	struct opts o = { .kinds = 7, .min_gap = 0.6, .png_every = 1 };
	struct gen_clip clip;
	char jpath[4096];
	int r;

	gen_config_default(&o.cfg);
	if (parse_args(argc, argv, &o) < 0)
		return 2;
	if ((r = gen_clip_init(&clip, &o.cfg)) < 0) {
		fprintf(stderr, "gen-video: %s\n", rt_strerror(r));
		return 2;
	}
	r = add_gestures(&clip, &o);
	if (r == 0 && (r = write_take(&clip, &o)) < 0)
		fprintf(stderr, "gen-video: %s: %s\n", o.out, rt_strerror(r));
	json_path(o.out, jpath, sizeof(jpath));
	if (r == 0 && (r = write_json(jpath, &clip)) < 0)
		fprintf(stderr, "gen-video: %s: %s\n", jpath, rt_strerror(r));
	gen_clip_free(&clip);
	return r < 0 ? 1 : 0;
}
