/* fuzz_daemon.c: libFuzzer target for retimed's request path: a real
 * daemon context (the daemon/ objects as built, on protocol/, formats/,
 * core/) with its listening socket, client connections, output queues,
 * the compute and storage workers, the result cache and a state directory
 * holding two takes, but no camera (device "none": take.start and
 * camera.set answer -32002, and no capture thread runs, so an input's
 * outcome depends on its bytes only).
 *
 * Each input is what one client sends on one connection: the harness
 * connects to the daemon's socket, the daemon accepts (rtd_client_accept),
 * the bytes are written and the write side shut (EOF), and the harness
 * then runs the loop's dispatch (client I/O, worker completions) until the
 * client is closed and both workers are idle. Every line the daemon sends
 * must read back as a JSON-RPC result, error or event; none may be an
 * internal error (-32603: "out of memory, a bug"); the connection must be
 * closed only at its EOF or after a line over the limit (any other close
 * drops replies owed); and the whole must settle within SETTLE_S.
 *
 * Between inputs the state is put back as it was: takes an input imported
 * are deleted from the state directory, renamed or deleted ones rewritten,
 * the list rebuilt, the cache emptied; a crash then replays from its input
 * alone. The two takes are the bundled fixture signals
 * (fixtures/bouncing_ball_retiming/{ref,new}.csv) under the ids the
 * protocol's examples use, so docs/protocol.md's requests are seeds as
 * they stand.
 *
 * Not covered: recording (take.start with a camera, take.stop saving a
 * take): a camera brings capture and analysis threads whose timing no
 * input controls; the integration tests drive them through the virtual
 * V4L2 device. take.import with a "path" runs for real on whatever file
 * it names (an unknown path, the usual case, fails at once). */
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <signal.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "base/rt_log.h"
#include "daemon/daemon.h"
#include "daemon/store.h"
#include "formats/signal_csv.h"
#include "fuzz/fuzz.h"

#ifndef RT_FUZZ_FIXTURES
#define RT_FUZZ_FIXTURES "fixtures"
#endif

#define SETTLE_S	20	/* an input not done by then is a hang */
#define N_BASE		2

struct base_take {
	const char	*id;
	const char	*csv;
	enum rtd_role	role;
	struct rtd_take_meta meta;	/* as loaded from the state directory */
	struct rtd_signals *sig;
};

static struct base_take base[N_BASE] = {
	{ "20251213-163501-ref-1", "ref.csv", RTD_ROLE_REFERENCE, { 0 }, NULL },
	{ "20251213-163420-new-1", "new.csv", RTD_ROLE_NEW, { 0 }, NULL },
};

static struct rtd d;
static char state_dir[64];
static int echo;		/* RT_FUZZ_ECHO set: print what the daemon sends */

static void die(const char *what, int r)
{
	fprintf(stderr, "fuzz_daemon: %s: %s\n", what, strerror(r < 0 ? -r : r));
	abort();
}

/* ---- set-up ---- */

static void set(const char *sec, const char *key, const char *value)
{
	char err[256];

	if (rtd_config_set(&d.cfg, sec, key, value, err, sizeof(err)) < 0) {
		fprintf(stderr, "fuzz_daemon: %s\n", err);
		abort();
	}
}

