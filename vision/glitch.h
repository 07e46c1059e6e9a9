/* glitch.h: a picture that is wrong on its own, told by its neighbours.
 *
 * A JPEG whose entropy data was garbled on the way (a bad USB transfer)
 * often still decodes, with no warning from libjpeg: Huffman codes
 * resynchronise, but every block after the damage has the wrong DC
 * (brightness) offset or scrambled detail, until the end of the picture.
 * The optical flow of such a frame is noise, a false impulse. Motion
 * cannot be told from damage in one pair of frames, but it can with the
 * next frame: damage is in this frame only, so the frames before and
 * after agree with each other where this one differs from both; moving
 * things also differ between the frames before and after.
 *
 * Test, per 8x8 block of the analysis image, each frame's mean brightness
 * taken off first (so a flickering lamp counts for nothing): A = mean
 * |cur - (prev + next) / 2|, B = mean |next - prev|. A block is *alone*
 * when A > 10 grey levels and A > 2 B + 3 (it changed in this frame
 * only), *moving* when A > 10 otherwise. The frame is a glitch when at
 * least 35 % of its blocks are alone and at least twice as many as are
 * moving. Measured (docs/reliability.md): damaged frames 85-100 % alone;
 * real gestures at most 21.5 % (a slap at 30 fps), synthetic fixtures and
 * 60 fps takes under 1 %. Not seen: a glitch in two frames in a row, or
 * while the whole picture moves (a pan: every block moves), or damage to
 * less than about a third of the picture (its false motion is small).
 * Cost: one sampled pass over three images, no allocation (0.045 ms at
 * 320x180: docs/benchmarks-vision.md). */
#ifndef RT_VISION_GLITCH_H
#define RT_VISION_GLITCH_H

#include "vision/image.h"

/* 1 when cur is a glitch between prev and next (same sizes, each side at
 * least 8), else 0 (also for images of different sizes). */
int rt_glitch_frame(const struct rt_gray *prev, const struct rt_gray *cur,
		    const struct rt_gray *next);

#endif
