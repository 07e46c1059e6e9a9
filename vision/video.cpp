/* video.cpp: the C++ shim behind video.h: video files through
 * cv::VideoCapture's FFmpeg backend (Debian's OpenCV 4.6 links libavcodec,
 * which decodes the shared HEVC clips), frames converted to gray or RGB.
 *
 * Layout: the decoded BGR frame and its gray/RGB conversion live in
 * cv::Mats kept across frames; same-size frames reuse them, so reading
 * allocates nothing of ours after the first frame (FFmpeg has its own
 * frame pools). Costs: FFmpeg's decode (HEVC 720p: several ms a frame)
 * plus one color conversion; meant for offline extraction and tests, not
 * the live path.
 * Timestamps: see video.h; microseconds from the stream's start. FFmpeg's
 * backend is named explicitly so that a file which is not a video fails
 * fast, without OpenCV trying (and loudly warning from) every backend. */
#include <cerrno>
#include <cmath>
#include <new>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

extern "C" {
#include "base/rt_err.h"
#include "vision/video.h"
}

#define DEFAULT_FPS 30.0	/* when the container gives none */

struct rt_video {
	cv::VideoCapture	cap;
	cv::Mat			bgr;
	cv::Mat			gray;
	cv::Mat			rgb;
	rt_gray			img;
	double			fps;
	uint32_t		w;
	uint32_t		h;
	uint64_t		n;		/* frames returned */
	int64_t			last_ts_us;
};

namespace {

/* The next frame's timestamp: the container's while it increases. */
int64_t next_ts(rt_video *v)
{
	double ms = v->cap.get(cv::CAP_PROP_POS_MSEC);
	int64_t step = (int64_t)std::llround(1e6 / v->fps);
	int64_t ts;

	if (std::isfinite(ms) && ms >= 0 && ms < 9.2e15)
		ts = (int64_t)std::llround(ms * 1000.0);
	else
		ts = v->n == 0 ? 0 : v->last_ts_us + step;
	if (v->n > 0 && ts <= v->last_ts_us)
		ts = v->last_ts_us + step;
	return ts;
}

/* Reads the next BGR frame. 0, -EPIPE, RT_EINPUT. */
int read_frame(rt_video *v, int64_t *ret_ts_us)
{
	if (!v->cap.read(v->bgr) || v->bgr.empty())
		return -EPIPE;
	if ((uint32_t)v->bgr.cols != v->w || (uint32_t)v->bgr.rows != v->h ||
	    v->bgr.depth() != CV_8U)
		return RT_EINPUT;
	*ret_ts_us = next_ts(v);
	v->last_ts_us = *ret_ts_us;
	v->n++;
	return 0;
}

int color_code(int channels, bool to_gray)
{
	if (channels == 4)
		return to_gray ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGRA2RGB;
	if (channels == 1)
		return to_gray ? -1 : cv::COLOR_GRAY2RGB;
	return to_gray ? cv::COLOR_BGR2GRAY : cv::COLOR_BGR2RGB;
}

} /* namespace */

extern "C" int rt_video_open(const char *path, rt_video **ret) try {
	if (!path || !ret)
		return -EINVAL;
	if (access(path, R_OK) != 0)
		return -errno;

	rt_video *v = new rt_video();

	/* Opening a non-video makes FFmpeg's backend warn through OpenCV's
	 * logger; vision/ reports by return code only. */
	cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
	if (!v->cap.open(path, cv::CAP_FFMPEG) || !v->cap.isOpened()) {
		delete v;
		return RT_EINPUT;
	}
	v->fps = v->cap.get(cv::CAP_PROP_FPS);
	if (!std::isfinite(v->fps) || v->fps <= 0 || v->fps > 10000)
		v->fps = DEFAULT_FPS;
	v->w = (uint32_t)v->cap.get(cv::CAP_PROP_FRAME_WIDTH);
	v->h = (uint32_t)v->cap.get(cv::CAP_PROP_FRAME_HEIGHT);
	if (v->w == 0 || v->h == 0) {
		delete v;
		return RT_EINPUT;
	}
	*ret = v;
	return 0;
} catch (const std::bad_alloc &) {
	return -ENOMEM;
} catch (...) {
	return RT_EINPUT;
}

extern "C" double rt_video_fps(const rt_video *v)
{
	return v->fps;
}

extern "C" uint32_t rt_video_width(const rt_video *v)
{
	return v->w;
}

extern "C" uint32_t rt_video_height(const rt_video *v)
{
	return v->h;
}

extern "C" uint64_t rt_video_frames(const rt_video *v)
{
	return v->n;
}

extern "C" uint64_t rt_video_frame_count(const rt_video *v) try {
	double n = const_cast<rt_video *>(v)->cap.get(cv::CAP_PROP_FRAME_COUNT);

	return n > 0 && n < 1e12 ? (uint64_t)n : 0;
} catch (...) {
	return 0;
}

extern "C" int rt_video_next(rt_video *v, const struct rt_gray **ret,
			     int64_t *ret_ts_us) try {
	int64_t ts;
	int r = read_frame(v, &ts);
	int code;

	if (r < 0)
		return r;
	code = color_code(v->bgr.channels(), true);
	if (code < 0)
		v->bgr.copyTo(v->gray);
	else
		cv::cvtColor(v->bgr, v->gray, code);
	if (!v->gray.isContinuous())
		return RT_EINPUT;
	v->img = rt_gray{ v->gray.data, v->w, v->h };
	*ret = &v->img;
	*ret_ts_us = ts;
	return 0;
} catch (const std::bad_alloc &) {
	return -ENOMEM;
} catch (...) {
	return RT_EINPUT;
}

extern "C" int rt_video_next_rgb(rt_video *v, const uint8_t **ret_rgb,
				 int64_t *ret_ts_us) try {
	int64_t ts;
	int r = read_frame(v, &ts);

	if (r < 0)
		return r;
	cv::cvtColor(v->bgr, v->rgb, color_code(v->bgr.channels(), false));
	if (!v->rgb.isContinuous())
		return RT_EINPUT;
	*ret_rgb = v->rgb.data;
	*ret_ts_us = ts;
	return 0;
} catch (const std::bad_alloc &) {
	return -ENOMEM;
} catch (...) {
	return RT_EINPUT;
}

extern "C" void rt_video_free(rt_video *v)
{
	delete v;
}
