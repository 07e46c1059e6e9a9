/* rt_log.c: see rt_log.h. One fprintf per message, so lines from several
 * threads do not interleave within a line. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "base/rt_log.h"

static atomic_int level = -1;

static int level_from_env(void)
{
	static const struct {
		const char *name;
		int prio;
	} names[] = {
		{ "debug", LOG_DEBUG }, { "info", LOG_INFO },
		{ "notice", LOG_NOTICE }, { "warning", LOG_WARNING },
		{ "err", LOG_ERR },
	};
	const char *e = getenv("RT_LOG_LEVEL");

	for (size_t i = 0; e && i < RT_ARRAY_SIZE(names); i++)
		if (!strcmp(e, names[i].name))
			return names[i].prio;
	return LOG_INFO;
}

int rt_log_level(void)
{
	int l = atomic_load(&level);

	if (l < 0) {
		l = level_from_env();
		atomic_store(&level, l);
	}
	return l;
}

void rt_log_set_level(int prio)
{
	atomic_store(&level, prio);
}

void rt_log_write(int prio, const char *tag, const char *fmt, ...)
{
	static const char *const names[] = {
		"emerg", "alert", "crit", "error", "warning", "notice", "info",
		"debug",
	};
	char msg[1024];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	if (getenv("JOURNAL_STREAM"))
		fprintf(stderr, "<%d>%s: %s\n", prio & 7, tag, msg);
	else
		fprintf(stderr, "%s: %s: %s\n", tag, names[prio & 7], msg);
}
