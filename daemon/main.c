/* main.c: retimed, the daemon: command line, configuration, start-up in
 * order (signals blocked, state directory scanned, workers, camera, socket,
 * READY=1), the loop, and an orderly stop (a recording is saved, queued
 * saves finish, clients get what was queued for them).
 *
 *   retimed [--config FILE] [--state-dir DIR] [--socket PATH]
 *           [--device DEV|none] [--set SECTION.KEY=VALUE]... [--verbose]
 *   retimed --check-config [FILE]
 * Exit status: 0 after SIGTERM/SIGINT, 1 on a start-up failure (logged),
 * 2 on a usage or configuration error. */
#include <errno.h>
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define RT_LOG_TAG "retimed"
#include "base/rt_cleanup.h"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/call.h"
#include "daemon/store.h"
#include "daemon/takes.h"

#define EXIT_USAGE 2

struct args {
	const char	*config;
	int		config_given;
	int		check;
	const char	*sets[64];	/* SECTION.KEY=VALUE, in order */
	size_t		n_sets;
};

static void usage(FILE *f)
{
	fprintf(f,
		"Usage: retimed [OPTIONS]\n"
		"       retimed --check-config [FILE]\n"
		"The retime daemon: records takes from the camera and answers\n"
		"correspondence and retime requests on a Unix socket (retimed(8)).\n\n"
		"  -c, --config FILE       configuration file (default %s)\n"
		"      --check-config [FILE]  validate, print the effective configuration, exit\n"
		"  -s, --state-dir DIR     takes live here ([storage] state_dir)\n"
		"  -S, --socket PATH       listen here ([server] socket)\n"
		"  -d, --device DEV        camera ([camera] device; \"none\": no camera)\n"
		"      --set SEC.KEY=VAL   any configuration key, e.g. server.max_clients=8\n"
		"  -v, --verbose           debug messages\n"
		"  -h, --help, -V, --version\n",
		RTD_DEFAULT_CONFIG);
}

static int add_set(struct args *a, const char *s)
{
	if (a->n_sets == RT_ARRAY_SIZE(a->sets))
		return -E2BIG;
	a->sets[a->n_sets++] = s;
	return 0;
}

static int parse_args(int argc, char **argv, struct args *a, char *buf,
		      size_t bufsize)
{
	static const struct option opts[] = {
		{ "config", required_argument, NULL, 'c' },
		{ "check-config", optional_argument, NULL, 'C' },
		{ "state-dir", required_argument, NULL, 's' },
		{ "socket", required_argument, NULL, 'S' },
		{ "device", required_argument, NULL, 'd' },
		{ "set", required_argument, NULL, 'o' },
		{ "verbose", no_argument, NULL, 'v' },
		{ "help", no_argument, NULL, 'h' },
		{ "version", no_argument, NULL, 'V' },
		{ 0 },
	};
	size_t used = 0;
	int c;

	a->config = RTD_DEFAULT_CONFIG;
	while ((c = getopt_long(argc, argv, "c:s:S:d:vhV", opts, NULL)) != -1) {
		const char *key = NULL;

		switch (c) {
		case 'c':
			a->config = optarg;
			a->config_given = 1;
			break;
		case 'C':
			a->check = 1;
			/* "--check-config FILE" as well as "--check-config=FILE". */
			if (!optarg && optind < argc && argv[optind][0] != '-')
				optarg = argv[optind++];
			if (optarg) {
				a->config = optarg;
				a->config_given = 1;
			}
			break;
		case 's':
			key = "storage.state_dir";
			break;
		case 'S':
			key = "server.socket";
			break;
		case 'd':
			key = "camera.device";
			break;
		case 'o':
			if (add_set(a, optarg) < 0)
				return -E2BIG;
			break;
		case 'v':
			rt_log_set_level(LOG_DEBUG);
			break;
		case 'h':
			usage(stdout);
			exit(0);
		case 'V':
			printf("%s\n", RTD_SERVER_NAME);
			exit(0);
		default:
			return -EINVAL;
		}
		if (key) {
			int n = snprintf(buf + used, bufsize - used, "%s=%s", key, optarg);

			if (n < 0 || (size_t)n >= bufsize - used || add_set(a, buf + used) < 0)
				return -E2BIG;
			used += (size_t)n + 1;
		}
	}
	return optind < argc ? -EINVAL : 0;
}

/* "SECTION.KEY=VALUE" onto the config. */
static int apply_set(struct rtd_config *c, const char *s, char *err, size_t n)
{
	char sec[32], key[64];
	const char *dot = strchr(s, '.'), *eq = strchr(s, '=');

	if (!dot || !eq || dot > eq || (size_t)(dot - s) >= sizeof(sec) ||
	    (size_t)(eq - dot - 1) >= sizeof(key)) {
		snprintf(err, n, "--set '%s': expected SECTION.KEY=VALUE", s);
		return -EINVAL;
	}
	snprintf(sec, sizeof(sec), "%.*s", (int)(dot - s), s);
	snprintf(key, sizeof(key), "%.*s", (int)(eq - dot - 1), dot + 1);
	return rtd_config_set(c, sec, key, eq + 1, err, n);
}

static int build_config(const struct args *a, struct rtd_config *c,
			char *err, size_t n)
{
	int r;

	rtd_config_default(c);
	r = rtd_config_load(c, a->config, a->config_given, err, n);
	for (size_t i = 0; r == 0 && i < a->n_sets; i++)
		r = apply_set(c, a->sets[i], err, n);
	if (r == 0)
		r = rtd_config_check(c, err, n);
	return r;
}

/* ---- reload ---- */

static struct args g_args;

