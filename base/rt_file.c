/* rt_file.c: inputs opened without blocking and refused unless they are
 * regular files (rt_file.h). */
#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "base/rt_err.h"
#include "base/rt_file.h"

int rt_file_check_mode(mode_t mode)
{
	if (S_ISREG(mode))
		return 0;
	return S_ISDIR(mode) ? -EISDIR : RT_ENOTREG;
}

int rt_file_open_read(const char *path)
{
	struct stat st;
	int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC), e, fl;

	if (fd < 0)
		return -errno;
	if (fstat(fd, &st) < 0)
		e = -errno;
	else
		e = rt_file_check_mode(st.st_mode);
	/* Regular files ignore O_NONBLOCK today; cleared anyway so a read
	 * never answers EAGAIN on a filesystem that would honour it. */
	if (e == 0 && ((fl = fcntl(fd, F_GETFL)) < 0 ||
		       fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) < 0))
		e = -errno;
	if (e < 0) {
		close(fd);
		return e;
	}
	return fd;
}

int rt_file_fopen_read(const char *path, FILE **ret)
{
	int fd = rt_file_open_read(path), e;
	FILE *f;

	if (fd < 0)
		return fd;
	f = fdopen(fd, "rb");
	if (!f) {
		e = -errno;
		close(fd);
		return e;
	}
	*ret = f;
	return 0;
}
