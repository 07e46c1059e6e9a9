/* listen.c: the listening Unix socket. Socket activation first
 * (sd_listen_fds: one SOCK_STREAM AF_UNIX socket handed over by
 * retimed.socket, or by a test setting LISTEN_FDS/LISTEN_PID); otherwise
 * bound here at the configured path: a stale socket file (nobody accepts
 * on it) is replaced, a live one is an error (another daemon runs), and
 * the file gets its mode (0660) and group ("retimed", when that group
 * exists) before listen(), so nobody connects through looser
 * permissions in between. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#define RT_LOG_TAG "listen"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/daemon.h"

#define BACKLOG 64

static int from_systemd(struct rtd *d)
{
	int n = sd_listen_fds(1), fd = SD_LISTEN_FDS_START;

	if (n <= 0)
		return n;
	for (int i = 1; i < n; i++)
		close(SD_LISTEN_FDS_START + i);
	if (n > 1)
		rt_log(LOG_WARNING, "%d sockets passed, using the first, ignoring", n);
	if (sd_is_socket_unix(fd, SOCK_STREAM, 1, NULL, 0) <= 0) {
		rt_log(LOG_ERR, "the passed fd %d is not a listening Unix stream socket", fd);
		return -EINVAL;
	}
	if (fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK) < 0 ||
	    fcntl(fd, F_SETFD, FD_CLOEXEC) < 0)
		return -errno;
	d->listen_fd = fd;
	d->listen_activated = 1;
	rt_log(LOG_INFO, "listening on the socket systemd passed");
	return 1;
}

/* 1 when something accepts connections at addr. */
static int socket_alive(const struct sockaddr_un *addr)
{
	int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	int alive;

	if (fd < 0)
		return 0;
	alive = connect(fd, (const struct sockaddr *)addr, sizeof(*addr)) == 0;
	close(fd);
	return alive;
}

static int clear_path(const struct sockaddr_un *addr)
{
	struct stat st;

	if (lstat(addr->sun_path, &st) < 0)
		return errno == ENOENT ? 0 : -errno;
	if (!S_ISSOCK(st.st_mode)) {
		rt_log(LOG_ERR, "%s exists and is not a socket", addr->sun_path);
		return -EEXIST;
	}
	if (socket_alive(addr)) {
		rt_log(LOG_ERR, "%s: another retimed is listening there", addr->sun_path);
		return -EADDRINUSE;
	}
	if (unlink(addr->sun_path) < 0)
		return -errno;
	rt_log(LOG_NOTICE, "replaced the stale socket %s", addr->sun_path);
	return 0;
}

/* /run/retimed for a daemon started by hand as root (systemd and
 * tmpfiles.d make it otherwise): one level, 0755. */
static int make_parent(const char *path)
{
	char dir[sizeof(((struct sockaddr_un *)0)->sun_path)];
	char *slash;

	snprintf(dir, sizeof(dir), "%s", path);
	slash = strrchr(dir, '/');
	if (!slash || slash == dir)
		return 0;
	*slash = '\0';
	if (mkdir(dir, 0755) < 0 && errno != EEXIST)
		return -errno;
	return 0;
}

/* Mode and group on the socket file: group only when it exists (a user
 * daemon has none, and then the mode alone protects the socket). */
static int set_access(const struct rtd_config *cfg)
{
	struct group *g = cfg->group[0] ? getgrnam(cfg->group) : NULL;

	if (g && chown(cfg->socket_path, (uid_t)-1, g->gr_gid) < 0)
		rt_log(LOG_WARNING, "%s: cannot give it group %s: %s, ignoring",
		       cfg->socket_path, cfg->group, strerror(errno));
	if (chmod(cfg->socket_path, cfg->socket_mode) < 0)
		return -errno;
	return 0;
}

static int bind_here(struct rtd *d)
{
	struct sockaddr_un addr = { .sun_family = AF_UNIX };
	mode_t old;
	int fd, r;

	if (strlen(d->cfg.socket_path) >= sizeof(addr.sun_path))
		return -ENAMETOOLONG;
	strcpy(addr.sun_path, d->cfg.socket_path);
	r = make_parent(addr.sun_path);
	if (r == 0)
		r = clear_path(&addr);
	if (r < 0)
		return r;
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return -errno;
	/* Born owner-only; opened up to the configured mode below. */
	old = umask(0177);
	r = bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0 ? -errno : 0;
	umask(old);
	if (r == 0)
		r = set_access(&d->cfg);
	if (r == 0 && listen(fd, BACKLOG) < 0)
		r = -errno;
	if (r < 0) {
		close(fd);
		return r;
	}
	d->listen_fd = fd;
	rt_log(LOG_INFO, "listening on %s (mode %04o)", d->cfg.socket_path,
	       (unsigned)d->cfg.socket_mode);
	return 0;
}

int rtd_listen_open(struct rtd *d)
{
	int r = from_systemd(d);

	if (r > 0)
		return 0;
	if (r < 0) {
		rt_log(LOG_ERR, "socket activation: %s", rt_strerror(r));
		return r;
	}
	r = bind_here(d);
	if (r < 0)
		rt_log(LOG_ERR, "cannot listen on %s: %s", d->cfg.socket_path,
		       rt_strerror(r));
	return r;
}

void rtd_listen_close(struct rtd *d)
{
	if (d->listen_fd < 0)
		return;
	close(d->listen_fd);
	d->listen_fd = -1;
	/* An activated socket belongs to systemd, which keeps it for the next
	 * start; ours goes with us. */
	if (!d->listen_activated)
		unlink(d->cfg.socket_path);
}
