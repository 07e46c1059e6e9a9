/* rt_time.h: the project's clock reads, one place for each unit: the
 * CLOCK_MONOTONIC time every timestamp of the project is on (frames,
 * samples, takes' t = 0, clients' playback starts, deadlines), and a
 * thread's CPU time for the cost figures. Inline: the C client library
 * uses them too and exports nothing but rt_client_*. One clock_gettime
 * (vDSO, ~20-50 ns) per call. */
#ifndef RT_TIME_H
#define RT_TIME_H

#include <stdint.h>
#include <time.h>

static inline int64_t rt_time_ns(clockid_t id)
{
	struct timespec ts;

	clock_gettime(id, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* CLOCK_MONOTONIC in nanoseconds, microseconds, milliseconds, seconds. */
static inline int64_t rt_time_now_ns(void)
{
	return rt_time_ns(CLOCK_MONOTONIC);
}

static inline int64_t rt_time_now_us(void)
{
	return rt_time_ns(CLOCK_MONOTONIC) / 1000;
}

static inline int64_t rt_time_now_ms(void)
{
	return rt_time_ns(CLOCK_MONOTONIC) / 1000000;
}

static inline double rt_time_now_s(void)
{
	return (double)rt_time_ns(CLOCK_MONOTONIC) * 1e-9;
}

/* The calling thread's CPU time, nanoseconds. */
static inline int64_t rt_time_thread_cpu_ns(void)
{
	return rt_time_ns(CLOCK_THREAD_CPUTIME_ID);
}

#endif
