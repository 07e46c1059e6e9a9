/* video.h: reading any video file OpenCV can open through its FFmpeg
 * backend (C++ shim video.cpp), frame by frame as grayscale (or RGB), with
 * each frame's timestamp.
 *
 * Timestamps: the container's presentation time (CAP_PROP_POS_MSEC) while
 * it strictly increases; where it does not (no timestamps, a broken
 * stream), the previous timestamp plus 1 / fps. A file with no usable
 * frame rate is taken as 30 fps. */
#ifndef RT_VISION_VIDEO_H
#define RT_VISION_VIDEO_H

#include <stdint.h>

#include "vision/image.h"

typedef struct rt_video rt_video;

/* 0, -ENOENT, RT_EINPUT (not a video OpenCV can decode). */
int rt_video_open(const char *path, rt_video **ret);
double rt_video_fps(const rt_video *v);
uint32_t rt_video_width(const rt_video *v);
uint32_t rt_video_height(const rt_video *v);
/* Next frame as gray at full size (*ret valid until the next call) and its
 * timestamp (from the container, else index / fps). 0, -EPIPE at the end,
 * RT_EINPUT (the frame size changed mid-stream), -ENOMEM. */
int rt_video_next(rt_video *v, const struct rt_gray **ret, int64_t *ret_ts_us);
/* The same, as packed RGB (width * height * 3 bytes); each call consumes a
 * frame, like rt_video_next. For tests that encode camera-like frames. */
int rt_video_next_rgb(rt_video *v, const uint8_t **ret_rgb,
		      int64_t *ret_ts_us);
/* Frames returned so far. */
uint64_t rt_video_frames(const rt_video *v);
/* Frames the container says it holds (an estimate for some formats:
 * progress only), 0 when it does not say. */
uint64_t rt_video_frame_count(const rt_video *v);
void rt_video_free(rt_video *v);

#endif
