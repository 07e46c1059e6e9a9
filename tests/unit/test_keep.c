/* test_keep.c: the frame keeper (capture/keep.h): committed frames reach
 * the file byte for byte and in order, the uncommitted tail is dropped at
 * finish, frames before from_us are ignored, a full queue drops frames
 * (counted) while the queue wraps around correctly under every frame size,
 * a write error (EFBIG through RLIMIT_FSIZE, in a child) stops the writing
 * and removes the file, abort removes it; and the per-frame cost of a
 * push for 720p-sized MJPEG and YUYV frames, printed (the figure in
 * capture/README.md). Files live in a fresh temporary directory. */
#include <errno.h>
#include <limits.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>

#include "base/rt_err.h"
#include "capture/keep.h"
#include "capture/rtv.h"

#define PERIOD_US	16683
#define T0_US		INT64_C(7000000)
#define TS(k)		(T0_US + (int64_t)(k) * PERIOD_US)

static char dir[PATH_MAX];

static const char *tmp_path(const char *name)
{
	static char p[PATH_MAX + 64];

	snprintf(p, sizeof(p), "%s/%s", dir, name);
	return p;
}

static const struct rt_rtv_header mjpeg_hdr = {
	.fmt = RT_PIX_MJPEG, .width = 64, .height = 48, .fps_num = 60000,
	.fps_den = 1001,
};

/* Frame k: size(k) bytes of a pattern only frame k has. */
static size_t size_of(int k, size_t max)
{
	return 1 + ((size_t)k * 7919) % max;
}

static void frame_k(uint8_t *buf, int k, size_t max, struct rt_frame *f)
{
	size_t n = size_of(k, max);

	for (size_t i = 0; i < n; i++)
		buf[i] = (uint8_t)(k * 31 + i * 7);
	*f = (struct rt_frame){
		.data = buf, .size = n, .width = 64, .height = 48,
		.fmt = RT_PIX_MJPEG, .ts_us = TS(k), .sequence = (uint32_t)k,
		.flags = 0,
	};
}

/* The file holds frames first..first+n-1 of frame_k, exactly. */
static void check_file(const char *path, int first, int n, size_t max)
{
	uint8_t *want = malloc(max);
	rt_rtv_reader *r;
	struct rt_frame f, w;
	int k = first;

	assert_non_null(want);
	assert_int_equal(rt_rtv_open(path, &r), 0);
	assert_int_equal(rt_rtv_header(r)->n_frames, (uint64_t)n);
	assert_int_equal(rt_rtv_header(r)->fps_num, 60000);
	while (rt_rtv_next(r, &f) == 0) {
		frame_k(want, k, max, &w);
		assert_int_equal(f.size, w.size);
		assert_memory_equal(f.data, want, w.size);
		assert_int_equal(f.ts_us, w.ts_us);
		assert_int_equal(f.sequence, w.sequence);
		k++;
	}
	assert_int_equal(k - first, n);
	rt_rtv_close(r);
	free(want);
}

static void wait_written(rt_keep *k, uint64_t n)
{
	struct rt_keep_stats st;

	for (int i = 0; i < 20000; i++) {
		rt_keep_get_stats(k, &st);
		if (st.written >= n)
			return;
		usleep(100);
	}
	fail_msg("the writer did not write %llu frames", (unsigned long long)n);
}

static void committed_frames_kept(void **state)
{
	const char *path = tmp_path("a.rtv");
	uint8_t buf[4096];
	struct rt_keep_stats st;
	struct rt_frame f;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 1 << 20, 4096, 0, &k), 0);
	assert_true(rt_keep_first_us(k) == INT64_MAX);
	for (int i = 0; i < 50; i++) {
		frame_k(buf, i, 4096, &f);
		rt_keep_push(k, &f);
		/* The take's samples lag its frames: commit what is behind. */
		if (i >= 10)
			rt_keep_commit(k, TS(i - 10));
	}
	assert_true(rt_keep_first_us(k) == TS(0));
	rt_keep_commit(k, TS(39));
	rt_keep_commit(k, TS(20));	/* never lowers */
	assert_int_equal(rt_keep_finish(k, &st), 0);
	assert_int_equal(st.pushed, 50);
	assert_int_equal(st.queued, 50);
	assert_int_equal(st.written, 40);	/* 40..49: after the take */
	assert_int_equal(st.dropped, 0);
	assert_int_equal(st.error, 0);
	check_file(path, 0, 40, 4096);
}

