/* interpose.c: the libc entry points the virtual device replaces, and the
 * real ones behind them (dlsym(RTLD_NEXT), each resolved on first use).
 *
 * Every entry point first asks, lock-free, whether the fd is ours (an
 * atomic table indexed by fd) or the path one of ours (a prefix test on
 * "/dev/", then the config); anything else goes straight to the real
 * libc, so the program's other I/O pays a load and a compare.
 *
 * A device fd is one end of an AF_UNIX socketpair, so poll, ppoll,
 * select, pselect and epoll work on it natively and need no wrapper:
 * the device writes one byte to it per buffer ready to dequeue and
 * DQBUF reads one, so POLLIN means "a DQBUF will not block"; unplugging
 * closes the other end (POLLERR | POLLHUP, see device.c). Only POLLPRI
 * (a pending control event) cannot ride on the socket: poll, ppoll,
 * select and pselect add it (events.c says what that misses). munmap is
 * wrapped only to keep V4L2_BUF_FLAG_MAPPED right: the buffers are a
 * memfd the program maps directly.
 *
 * Tools learn what a node is from /sys/dev/char/81:N/uevent: open and
 * fopen serve that file and its siblings under /sys/class/video4linux
 * from memory (the fake sysfs tree of RT_VV4L2_SYSFS is another thing).
 *
 * Not emulated: fopen() of the node itself, relative paths (a dirfd plus a relative name),
 * directory listings of /dev, and device fds inherited across fork. */
#define RT_LOG_TAG "vv4l2"
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include "base/rt_log.h"
#include "vv4l2.h"

struct vv_real vv_real;

/* The fortified and legacy names have no prototype in glibc 2.36's
 * headers; these are their ABI. */
int __poll_chk(struct pollfd *fds, nfds_t n, int timeout, size_t fdslen);
int __open_2(const char *path, int flags);
int __open64_2(const char *path, int flags);
int __openat_2(int dirfd, const char *path, int flags);
int __openat64_2(int dirfd, const char *path, int flags);
ssize_t __read_chk(int fd, void *buf, size_t n, size_t buflen);
ssize_t __readlink_chk(const char *path, char *buf, size_t n, size_t buflen);
ssize_t __readlinkat_chk(int dirfd, const char *path, char *buf, size_t n,
			 size_t buflen);
char *__realpath_chk(const char *path, char *resolved, size_t resolvedlen);
int __xstat(int ver, const char *path, struct stat *st);
int __lxstat(int ver, const char *path, struct stat *st);
int __fxstat(int ver, int fd, struct stat *st);
int __fxstatat(int ver, int dirfd, const char *path, struct stat *st,
	       int flags);
int __xstat64(int ver, const char *path, struct stat64 *st);
int __lxstat64(int ver, const char *path, struct stat64 *st);
int __fxstat64(int ver, int fd, struct stat64 *st);
int __fxstatat64(int ver, int dirfd, const char *path, struct stat64 *st,
		 int flags);

static void *lookup(const char *name)
{
	static const char msg[] = "vv4l2: the next library lacks a wrapped libc symbol\n";
	void *p = dlsym(RTLD_NEXT, name);

	if (!p) {
		/* No stdio: we may be called from inside it. */
		syscall(SYS_write, 2, msg, sizeof(msg) - 1);
		abort();
	}
	return p;
}

/* Resolved on first use, so a call made before our constructor (from
 * another library's) still reaches libc. */
