/* synth_pairs.c: the authors' real pairs listed and read (synth_pairs.h):
 * readdir and sort for scenes, formats/signal_csv.h and core/signal.h for a
 * take. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "formats/signal_csv.h"
#include "synth/synth_pairs.h"

static int cmp_str(const void *a, const void *b)
{
	return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Sorted scene names (directories) under dir; *ret_n of them. */
int synth_pairs_scenes(const char *dir, char ***ret, size_t *ret_n)
{
	DIR *d = opendir(dir);
	struct dirent *e;
	char **names = NULL;
	size_t n = 0;

	if (!d)
		return -1;
	while ((e = readdir(d))) {
		char **t;

		if (e->d_name[0] == '.')
			continue;
		t = realloc(names, (n + 1) * sizeof(*t));
		if (!t)
			break;
		names = t;
		names[n] = strdup(e->d_name);
		if (names[n])
			n++;
	}
	closedir(d);
	qsort(names, n, sizeof(*names), cmp_str);
	*ret = names;
	*ret_n = n;
	return 0;
}

int synth_pairs_load(const char *path, double rate_hz, struct rt_series *out,
		     double *ret_rate)
{
	struct rt_csv_signal s;
	struct rt_fmt_err e;
	double rate = rate_hz;
	int rc;

	memset(&e, 0, sizeof(e));
	rc = rt_signal_csv_read(path, NULL, &s, &e);

	if (rc < 0) {
		fprintf(stderr, "%s\n", e.msg[0] ? e.msg : path);
		return rc;
	}
	if (!(rate > 0))
		rc = rt_signal_rate(s.t_s, s.n, &rate);
	if (rc == 0)
		rc = rt_signal_resample(s.t_s, s.v, s.n, s.t_s[0], s.t_s[s.n - 1],
					rate, out);
	rt_csv_signal_clear(&s);
	if (ret_rate)
		*ret_rate = rate;
	return rc;
}