static void configure(void)
{
	char sock[96], err[256];

	snprintf(state_dir, sizeof(state_dir), "%s/rt-fuzz-XXXXXX",
		 access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
	if (!mkdtemp(state_dir))
		die("mkdtemp", -errno);
	snprintf(sock, sizeof(sock), "%s/retimed.sock", state_dir);
	rtd_config_default(&d.cfg);
	set("camera", "device", "none");
	set("storage", "state_dir", state_dir);
	set("server", "socket", sock);
	/* Small enough that an input can pass it. */
	set("server", "max_line_bytes", "8192");
	if (rtd_config_check(&d.cfg, err, sizeof(err)) < 0) {
		fprintf(stderr, "fuzz_daemon: %s\n", err);
		abort();
	}
}

/* A fixture CSV as a take on disk, written by the store as a save does. */
static void write_base(struct base_take *b)
{
	static const char names[1][RT_EXTRACT_NAME_MAX] = { "s" };
	struct rt_csv_signal csv = { 0 };
	struct rt_fmt_err fe = { 0 };
	struct rtd_take_meta m;
	struct rtd_signals *s;
	char path[512];
	int r;

	snprintf(path, sizeof(path), "%s/bouncing_ball_retiming/%s",
		 RT_FUZZ_FIXTURES, b->csv);
	if ((r = rt_signal_csv_read(path, NULL, &csv, &fe)) < 0) {
		fprintf(stderr, "fuzz_daemon: %s\n", fe.msg);
		abort();
	}
	s = rtd_signals_new(1, names);
	for (size_t i = 0; s && i < csv.n; i++)
		if (rtd_signals_append(s, csv.t_s[i], &csv.v[i], 0) < 0)
			die("append", -ENOMEM);
	rt_csv_signal_clear(&csv);
	if (!s)
		die("signals", -ENOMEM);
	rtd_take_meta_init(&m);
	snprintf(m.id, sizeof(m.id), "%s", b->id);
	snprintf(m.name, sizeof(m.name), "bounce %s", b->csv);
	snprintf(m.source, sizeof(m.source), "import");
	m.role = b->role;
	m.frame_at_t0 = 3;
	m.scene_fps = 59.94005994005994;
	rtd_take_meta_from_signals(&m, s);
	if ((r = rtd_store_save(state_dir, &m, s, NULL)) < 0)
		die("save", r);
	rtd_signals_unref(s);
}

static void found(void *user, const struct rtd_take_meta *m,
		  struct rtd_signals *s)
{
	(void)user;
	for (size_t i = 0; i < N_BASE; i++)
		if (!strcmp(base[i].id, m->id)) {
			base[i].meta = *m;
			base[i].sig = s;
			return;
		}
	rtd_signals_unref(s);
}

/* The takes as the daemon loads them at start (rtd_store_scan). */
static void load_base(void)
{
	size_t skipped = 0;
	int r = rtd_store_init(state_dir);

	if (r < 0)
		die("store init", r);
	for (size_t i = 0; i < N_BASE; i++)
		write_base(&base[i]);
	if ((r = rtd_store_scan(state_dir, found, NULL, &skipped)) < 0)
		die("scan", r);
	for (size_t i = 0; i < N_BASE; i++)
		if (!base[i].sig)
			die(base[i].id, -ENOENT);
}

static void watch_worker(rtd_worker *w, struct rtd_src *src,
			 enum rtd_src_kind kind)
{
	int r;

	src->kind = kind;
	if ((r = rtd_loop_watch(&d, rtd_worker_fd(w), src, EPOLLIN, 0)) < 0)
		die("epoll", r);
}

/* What main.c's start() does, less signals, camera and watchdog. */
static void start(void)
{
	int r;

	d.start_us = rtd_now_us();
	d.listen_fd = d.sig_fd = d.timer_fd = -1;
	d.table = (struct rt_rpc_table){ rtd_methods, rtd_n_methods };
	if (rt_rpc_table_check(&d.table) < 0)
		die("method table", -EINVAL);
	rt_rpc_limits_default(&d.limits);
	d.limits.max_line_bytes = d.cfg.max_line_bytes;
	d.limits.max_clients = d.cfg.max_clients;
	d.limits.client_out_bytes = d.cfg.client_out_bytes;
	d.history = calloc(RTD_HISTORY, sizeof(*d.history));
	d.epfd = epoll_create1(EPOLL_CLOEXEC);
	if (!d.history || d.epfd < 0)
		die("start", -ENOMEM);
	if ((r = rtd_cache_new(&d.cache)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FAIR, "rt-compute",
				&d.compute)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FIFO, "rt-store",
				&d.store)) < 0 ||
	    (r = rtd_worker_new(RTD_JOBS_MAX, RTD_WORKER_FIFO, "rt-parse",
				&d.parse)) < 0 ||
	    (r = rtd_camera_init(&d.cam, &d.cfg)) < 0 ||
	    (r = rtd_listen_open(&d)) < 0)
		die("start", r);
	watch_worker(d.compute, &d.src_compute, RTD_SRC_COMPUTE);
	watch_worker(d.store, &d.src_store, RTD_SRC_STORE);
	watch_worker(d.parse, &d.src_parse, RTD_SRC_PARSE);
}