#define REAL(name)							\
	({								\
		static __typeof__(&name) real_;				\
		__typeof__(&name) p_ =					\
			__atomic_load_n(&real_, __ATOMIC_ACQUIRE);	\
		if (!p_) {						\
			p_ = (__typeof__(&name))lookup(#name);		\
			__atomic_store_n(&real_, p_, __ATOMIC_RELEASE);	\
		}							\
		p_;							\
	})

static pthread_once_t init_once = PTHREAD_ONCE_INIT;

static void init_all(void)
{
	vv_real.open = REAL(open);
	vv_real.openat = REAL(openat);
	vv_real.close = REAL(close);
	vv_real.ioctl = REAL(ioctl);
	vv_real.mmap = REAL(mmap);
	vv_real.munmap = REAL(munmap);
	vv_real.read = REAL(read);
	vv_real.write = REAL(write);
	vv_real.fstat = REAL(fstat);
	vv_real.fcntl = REAL(fcntl);
	vv_real.dup = REAL(dup);
	vv_real.dup3 = REAL(dup3);
	vv_config_load();
	vv_device_init();
}

void vv_init(void)
{
	pthread_once(&init_once, init_all);
}

/* The fake sysfs tree must exist before the program looks for the
 * camera there, which is before it opens anything. */
__attribute__((constructor)) static void vv_ctor(void)
{
	vv_init();
}

static int fd_is_ours(int fd)
{
	return fd >= 0 && fd < VV_FD_MAX &&
	       atomic_load_explicit(&vv_fds[fd], memory_order_acquire);
}

static int fail(int e)
{
	errno = e;
	return -1;
}

/* ---- open ---- */

/* A read-only memfd holding one of our /sys files. */
static int open_sys(const char *text, int flags)
{
	size_t len = strlen(text);
	int fd;

	if ((flags & O_ACCMODE) != O_RDONLY)
		return fail(EACCES);
	fd = memfd_create("vv4l2-sysfs", (flags & O_CLOEXEC) ? MFD_CLOEXEC : 0);
	if (fd < 0)
		return -1;
	if (REAL(write)(fd, text, len) != (ssize_t)len ||
	    lseek(fd, 0, SEEK_SET) < 0) {
		REAL(close)(fd);
		return fail(EIO);
	}
	return fd;
}

/* 1 and *ret set when the path is ours; 0 to pass through. */
static int open_ours(const char *path, int flags, int *ret)
{
	enum vv_path k = vv_path_kind(path);
	char text[256];
	int fd;
	int s;

	if (k == VV_PATH_NONE) {
		s = vv_sys_file(path, text, sizeof(text));
		if (s == 0)
			return 0;
		*ret = s < 0 ? fail(-s) : open_sys(text, flags);
		return 1;
	}
	if (k == VV_PATH_ABSENT)
		*ret = fail(ENOENT);
	else if (flags & O_DIRECTORY)
		*ret = fail(ENOTDIR);
	else if ((flags & (O_CREAT | O_EXCL)) == (O_CREAT | O_EXCL))
		*ret = fail(EEXIST);
	else if ((fd = vv_dev_open(flags)) < 0)
		*ret = fail(-fd);
	else
		*ret = fd;
	return 1;
}

static int needs_mode(int flags)
{
	return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE;
}

int open(const char *path, int flags, ...)
{
	mode_t mode = 0;
	int r;

	if (needs_mode(flags)) {
		va_list ap;

		va_start(ap, flags);
		mode = va_arg(ap, mode_t);
		va_end(ap);
	}
	if (open_ours(path, flags, &r))
		return r;
	return REAL(open)(path, flags, mode);
}

int open64(const char *path, int flags, ...)
{
	mode_t mode = 0;
	int r;

	if (needs_mode(flags)) {
		va_list ap;

		va_start(ap, flags);
		mode = va_arg(ap, mode_t);
		va_end(ap);
	}
	if (open_ours(path, flags, &r))
		return r;
	return REAL(open64)(path, flags, mode);
}

int openat(int dirfd, const char *path, int flags, ...)
{
	mode_t mode = 0;
	int r;

	if (needs_mode(flags)) {
		va_list ap;

		va_start(ap, flags);
		mode = va_arg(ap, mode_t);
		va_end(ap);
	}
	if (open_ours(path, flags, &r))
		return r;
	return REAL(openat)(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char *path, int flags, ...)
{
	mode_t mode = 0;
	int r;

	if (needs_mode(flags)) {
		va_list ap;

		va_start(ap, flags);
		mode = va_arg(ap, mode_t);
		va_end(ap);
	}
	if (open_ours(path, flags, &r))
		return r;
	return REAL(openat64)(dirfd, path, flags, mode);
}

int __open_2(const char *path, int flags)
{
	int r;

	if (open_ours(path, flags, &r))
		return r;
	return REAL(__open_2)(path, flags);
}

int __open64_2(const char *path, int flags)
{
	int r;

	if (open_ours(path, flags, &r))
		return r;
	return REAL(__open64_2)(path, flags);
}

int __openat_2(int dirfd, const char *path, int flags)
{
	int r;

	if (open_ours(path, flags, &r))
		return r;
	return REAL(__openat_2)(dirfd, path, flags);
}

int __openat64_2(int dirfd, const char *path, int flags)
{
	int r;

	if (open_ours(path, flags, &r))
		return r;
	return REAL(__openat64_2)(dirfd, path, flags);
}

/* ---- fopen: libstdc++'s ifstream reads sysfs through it ---- */

static int fopen_ours(const char *path, const char *mode, FILE **ret)
{
	char text[256];
	int s = vv_sys_file(path, text, sizeof(text));
	FILE *f;
	int fd;

	if (s == 0)
		return 0;
	*ret = NULL;
	if (s < 0) {
		errno = -s;
		return 1;
	}
	if (strpbrk(mode, "wa+")) {
		errno = EACCES;
		return 1;
	}
	/* A real fd under the FILE: libstdc++ reads through fileno(). */
	fd = open_sys(text, O_RDONLY | O_CLOEXEC);
	f = fd < 0 ? NULL : fdopen(fd, "r");
	if (!f && fd >= 0)
		REAL(close)(fd);
	*ret = f;
	return 1;
}

FILE *fopen(const char *restrict path, const char *restrict mode)
{
	FILE *f;

	return fopen_ours(path, mode, &f) ? f : REAL(fopen)(path, mode);
}

FILE *fopen64(const char *restrict path, const char *restrict mode)
{
	FILE *f;

	return fopen_ours(path, mode, &f) ? f : REAL(fopen64)(path, mode);
}

/* ---- close, dup ---- */

int close(int fd)
{
	int r;

	if (!fd_is_ours(fd))
		return REAL(close)(fd);
	r = vv_dev_close(fd);
	return r < 0 ? fail(-r) : 0;
}

int dup(int fd)
{
	int nfd = REAL(dup)(fd);

	if (nfd >= 0 && fd_is_ours(fd))
		vv_dev_alias(fd, nfd);
	return nfd;
}

/* dup2/dup3 onto one of our fds closes that one first, as the kernel does. */
int dup3(int fd, int nfd, int flags)
{
	int r;

	if (fd != nfd && fd_is_ours(nfd) && fcntl(fd, F_GETFD) >= 0)
		vv_dev_forget(nfd);
	r = REAL(dup3)(fd, nfd, flags);
	if (r >= 0 && fd_is_ours(fd))
		vv_dev_alias(fd, r);
	return r;
}

int dup2(int fd, int nfd)
{
	int r;

	if (fd != nfd && fd_is_ours(nfd) && fcntl(fd, F_GETFD) >= 0)
		vv_dev_forget(nfd);
	r = REAL(dup2)(fd, nfd);
	if (r >= 0 && fd != nfd && fd_is_ours(fd))
		vv_dev_alias(fd, r);
	return r;
}

/* fcntl's third argument is an int or a pointer by cmd; like glibc, take
 * it as a pointer-sized word and hand it on unchanged. */
static int fcntl_common(int (*real)(int, int, ...), int fd, int cmd,
			void *arg)
{
	int r = real(fd, cmd, arg);

	if (r >= 0 && (cmd == F_DUPFD || cmd == F_DUPFD_CLOEXEC) &&
	    fd_is_ours(fd))
		vv_dev_alias(fd, r);
	return r;
}

int fcntl(int fd, int cmd, ...)
{
	va_list ap;
	void *arg;

	va_start(ap, cmd);
	arg = va_arg(ap, void *);
	va_end(ap);
	return fcntl_common(REAL(fcntl), fd, cmd, arg);
}

int fcntl64(int fd, int cmd, ...)
{
	va_list ap;
	void *arg;

	va_start(ap, cmd);
	arg = va_arg(ap, void *);
	va_end(ap);
	return fcntl_common(REAL(fcntl64), fd, cmd, arg);
}

/* ---- ioctl ---- */

int ioctl(int fd, unsigned long request, ...)
{
	struct vv_fh *fh;
	va_list ap;
	void *arg;
	int r;

	va_start(ap, request);
	arg = va_arg(ap, void *);
	va_end(ap);
	if (!fd_is_ours(fd))
		return REAL(ioctl)(fd, request, arg);
	pthread_mutex_lock(&vv_lock);
	fh = vv_fh_get(fd);
	if (!fh) {
		pthread_mutex_unlock(&vv_lock);
		return REAL(ioctl)(fd, request, arg);
	}
	/* Callers pass the request as unsigned long or sign-extended int:
	 * the kernel looks at 32 bits only. */
	r = vv_ioctl(fh, fd, (unsigned)request, arg);
	vv_fh_put(fh);
	pthread_mutex_unlock(&vv_lock);
	return r < 0 ? fail(-r) : r;
}

/* ---- mmap ---- */

static void *mmap_common(void *(*real)(void *, size_t, int, int, int, off_t),
			 void *addr, size_t len, int prot, int flags, int fd,
			 off_t off)
{
	struct vv_fh *fh;
	void *p;
	int e = 0;

	if (!fd_is_ours(fd) || (flags & MAP_ANONYMOUS))
		return real(addr, len, prot, flags, fd, off);
	pthread_mutex_lock(&vv_lock);
	fh = vv_fh_get(fd);
	if (!fh) {
		pthread_mutex_unlock(&vv_lock);
		return real(addr, len, prot, flags, fd, off);
	}
	p = vv_mmap(fh, addr, len, prot, flags, off, &e);
	vv_fh_put(fh);
	pthread_mutex_unlock(&vv_lock);
	if (p == MAP_FAILED)
		errno = e;
	return p;
}

void *mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
	return mmap_common(REAL(mmap), addr, len, prot, flags, fd, off);
}

void *mmap64(void *addr, size_t len, int prot, int flags, int fd, off64_t off)
{
	return mmap_common(REAL(mmap64), addr, len, prot, flags, fd, off);
}

int munmap(void *addr, size_t len)
{
	vv_munmap_track(addr, len);
	return REAL(munmap)(addr, len);
}

/* ---- poll, select: POLLPRI for pending control events ---- */

#define POLL_MAX 4096	/* larger sets are passed through unmarked */

/* Marks pollfds of ours with events; the count of them. */
static int poll_events(struct pollfd *fds, nfds_t n, unsigned char *pri)
{
	int k = 0;

	if (n > POLL_MAX)
		return 0;
	for (nfds_t i = 0; i < n; i++) {
		pri[i] = (fds[i].events & POLLPRI) && fd_is_ours(fds[i].fd) &&
			 vv_fd_has_event(fds[i].fd);
		k += pri[i];
	}
	return k;
}

/* With events pending the answer is now: the real poll only looks. */
static int poll_common(struct pollfd *fds, nfds_t n, int pending,
		       const unsigned char *pri, int r)
{
	if (!pending || r < 0)
		return r;
	r = 0;
	for (nfds_t i = 0; i < n; i++) {
		if (pri[i])
			fds[i].revents |= POLLPRI;
		r += fds[i].revents != 0;
	}
	return r;
}

int poll(struct pollfd *fds, nfds_t n, int timeout)
{
	unsigned char pri[POLL_MAX];
	int k = poll_events(fds, n, pri);

	return poll_common(fds, n, k, pri, REAL(poll)(fds, n, k ? 0 : timeout));
}

int __poll_chk(struct pollfd *fds, nfds_t n, int timeout, size_t fdslen)
{
	unsigned char pri[POLL_MAX];
	int k = poll_events(fds, n, pri);

	return poll_common(fds, n, k, pri,
			   REAL(__poll_chk)(fds, n, k ? 0 : timeout, fdslen));
}

int ppoll(struct pollfd *fds, nfds_t n, const struct timespec *tmo,
	  const sigset_t *mask)
{
	static const struct timespec zero;
	unsigned char pri[POLL_MAX];
	int k = poll_events(fds, n, pri);

	return poll_common(fds, n, k, pri,
			   REAL(ppoll)(fds, n, k ? &zero : tmo, mask));
}

/* Our fds in exceptfds with events pending: removed from the set the
 * real select sees (so it does not wait), added back after. */
static int select_events(int n, fd_set *ex, fd_set *pri)
{
	int k = 0;

	FD_ZERO(pri);
	for (int fd = 0; ex && fd < n && fd < FD_SETSIZE; fd++)
		if (FD_ISSET(fd, ex) && fd_is_ours(fd) && vv_fd_has_event(fd)) {
			FD_SET(fd, pri);
			k++;
		}
	return k;
}

static int select_merge(int n, fd_set *ex, const fd_set *pri, int r)
{
	if (r < 0)
		return r;
	for (int fd = 0; fd < n && fd < FD_SETSIZE; fd++)
		if (FD_ISSET(fd, pri) && !FD_ISSET(fd, ex)) {
			FD_SET(fd, ex);
			r++;
		}
	return r;
}

int select(int n, fd_set *rd, fd_set *wr, fd_set *ex, struct timeval *tv)
{
	struct timeval zero = { 0, 0 };
	fd_set pri;
	int k = select_events(n, ex, &pri);

	if (!k)
		return REAL(select)(n, rd, wr, ex, tv);
	return select_merge(n, ex, &pri, REAL(select)(n, rd, wr, ex, &zero));
}

int pselect(int n, fd_set *rd, fd_set *wr, fd_set *ex,
	    const struct timespec *ts, const sigset_t *mask)
{
	static const struct timespec zero;
	fd_set pri;
	int k = select_events(n, ex, &pri);

	if (!k)
		return REAL(pselect)(n, rd, wr, ex, ts, mask);
	return select_merge(n, ex, &pri,
			    REAL(pselect)(n, rd, wr, ex, &zero, mask));
}

/* ---- read, write: a node without V4L2_CAP_READWRITE says EINVAL ---- */

ssize_t read(int fd, void *buf, size_t n)
{
	if (fd_is_ours(fd))
		return fail(EINVAL);
	return REAL(read)(fd, buf, n);
}

ssize_t __read_chk(int fd, void *buf, size_t n, size_t buflen)
{
	if (fd_is_ours(fd))
		return fail(EINVAL);
	return REAL(__read_chk)(fd, buf, n, buflen);
}

ssize_t write(int fd, const void *buf, size_t n)
{
	if (fd_is_ours(fd))
		return fail(EINVAL);
	return REAL(write)(fd, buf, n);
}

/* ---- stat family ---- */

/* 1 when the path is ours (*st filled or errno set, *ret the result). */
static int stat_ours(const char *path, struct stat *st, int follow, int *ret)
{
	enum vv_path k = vv_path_kind(path);

	if (k == VV_PATH_NONE)
		return 0;
	if (k == VV_PATH_ABSENT) {
		*ret = fail(ENOENT);
		return 1;
	}
	vv_fill_stat(st, k == VV_PATH_LINK && !follow);
	*ret = 0;
	return 1;
}

/* stat64 has stat's layout on the 64-bit ABIs this builds for. */
_Static_assert(sizeof(struct stat) == sizeof(struct stat64),
	       "struct stat64 differs from struct stat");

static int fstat_ours(int fd, struct stat *st)
{
	if (!fd_is_ours(fd))
		return 0;
	vv_fill_stat(st, 0);
	return 1;
}

int stat(const char *path, struct stat *st)
{
	int r;

	return stat_ours(path, st, 1, &r) ? r : REAL(stat)(path, st);
}

int stat64(const char *path, struct stat64 *st)
{
	int r;

	return stat_ours(path, (struct stat *)st, 1, &r) ? r
		: REAL(stat64)(path, st);
}

int lstat(const char *path, struct stat *st)
{
	int r;

	return stat_ours(path, st, 0, &r) ? r : REAL(lstat)(path, st);
}

int lstat64(const char *path, struct stat64 *st)
{
	int r;

	return stat_ours(path, (struct stat *)st, 0, &r) ? r
		: REAL(lstat64)(path, st);
}

int fstat(int fd, struct stat *st)
{
	return fstat_ours(fd, st) ? 0 : REAL(fstat)(fd, st);
}

int fstat64(int fd, struct stat64 *st)
{
	return fstat_ours(fd, (struct stat *)st) ? 0 : REAL(fstat64)(fd, st);
}

static int fstatat_ours(int dirfd, const char *path, struct stat *st,
			int flags, int *ret)
{
	if ((flags & AT_EMPTY_PATH) && path && !*path) {
		*ret = 0;
		return fstat_ours(dirfd, st);
	}
	return stat_ours(path, st, !(flags & AT_SYMLINK_NOFOLLOW), ret);
}

int fstatat(int dirfd, const char *path, struct stat *st, int flags)
{
	int r;

	return fstatat_ours(dirfd, path, st, flags, &r) ? r
		: REAL(fstatat)(dirfd, path, st, flags);
}

int fstatat64(int dirfd, const char *path, struct stat64 *st, int flags)
{
	int r;

	return fstatat_ours(dirfd, path, (struct stat *)st, flags, &r) ? r
		: REAL(fstatat64)(dirfd, path, st, flags);
}

int __xstat(int ver, const char *path, struct stat *st)
{
	int r;

	return stat_ours(path, st, 1, &r) ? r : REAL(__xstat)(ver, path, st);
}

int __xstat64(int ver, const char *path, struct stat64 *st)
{
	int r;

	return stat_ours(path, (struct stat *)st, 1, &r) ? r
		: REAL(__xstat64)(ver, path, st);
}

int __lxstat(int ver, const char *path, struct stat *st)
{
	int r;

	return stat_ours(path, st, 0, &r) ? r : REAL(__lxstat)(ver, path, st);
}

int __lxstat64(int ver, const char *path, struct stat64 *st)
{
	int r;

	return stat_ours(path, (struct stat *)st, 0, &r) ? r
		: REAL(__lxstat64)(ver, path, st);
}

int __fxstat(int ver, int fd, struct stat *st)
{
	return fstat_ours(fd, st) ? 0 : REAL(__fxstat)(ver, fd, st);
}

int __fxstat64(int ver, int fd, struct stat64 *st)
{
	return fstat_ours(fd, (struct stat *)st) ? 0
		: REAL(__fxstat64)(ver, fd, st);
}

int __fxstatat(int ver, int dirfd, const char *path, struct stat *st,
	       int flags)
{
	int r;

	return fstatat_ours(dirfd, path, st, flags, &r) ? r
		: REAL(__fxstatat)(ver, dirfd, path, st, flags);
}

int __fxstatat64(int ver, int dirfd, const char *path, struct stat64 *st,
		 int flags)
{
	int r;

	return fstatat_ours(dirfd, path, (struct stat *)st, flags, &r) ? r
		: REAL(__fxstatat64)(ver, dirfd, path, st, flags);
}

static void stat_to_statx(const struct stat *st, struct statx *sx)
{
	memset(sx, 0, sizeof(*sx));
	sx->stx_mask = STATX_BASIC_STATS;
	sx->stx_blksize = (uint32_t)st->st_blksize;
	sx->stx_nlink = (uint32_t)st->st_nlink;
	sx->stx_uid = st->st_uid;
	sx->stx_gid = st->st_gid;
	sx->stx_mode = (uint16_t)st->st_mode;
	sx->stx_ino = st->st_ino;
	sx->stx_size = (uint64_t)st->st_size;
	sx->stx_atime.tv_sec = st->st_atim.tv_sec;
	sx->stx_mtime.tv_sec = st->st_mtim.tv_sec;
	sx->stx_ctime.tv_sec = st->st_ctim.tv_sec;
	sx->stx_rdev_major = major(st->st_rdev);
	sx->stx_rdev_minor = minor(st->st_rdev);
	sx->stx_dev_major = major(st->st_dev);
	sx->stx_dev_minor = minor(st->st_dev);
}

int statx(int dirfd, const char *path, int flags, unsigned mask,
	  struct statx *sx)
{
	struct stat st;
	int r;

	if (fstatat_ours(dirfd, path, &st, flags, &r)) {
		if (r == 0)
			stat_to_statx(&st, sx);
		return r;
	}
	return REAL(statx)(dirfd, path, flags, mask, sx);
}

/* ---- access, readlink, realpath ---- */

static int access_ours(const char *path, int mode, int *ret)
{
	enum vv_path k = vv_path_kind(path);

	if (k == VV_PATH_NONE)
		return 0;
	if (k == VV_PATH_ABSENT)
		*ret = fail(ENOENT);
	else if (mode & X_OK)
		*ret = fail(EACCES);	/* a 0660 char device */
	else
		*ret = 0;
	return 1;
}

int access(const char *path, int mode)
{
	int r;

	return access_ours(path, mode, &r) ? r : REAL(access)(path, mode);
}

int faccessat(int dirfd, const char *path, int mode, int flags)
{
	int r;

	return access_ours(path, mode, &r) ? r
		: REAL(faccessat)(dirfd, path, mode, flags);
}

/* The by-id link points where udev's does: "../../videoN". */
static int readlink_ours(const char *path, char *buf, size_t n, ssize_t *ret)
{
	enum vv_path k = vv_path_kind(path);
	char node[VV_NAME_MAX];
	char target[VV_NAME_MAX];
	size_t len;

	if (k == VV_PATH_NONE)
		return 0;
	if (k == VV_PATH_ABSENT || vv_node_path(node, sizeof(node)) < 0) {
		*ret = fail(ENOENT);
		return 1;
	}
	if (k == VV_PATH_NODE) {
		*ret = fail(EINVAL);
		return 1;
	}
	len = (size_t)snprintf(target, sizeof(target), "../../%s", node + 5);
	if (len > n)
		len = n;
	memcpy(buf, target, len);
	*ret = (ssize_t)len;
	return 1;
}

ssize_t readlink(const char *path, char *buf, size_t n)
{
	ssize_t r;

	return readlink_ours(path, buf, n, &r) ? r : REAL(readlink)(path, buf, n);
}

ssize_t __readlink_chk(const char *path, char *buf, size_t n, size_t buflen)
{
	ssize_t r;

	return readlink_ours(path, buf, n, &r) ? r
		: REAL(__readlink_chk)(path, buf, n, buflen);
}

ssize_t readlinkat(int dirfd, const char *path, char *buf, size_t n)
{
	ssize_t r;

	return readlink_ours(path, buf, n, &r) ? r
		: REAL(readlinkat)(dirfd, path, buf, n);
}

ssize_t __readlinkat_chk(int dirfd, const char *path, char *buf, size_t n,
			 size_t buflen)
{
	ssize_t r;

	return readlink_ours(path, buf, n, &r) ? r
		: REAL(__readlinkat_chk)(dirfd, path, buf, n, buflen);
}

/* 1 when ours: *ret is the node's path (in resolved, or malloc'd). */
static int realpath_ours(const char *path, char *resolved, char **ret)
{
	enum vv_path k = vv_path_kind(path);
	char node[VV_NAME_MAX];

	if (k == VV_PATH_NONE)
		return 0;
	*ret = NULL;
	if (k == VV_PATH_ABSENT || vv_node_path(node, sizeof(node)) < 0) {
		errno = ENOENT;
		return 1;
	}
	if (!resolved)
		*ret = strdup(node);
	else
		*ret = strcpy(resolved, node);
	return 1;
}

char *realpath(const char *restrict path, char *restrict resolved)
{
	char *r;

	return realpath_ours(path, resolved, &r) ? r
		: REAL(realpath)(path, resolved);
}

char *__realpath_chk(const char *path, char *resolved, size_t resolvedlen)
{
	char *r;

	return realpath_ours(path, resolved, &r) ? r
		: REAL(__realpath_chk)(path, resolved, resolvedlen);
}

char *canonicalize_file_name(const char *path)
{
	char *r;

	return realpath_ours(path, NULL, &r) ? r
		: REAL(canonicalize_file_name)(path);
}
