/* rt_str.h: bounded string copies, for the fixed-size name and path
 * buffers of the project's structs (device nodes, card names, USB
 * serials). Inline, no allocation; O(length). */
#ifndef RT_STR_H
#define RT_STR_H

#include <stddef.h>
#include <string.h>

/* Copies src into dst[n] (n >= 1), cut to fit, always terminated. */
static inline void rt_str_copy(char *dst, size_t n, const char *src)
{
	size_t len = strnlen(src, n - 1);

	memcpy(dst, src, len);
	dst[len] = '\0';
}

#endif
