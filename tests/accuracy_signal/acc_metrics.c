/* acc_metrics.c: correlation, impulse agreement and the authors' stored
 * measures (acc_metrics.h). The CSV reader takes the authors' layout
 * only: '#' comment lines (one of them "# params: {json}" with the crop
 * and time crop), a header, numeric rows. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "accuracy_signal/acc_metrics.h"

double acc_pearson(const double *a, const double *b, size_t n)
{
	double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;

	if (n < 2)
		return 0;
	for (size_t i = 0; i < n; i++) {
		ma += a[i];
		mb += b[i];
	}
	ma /= (double)n;
	mb /= (double)n;
	for (size_t i = 0; i < n; i++) {
		sab += (a[i] - ma) * (b[i] - mb);
		saa += (a[i] - ma) * (a[i] - ma);
		sbb += (b[i] - mb) * (b[i] - mb);
	}
	return saa > 0 && sbb > 0 ? sab / sqrt(saa * sbb) : 0;
}

static double max_abs(const double *v, size_t n)
{
	double m = 0;

	for (size_t i = 0; i < n; i++)
		m = fabs(v[i]) > m ? fabs(v[i]) : m;
	return m;
}

static int is_local_max(const double *v, size_t n, size_t i)
{
	double a = fabs(v[i]);

	return (i == 0 || a >= fabs(v[i - 1])) &&
	       (i + 1 == n || a >= fabs(v[i + 1]));
}

static int near_any(const size_t *idx, size_t m, size_t i, size_t sep)
{
	for (size_t k = 0; k < m; k++)
		if ((idx[k] > i ? idx[k] - i : i - idx[k]) <= sep)
			return 1;
	return 0;
}

size_t acc_impulses(const double *v, size_t n, double rel, size_t sep,
		    size_t max, size_t *idx)
{
	double floor_v = rel * max_abs(v, n);
	size_t m = 0;

	/* Greedy, largest first: O(n * max), n is a few hundred. */
	while (m < max) {
		size_t best = n;

		for (size_t i = 0; i < n; i++)
			if (is_local_max(v, n, i) && fabs(v[i]) >= floor_v &&
			    fabs(v[i]) > 0 && !near_any(idx, m, i, sep) &&
			    (best == n || fabs(v[i]) > fabs(v[best])))
				best = i;
		if (best == n)
			break;
		idx[m++] = best;
	}
	return m;
}

int acc_impulse_hit(const double *ref, const double *cand, size_t n,
		    size_t k, size_t tol, double share)
{
	double mr = max_abs(ref, n);
	double floor_v = mr > 0 ? share * fabs(ref[k]) / mr * max_abs(cand, n) : 0;
	size_t lo = k >= tol ? k - tol : 0, hi = k + tol < n ? k + tol : n - 1;

	for (size_t j = lo; j <= hi; j++)
		if (is_local_max(cand, n, j) && fabs(cand[j]) >= floor_v &&
		    (cand[j] > 0) == (ref[k] > 0))
			return 1;
	return 0;
}

/* ---- the authors' CSV ---- */

static int json_int(const char *line, const char *key, int *ret)
{
	const char *p = strstr(line, key);

	return p && sscanf(p + strlen(key), " : %d", ret) == 1 ? 0 : -1;
}

static int parse_params(const char *line, struct acc_authors *a)
{
	const char *fr = strstr(line, "\"frame rate\"");

	if (json_int(line, "\"x1\"", &a->x1) || json_int(line, "\"x2\"", &a->x2) ||
	    json_int(line, "\"y1\"", &a->y1) || json_int(line, "\"y2\"", &a->y2) ||
	    json_int(line, "\"start\"", &a->start) ||
	    json_int(line, "\"stop\"", &a->stop) || !fr ||
	    sscanf(fr + strlen("\"frame rate\""), " : %lf", &a->fps) != 1)
		return -1;
	return 0;
}

/* Field index of name in a header line, or -1. */
static int column_of(const char *header, const char *name)
{
	char buf[2048], *save = NULL, *tok;
	int i = 0;

	snprintf(buf, sizeof(buf), "%s", header);
	buf[strcspn(buf, "\r\n")] = '\0';
	for (tok = strtok_r(buf, ",", &save); tok;
	     tok = strtok_r(NULL, ",", &save), i++)
		if (!strcmp(tok, name))
			return i;
	return -1;
}

static int parse_row(const char *line, const int *col, double *out)
{
	const char *p = line;
	int want = 0;

	for (int i = 0; *p && want < 3; i++) {
		char *end;
		double x = strtod(p, &end);

		for (int k = 0; k < 3; k++)
			if (col[k] == i) {
				if (end == p)
					return -1;
				out[k] = x;
				want++;
			}
		p = strchr(p, ',');
		if (!p)
			break;
		p++;
	}
	return want == 3 ? 0 : -1;
}

static int add_row(struct acc_authors *a, size_t *cap, const double *v)
{
	if (a->n == *cap) {
		size_t c = *cap ? 2 * *cap : 128;
		int *f = realloc(a->frame, c * sizeof(*f));
		double *m, *vy;

		if (f)
			a->frame = f;
		m = realloc(a->mag, c * sizeof(*m));
		if (m)
			a->mag = m;
		vy = realloc(a->vel_y, c * sizeof(*vy));
		if (vy)
			a->vel_y = vy;
		if (!f || !m || !vy)
			return -1;
		*cap = c;
	}
	a->frame[a->n] = (int)v[0];
	a->mag[a->n] = v[1];
	a->vel_y[a->n] = v[2];
	a->n++;
	return 0;
}

static int read_lines(FILE *f, struct acc_authors *a, char *err,
		      size_t err_size)
{
	char line[4096];
	int col[3] = { -1, -1, -1 }, have_params = 0, header = 0;
	size_t cap = 0;
	double v[3];

	while (fgets(line, sizeof(line), f)) {
		if (!strncmp(line, "# params:", 9)) {
			have_params = parse_params(line, a) == 0;
		} else if (line[0] == '#' || line[0] == '\n') {
			continue;
		} else if (!header) {
			col[0] = column_of(line, "frame");
			col[1] = column_of(line, "Oflow_magnitude_-_mean_1");
			col[2] = column_of(line, "Velocity_Y_1");
			header = 1;
		} else if (parse_row(line, col, v) < 0 || add_row(a, &cap, v) < 0) {
			snprintf(err, err_size, "bad row '%.60s'", line);
			return -1;
		}
	}
	if (!have_params || col[0] < 0 || col[1] < 0 || col[2] < 0 || a->n < 3) {
		snprintf(err, err_size, "no params line, columns or rows");
		return -1;
	}
	return 0;
}

int acc_authors_read(const char *path, struct acc_authors *ret, char *err,
		     size_t err_size)
{
	struct acc_authors a = { 0 };
	FILE *f = fopen(path, "r");
	int r;

	if (!f) {
		snprintf(err, err_size, "%s: %s", path, strerror(errno));
		return -1;
	}
	r = read_lines(f, &a, err, err_size);
	fclose(f);
	if (r < 0) {
		acc_authors_clear(&a);
		return -1;
	}
	*ret = a;
	return 0;
}

void acc_authors_clear(struct acc_authors *a)
{
	free(a->frame);
	free(a->mag);
	free(a->vel_y);
	memset(a, 0, sizeof(*a));
}