static void rebuild_list(void);

static int remove_one(const char *path, const struct stat *st, int flag,
		      struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path) < 0 ? -1 : 0;
}

/* The state directory goes with a run that ends normally (a crash keeps
 * it, with the takes as they were). */
static void remove_state(void)
{
	nftw(state_dir, remove_one, 16, FTW_DEPTH | FTW_PHYS);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc;
	(void)argv;
	/* The daemon's own choices (main.c): a client gone mid-write is an
	 * error return, not a signal. */
	signal(SIGPIPE, SIG_IGN);
	rt_log_set_level(getenv("RT_FUZZ_LOG") ? LOG_DEBUG : LOG_EMERG);
	echo = getenv("RT_FUZZ_ECHO") != NULL;
	configure();
	atexit(remove_state);
	load_base();
	start();
	rebuild_list();
	return 0;
}

/* ---- one input ---- */

struct peer {
	int	fd;
	char	*buf;		/* what the daemon sent, not yet split */
	size_t	len;
	size_t	cap;
	int	eof;
};

/* Every line the daemon sends is a reply or an event, never -32603. */
static void check_line(const char *line, size_t len)
{
	struct rt_rpc_msg m;
	struct rt_fmt_err fe = { 0 };

	if (echo)
		fprintf(stderr, "<- %.*s\n", (int)len, line);
	FUZZ_CHECK(rt_rpc_parse_reply(line, len, &m, &fe) == 0);
	if (m.kind == RT_RPC_MSG_ERROR) {
		if (m.code == RT_RPC_INTERNAL_ERROR)
			fprintf(stderr, "fuzz_daemon: %.*s\n", (int)len, line);
		FUZZ_CHECK(m.code != RT_RPC_INTERNAL_ERROR);
	}
	rt_rpc_msg_clear(&m);
}

static void split_lines(struct peer *p)
{
	size_t from = 0;
	char *lf;

	while ((lf = memchr(p->buf + from, '\n', p->len - from))) {
		size_t n = (size_t)(lf - (p->buf + from));

		check_line(p->buf + from, n);
		from += n + 1;
	}
	memmove(p->buf, p->buf + from, p->len - from);
	p->len -= from;
}

/* Reads what the daemon sent so far (the socket is non-blocking). */
static void drain(struct peer *p)
{
	for (;;) {
		ssize_t n;

		if (p->cap - p->len < 65536) {
			p->cap = p->cap ? 2 * p->cap : 1 << 17;
			p->buf = realloc(p->buf, p->cap);
			if (!p->buf)
				die("peer buffer", -ENOMEM);
		}
		n = read(p->fd, p->buf + p->len, p->cap - p->len);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0) {
			p->eof |= n == 0;
			break;
		}
		p->len += (size_t)n;
	}
	split_lines(p);
}

static int connect_client(void)
{
	struct sockaddr_un addr = { .sun_family = AF_UNIX };
	int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);

	snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", d.cfg.socket_path);
	if (fd < 0 || connect(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0)
		die("connect", -errno);
	rtd_client_accept(&d);
	FUZZ_CHECK(d.n_clients == 1 && d.clients);
	return fd;
}

static void send_all(int fd, const uint8_t *data, size_t size)
{
	while (size > 0) {
		ssize_t n = write(fd, data, size);

		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0)
			die("write", -errno);
		data += n;
		size -= (size_t)n;
	}
	shutdown(fd, SHUT_WR);
}

