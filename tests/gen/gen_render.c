/* gen_render.c: clip setup and frame rendering (gen_render.h).
 *
 * Layout: the background is drawn once; a frame is a copy of it, then
 * each hand averaged over its exposure sub-samples (one per 2 pixels of
 * motion, at most 8), then one pass applying the frame's gain (flicker)
 * and per-pixel noise (a sum of two uniform draws, triangular: close
 * enough to a sensor's, one 64-bit draw a pixel instead of three
 * Box-Muller Gaussians). Noise is reseeded per frame from
 * (seed, k), which keeps frames independent of rendering order. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "gen/gen_out.h"
#include "gen/gen_render.h"
#include "gen/gen_scene.h"

#define MAX_SUB 8

void gen_config_default(struct gen_config *c)
{
	memset(c, 0, sizeof(*c));
	c->seed = 1;
	c->scene_seed = 1;
	c->w = 320;
	c->h = 180;
	c->fps = 60;
	c->seconds = 4;
	c->hands = 1;
	c->fmt = RT_PIX_MJPEG;
	c->quality = 85;
	c->noise = 2.0;
	c->flicker = 0.02;
	c->exposure = 0.5;
}

int gen_clip_init(struct gen_clip *c, const struct gen_config *cfg)
{
	struct gen_rng g;
	int r;

	memset(c, 0, sizeof(*c));
	if (cfg->hands < 1 || cfg->hands > 2 || cfg->seconds <= 0 ||
	    cfg->exposure < 0 || cfg->exposure > 1 || cfg->noise < 0 ||
	    cfg->flicker < 0 || cfg->flicker > 0.5)
		return -EINVAL;
	r = gen_fps_fraction(cfg->fps, &c->fps_num, &c->fps_den);
	if (r < 0)
		return r;
	c->cfg = *cfg;
	c->fps = (double)c->fps_num / c->fps_den;
	c->n_frames = (uint64_t)llround(cfg->seconds * c->fps);
	if ((r = gen_image_alloc(&c->bg, cfg->w, cfg->h)) < 0 ||
	    (r = gen_image_alloc(&c->frame, cfg->w, cfg->h)) < 0) {
		gen_clip_free(c);
		return r;
	}
	gen_scene_render(&c->bg, cfg->scene_seed, &c->desk_y);
	gen_rng_seed(&g, cfg->scene_seed ^ 0x4a9d5ULL);
	c->n_tracks = cfg->hands;
	for (int i = 0; i < c->n_tracks; i++) {
		enum gen_side side = cfg->hands == 1 ? GEN_FULL :
				     i == 0 ? GEN_LEFT : GEN_RIGHT;
		gen_track_init(&c->track[i], side, cfg->w, cfg->h, &g);
		gen_skin_draw(&c->skin[i], cfg->scene_seed + (uint64_t)i * 7919);
	}
	gen_rng_seed(&g, cfg->seed ^ 0xf11cULL);
	c->flicker_ph = gen_rng_range(&g, 0, 2 * M_PI);
	c->drift_ph = gen_rng_range(&g, 0, 2 * M_PI);
	return 0;
}

int gen_clip_plan(struct gen_clip *c, int *bad_track, size_t *bad_index)
{
	for (int i = 0; i < c->n_tracks; i++) {
		int r = gen_track_plan(&c->track[i], c->fps, bad_index);
		if (r < 0) {
			*bad_track = i;
			return r;
		}
	}
	return 0;
}

/* The hand's poses over frame k's exposure, one sub-sample per 2 pixels
 * of motion (JPEG hides the steps), at the midpoints of n equal slices:
 * the mean sample time stays mid-exposure whatever n is, so the image
 * does not jump when n changes with the speed. Returns n. */
static int exposure_poses(const struct gen_clip *c, const struct gen_track *tr,
			  double t, struct gen_pose *poses)
{
	double span = c->cfg.exposure / c->fps, d;
	int n;

	if (span <= 0) {
		gen_track_pose(tr, c->fps, t, &poses[0]);
		return 1;
	}
	gen_track_pose(tr, c->fps, t, &poses[0]);
	gen_track_pose(tr, c->fps, t - span, &poses[1]);
	d = gen_pose_distance(&poses[0], &poses[1]);
	n = 1 + (int)floor(d / 2);
	n = n > MAX_SUB ? MAX_SUB : n;
	for (int j = 0; j < n; j++)
		gen_track_pose(tr, c->fps, t - span * (j + 0.5) / n, &poses[j]);
	return n;
}

/* Lamp flicker: 100 Hz mains light, sampled at the frame rate (so it
 * aliases to a 20 Hz beat at 60 fps, as on real footage), plus a slow
 * drift of the camera's exposure. */
static double frame_gain(const struct gen_clip *c, double t)
{
	double a = c->cfg.flicker;

	return 1 + a * sin(2 * M_PI * 100 * t + c->flicker_ph) +
	       0.3 * a * sin(2 * M_PI * 0.23 * t + c->drift_ph);
}

static void sensor(struct gen_clip *c, uint64_t k, double t)
{
	double gain = frame_gain(c, t), ns = c->cfg.noise / 418.04;
	size_t n = (size_t)c->frame.w * c->frame.h;
	uint8_t *p = c->frame.rgb;
	struct gen_rng g;
	float lut[256];

	/* a sum of two uniform 10-bit draws: mean 1023, sigma 418.04 */
	for (int v = 0; v < 256; v++)
		lut[v] = (float)(v * gain - 1023 * ns);
	gen_rng_seed(&g, c->cfg.seed * 0x9e3779b97f4a7c15ULL + k);
	for (size_t i = 0; i < n; i++, p += 3) {
		uint64_t x = gen_rng_next(&g);
		for (int ch = 0; ch < 3; ch++, x >>= 20) {
			unsigned s = (unsigned)(x & 1023) + (unsigned)(x >> 10 & 1023);
			p[ch] = gen_clamp8(lut[p[ch]] + s * ns);
		}
	}
}

void gen_clip_render(struct gen_clip *c, uint64_t k)
{
	double t = (double)k / c->fps;
	struct gen_pose poses[MAX_SUB];

	memcpy(c->frame.rgb, c->bg.rgb, (size_t)c->bg.w * c->bg.h * 3);
	for (int i = 0; i < c->n_tracks; i++) {
		int n = exposure_poses(c, &c->track[i], t, poses);
		gen_hand_render(&c->frame, &c->skin[i], poses, n);
	}
	sensor(c, k, t);
}

void gen_clip_free(struct gen_clip *c)
{
	gen_image_free(&c->bg);
	gen_image_free(&c->frame);
}
