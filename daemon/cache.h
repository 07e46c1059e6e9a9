/* cache.h: correspondence and retime results, kept per (method, take
 * pair, column, params, options) so a repeated request is answered
 * without recomputing, with the same bytes.
 *
 * Keys are text built by the caller (take ids never repeat, so an id
 * names one immutable signal table; inline signals are keyed by a hash
 * of their values). Values are jansson trees, copied out on a hit.
 * Bounded LRU: RTD_CACHE_ENTRIES entries and RTD_CACHE_BYTES of
 * serialized result at most. Thread-safe (one mutex): the compute thread
 * reads and fills it, the main loop drops a deleted take's entries. */
#ifndef RT_DAEMON_CACHE_H
#define RT_DAEMON_CACHE_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#define RTD_CACHE_ENTRIES	64
#define RTD_CACHE_BYTES		((size_t)128 << 20)

struct rtd_cache;

int rtd_cache_new(struct rtd_cache **ret);
void rtd_cache_free(struct rtd_cache *c);

/* A deep copy of the value stored under key, or NULL. */
json_t *rtd_cache_get(struct rtd_cache *c, const char *key);
/* Stores a copy of value (size: its serialized bytes, for the bound). */
void rtd_cache_put(struct rtd_cache *c, const char *key, const json_t *value,
		   size_t size);
/* Drops every entry whose key mentions the take id. */
void rtd_cache_forget(struct rtd_cache *c, const char *take_id);
size_t rtd_cache_count(struct rtd_cache *c);

/* FNV-1a, 64 bits, for inline signals and curves in keys. */
uint64_t rtd_hash(const void *data, size_t n, uint64_t h);
#define RTD_HASH_INIT	UINT64_C(0xcbf29ce484222325)

#endif
