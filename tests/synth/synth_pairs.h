/* synth_pairs.h: the authors' real pairs ($RT_SHARED/data/pairs/<scene>/
 * {ref,new}[_K].csv), listed and read onto uniform grids, for the
 * benchmarks (tests/bench/bench_real.c) and the accuracy report's live
 * preview section (tests/synth/synth_preview.c). O(samples) per take. */
#ifndef RT_TESTS_SYNTH_PAIRS_H
#define RT_TESTS_SYNTH_PAIRS_H

#include <stddef.h>

#include "core/signal.h"

/* Sorted scene names (directories) under dir; *ret (*ret_n strings) and
 * its strings malloc'd. 0, or -1 when dir cannot be opened. */
int synth_pairs_scenes(const char *dir, char ***ret, size_t *ret_n);

/* Reads one take (formats/signal_csv.h, column `s`) and resamples it over
 * its own span at rate_hz, or at its estimated rate when rate_hz <= 0;
 * *ret_rate (may be NULL) gets the rate used. Reports a read error on
 * stderr. 0 or the failing call's code. */
int synth_pairs_load(const char *path, double rate_hz, struct rt_series *out,
		     double *ret_rate);

#endif
