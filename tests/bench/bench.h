/* bench.h: internals shared by the benchmark files of build/tests/bench
 * (make bench -> docs/benchmarks.md).
 *
 * Each measured case runs in a forked child so its peak memory (VmHWM,
 * cross-checked with wait4's ru_maxrss) is its own; the child sends back a
 * fixed-size result struct through a pipe. Times are CLOCK_MONOTONIC
 * medians of interleaved repetitions (the machine is shared: a ratio is
 * taken per repetition, between runs a few milliseconds apart). */
#ifndef RT_TESTS_BENCH_H
#define RT_TESTS_BENCH_H

#include <stddef.h>
#include <stdint.h>

#define BENCH_MAX_PAIRS 1024
#define BENCH_MAX_REPS	64
#define BENCH_CHILD_TIMEOUT_S 1800	/* per case, then the case fails */

double bench_now_s(void);
double bench_median(double *v, size_t n);	/* sorts v */
double bench_min(const double *v, size_t n);
double bench_max(const double *v, size_t n);

/* Peak memory of a child, KiB: VmHWM read by the child at its end, and
 * VmHWM at its start (what it inherited from the parent). */
struct bench_mem {
	long	peak_kib;
	long	start_kib;
	long	maxrss_kib;	/* wait4() ru_maxrss */
};

long bench_vmhwm_kib(void);	/* this process; -1 if unknown */

/* Runs fn(arg, out) in a child; out (out_size bytes) comes back filled.
 * 0, or -1 when the child failed (its stderr says why). */
int bench_in_child(int (*fn)(const void *arg, void *out), const void *arg,
		   void *out, size_t out_size, struct bench_mem *mem);

/* ---- synthetic sizes (bench_synth.c) ---- */

struct bench_size_arg {
	size_t	n;		/* N = M */
	size_t	reps;
	size_t	full_max_cells;	/* params.full_max_cells; 0 = the default */
	int	no_fix;		/* params.fix_counts = 0: one plain pass */
	uint64_t seed;
};

struct bench_size_res {
	size_t	n;
	size_t	reps;
	double	plain_s;	/* medians */
	double	corr_s;
	double	ratio;		/* median of per-repetition ratios */
	double	ratio_min;
	double	ratio_max;
	int	banded;
	size_t	rounds;
	size_t	n_truth;
	size_t	n_correct;
	size_t	n_pred;
	double	dtw_cost;
	size_t	path_on_truth;	/* true pairs the path passes within 2
				 * samples of; SIZE_MAX after edits */
	size_t	n_pairs;
	uint32_t pair_ref[BENCH_MAX_PAIRS];
	uint32_t pair_new[BENCH_MAX_PAIRS];
};

int bench_size_child(const void *arg, void *out);

struct synth_case;
/* The inputs of the size cases: the base family at tempo 1 with local
 * tempo changes, exactly n samples per take. */
int bench_synth_case(size_t n, uint64_t seed, struct synth_case *c);

struct bench_naive_arg {
	size_t	n;
	double	budget_s;	/* above this, sample cells and extrapolate */
	uint64_t seed;
};

struct bench_naive_res {
	size_t	n;
	size_t	path_len;
	size_t	cells_run;	/* path cells actually recomputed */
	double	naive_s;	/* for all path cells (extrapolated if sampled) */
	double	exact_s;	/* rt_dtw_new + rt_dtw_delta_e */
	double	plain_s;	/* one plain pass, same table */
	double	corr_s;		/* rt_correspond, same inputs */
	double	max_abs_diff;	/* |ΔE naive - ΔE exact| over cells run */
	int	extrapolated;
};

int bench_naive_child(const void *arg, void *out);

/* ---- live match preview (bench_preview.c) ---- */

struct bench_preview_arg {
	size_t	n;		/* reference and new take, samples */
	double	band_s;		/* rt_preview_params.band_s */
	uint64_t seed;
};

struct bench_preview_res {
	size_t	n;
	double	band_s;
	size_t	mem_bytes;	/* rt_preview_memory */
	double	med_us;		/* CPU per pushed sample */
	double	p99_us;
	double	max_us;
	double	mean_us;
	size_t	matches;
	size_t	unmatched;
	size_t	ambiguous;
	size_t	n_truth;
	size_t	on_truth;	/* matches within 2 samples of a true pair */
};

int bench_preview_child(const void *arg, void *out);

/* ---- real pairs (bench_real.c) ---- */

struct bench_real_res {
	char	scene[96];
	char	file[32];	/* ref.csv, ref_1.csv, ... */
	size_t	n_ref;
	size_t	n_new;
	size_t	reps;
	double	corr_s;		/* median */
	double	plain_s;
	double	authors_s;	/* expected.json; < 0 when absent */
	size_t	n_pairs;
	long	authors_peaks;	/* n_interior_peaks; < 0 when absent */
	int	error;		/* 0, or the failing call's code */
};

/* Scans shared_dir/data/pairs; *ret is malloc'd (*ret_n rows). 0, or -1
 * when the directory is missing (the caller says so in the report). */
int bench_real_pairs(const char *shared_dir, size_t reps,
		     struct bench_real_res **ret, size_t *ret_n);

#endif
