/* rt_log.h: logging to stderr, with syslog priority prefixes ("<3>") when
 * running under systemd (JOURNAL_STREAM set) so the journal keeps levels.
 * core/, formats/, protocol/ and the client library never log: they return
 * codes and the caller logs once. Each .c file that logs defines RT_LOG_TAG
 * before including this header. */
#ifndef RT_LOG_H
#define RT_LOG_H

#include <stdatomic.h>
#include <syslog.h>

#ifndef RT_LOG_TAG
#define RT_LOG_TAG "retimed"
#endif

/* Messages above this priority (LOG_DEBUG > LOG_INFO ...) are dropped;
 * default LOG_INFO, or RT_LOG_LEVEL=debug|info|notice|warning|err. */
int rt_log_level(void);
void rt_log_set_level(int prio);

void rt_log_write(int prio, const char *tag, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* Lazy: arguments are not evaluated when the level filters the message. */
#define rt_log(prio, ...)                                       \
	do {                                                    \
		if ((prio) <= rt_log_level())                   \
			rt_log_write((prio), RT_LOG_TAG, __VA_ARGS__); \
	} while (0)

/* Logs once per flag until rt_log_rearm(flag): a flapping device warns once. */
#define rt_log_once(flag, prio, ...)                                  \
	do {                                                          \
		if (!atomic_exchange((flag), 1))                      \
			rt_log((prio), __VA_ARGS__);                  \
	} while (0)
#define rt_log_rearm(flag) atomic_store((flag), 0)

#endif
