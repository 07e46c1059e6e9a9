/* synth_machine.h: a one-paragraph description of the machine a report was
 * measured on (CPU model, cores, memory, kernel, compiler, date), for
 * docs/accuracy.md and docs/benchmarks.md. Reads /proc and uname; O(1). */
#ifndef RT_TESTS_SYNTH_MACHINE_H
#define RT_TESTS_SYNTH_MACHINE_H

#include <stddef.h>

struct synth_machine {
	char	cpu[128];	/* /proc/cpuinfo "model name" */
	long	cores;		/* online */
	double	mem_gib;	/* MemTotal */
	char	kernel[256];	/* uname -srm */
	char	compiler[64];	/* __VERSION__ */
	char	date[32];	/* UTC, ISO 8601 */
};

void synth_machine_get(struct synth_machine *m);

#endif
