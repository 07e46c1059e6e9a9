/* rpc_int.h: what protocol/'s files share and nobody else calls. */
#ifndef RT_PROTOCOL_RPC_INT_H
#define RT_PROTOCOL_RPC_INT_H

#include <stddef.h>

#include <jansson.h>

/* j as one compact line plus LF (rt_json_dumps: shortest exact reals).
 * 0 or -ENOMEM; *ret untouched on failure. O(text). */
int rt_rpc_dump_line(const json_t *j, char **ret, size_t *ret_len);

/* A JSON string of s[0..n) with every byte of a broken UTF-8 sequence
 * made '?' (text cut to fit may end inside a character); NULL only when
 * out of memory. */
json_t *rt_rpc_text_json(const char *s, size_t n);

#endif
