/* rt_file.h: opening an input file for reading so that the open and the
 * reads cannot block forever on something that is not a file.
 *
 * open(2) of a FIFO without a writer blocks until one comes, a read of
 * /dev/zero never ends and a directory reads as EISDIR or garbage: every
 * reader of the project (rtv, signal CSV, curves JSON, videos, the daemon's
 * configuration) opens its input through here, for the daemon and
 * retimectl alike. Cost: one open, one fstat, one fcntl. */
#ifndef RT_FILE_H
#define RT_FILE_H

#include <stdio.h>
#include <sys/types.h>

/* Opens path O_RDONLY | O_CLOEXEC, with O_NONBLOCK for the open itself (a
 * FIFO then opens at once instead of waiting for a writer), checks with
 * fstat that it is a regular file, then clears O_NONBLOCK. The fd (>= 0),
 * -errno from open/fstat, -EISDIR for a directory, RT_ENOTREG for a FIFO,
 * socket or device. */
int rt_file_open_read(const char *path);

/* The same as a FILE ("rb", close-on-exec): 0 or a code as above. */
int rt_file_fopen_read(const char *path, FILE **ret);

/* 0 when mode is a regular file's, else -EISDIR or RT_ENOTREG (as above):
 * for a file already open (fstat). */
int rt_file_check_mode(mode_t mode);

#endif
