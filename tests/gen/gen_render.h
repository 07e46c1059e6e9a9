/* gen_render.h: one synthetic clip: its configuration, background, hands
 * and their tracks, and the rendering of frame k (background, hands with
 * motion blur over the exposure, then the sensor: exposure flicker and
 * noise).
 *
 * Timing model: frame k's timestamp t_k = k / fps is the END of its
 * exposure (V4L2's usual end-of-frame stamp); the exposure spans
 * [t_k - exposure / fps, t_k]. Rendering frame k is a pure function of
 * (configuration, k): frames may be rendered in any order. */
#ifndef GEN_RENDER_H
#define GEN_RENDER_H

#include <stdint.h>

#include "capture/frame.h"
#include "gen/gen_hand.h"
#include "gen/gen_image.h"
#include "gen/gen_motion.h"

struct gen_config {
	uint64_t	seed;		/* the take: gestures' draws, noise */
	uint64_t	scene_seed;	/* the room and the hands' looks */
	int		w, h;
	double		fps;		/* nominal; exact value is num/den */
	double		seconds;
	int		hands;		/* 1 (ROI "full") or 2 (left, right) */
	enum rt_pixfmt	fmt;
	int		quality;	/* JPEG */
	double		noise;		/* sensor noise sigma, 8-bit levels */
	double		flicker;	/* relative amplitude of lamp flicker */
	double		exposure;	/* fraction of the period; 0 = no blur */
};

void gen_config_default(struct gen_config *c);

struct gen_clip {
	struct gen_config cfg;
	uint32_t	fps_num, fps_den;
	double		fps;		/* fps_num / fps_den */
	uint64_t	n_frames;
	double		desk_y;
	struct gen_image bg, frame;
	int		n_tracks;
	struct gen_track track[2];
	struct gen_skin	skin[2];
	double		flicker_ph, drift_ph;
};

/* Draws the background and the hands' rest poses (no gestures yet: add
 * them to c->track[i], then gen_clip_plan). 0, -EINVAL, -ENOMEM. */
int gen_clip_init(struct gen_clip *c, const struct gen_config *cfg);
/* Fits every track's phases. 0 or -ERANGE (*bad_track, *bad_index). */
int gen_clip_plan(struct gen_clip *c, int *bad_track, size_t *bad_index);
/* Renders frame k into c->frame. Cost, with the encoding (measured):
 * ~2 ms at 320x180, ~40 ms at 1280x720, ~70 ms at 1920x1080. */
void gen_clip_render(struct gen_clip *c, uint64_t k);
void gen_clip_free(struct gen_clip *c);

#endif
