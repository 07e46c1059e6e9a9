/* test_capture_libcamera.c: the libcamera backend where there is no
 * camera (our machines have none): opening through capture.h and through
 * the shim's own C header fails with -ENODEV (no camera at all) or
 * -ENOENT (no camera with that id) and says so in one clear line; nothing
 * leaks or crashes on the way out, and a second manager can be started
 * after the first is gone. Built without libcamera, the backend reports
 * -ENOTSUP. A machine that does have a camera skips these loudly. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "capture/capture.h"
#include "capture/libcamera.h"

/* Weak: a build without libcamera has no shim, and these tests skip. */
#pragma weak rt_libcam_open

struct errcap {
	int	saved;
	char	path[64];
	char	text[8192];
};

static void errcap_begin(struct errcap *e)
{
	int fd;

	snprintf(e->path, sizeof(e->path), "/tmp/rt-test-lc.XXXXXX");
	fd = mkstemp(e->path);
	assert_true(fd >= 0);
	fflush(stderr);
	e->saved = dup(2);
	dup2(fd, 2);
	close(fd);
}

static const char *errcap_end(struct errcap *e)
{
	FILE *f;
	size_t n;

	fflush(stderr);
	dup2(e->saved, 2);
	close(e->saved);
	f = fopen(e->path, "r");
	n = f ? fread(e->text, 1, sizeof(e->text) - 1, f) : 0;
	e->text[n] = '\0';
	if (f)
		fclose(f);
	unlink(e->path);
	fputs(e->text, stderr);
	return e->text;
}

static void skip_if_camera(int r, const char *what)
{
	if (r == 0) {
		fprintf(stderr, "SKIP: libcamera found a camera (%s): the no-camera path is not exercised on this machine\n",
			what);
		skip();
	}
}

static void open_without_camera(void **state)
{
	struct rt_capture_config c;
	rt_capture *cap = NULL;
	struct errcap e;
	const char *log;
	int r;

	(void)state;
	if (!rt_capture_backend_available(RT_CAPTURE_LIBCAMERA)) {
		rt_capture_config_default(&c);
		c.kind = RT_CAPTURE_LIBCAMERA;
		c.device = "";
		errcap_begin(&e);
		r = rt_capture_open(&c, &cap);
		log = errcap_end(&e);
		assert_int_equal(r, -ENOTSUP);
		assert_non_null(strstr(log, "no libcamera support"));
		return;
	}
	rt_capture_config_default(&c);
	c.kind = RT_CAPTURE_LIBCAMERA;
	c.device = "";
	errcap_begin(&e);
	r = rt_capture_open(&c, &cap);
	log = errcap_end(&e);
	skip_if_camera(r, "first camera");
	assert_int_equal(r, -ENODEV);
	assert_null(cap);
	assert_non_null(strstr(log, "libcamera: no camera found"));
	/* The device string chooses the backend, and the id is kept. */
	c.kind = RT_CAPTURE_AUTO;
	c.device = "libcamera:/base/soc/i2c0mux/i2c@1/imx708@1a";
	assert_int_equal(rt_capture_open(&c, &cap), -ENODEV);
	assert_null(cap);
}

static void shim_reports_no_camera(void **state)
{
	struct rt_libcam_params p = { 0 };
	rt_libcam *l = NULL;
	char err[256] = "";
	int r;

	(void)state;
	if (!rt_capture_backend_available(RT_CAPTURE_LIBCAMERA)) {
		/* Built without libcamera: the shim is not linked at all. */
		assert_null((void *)rt_libcam_open);
		return;
	}
	assert_non_null((void *)rt_libcam_open);
	p.camera_id = "";
	p.width = 1280;
	p.height = 720;
	p.fps = 60;
	p.fmt = RT_PIX_MJPEG;
	/* Twice: the first manager must be gone before the second starts
	 * (libcamera allows one at a time). */
	for (int i = 0; i < 2; i++) {
		r = rt_libcam_open(&p, &l, err, sizeof(err));
		skip_if_camera(r, "first camera");
		assert_true(r == -ENODEV || r == -ENOENT);
		assert_null(l);
		assert_true(strlen(err) > 10);
		assert_non_null(strstr(err, "libcamera"));
	}
	/* No room for the message: the code alone. */
	assert_int_equal(rt_libcam_open(&p, &l, NULL, 0), r);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(open_without_camera),
		cmocka_unit_test(shim_reports_no_camera),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
