/* peer.h: who a client is, and what it may do (docs/protocol.md,
 * "Who may do what").
 *
 * The socket's group says who may talk to the daemon at all. Past that:
 * - a take belongs to the uid of the client that made it (take.start,
 *   take.import); anyone connected may read it (list, get, export,
 *   correspond, retime), but renaming, deleting, saving again or stopping
 *   it is for its owner or an admin: root, the daemon's own user, or a
 *   member of retimed.conf's [server] admin_group;
 * - a file named by take.import's path is opened with the client's rights,
 *   never the daemon's: a daemon running as root opens it under the
 *   client's uid, gid and groups (per-thread filesystem credentials,
 *   setfsuid/setfsgid and the raw setgroups syscall, which glibc would
 *   otherwise apply to every thread), then takes its own back; a daemon
 *   running as another user opens it as itself and refuses it unless the
 *   file's owner, group or other bits would let the client read it. Only
 *   regular files are taken. The readers then read that open file (its
 *   /proc/self/fd path), so what was checked is what is read.
 * Costs: a group lookup (getgrouplist) per check of a non-owner. */
#ifndef RT_DAEMON_PEER_H
#define RT_DAEMON_PEER_H

#include <sys/types.h>

#include "daemon/daemon.h"
#include "daemon/take.h"

/* 1 when uid (primary group gid) is root, the daemon's user, or in
 * admin_group (a group name; "" or unknown: no such group). */
int rtd_peer_is_admin(const char *admin_group, uid_t uid, gid_t gid);

/* 0 when the client may change take m (what: "rename", ...); else -EPERM
 * with err saying whose it is (data: owner_uid, uid). A call with no
 * client (the daemon's own save) may. */
int rtd_peer_may_change(struct rtd *d, uint64_t client_id,
			const struct rtd_take_meta *m, const char *what,
			struct rt_rpc_err *err);

/* The uid and gid of the client (the daemon's own when it has gone). */
void rtd_peer_creds(struct rtd *d, uint64_t client_id, uid_t *ret_uid,
		    gid_t *ret_gid);

/* Opens path read-only with the rights of (uid, gid), as above. 0 and *fd,
 * or -EACCES/-ENOENT/... as the client would have met them, -EPERM when a
 * non-root daemon cannot tell that the client may read it, -EINVAL for a
 * file that is not a regular file (why says which). */
int rtd_peer_open(const char *path, uid_t uid, gid_t gid, int *ret_fd,
		  char *why, size_t why_size);

#endif
