/* gen_cli.h: the command line of the generator (gen_video.c) and the
 * converter (rtv_convert.c): one getopt_long loop that names the program
 * and the option it refuses, and number parsing with bounds. */
#ifndef GEN_CLI_H
#define GEN_CLI_H

#include <getopt.h>
#include <stdio.h>

/* Parses argv with the long options lo (and -o FILE, -h): each option goes
 * to parse(o, c, optarg), which returns 0 or -EINVAL; -h/--help prints
 * usage to stdout and exits 0. A refusal prints "prog: bad value for
 * --name: 'arg'" (getopt itself reports unknown options). Returns optind,
 * or -EINVAL. */
int gen_getopt(int argc, char **argv, const struct option *lo,
	       const char *prog, int (*parse)(void *o, int c, const char *arg),
	       void (*usage)(FILE *f), void *o);

/* A finite number in [lo, hi], the whole of s. 0 or -EINVAL. */
int gen_parse_num(const char *s, double lo, double hi, double *ret);

#endif
