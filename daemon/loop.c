/* loop.c: the main loop: one epoll set over the listening socket, the
 * clients, a signalfd (SIGTERM, SIGINT: stop; SIGHUP: reload the config),
 * a timerfd (the watchdog, camera retries, status, client timeouts), the
 * camera's eventfd and the three workers' eventfds. Level-triggered, one thread; nothing in
 * it blocks: sockets are non-blocking, computations and storage run on
 * the workers, the capture on its own threads.
 *
 * Timer period: a third of the watchdog interval when systemd asks for
 * one (so a late tick still lands in time), else 1 s, never above 1 s. */
#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#define RT_LOG_TAG "loop"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"

#define MAX_EVENTS	64
#define CAM_RETRY_US	(2 * 1000000LL)

int rtd_loop_watch(struct rtd *d, int fd, struct rtd_src *src,
		   uint32_t events, int modify)
{
	struct epoll_event ev = { .events = events, .data.ptr = src };

	if (epoll_ctl(d->epfd, modify ? EPOLL_CTL_MOD : EPOLL_CTL_ADD, fd, &ev) < 0)
		return -errno;
	return 0;
}

static int make_signalfd(struct rtd *d)
{
	sigset_t set;

	sigemptyset(&set);
	sigaddset(&set, SIGTERM);
	sigaddset(&set, SIGINT);
	sigaddset(&set, SIGHUP);
	/* Blocked here before any thread starts, so every thread inherits
	 * the mask and only the signalfd sees them. */
	if (sigprocmask(SIG_BLOCK, &set, NULL) < 0)
		return -errno;
	d->sig_fd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
	return d->sig_fd < 0 ? -errno : 0;
}

static int make_timer(struct rtd *d)
{
	int64_t period = 1000000;
	struct itimerspec its;

	if (d->watchdog_usec && (int64_t)(d->watchdog_usec / 3) < period)
		period = (int64_t)(d->watchdog_usec / 3);
	if (period < 10000)
		period = 10000;
	d->tick_us = period;
	d->timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
	if (d->timer_fd < 0)
		return -errno;
	its.it_interval.tv_sec = period / 1000000;
	its.it_interval.tv_nsec = (long)(period % 1000000) * 1000;
	its.it_value = its.it_interval;
	return timerfd_settime(d->timer_fd, 0, &its, NULL) < 0 ? -errno : 0;
}

int rtd_loop_init(struct rtd *d)
{
	int r;

	d->src_listen.kind = RTD_SRC_LISTEN;
	d->src_signal.kind = RTD_SRC_SIGNAL;
	d->src_timer.kind = RTD_SRC_TIMER;
	d->src_camera.kind = RTD_SRC_CAMERA;
	d->src_compute.kind = RTD_SRC_COMPUTE;
	d->src_store.kind = RTD_SRC_STORE;
	d->src_parse.kind = RTD_SRC_PARSE;
	d->epfd = epoll_create1(EPOLL_CLOEXEC);
	if (d->epfd < 0)
		return -errno;
	if ((r = make_timer(d)) < 0 ||
	    (r = rtd_loop_watch(d, d->sig_fd, &d->src_signal, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, d->timer_fd, &d->src_timer, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, d->cam.efd, &d->src_camera, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, rtd_worker_fd(d->compute), &d->src_compute, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, rtd_worker_fd(d->store), &d->src_store, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, rtd_worker_fd(d->parse), &d->src_parse, EPOLLIN, 0)) < 0 ||
	    (r = rtd_loop_watch(d, d->listen_fd, &d->src_listen, EPOLLIN, 0)) < 0)
		return r;
	return 0;
}

/* Signals are blocked from the start (main.c) so no thread gets one. */
int rtd_loop_signals(struct rtd *d)
{
	return make_signalfd(d);
}

void rtd_loop_fini(struct rtd *d)
{
	if (d->timer_fd >= 0)
		close(d->timer_fd);
	if (d->sig_fd >= 0)
		close(d->sig_fd);
	if (d->epfd >= 0)
		close(d->epfd);
	d->timer_fd = d->sig_fd = d->epfd = -1;
}

/* ---- sources ---- */

static void on_signal(struct rtd *d)
{
	struct signalfd_siginfo si;

	while (read(d->sig_fd, &si, sizeof(si)) == sizeof(si)) {
		if (si.ssi_signo == SIGHUP) {
			rtd_reload(d);
			continue;
		}
		rt_log(LOG_INFO, "%s: stopping", strsignal((int)si.ssi_signo));
		d->stopping = 1;
	}
}

static void default_rois(const struct rtd *d, struct rt_roi *rois, size_t *n)
{
	struct rt_roi def[3];

	*n = rt_flow_default_rois(def);
	memcpy(rois, def, sizeof(def));
	if (d->cfg.n_rois) {
		memcpy(&rois[1], d->cfg.rois, d->cfg.n_rois * sizeof(*rois));
		*n = 1 + d->cfg.n_rois;
	}
}

int rtd_open_camera(struct rtd *d)
{
	struct rt_roi rois[RT_FLOW_MAX_ROIS];
	size_t n;
	int r;

	default_rois(d, rois, &n);
	r = rtd_camera_open(&d->cam, rois, n);
	d->hist_n = 0;
	d->live_ok = r == 0 && rt_stream_init(&d->live, 3 * d->cam.n_rois,
		d->cam.info.fps > 0 ? 1.0 / d->cam.info.fps : 0) == 0;
	d->cam_retry_us = rtd_now_us() + CAM_RETRY_US;
	return r;
}

static void on_timer(struct rtd *d)
{
	uint64_t n;
	int64_t now = rtd_now_us();

	if (read(d->timer_fd, &n, sizeof(n)) < 0)
		return;
	rtd_notify_watchdog(d, now);
	/* A camera that failed to open (not one the capture thread is
	 * waiting for after an unplug) is tried again now and then. */
	if (!d->cam.live && (d->cam.state == RTD_CAM_ABSENT ||
			     d->cam.state == RTD_CAM_ERROR) &&
	    now >= d->cam_retry_us && rtd_open_camera(d) == 0)
		rtd_event_health(d, "replugged");
	rtd_record_tick(d, now);
	rtd_take_retry(d, now);
	rtd_client_tick(d, now);
	rtd_notify_status(d);
}

static void on_event(struct rtd *d, struct rtd_src *src, uint32_t events)
{
	switch (src->kind) {
	case RTD_SRC_LISTEN:
		rtd_client_accept(d);
		break;
	case RTD_SRC_SIGNAL:
		on_signal(d);
		break;
	case RTD_SRC_TIMER:
		on_timer(d);
		break;
	case RTD_SRC_CAMERA:
		rtd_record_items(d);
		break;
	case RTD_SRC_COMPUTE:
		rtd_worker_complete(d->compute, d);
		break;
	case RTD_SRC_STORE:
		rtd_worker_complete(d->store, d);
		break;
	case RTD_SRC_PARSE:
		rtd_worker_complete(d->parse, d);
		break;
	case RTD_SRC_CLIENT:
		rtd_client_io((struct rtd_client *)src, events);
		break;
	}
}

int rtd_loop_run(struct rtd *d)
{
	struct epoll_event ev[MAX_EVENTS];

	while (!d->stopping) {
		int n = epoll_wait(d->epfd, ev, MAX_EVENTS, -1);

		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0) {
			rt_log(LOG_CRIT, "epoll_wait: %s", strerror(errno));
			return -errno;
		}
		for (int i = 0; i < n; i++)
			on_event(d, ev[i].data.ptr, ev[i].events);
		rtd_client_reap(d);
	}
	return 0;
}