static void before_from_ignored(void **state)
{
	const char *path = tmp_path("b.rtv");
	uint8_t buf[512];
	struct rt_keep_stats st;
	struct rt_frame f;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 1 << 20, 512, TS(5), &k), 0);
	for (int i = 0; i < 12; i++) {
		frame_k(buf, i, 512, &f);
		rt_keep_push(k, &f);
	}
	assert_true(rt_keep_first_us(k) == TS(5));
	rt_keep_commit(k, TS(11));
	assert_int_equal(rt_keep_finish(k, &st), 0);
	assert_int_equal(st.pushed, 7);
	check_file(path, 5, 7, 512);
}

/* Nothing committed (the writer holds every frame back): the smallest
 * queue fills, later frames are dropped and counted; what was queued is
 * written once committed. */
static void full_queue_drops_counted(void **state)
{
	const char *path = tmp_path("c.rtv");
	uint8_t buf[1000];
	struct rt_keep_stats st;
	struct rt_frame f;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 0, 1000, 0, &k), 0);
	for (int i = 0; i < 30; i++) {
		frame_k(buf, i, 1000, &f);
		f.size = 1000;
		for (size_t j = 0; j < f.size; j++)
			buf[j] = (uint8_t)(i + j);
		rt_keep_push(k, &f);
	}
	rt_keep_get_stats(k, &st);
	assert_true(st.queued >= 4 && st.queued < 30);
	assert_int_equal(st.queued + st.dropped, 30);
	assert_true(st.queue_peak <= st.queue_bytes);
	rt_keep_commit(k, TS(29));
	assert_int_equal(rt_keep_finish(k, &st), 0);
	assert_int_equal(st.written, st.queued);
	/* The first frames stayed, in order. */
	{
		rt_rtv_reader *r;
		int n = 0;

		assert_int_equal(rt_rtv_open(path, &r), 0);
		while (rt_rtv_next(r, &f) == 0) {
			assert_int_equal(f.sequence, n);
			assert_int_equal(f.data[999], (uint8_t)(n + 999));
			n++;
		}
		rt_rtv_close(r);
		assert_int_equal(n, (int)st.written);
	}
}

/* A queue of about four large frames and frames of every size, pushed
 * in bursts while the writer drains: records wrap around at every offset
 * and all arrive whole, in order. */
static void queue_wraps(void **state)
{
	const char *path = tmp_path("d.rtv");
	uint8_t buf[3000];
	struct rt_keep_stats st;
	struct rt_frame f;
	rt_keep *k;
	int n = 600;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 0, 3000, 0, &k), 0);
	for (int i = 0; i < n; i++) {
		frame_k(buf, i, 3000, &f);
		rt_keep_push(k, &f);
		rt_keep_commit(k, TS(i));
		if (i % 3 == 2)
			wait_written(k, (uint64_t)i + 1);
	}
	assert_int_equal(rt_keep_finish(k, &st), 0);
	assert_int_equal(st.dropped, 0);
	assert_int_equal(st.written, (uint64_t)n);
	check_file(path, 0, n, 3000);
}

static void nothing_committed(void **state)
{
	const char *path = tmp_path("e.rtv");
	uint8_t buf[64];
	struct rt_frame f;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 1 << 20, 64, 0, &k), 0);
	for (int i = 0; i < 3; i++) {
		frame_k(buf, i, 64, &f);
		rt_keep_push(k, &f);
	}
	assert_int_equal(rt_keep_finish(k, NULL), -ENODATA);
	assert_int_equal(access(path, F_OK), -1);
}

static void abort_removes(void **state)
{
	const char *path = tmp_path("f.rtv");
	uint8_t buf[64];
	struct rt_frame f;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(path, &mjpeg_hdr, 1 << 20, 64, 0, &k), 0);
	frame_k(buf, 0, 64, &f);
	rt_keep_push(k, &f);
	rt_keep_commit(k, TS(0));
	wait_written(k, 1);
	rt_keep_abort(k);
	assert_int_equal(access(path, F_OK), -1);
	rt_keep_abort(NULL);
}

static void bad_arguments(void **state)
{
	struct rt_rtv_header h = mjpeg_hdr;
	rt_keep *k;

	(void)state;
	assert_int_equal(rt_keep_new(tmp_path("g.rtv"), &h, 1 << 20, 0, 0, &k),
			 -EINVAL);
	h.width = 0;
	assert_int_equal(rt_keep_new(tmp_path("g.rtv"), &h, 1 << 20, 64, 0, &k),
			 -EINVAL);
	assert_int_equal(rt_keep_new("/nonexistent/dir/x.rtv", &mjpeg_hdr,
				     1 << 20, 64, 0, &k), -ENOENT);
}

/* In a child: files of at most 256 KiB. The write fails with EFBIG,
 * the error stays, later frames are ignored, finish removes the file. */
