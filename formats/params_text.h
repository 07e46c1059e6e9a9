/* params_text.h: struct rt_params as NAME=VALUE text and as JSON, one table
 * for every field, so a command line (--param NAME=VALUE), a config or a
 * result document names the tunables the same way: the field names of
 * core/params.h.
 *
 * Values: reals as C numbers ("inf" only where the field allows it);
 * counts as non-negative integers; switches as 0/1, true/false, yes/no,
 * on/off; handle_mode as keep_angle or time_only. Cost O(fields). */
#ifndef RT_FORMATS_PARAMS_TEXT_H
#define RT_FORMATS_PARAMS_TEXT_H

#include <stddef.h>

#include <jansson.h>

#include "core/params.h"
#include "formats/fmt_common.h"

struct rt_param_info {
	const char	*name;		/* the struct field's name */
	const char	*kind;		/* "real", "count", "switch", "mode" */
	const char	*help;		/* one line, with the default's meaning */
};

/* The i-th parameter, NULL past the last: for listing them. */
const struct rt_param_info *rt_param_info_at(size_t i);
/* 1 when name is a parameter. */
int rt_params_known(const char *name);
/* "delta_e_min, area_max_pct, ...": every name, in table order. 0, or
 * -ENAMETOOLONG when size is too small (buf then holds a prefix).
 * RT_PARAMS_NAMES_MAX always holds them (tests/unit/test_formats.c). */
#define RT_PARAMS_NAMES_MAX 1024
int rt_params_names(char *buf, size_t size);

/* Sets one field from text. RT_EINPUT with e saying "NAME: …" (unknown
 * name, with the known ones; malformed or out-of-range value); p untouched
 * then. */
int rt_params_set(struct rt_params *p, const char *name, const char *value,
		  struct rt_fmt_err *e);

/* "NAME=VALUE" form of rt_params_set. */
int rt_params_set_kv(struct rt_params *p, const char *kv,
		     struct rt_fmt_err *e);

/* The current value of a field as text ("2", "inf", "keep_angle") into buf.
 * -ENOENT for an unknown name. */
int rt_params_get(const struct rt_params *p, const char *name, char *buf,
		  size_t size);

/* Every field as a JSON object (non-finite reals as the string "inf").
 * New reference, NULL on allocation failure. */
json_t *rt_params_json(const struct rt_params *p);

#endif
