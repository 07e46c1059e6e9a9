/* file.c: the file backend: recorded takes (.rtv, capture/rtv.h) replayed
 * as the MJPEG/YUYV frames the camera gave, with their stored timestamps
 * and sequence numbers; any other video through vision/video.h (OpenCV),
 * delivered as RT_PIX_GRAY frames at full size. Optional real-time pacing
 * (config.realtime): frame k is handed out no earlier than its stored
 * time after the first frame, measured from when the first was handed out.
 * -EPIPE at the end.
 *
 * A file is told apart by its magic ("RTV1"), not its name.
 *
 * The same checks as a camera apply: flagged or truncated frames are
 * counted and skipped, sequence gaps counted as drops, stamps that do not
 * increase replaced by estimates (stamps in the future are normal here:
 * they come from another boot).
 *
 * Costs: one read (rtv) or one decode to gray (OpenCV) per frame; no copy;
 * the frame handed out is the reader's buffer, valid until release. */
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define RT_LOG_TAG "file"
#include "base/rt_err.h"
#include "base/rt_file.h"
#include "base/rt_log.h"
#include "base/rt_str.h"
#include "base/rt_time.h"
#include "capture/backend.h"
#include "capture/check.h"
#include "capture/rtv.h"
#include "vision/video.h"

struct rt_file {
	rt_capture	base;
	rt_rtv_reader	*rtv;		/* one of rtv or video */
	rt_video	*video;
	struct rt_frame	frame;
	int		pending;	/* frame read, not yet handed out */
	uint32_t	next_seq;	/* video files: frame index */
	struct rt_seq_track seq;
	struct rt_ts_guard ts;
	int		paced;		/* pacing anchor set */
	int64_t		pace_wall_us;	/* monotonic time of the first frame */
	int64_t		pace_ts_us;	/* its stored stamp */
	atomic_int	warned_skip;
	atomic_int	warned_ts;
	atomic_int	warned_bad;
	atomic_int	warned_rec;
};

#define FILE_OF(c) ((struct rt_file *)(c))

/* The next good record: damaged ones are skipped and counted (the reader
 * moves past each, so this ends), a take cut short is said once. */
static int read_rtv(struct rt_file *f)
{
	const struct rt_rtv_stats *st = rt_rtv_stats(f->rtv);
	int r;

	while ((r = rt_rtv_next(f->rtv, &f->frame)) == RT_EINPUT) {
		if (st->missing) {
			rt_log_once(&f->warned_bad, LOG_WARNING,
				    "'%s': truncated: the header counts %llu frames, the file ends %llu short; using those before",
				    f->base.device,
				    (unsigned long long)rt_rtv_header(f->rtv)->n_frames,
				    (unsigned long long)st->missing);
			return -EPIPE;
		}
		f->base.info.errors++;
		rt_log_once(&f->warned_rec, LOG_WARNING,
			    "'%s': damaged record (CRC or size), skipping such records (counted)",
			    f->base.device);
	}
	return r;
}

static int read_video(struct rt_file *f)
{
	const struct rt_gray *g;
	int64_t ts;
	int r = rt_video_next(f->video, &g, &ts);

	if (r < 0)
		return r;
	memset(&f->frame, 0, sizeof(f->frame));
	f->frame.data = g->data;
	f->frame.size = (size_t)g->width * g->height;
	f->frame.width = g->width;
	f->frame.height = g->height;
	f->frame.stride = g->width;
	f->frame.fmt = RT_PIX_GRAY;
	f->frame.ts_us = ts;
	f->frame.sequence = f->next_seq++;
	return 0;
}

/* The next usable frame, checked and counted, into f->frame. */
static int read_next(struct rt_file *f)
{
	struct rt_capture_info *in = &f->base.info;
	int bad;

	for (;;) {
		int r = f->rtv ? read_rtv(f) : read_video(f);

		if (r < 0)
			return r;
		in->dropped += rt_seq_gap(&f->seq, f->frame.sequence);
		if (rt_frame_check(&f->frame) < 0) {
			in->errors++;
			rt_log_once(&f->warned_skip, LOG_WARNING,
				    "'%s': frame #%u flagged or truncated, skipping such frames (counted)",
				    f->base.device, f->frame.sequence);
			continue;
		}
		f->frame.ts_us = rt_ts_guard_apply(&f->ts, f->frame.ts_us,
						   f->frame.sequence, 0, &bad);
		if (bad) {
			in->bad_timestamps++;
			rt_log_once(&f->warned_ts, LOG_WARNING,
				    "'%s': frame #%u stamped out of order, estimating such stamps (counted)",
				    f->base.device, f->frame.sequence);
		}
		return 0;
	}
}

static void sleep_until(int64_t t_us)
{
	struct timespec ts = {
		.tv_sec = t_us / 1000000,
		.tv_nsec = (long)(t_us % 1000000) * 1000,
	};

	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) ==
	       EINTR)
		;
}

