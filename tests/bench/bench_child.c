/* bench_child.c: timing helpers and the fork-per-case runner (bench.h).
 * A child writes its result struct then its memory figures to a pipe and
 * exits with _exit (no atexit handlers, no double flush of stdio); it is
 * killed after BENCH_CHILD_TIMEOUT_S. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "bench/bench.h"

double bench_now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

double bench_median(double *v, size_t n)
{
	if (n == 0)
		return 0;
	qsort(v, n, sizeof(*v), cmp_double);
	return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double bench_min(const double *v, size_t n)
{
	double m = n ? v[0] : 0;

	for (size_t i = 1; i < n; i++)
		m = v[i] < m ? v[i] : m;
	return m;
}

double bench_max(const double *v, size_t n)
{
	double m = n ? v[0] : 0;

	for (size_t i = 1; i < n; i++)
		m = v[i] > m ? v[i] : m;
	return m;
}

long bench_vmhwm_kib(void)
{
	FILE *f = fopen("/proc/self/status", "r");
	char line[256];
	long kib = -1;

	if (!f)
		return -1;
	while (fgets(line, sizeof(line), f))
		if (sscanf(line, "VmHWM: %ld kB", &kib) == 1)
			break;
	fclose(f);
	return kib;
}

static int write_all(int fd, const void *buf, size_t n)
{
	const char *p = buf;

	while (n > 0) {
		ssize_t w = write(fd, p, n);

		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		p += w;
		n -= (size_t)w;
	}
	return 0;
}

static int read_all(int fd, void *buf, size_t n)
{
	char *p = buf;

	while (n > 0) {
		ssize_t r = read(fd, p, n);

		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			return -1;
		p += r;
		n -= (size_t)r;
	}
	return 0;
}

static void child_main(int fd, int (*fn)(const void *, void *),
		       const void *arg, size_t out_size)
{
	struct bench_mem mem = { .start_kib = bench_vmhwm_kib() };
	void *out = calloc(1, out_size);
	int ok;

	/* A case that hangs must not hang make bench: SIGALRM kills it. */
	alarm(BENCH_CHILD_TIMEOUT_S);

	ok = out && fn(arg, out) == 0;
	mem.peak_kib = bench_vmhwm_kib();
	if (ok)
		ok = write_all(fd, out, out_size) == 0 &&
		     write_all(fd, &mem, sizeof(mem)) == 0;
	free(out);
	close(fd);
	_exit(ok ? 0 : 1);
}

int bench_in_child(int (*fn)(const void *arg, void *out), const void *arg,
		   void *out, size_t out_size, struct bench_mem *mem)
{
	int fds[2], status = 0, got;
	struct rusage ru;
	pid_t pid;

	fflush(NULL);	/* the child must not flush our buffers again */
	if (pipe(fds) < 0)
		return -1;
	pid = fork();
	if (pid < 0) {
		close(fds[0]);
		close(fds[1]);
		return -1;
	}
	if (pid == 0) {
		close(fds[0]);
		child_main(fds[1], fn, arg, out_size);
	}
	close(fds[1]);
	got = read_all(fds[0], out, out_size) == 0 &&
	      read_all(fds[0], mem, sizeof(*mem)) == 0;
	close(fds[0]);
	while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR)
		;
	mem->maxrss_kib = ru.ru_maxrss;
	return got && WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}
