/* fuzz.h: what the libFuzzer targets of tests/fuzz/ share: libFuzzer's
 * entry points (declared here so -Wmissing-prototypes holds) and the
 * invariant check, which aborts so that libFuzzer records the input as a
 * crash like any sanitizer report.
 *
 * Each target feeds its bytes to the project's real code (the libraries
 * and daemon objects built by `make fuzz-build`) and checks what the code
 * promises in its header beyond "does not crash". */
#ifndef RT_TESTS_FUZZ_H
#define RT_TESTS_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv);

/* A broken promise is a finding: abort with where and what. */
#define FUZZ_CHECK(cond)						\
	do {								\
		if (!(cond)) {						\
			fprintf(stderr, "%s:%d: invariant broken: %s\n",\
				__FILE__, __LINE__, #cond);		\
			abort();					\
		}							\
	} while (0)

/* FNV-1a: inputs choose their own options (line limit, read sizes) from
 * their bytes, so a corpus file is the plain text it looks like. */
static inline uint64_t fuzz_hash(const uint8_t *d, size_t n)
{
	uint64_t h = UINT64_C(0xcbf29ce484222325);

	for (size_t i = 0; i < n; i++)
		h = (h ^ d[i]) * UINT64_C(0x100000001b3);
	return h;
}

/* xorshift64: reproducible read sizes from the hash. */
static inline uint64_t fuzz_next(uint64_t *s)
{
	*s ^= *s << 13;
	*s ^= *s >> 7;
	*s ^= *s << 17;
	return *s;
}

#endif
