/* peer.c: who a client is and what it may do (peer.h). */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/fsuid.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#define RT_LOG_TAG "peer"
#include "base/rt_err.h"
#include "base/rt_log.h"
#include "daemon/peer.h"

#define MAX_GROUPS 256

/* uid's groups (gid first), from the user database; 1 entry when uid has
 * no passwd entry. */
static int groups_of(uid_t uid, gid_t gid, gid_t *out, int cap)
{
	char buf[4096];
	struct passwd pw, *res = NULL;
	int n = cap;

	out[0] = gid;
	if (getpwuid_r(uid, &pw, buf, sizeof(buf), &res) != 0 || !res)
		return 1;
	if (getgrouplist(res->pw_name, gid, out, &n) < 0)
		return cap;	/* more than cap: the first cap of them */
	return n;
}

static int in_group(uid_t uid, gid_t gid, gid_t want)
{
	gid_t g[MAX_GROUPS];
	int n = groups_of(uid, gid, g, MAX_GROUPS);

	for (int i = 0; i < n; i++)
		if (g[i] == want)
			return 1;
	return 0;
}

int rtd_peer_is_admin(const char *admin_group, uid_t uid, gid_t gid)
{
	char buf[4096];
	struct group gr, *res = NULL;

	if (uid == 0 || uid == geteuid())
		return 1;
	if (!admin_group || !admin_group[0] ||
	    getgrnam_r(admin_group, &gr, buf, sizeof(buf), &res) != 0 || !res)
		return 0;
	return in_group(uid, gid, res->gr_gid);
}

void rtd_peer_creds(struct rtd *d, uint64_t client_id, uid_t *ret_uid,
		    gid_t *ret_gid)
{
	struct rtd_client *c = client_id ? rtd_client_find(d, client_id) : NULL;

	*ret_uid = c ? c->uid : geteuid();
	*ret_gid = c ? c->gid : getegid();
}

int rtd_peer_may_change(struct rtd *d, uint64_t client_id,
			const struct rtd_take_meta *m, const char *what,
			struct rt_rpc_err *err)
{
	uid_t uid;
	gid_t gid;

	if (!client_id)
		return 0;	/* the daemon's own call */
	rtd_peer_creds(d, client_id, &uid, &gid);
	if ((m->owner_uid >= 0 && (uid_t)m->owner_uid == uid) ||
	    rtd_peer_is_admin(d->cfg.admin_group, uid, gid))
		return 0;
	if (m->owner_uid < 0)
		rt_rpc_err_msg(err, -EPERM, "not permitted: take '%s' has no owner "
			       "(made before takes had owners): only an admin may %s it",
			       m->id, what);
	else
		rt_rpc_err_msg(err, -EPERM, "not permitted: take '%s' is uid %lld's: "
			       "only its owner or an admin may %s it", m->id,
			       (long long)m->owner_uid, what);
	rt_rpc_err_data(err, "owner_uid", m->owner_uid < 0 ? json_null() :
			json_integer(m->owner_uid));
	rt_rpc_err_data(err, "uid", json_integer(uid));
	return -EPERM;
}

/* ---- opening a file as the client ---- */

struct creds {
	gid_t	groups[MAX_GROUPS];
	int	n;
};

/* This thread's filesystem identity becomes (uid, gid, uid's groups);
 * the raw syscall for the groups, as glibc's setgroups() would change
 * every thread's. */
static int become(uid_t uid, gid_t gid, struct creds *saved)
{
	gid_t g[MAX_GROUPS];
	int n = groups_of(uid, gid, g, MAX_GROUPS);

	saved->n = getgroups(MAX_GROUPS, saved->groups);
	if (saved->n < 0)
		return -errno;
	if (syscall(SYS_setgroups, (size_t)n, g) < 0)
		return -errno;
	setfsgid(gid);
	setfsuid(uid);
	if ((uid_t)setfsuid((uid_t)-1) != uid ||
	    (gid_t)setfsgid((gid_t)-1) != gid)
		return -EPERM;
	return 0;
}

static void unbecome(const struct creds *saved)
{
	setfsuid(geteuid());
	setfsgid(getegid());
	if (syscall(SYS_setgroups, (size_t)saved->n, saved->groups) < 0 ||
	    (uid_t)setfsuid((uid_t)-1) != geteuid()) {
		/* Never carry on with another's rights. */
		rt_log(LOG_CRIT, "could not take back the daemon's credentials: %s",
		       rt_strerror(-errno));
		abort();
	}
}

/* A daemon that cannot take the client's identity judges by the file's
 * own bits. */
static int client_may_read(const struct stat *st, uid_t uid, gid_t gid)
{
	if (st->st_uid == uid)
		return !!(st->st_mode & S_IRUSR);
	if (st->st_mode & S_IROTH)
		return 1;
	return (st->st_mode & S_IRGRP) && in_group(uid, gid, st->st_gid);
}

static int open_file(const char *path)
{
	int fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);

	return fd < 0 ? -errno : fd;
}

int rtd_peer_open(const char *path, uid_t uid, gid_t gid, int *ret_fd,
		  char *why, size_t why_size)
{
	struct stat st;
	struct creds saved;
	int impersonate = geteuid() == 0 && uid != 0;
	int fd, r;

	if (impersonate) {
		r = become(uid, gid, &saved);
		fd = r < 0 ? r : open_file(path);
		unbecome(&saved);
		if (r < 0) {
			snprintf(why, why_size, "could not take uid %u's rights (%s)",
				 (unsigned)uid, rt_strerror(r));
			return r;
		}
	} else {
		fd = open_file(path);
	}
	if (fd < 0) {
		snprintf(why, why_size, "%s (opened with the rights of uid %u)",
			 rt_strerror(fd), (unsigned)uid);
		return fd;
	}
	if (fstat(fd, &st) < 0) {
		r = -errno;
		close(fd);
		snprintf(why, why_size, "%s", rt_strerror(r));
		return r;
	}
	if (!S_ISREG(st.st_mode)) {
		close(fd);
		snprintf(why, why_size, "not a regular file (%s)",
			 S_ISDIR(st.st_mode) ? "a directory" :
			 S_ISFIFO(st.st_mode) ? "a FIFO" :
			 S_ISSOCK(st.st_mode) ? "a socket" : "a device");
		return -EINVAL;
	}
	if (!impersonate && uid != geteuid() && uid != 0 &&
	    !client_may_read(&st, uid, gid)) {
		close(fd);
		snprintf(why, why_size, "uid %u may not read it (the daemon runs "
			 "as uid %u and judges by the file's mode)", (unsigned)uid,
			 (unsigned)geteuid());
		return -EPERM;
	}
	/* Blocking from here: a regular file never waits, and the readers
	 * expect plain reads. */
	fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
	*ret_fd = fd;
	return 0;
}
