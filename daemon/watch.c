/* watch.c: the epoll set's registrations, for the loop's own sources and
 * every client's socket: one epoll_ctl, so that client.c need not call
 * up into loop.c. Costs: a system call. */
#include <errno.h>
#include <sys/epoll.h>

#include "daemon/daemon.h"

int rtd_watch(struct rtd *d, int fd, struct rtd_src *src, uint32_t events,
	      int modify)
{
	struct epoll_event ev = { .events = events, .data.ptr = src };

	if (epoll_ctl(d->epfd, modify ? EPOLL_CTL_MOD : EPOLL_CTL_ADD, fd, &ev) < 0)
		return -errno;
	return 0;
}