/* SIGHUP: reads the config again and applies what can change live. */
static void reload(struct rtd *d)
{
	struct rtd_config c;
	char err[1024];

	rtd_notify_reloading();
	if (build_config(&g_args, &c, err, sizeof(err)) < 0) {
		rt_log(LOG_ERR, "reload: %s: keeping the running configuration", err);
		rtd_notify_ready(d);
		return;
	}
	if (strcmp(c.state_dir, d->cfg.state_dir) || strcmp(c.socket_path, d->cfg.socket_path))
		rt_log(LOG_WARNING, "reload: the state directory and the socket change only at restart, ignoring");
	snprintf(c.state_dir, sizeof(c.state_dir), "%s", d->cfg.state_dir);
	snprintf(c.socket_path, sizeof(c.socket_path), "%s", d->cfg.socket_path);
	d->cfg = c;
	d->limits.max_line_bytes = c.max_line_bytes;
	d->limits.max_clients = c.max_clients;
	d->limits.client_out_bytes = c.client_out_bytes;
	d->limits.client_stall_s = c.client_stall_s;
	d->cam.controls = c.controls;
	/* A new camera setting takes effect now, unless a take records. */
	if (!d->rec && d->cam.state != RTD_CAM_NONE)
		rtd_record_open_camera(d);
	rt_log(LOG_INFO, "configuration reloaded from %s",
	       c.source[0] ? c.source : "defaults");
	rtd_notify_ready(d);
}

/* ---- start and stop ---- */

static int start(struct rtd *d)
{
	int r;

	d->start_us = rtd_now_us();
	d->listen_fd = d->sig_fd = d->timer_fd = d->epfd = -1;
	rtd_dispatch_table(&d->table);
	if (rt_rpc_table_check(&d->table) < 0)
		abort();
	rt_rpc_limits_default(&d->limits);
	d->limits.max_line_bytes = d->cfg.max_line_bytes;
	d->limits.max_clients = d->cfg.max_clients;
	d->limits.client_out_bytes = d->cfg.client_out_bytes;
	d->limits.client_stall_s = d->cfg.client_stall_s;
	if ((r = rtd_record_init(d)) < 0 || (r = rtd_loop_signals(d)) < 0 || (r = rtd_takes_load(d)) < 0 ||
	    (r = rtd_cache_new(&d->cache)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FAIR, "rt-compute",
				&d->compute)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FIFO, "rt-store",
				&d->store)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FIFO, "rt-parse",
				&d->parse)) < 0 ||
	    (r = rtd_camera_init(&d->cam, &d->cfg)) < 0)
		return r;
	if (d->cam.state != RTD_CAM_NONE)
		rtd_record_open_camera(d);	/* absent is fine: retried */
	if ((r = rtd_listen_open(d)) < 0)
		return r;
	d->watchdog_usec = rtd_notify_watchdog_usec();
	return rtd_loop_init(d);
}

static void close_clients(struct rtd *d)
{
	for (struct rtd_client *c = d->clients; c; c = c->next)
		rtd_client_close(c, "server stopping");
	rtd_client_reap(d);
}

static void stop(struct rtd *d)
{
	rtd_notify_stopping();
	rtd_listen_close(d);
	/* A take still recording is saved, unsaved ones get a last try, then
	 * every queued job runs. */
	rtd_record_end(d, 0);
	rtd_takes_retry(d, INT64_MAX);
	/* Parsed lines may still start calls on the other two; queued ones
	 * are not parsed. */
	rtd_parse_drop_queued(d);
	rtd_worker_free(d->parse, d);
	d->parse = NULL;
	rtd_worker_free(d->compute, d);
	d->compute = NULL;
	rtd_worker_free(d->store, d);
	d->store = NULL;
	if (d->cam.queue)
		rtd_camera_fini(&d->cam);
	close_clients(d);
	rtd_takes_free(d);
	rtd_cache_free(d->cache);
	rtd_record_fini(d);
	rtd_loop_fini(d);
}

static int check_config(const struct args *a)
{
	struct rtd_config c;
	char err[1024];

	if (build_config(a, &c, err, sizeof(err)) < 0) {
		fprintf(stderr, "retimed: %s\n", err);
		return EXIT_USAGE;
	}
	rtd_config_print(&c, stdout);
	return 0;
}

int main(int argc, char **argv)
{
	static struct rtd d;
	static char buf[3 * RTD_PATH_MAX];	/* g_args.sets point here */
	char err[1024];
	int r;

	/* A client gone mid-write is an error return, never a signal; a
	 * file-size limit is EFBIG (a storage error), not a kill. */
	signal(SIGPIPE, SIG_IGN);
	signal(SIGXFSZ, SIG_IGN);
	if (parse_args(argc, argv, &g_args, buf, sizeof(buf)) < 0) {
		usage(stderr);
		return EXIT_USAGE;
	}
	if (g_args.check)
		return check_config(&g_args);
	if (build_config(&g_args, &d.cfg, err, sizeof(err)) < 0) {
		rt_log(LOG_ERR, "%s", err);
		return EXIT_USAGE;
	}
	d.config_path = g_args.config;
	r = start(&d);
	if (r == 0) {
		rt_log(LOG_INFO, "%s ready (camera %s)", RTD_SERVER_NAME,
		       rtd_camera_state_name(d.cam.state));
		rtd_notify_ready(&d);
		while ((r = rtd_loop_run(&d)) == RTD_LOOP_RELOAD)
			reload(&d);
	} else {
		rt_log(LOG_ERR, "start-up failed: %s", rt_strerror(r));
	}
	stop(&d);
	return r < 0 ? 1 : 0;
}
