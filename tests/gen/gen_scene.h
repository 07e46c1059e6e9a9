/* gen_scene.h: the static background of a synthetic gesture video: a desk
 * against a wall, cluttered with a monitor, posters, a cup, a bottle,
 * books and a keyboard, all textured (value noise, grain, text lines) so a
 * dense optical flow sees detail everywhere, as on the real clips. Drawn
 * once per clip; the camera never moves. */
#ifndef GEN_SCENE_H
#define GEN_SCENE_H

#include <stdint.h>

#include "gen/gen_image.h"

/* Paints the whole of im (already allocated) from seed. The desk top's
 * height (frame-height units, from the top) is returned in *ret_desk_y.
 * Cost: O(w * h) with a few noise octaves a pixel; ~0.1 s at 1080p. */
void gen_scene_render(struct gen_image *im, uint64_t seed,
		      double *ret_desk_y);

#endif
