/* gen_cli.c: gen_cli.h. */
#include <errno.h>
#include <stdlib.h>

#include "gen/gen_cli.h"

int gen_getopt(int argc, char **argv, const struct option *lo,
	       const char *prog, int (*parse)(void *o, int c, const char *arg),
	       void (*usage)(FILE *f), void *o)
{
	int c, idx = -1;

	while ((c = getopt_long(argc, argv, "o:h", lo, &idx)) != -1) {
		if (c == 'h') {
			usage(stdout);
			exit(0);
		}
		if (c == '?' || parse(o, c, optarg) < 0) {
			if (c != '?')
				fprintf(stderr, "%s: bad value for %s%s: '%s'\n",
					prog, idx >= 0 ? "--" : "-",
					idx >= 0 ? lo[idx].name : "o", optarg);
			return -EINVAL;
		}
		idx = -1;
	}
	return optind;
}

int gen_parse_num(const char *s, double lo, double hi, double *ret)
{
	char *end;
	double v;

	errno = 0;
	v = strtod(s, &end);
	if (errno || end == s || *end || !(v >= lo && v <= hi))
		return -EINVAL;
	*ret = v;
	return 0;
}
