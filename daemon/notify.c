/* notify.c: the service manager's side (sd_notify through libsystemd):
 * READY=1 once the socket listens and the camera is open or known absent,
 * STATUS= lines when what they say changes, WATCHDOG=1 from the main
 * loop's timer only while the capture side is alive too, STOPPING=1 and
 * RELOADING=1. Without $NOTIFY_SOCKET every call is a no-op, so the daemon
 * runs the same by hand; tests set NOTIFY_SOCKET to a datagram socket of
 * their own and read what is sent. Costs: one datagram per call. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <systemd/sd-daemon.h>

#define RT_LOG_TAG "notify"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/daemon.h"

static atomic_int warned_send;
static atomic_int warned_stall;

static void notify_send(const char *what)
{
	int r = sd_notify(0, what);

	if (r < 0)
		rt_log_once(&warned_send, LOG_WARNING,
			    "sd_notify failed: %s, ignoring", rt_strerror(r));
}

uint64_t rtd_notify_watchdog_usec(void)
{
	uint64_t usec = 0;

	if (sd_watchdog_enabled(0, &usec) <= 0)
		return 0;
	return usec;
}

static void status_text(struct rtd *d, char *buf, size_t n)
{
	const struct rtd_take_meta *rec = rtd_record_meta(d);
	int k;

	k = snprintf(buf, n, "camera %s", rtd_camera_state_name(d->cam.state));
	if (d->cam.state == RTD_CAM_STREAMING && k > 0 && (size_t)k < n)
		k += snprintf(buf + k, n - (size_t)k, " (%.96s, %ux%u %s)",
			      d->cam.info.device, d->cam.info.width,
			      d->cam.info.height,
			      rtd_pixfmt_fourcc(d->cam.info.fmt));
	if (k > 0 && (size_t)k < n)
		k += snprintf(buf + k, n - (size_t)k, "; %zu take%s; %zu client%s",
			      d->n_takes, d->n_takes == 1 ? "" : "s",
			      d->n_clients, d->n_clients == 1 ? "" : "s");
	if (rec && k > 0 && (size_t)k < n)
		snprintf(buf + k, n - (size_t)k, "; recording '%.64s'", rec->name);
}

void rtd_notify_ready(struct rtd *d)
{
	char line[sizeof(d->status) + 16];

	status_text(d, d->status, sizeof(d->status));
	snprintf(line, sizeof(line), "READY=1\nSTATUS=%s", d->status);
	notify_send(line);
}

void rtd_notify_status(struct rtd *d)
{
	char now[sizeof(d->status)], line[sizeof(d->status) + 8];

	status_text(d, now, sizeof(now));
	if (!strcmp(now, d->status))
		return;
	memcpy(d->status, now, sizeof(now));
	snprintf(line, sizeof(line), "STATUS=%s", now);
	notify_send(line);
}

void rtd_notify_watchdog(struct rtd *d, int64_t now_us)
{
	if (!d->watchdog_usec)
		return;
	/* The loop is alive: we are in it. The capture side must be too, or
	 * the service manager should restart us. */
	if (!rtd_camera_alive(&d->cam, now_us)) {
		rt_log_once(&warned_stall, LOG_ERR,
			    "no frame from the camera for %lld s while streaming: not feeding the watchdog",
			    (long long)(RTD_CAM_STALL_US / 1000000));
		return;
	}
	rt_log_rearm(&warned_stall);
	notify_send("WATCHDOG=1");
}

void rtd_notify_stopping(void)
{
	notify_send("STOPPING=1");
}

void rtd_notify_reloading(void)
{
	notify_send("RELOADING=1");
}
