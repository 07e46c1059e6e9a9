/* video.h: reading any video file OpenCV can open (C++ shim video.cpp),
 * frame by frame as grayscale, with each frame's timestamp. */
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
 * timestamp (from the container, else index / fps). 0, -EPIPE at the end. */
int rt_video_next(rt_video *v, const struct rt_gray **ret, int64_t *ret_ts_us);
void rt_video_free(rt_video *v);

#endif
