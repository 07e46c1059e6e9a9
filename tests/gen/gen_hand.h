/* gen_hand.h: a textured hand-like shape (palm, four fingers, thumb, and a
 * forearm in a sleeve running off the frame) drawn over the background,
 * with motion blur from sub-samples over the exposure.
 *
 * The shape is a union of capsules and a rounded box in hand units (one
 * unit = the palm's width), y up, fingers along +y. Skin is textured in
 * hand coordinates (fingers: along their own length), so the texture moves
 * and stretches with the hand exactly as the pose says: what the optical
 * flow should find. */
#ifndef GEN_HAND_H
#define GEN_HAND_H

#include <stdint.h>

#include "gen/gen_image.h"

struct gen_pose {
	double	cx, cy;		/* palm centre, pixels */
	double	scale;		/* palm width, pixels */
	double	angle;		/* radians, counter-clockwise on screen */
	double	spread;		/* 0 closed (fist), 1 fully open */
	int	mirror;		/* +1 right hand (thumb on screen left), -1 left */
};

struct gen_skin {
	double		tone[3];	/* base skin colour, 0..255 */
	double		sleeve[3];
	uint32_t	seed;		/* texture */
};

void gen_skin_draw(struct gen_skin *s, uint64_t seed);

/* Draws the hand averaged over n poses (n >= 1: the exposure's
 * sub-samples; 1 = no blur). Cost: the union of the poses' bounding boxes
 * times n shape evaluations (~6 primitives and 3 noise lookups each). */
void gen_hand_render(struct gen_image *im, const struct gen_skin *s,
		     const struct gen_pose *poses, int n);

/* Largest on-screen displacement (pixels) of the hand's points between
 * two poses: how much blur the exposure needs. */
double gen_pose_distance(const struct gen_pose *a, const struct gen_pose *b);

#endif