static int efbig_child(const char *path)
{
	struct rlimit rl = { 256 << 10, 256 << 10 };
	static uint8_t buf[40000];
	struct rt_keep_stats st;
	struct rt_frame f;
	uint64_t pushed;
	rt_keep *k;
	int i;

	signal(SIGXFSZ, SIG_IGN);
	if (setrlimit(RLIMIT_FSIZE, &rl) < 0 ||
	    rt_keep_new(path, &mjpeg_hdr, 1 << 20, sizeof(buf), 0, &k) < 0)
		return 2;
	for (i = 0; i < 400 && !rt_keep_error(k); i++) {
		frame_k(buf, i, sizeof(buf), &f);
		rt_keep_push(k, &f);
		rt_keep_commit(k, TS(i));
		usleep(2000);
	}
	if (rt_keep_error(k) != -EFBIG)
		return 3;
	rt_keep_get_stats(k, &st);
	pushed = st.pushed;
	frame_k(buf, i, sizeof(buf), &f);
	rt_keep_push(k, &f);	/* ignored: the writing has stopped */
	rt_keep_get_stats(k, &st);
	if (st.pushed != pushed)
		return 5;
	if (rt_keep_finish(k, &st) != -EFBIG || st.error != -EFBIG ||
	    access(path, F_OK) == 0)
		return 4;
	return 0;
}

static void write_error_stops(void **state)
{
	const char *path = tmp_path("h.rtv");
	int status = 0;
	pid_t pid;

	(void)state;
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0)
		_exit(efbig_child(path));
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
}

/* ---- cost ---- */

static void measure(const char *what, enum rt_pixfmt fmt, size_t size,
		    int n)
{
	struct rt_rtv_header h = { .fmt = fmt, .width = 1280, .height = 720,
				   .fps_num = 60, .fps_den = 1 };
	const char *path = tmp_path("cost.rtv");
	uint8_t *buf = malloc(size);
	struct rt_keep_stats st;
	struct rt_frame f = { 0 };
	rt_keep *k;

	assert_non_null(buf);
	for (size_t i = 0; i < size; i++)
		buf[i] = (uint8_t)(i * 2654435761u >> 24);
	assert_int_equal(rt_keep_new(path, &h, (size_t)32 << 20, size, 0, &k), 0);
	f = (struct rt_frame){ .data = buf, .size = size, .width = 1280,
			       .height = 720, .fmt = fmt,
			       .stride = fmt == RT_PIX_YUYV ? 2560 : 0 };
	for (int i = 0; i < n; i++) {
		struct timespec ts = { 0, 16683000 };

		f.ts_us = TS(i);
		f.sequence = (uint32_t)i;
		rt_keep_push(k, &f);
		rt_keep_commit(k, f.ts_us);
		nanosleep(&ts, NULL);	/* a 60 fps camera */
	}
	assert_int_equal(rt_keep_finish(k, &st), 0);
	assert_int_equal(st.dropped, 0);
	printf("keep cost, %s (%zu KB a frame, %d frames at 60 fps to %s): push %.3f ms a frame (max %.3f) on the caller's thread, writer %.3f ms CPU a frame, queue peak %.1f MB\n",
	       what, size >> 10, n, dir,
	       (double)st.push_ns_total / st.pushed / 1e6,
	       (double)st.push_ns_max / 1e6,
	       (double)st.writer_cpu_ns / st.written / 1e6,
	       (double)st.queue_peak / 1e6);
	/* Loose: a loaded 2-core machine; the figure is the printout. */
	assert_true((double)st.push_ns_total / st.pushed < 5e6);
	unlink(path);
	free(buf);
}

static void push_cost(void **state)
{
	(void)state;
	measure("720p MJPEG", RT_PIX_MJPEG, 150 << 10, 240);
	measure("720p YUYV", RT_PIX_YUYV, (size_t)1280 * 720 * 2, 120);
}

static int setup(void **state)
{
	const char *t = getenv("TMPDIR");

	(void)state;
	snprintf(dir, sizeof(dir), "%s/test_keep.XXXXXX", t ? t : "/tmp");
	return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[PATH_MAX + 16];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	return system(cmd) == 0 ? 0 : -1;
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(committed_frames_kept),
		cmocka_unit_test(before_from_ignored),
		cmocka_unit_test(full_queue_drops_counted),
		cmocka_unit_test(queue_wraps),
		cmocka_unit_test(nothing_committed),
		cmocka_unit_test(abort_removes),
		cmocka_unit_test(bad_arguments),
		cmocka_unit_test(write_error_stops),
		cmocka_unit_test(push_cost),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}