/* loop.c's dispatch for the sources this daemon has. */
static void on_event(struct rtd_src *src, uint32_t events)
{
	if (src->kind == RTD_SRC_COMPUTE)
		rtd_worker_complete(d.compute, &d);
	else if (src->kind == RTD_SRC_STORE)
		rtd_worker_complete(d.store, &d);
	else if (src->kind == RTD_SRC_PARSE)
		rtd_worker_complete(d.parse, &d);
	else if (src->kind == RTD_SRC_CLIENT)
		rtd_client_io((struct rtd_client *)src, events);
}

/* The daemon closes a connection at its EOF, or after a line over the
 * limit (closing): any other close (out of memory for a reply, a write
 * error) loses replies the client is owed. */
static void check_close(struct rtd_client **cur)
{
	if (!*cur || !(*cur)->dead)
		return;
	FUZZ_CHECK((*cur)->eof || (*cur)->closing);
	*cur = NULL;
}

static int settled(void)
{
	return d.n_clients == 0 && rtd_worker_pending(d.compute) == 0 &&
	       rtd_worker_pending(d.store) == 0 &&
	       rtd_worker_pending(d.parse) == 0;
}

static void pump(struct peer *p)
{
	int64_t deadline = rtd_now_us() + SETTLE_S * 1000000LL;
	struct rtd_client *cur = d.clients;
	struct epoll_event ev[16];

	while (!settled()) {
		int n = epoll_wait(d.epfd, ev, 16, 10);

		for (int i = 0; i < n; i++) {
			on_event(ev[i].data.ptr, ev[i].events);
			check_close(&cur);
		}
		rtd_client_reap(&d);
		drain(p);
		FUZZ_CHECK(rtd_now_us() < deadline);
	}
	rtd_client_reap(&d);
	while (!p->eof)
		drain(p);
	/* The daemon closed after whole lines only. */
	FUZZ_CHECK(p->len == 0);
}

/* ---- back to the start state ---- */

static struct base_take *base_of(const char *id)
{
	for (size_t i = 0; i < N_BASE; i++)
		if (!strcmp(base[i].id, id))
			return &base[i];
	return NULL;
}

static void free_list(void)
{
	while (d.takes) {
		struct rtd_take *t = d.takes;

		d.takes = t->next;
		rtd_signals_unref(t->sig);
		free(t);
	}
	d.n_takes = 0;
}

static void rebuild_list(void)
{
	free_list();
	for (size_t i = 0; i < N_BASE; i++)
		rtd_take_add(&d, &base[i].meta, rtd_signals_ref(base[i].sig));
}

/* Disk first (what the input added, renamed or deleted), then the list. */
static void restore(void)
{
	int seen[N_BASE] = { 0 };
	int r;

	for (struct rtd_take *t = d.takes; t; t = t->next) {
		struct base_take *b = base_of(t->meta.id);

		if (!b) {
			if ((r = rtd_store_delete(state_dir, t->meta.id)) < 0)
				die("delete", r);
			continue;
		}
		seen[b - base] = 1;
		if (strcmp(t->meta.name, b->meta.name) &&
		    (r = rtd_store_write_meta(state_dir, &b->meta)) < 0)
			die("write meta", r);
	}
	for (size_t i = 0; i < N_BASE; i++)
		if (!seen[i] &&
		    (r = rtd_store_save(state_dir, &base[i].meta, base[i].sig, NULL)) < 0)
			die("save", r);
	rebuild_list();
	rtd_cache_free(d.cache);
	if ((r = rtd_cache_new(&d.cache)) < 0)
		die("cache", r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	/* The buffer is kept: a fresh 128 KiB one per input costs an mmap. */
	static struct peer p;

	p.len = 0;
	p.eof = 0;
	p.fd = connect_client();
	send_all(p.fd, data, size);
	if (fcntl(p.fd, F_SETFL, fcntl(p.fd, F_GETFL) | O_NONBLOCK) < 0)
		die("fcntl", -errno);
	pump(&p);
	close(p.fd);
	restore();
	return 0;
}
