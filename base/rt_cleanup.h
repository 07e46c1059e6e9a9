/* rt_cleanup.h: scope-bound cleanup (GCC/Clang cleanup attribute) and
 * ownership hand-off, in the manner of systemd's _cleanup_ and TAKE_PTR. */
#ifndef RT_CLEANUP_H
#define RT_CLEANUP_H

#include <stdlib.h>

#define RT_CLEANUP(f) __attribute__((cleanup(f)))

/* Returns the pointer and clears the variable, so cleanup skips it. */
#define RT_TAKE_PTR(p)                     \
	({                                 \
		__typeof__(p) rt_tmp_ = (p); \
		(p) = NULL;                \
		rt_tmp_;                   \
	})

static inline void rt_freep(void *p)
{
	free(*(void **)p);
}

#define RT_ARRAY_SIZE(a) (sizeof(a) / sizeof((a)[0]))

#endif
