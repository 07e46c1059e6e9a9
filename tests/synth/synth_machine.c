/* synth_machine.c: machine description for reports (see synth_machine.h).
 * Reads /proc/cpuinfo and /proc/meminfo line by line; unknown fields stay
 * "unknown" rather than failing a report. */
#include <stdio.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "synth/synth_machine.h"

/* Value after "key<spaces>:" on the first matching line of a /proc file. */
static int proc_field(const char *path, const char *key, char *out,
		      size_t size)
{
	FILE *f = fopen(path, "r");
	char line[512];
	size_t kl = strlen(key);
	int found = 0;

	if (!f)
		return 0;
	while (!found && fgets(line, sizeof(line), f)) {
		char *colon = strchr(line, ':');
		char *v;

		if (strncmp(line, key, kl) != 0 || !colon)
			continue;
		for (v = colon + 1; *v == ' ' || *v == '\t'; v++)
			;
		v[strcspn(v, "\n")] = '\0';
		snprintf(out, size, "%s", v);
		found = 1;
	}
	fclose(f);
	return found;
}

void synth_machine_get(struct synth_machine *m)
{
	struct utsname u;
	char mem[64];
	long kib = 0;
	time_t now = time(NULL);
	struct tm tm;

	memset(m, 0, sizeof(*m));
	if (!proc_field("/proc/cpuinfo", "model name", m->cpu, sizeof(m->cpu)))
		snprintf(m->cpu, sizeof(m->cpu), "unknown");
	m->cores = sysconf(_SC_NPROCESSORS_ONLN);
	if (proc_field("/proc/meminfo", "MemTotal", mem, sizeof(mem)))
		sscanf(mem, "%ld", &kib);
	m->mem_gib = (double)kib / (1024.0 * 1024.0);
	if (uname(&u) == 0)
		snprintf(m->kernel, sizeof(m->kernel), "%s %s %s", u.sysname,
			 u.release, u.machine);
	else
		snprintf(m->kernel, sizeof(m->kernel), "unknown");
	snprintf(m->compiler, sizeof(m->compiler), "%s", __VERSION__);
	gmtime_r(&now, &tm);
	strftime(m->date, sizeof(m->date), "%Y-%m-%d %H:%M UTC", &tm);
}