/* Real-time pacing: 0 when the pending frame is due, -EAGAIN when it is
 * not due within the grab timeout (after waiting that long). */
static int pace(struct rt_file *f)
{
	int64_t now = rt_time_now_us(), due;
	int64_t timeout = (int64_t)f->base.cfg.timeout_ms * 1000;

	if (!f->paced) {
		f->paced = 1;
		f->pace_wall_us = now;
		f->pace_ts_us = f->frame.ts_us;
		return 0;
	}
	due = f->pace_wall_us + (f->frame.ts_us - f->pace_ts_us);
	if (due <= now)
		return 0;
	if (due - now > timeout) {
		sleep_until(now + timeout);
		return -EAGAIN;
	}
	sleep_until(due);
	return 0;
}

static int file_grab(rt_capture *c, const struct rt_frame **ret)
{
	struct rt_file *f = FILE_OF(c);
	int r;

	if (!f->pending) {
		r = read_next(f);
		if (r < 0)
			return r;
		f->pending = 1;
	}
	if (c->cfg.realtime) {
		r = pace(f);
		if (r < 0)
			return r;
	}
	f->pending = 0;
	*ret = &f->frame;
	return 0;
}

static void file_release(rt_capture *c, const struct rt_frame *fr)
{
	/* The reader's buffer is reused by the next read: nothing to do. */
	(void)c;
	(void)fr;
}

static int file_start(rt_capture *c)
{
	FILE_OF(c)->paced = 0;	/* pacing restarts from now */
	return 0;
}

static int file_stop(rt_capture *c)
{
	(void)c;
	return 0;
}

static int file_reopen(rt_capture *c)
{
	(void)c;
	return -ENOTSUP;
}

static void file_destroy(rt_capture *c)
{
	struct rt_file *f = FILE_OF(c);

	rt_rtv_close(f->rtv);
	rt_video_free(f->video);
	free(f);
}

static const struct rt_capture_ops file_ops = {
	.name = "file",
	.start = file_start,
	.stop = file_stop,
	.grab = file_grab,
	.release = file_release,
	.reopen = file_reopen,
	.destroy = file_destroy,
};

/* 1 if path starts with the .rtv magic, 0 if not, -errno, -EISDIR or
 * RT_ENOTREG: the path is checked here for both readers, OpenCV opening
 * by name whatever it is (a FIFO would block it). */
static int is_rtv(const char *path)
{
	char magic[4];
	FILE *fp;
	size_t n;
	int r = rt_file_fopen_read(path, &fp);

	if (r < 0)
		return r;
	n = fread(magic, 1, sizeof(magic), fp);
	fclose(fp);
	return n == sizeof(magic) && !memcmp(magic, "RTV1", 4);
}

static int open_rtv(struct rt_file *f)
{
	struct rt_capture_info *in = &f->base.info;
	const struct rt_rtv_header *h;
	int r = rt_rtv_open(f->base.device, &f->rtv);

	if (r < 0)
		return r;
	h = rt_rtv_header(f->rtv);
	in->fmt = h->fmt;
	in->width = h->width;
	in->height = h->height;
	in->fps = h->fps_num && h->fps_den ? (double)h->fps_num / h->fps_den :
					       0;
	/* A camera's JPEG never outgrows its raw 4:2:2 size in practice. */
	in->max_frame_size = (size_t)h->width * h->height *
			     (h->fmt == RT_PIX_GRAY ? 1 : 2);
	in->total_frames = h->n_frames;
	return 0;
}

static int open_video(struct rt_file *f)
{
	struct rt_capture_info *in = &f->base.info;
	int r = rt_video_open(f->base.device, &f->video);

	if (r < 0)
		return r;
	in->fmt = RT_PIX_GRAY;
	in->width = rt_video_width(f->video);
	in->height = rt_video_height(f->video);
	in->fps = rt_video_fps(f->video);
	in->max_frame_size = (size_t)in->width * in->height;
	in->total_frames = rt_video_frame_count(f->video);
	return 0;
}

int rt_file_open(const struct rt_capture_config *cfg, rt_capture **ret)
{
	struct rt_file *f = calloc(1, sizeof(*f));
	struct rt_capture_info *in;
	int r;

	if (!f)
		return -ENOMEM;
	rt_capture_base_init(&f->base, &file_ops, cfg, RT_CAPTURE_FILE);
	in = &f->base.info;
	r = is_rtv(f->base.device);
	if (r >= 0)
		r = r ? open_rtv(f) : open_video(f);
	if (r < 0) {
		rt_log(LOG_ERR, "'%s': %s", f->base.device,
		       r == RT_EINPUT ? "not a recorded take or a video OpenCV reads" :
					rt_strerror(r));
		free(f);
		return r;
	}
	if (!(in->fps > 0))
		in->fps = f->base.cfg.fps;
	rt_str_copy(in->device, sizeof(in->device), f->base.device);
	rt_ts_guard_init(&f->ts, in->fps, 0);
	*ret = &f->base;
	return 0;
}
