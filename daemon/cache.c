/* cache.c: the bounded LRU result cache (cache.h): a doubly linked list,
 * most recent first, searched linearly (64 entries: a lookup is cheaper
 * than the hashing a table would need). Keys are strdup'd; values deep
 * copies, so no jansson tree is shared between threads. */
#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "daemon/cache.h"

struct entry {
	char		*key;
	json_t		*value;
	size_t		size;
	struct entry	*prev;
	struct entry	*next;
};

struct rtd_cache {
	pthread_mutex_t	mu;
	struct entry	*head;
	struct entry	*tail;
	size_t		n;
	size_t		bytes;
};

uint64_t rtd_hash(const void *data, size_t n, uint64_t h)
{
	const unsigned char *p = data;

	for (size_t i = 0; i < n; i++) {
		h ^= p[i];
		h *= UINT64_C(0x100000001b3);
	}
	return h;
}

int rtd_cache_new(struct rtd_cache **ret)
{
	struct rtd_cache *c = calloc(1, sizeof(*c));

	if (!c)
		return -ENOMEM;
	pthread_mutex_init(&c->mu, NULL);
	*ret = c;
	return 0;
}

static void unlink_entry(struct rtd_cache *c, struct entry *e)
{
	if (e->prev)
		e->prev->next = e->next;
	else
		c->head = e->next;
	if (e->next)
		e->next->prev = e->prev;
	else
		c->tail = e->prev;
	c->n--;
	c->bytes -= e->size;
}

static void push_front(struct rtd_cache *c, struct entry *e)
{
	e->prev = NULL;
	e->next = c->head;
	if (c->head)
		c->head->prev = e;
	c->head = e;
	if (!c->tail)
		c->tail = e;
	c->n++;
	c->bytes += e->size;
}

static void free_entry(struct entry *e)
{
	free(e->key);
	json_decref(e->value);
	free(e);
}

void rtd_cache_free(struct rtd_cache *c)
{
	if (!c)
		return;
	while (c->head) {
		struct entry *e = c->head;

		unlink_entry(c, e);
		free_entry(e);
	}
	pthread_mutex_destroy(&c->mu);
	free(c);
}

static struct entry *find(struct rtd_cache *c, const char *key)
{
	for (struct entry *e = c->head; e; e = e->next)
		if (!strcmp(e->key, key))
			return e;
	return NULL;
}

json_t *rtd_cache_get(struct rtd_cache *c, const char *key)
{
	json_t *v = NULL;
	struct entry *e;

	pthread_mutex_lock(&c->mu);
	e = find(c, key);
	if (e) {
		unlink_entry(c, e);
		push_front(c, e);
		v = json_deep_copy(e->value);
	}
	pthread_mutex_unlock(&c->mu);
	return v;
}

void rtd_cache_put(struct rtd_cache *c, const char *key, const json_t *value,
		   size_t size)
{
	struct entry *e;

	if (size > RTD_CACHE_BYTES / 4)
		return;	/* one huge document would flush everything else */
	e = calloc(1, sizeof(*e));
	if (!e)
		return;
	e->key = strdup(key);
	e->value = json_deep_copy(value);
	e->size = size + strlen(key);
	if (!e->key || !e->value) {
		free_entry(e);
		return;
	}
	pthread_mutex_lock(&c->mu);
	{
		struct entry *old = find(c, key);

		if (old) {
			unlink_entry(c, old);
			free_entry(old);
		}
	}
	push_front(c, e);
	while (c->n > RTD_CACHE_ENTRIES || c->bytes > RTD_CACHE_BYTES) {
		struct entry *last = c->tail;

		unlink_entry(c, last);
		free_entry(last);
	}
	pthread_mutex_unlock(&c->mu);
}

void rtd_cache_forget(struct rtd_cache *c, const char *take_id)
{
	struct entry *e, *next;

	pthread_mutex_lock(&c->mu);
	for (e = c->head; e; e = next) {
		next = e->next;
		if (strstr(e->key, take_id)) {
			unlink_entry(c, e);
			free_entry(e);
		}
	}
	pthread_mutex_unlock(&c->mu);
}

size_t rtd_cache_count(struct rtd_cache *c)
{
	size_t n;

	pthread_mutex_lock(&c->mu);
	n = c->n;
	pthread_mutex_unlock(&c->mu);
	return n;
}
