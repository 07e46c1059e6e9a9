/* bench_main.c: build/tests/bench, the benchmarks of docs/benchmarks.md.
 *
 *   bench [--out FILE] [--quick]        (make bench: --out docs/benchmarks.md)
 *
 * Cases, each in its own child process (bench.h): rt_correspond() at
 * N = M = 600, 3600, 7200, 36000 against one plain DTW pass over the same
 * table; the 60 s case again with the band forced, compared with the full
 * tables; the naive per-cell ΔE at 600 (and 3600, sampled); the real pairs
 * of $RT_SHARED (default ../shared); the live match preview's CPU per
 * sample with a 60 s reference (full rows and the default band) and a
 * 10-minute one. Exit status 1 when a case failed or
 * the 10-minute case passed 512 MiB. Wall time: a few minutes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench.h"
#include "synth/synth_machine.h"

#define MEM_LIMIT_KIB	(512L * 1024)
#define RATE_HZ		59.94
#define N_SIZES		4

struct size_row {
	struct bench_size_res res;
	struct bench_mem mem;
	int	ok;
};

struct naive_row {
	struct bench_naive_res res;
	struct bench_mem mem;
	int	ok;
};

/* Band against full tables, one pass each (fix_counts = 0, so both see
 * the unedited reference): the default and the other mode at 60 s (band
 * forced with 1 Mi cells; full_max_cells = 0 is not usable, see the
 * report) and at 120 s (full forced with 64 Mi cells: a check, not a
 * configuration). */
#define N_CMP 5
static const struct {
	size_t	n;
	size_t	full_max_cells;	/* 0 = default; else compared with the row above */
} cmps[N_CMP] = {
	{ 3600, 0 }, { 3600, (size_t)1 << 20 },
	{ 7200, 0 }, { 7200, (size_t)64 << 20 },
	{ 36000, 0 },	/* full tables would need ~10 GiB: truth only */
};

struct preview_row {
	struct bench_preview_res res;
	struct bench_mem mem;
	int	ok;
};

/* The live preview: N samples of reference and of new take, band_s. */
#define N_PREVIEW 3
static const struct {
	size_t	n;
	double	band_s;
} previews[N_PREVIEW] = { { 3600, 0 }, { 3600, 20 }, { 36000, 20 } };

struct run {
	int	quick;
	struct preview_row preview[N_PREVIEW];
	const char *out;
	const char *shared;
	struct size_row sizes[N_SIZES];
	struct size_row cmp[N_CMP];
	struct naive_row naive[2];	/* 600 full, 3600 sampled */
	struct bench_real_res *real;
	size_t	n_real;
	int	real_missing;
	struct synth_machine m;
};

static const size_t sizes[N_SIZES] = { 600, 3600, 7200, 36000 };

static size_t reps_for(size_t n, int quick)
{
	if (n <= 600)
		return quick ? 5 : 15;
	if (n <= 3600)
		return quick ? 2 : 5;
	return quick ? 1 : 3;
}

static void run_size(size_t n, size_t full_max_cells, int no_fix, int quick,
		     struct size_row *row)
{
	struct bench_size_arg arg = { .n = n, .reps = reps_for(n, quick),
				      .full_max_cells = full_max_cells,
				      .no_fix = no_fix, .seed = 2024 + n };

	fprintf(stderr, "bench: N = M = %zu%s%s, %zu repetitions...\n", n,
		no_fix ? ", one pass" : "",
		full_max_cells ? ", table mode forced" : "", arg.reps);
	row->ok = bench_in_child(bench_size_child, &arg, &row->res,
				 sizeof(row->res), &row->mem) == 0;
	if (!row->ok)
		fprintf(stderr, "bench: N = %zu failed\n", n);
}

static void run_naive(size_t n, double budget_s, struct naive_row *row)
{
	struct bench_naive_arg arg = { .n = n, .budget_s = budget_s,
				       .seed = 2024 + n };

	fprintf(stderr, "bench: naive per-cell ΔE at N = M = %zu "
		"(budget %.0f s)...\n", n, budget_s);
	row->ok = bench_in_child(bench_naive_child, &arg, &row->res,
				 sizeof(row->res), &row->mem) == 0;
}

static void run_all(struct run *r)
{
	synth_machine_get(&r->m);
	for (int i = 0; i < N_SIZES; i++)
		run_size(sizes[i], 0, 0, r->quick, &r->sizes[i]);
	for (int i = 0; i < N_CMP; i++)
		run_size(cmps[i].n, cmps[i].full_max_cells, 1, r->quick,
			 &r->cmp[i]);
	run_naive(600, r->quick ? 20 : 600, &r->naive[0]);
	run_naive(3600, r->quick ? 5 : 30, &r->naive[1]);
	for (int i = 0; i < N_PREVIEW; i++) {
		struct bench_preview_arg arg = { .n = previews[i].n,
						 .band_s = previews[i].band_s,
						 .seed = 2024 + previews[i].n };

		fprintf(stderr, "bench: live preview, N = %zu, band %.0f s...\n",
			arg.n, arg.band_s);
		r->preview[i].ok = bench_in_child(bench_preview_child, &arg,
						  &r->preview[i].res,
						  sizeof(r->preview[i].res),
						  &r->preview[i].mem) == 0;
	}
	fprintf(stderr, "bench: real pairs in %s...\n", r->shared);
	r->real_missing = bench_real_pairs(r->shared, r->quick ? 3 : 9,
					   &r->real, &r->n_real) < 0;
}

/* ---- tables ---- */

static double mib(long kib)
{
	return (double)kib / 1024.0;
}

static long peak_kib(const struct bench_mem *m)
{
	return m->peak_kib > m->maxrss_kib ? m->peak_kib : m->maxrss_kib;
}

static void size_table(FILE *f, const struct run *r)
{
	fprintf(f, "| N = M | take | table cells | reps | one plain DTW pass "
		"| rt_correspond | ratio: median [min, max] | within 3x "
		"| peak memory | mode, rounds | pairs correct / true (predicted) "
		"|\n|---:|---:|---:|---:|---:|---:|---:|:---:|---:|---|---:|\n");
	for (int i = 0; i < N_SIZES; i++) {
		const struct size_row *row = &r->sizes[i];
		const struct bench_size_res *s = &row->res;
		double n = (double)sizes[i];

		if (!row->ok) {
			fprintf(f, "| %zu | | | | **failed** | | | | | | |\n",
				sizes[i]);
			continue;
		}
		fprintf(f, "| %zu | %.0f s | %.3g | %zu | %.3f s | %.3f s "
			"| **%.2f** [%.2f, %.2f] | %s | %.0f MiB | %s, %zu "
			"| %zu / %zu (%zu) |\n", sizes[i], n / RATE_HZ, n * n,
			s->reps, s->plain_s, s->corr_s, s->ratio, s->ratio_min,
			s->ratio_max, s->ratio <= 3.0 ? "yes" : "**no**",
			mib(peak_kib(&row->mem)), s->banded ? "banded" : "full",
			s->rounds, s->n_correct, s->n_truth, s->n_pred);
	}
}

static void memory_line(FILE *f, const struct run *r)
{
	const struct size_row *big = &r->sizes[N_SIZES - 1];
	long kib = peak_kib(&big->mem);

	if (!big->ok) {
		fprintf(f, "\n10-minute case: **failed to run**.\n");
		return;
	}
	fprintf(f, "\n10-minute case (36000 x 36000): peak %.0f MiB "
		"(VmHWM %.0f MiB, ru_maxrss %.0f MiB, %.0f MiB inherited at "
		"fork) - %s the 512 MiB limit.\n", mib(kib),
		mib(big->mem.peak_kib), mib(big->mem.maxrss_kib),
		mib(big->mem.start_kib),
		kib <= MEM_LIMIT_KIB ? "**within**" : "**over**");
}

static size_t nearest(const struct bench_size_res *b, uint32_t x, uint32_t y)
{
	size_t best = (size_t)-1;

	for (size_t j = 0; j < b->n_pairs; j++) {
		size_t dx = b->pair_ref[j] > x ? b->pair_ref[j] - x : x - b->pair_ref[j];
		size_t dy = b->pair_new[j] > y ? b->pair_new[j] - y : y - b->pair_new[j];
		size_t d = dx > dy ? dx : dy;

		best = d < best ? d : best;
	}
	return best;
}

static void cmp_row(FILE *f, const char *what, const struct size_row *row)
{
	const struct bench_size_res *s = &row->res;

	fprintf(f, "| %zu | %s | %s | %.3f s | %.0f MiB | %zu | %zu / %zu "
		"| ", s->n, what, s->banded ? "banded" : "full", s->corr_s,
		mib(peak_kib(&row->mem)), s->n_pairs, s->n_correct, s->n_truth);
	if (s->path_on_truth == SIZE_MAX)
		fprintf(f, "(edited) ");
	else
		fprintf(f, "%zu / %zu ", s->path_on_truth, s->n_truth);
	fprintf(f, "| %.6g |\n", s->dtw_cost);
}

/* How many pairs of a are found in b identically, within 2 samples. */
static void agreement(FILE *f, const struct bench_size_res *a,
		      const struct bench_size_res *b)
{
	size_t same = 0, within2 = 0;

	for (size_t i = 0; i < a->n_pairs; i++) {
		size_t d = nearest(b, a->pair_ref[i], a->pair_new[i]);

		same += d == 0;
		within2 += d <= 2;
	}
	fprintf(f, "| | | %zu of %zu default pairs found identically, %zu "
		"within 2 samples; E(P) %+.3g %% | | | | | | |\n", same,
		a->n_pairs, within2,
		100.0 * (b->dtw_cost - a->dtw_cost) / a->dtw_cost);
}

static void band_table(FILE *f, const struct run *r)
{
	fprintf(f, "| N = M | parameters | mode | rt_correspond | peak memory "
		"| pairs | correct / true | path within 2 of truth | E(P) |\n"
		"|---:|---|---|---:|---:|---:|---:|---:|---:|\n");
	for (int i = 0; i < N_CMP; i++) {
		const struct size_row *row = &r->cmp[i];
		char what[64] = "default";

		if (!row->ok) {
			fprintf(f, "| %zu | | **failed** | | | | | | |\n",
				cmps[i].n);
			continue;
		}
		if (cmps[i].full_max_cells)
			snprintf(what, sizeof(what), "full_max_cells = %zu Mi",
				 cmps[i].full_max_cells >> 20);
		cmp_row(f, what, row);
		if (cmps[i].full_max_cells && i > 0 && r->cmp[i - 1].ok)
			agreement(f, &r->cmp[i - 1].res, &row->res);
	}
}

static void naive_table(FILE *f, const struct run *r)
{
	fprintf(f, "| N = M | path cells | naive: one DTW per path cell "
		"| exact ΔE (tables + formula) | rt_correspond | one plain pass "
		"| naive / plain | naive / rt_correspond | max abs ΔE diff "
		"| peak memory |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
	for (int i = 0; i < 2; i++) {
		const struct naive_row *row = &r->naive[i];
		const struct bench_naive_res *s = &row->res;

		if (!row->ok) {
			fprintf(f, "| %s | **failed** | | | | | | | | |\n",
				i ? "3600" : "600");
			continue;
		}
		fprintf(f, "| %zu | %zu | %.2f s%s | %.4f s | %.4f s | %.4f s "
			"| %.0f | %.0f | %.2g (%zu cells) | %.0f MiB |\n", s->n,
			s->path_len, s->naive_s,
			s->extrapolated ? " (**extrapolated**)" : "", s->exact_s,
			s->corr_s, s->plain_s, s->naive_s / s->plain_s,
			s->naive_s / s->corr_s, s->max_abs_diff, s->cells_run,
			mib(peak_kib(&row->mem)));
	}
	for (int i = 0; i < 2; i++)
		if (r->naive[i].ok && r->naive[i].res.extrapolated)
			fprintf(f, "\nAt N = %zu the naive time is extrapolated: "
				"%zu of %zu path cells (evenly spaced) were "
				"recomputed and timed, the total scaled by "
				"path cells / cells run.\n", r->naive[i].res.n,
				r->naive[i].res.cells_run, r->naive[i].res.path_len);
}

static void real_table(FILE *f, const struct run *r)
{
	if (r->real_missing) {
		fprintf(f, "**Skipped**: no %s/data/pairs (set RT_SHARED).\n",
			r->shared);
		return;
	}
	fprintf(f, "| scene | file | N x M | reps | rt_correspond (median) "
		"| one plain pass | authors' Python | speed-up | pairs found "
		"(authors' interior peaks) |\n"
		"|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
	for (size_t i = 0; i < r->n_real; i++) {
		const struct bench_real_res *s = &r->real[i];

		if (s->error) {
			fprintf(f, "| %s | %s | | | **failed (%d)** | | | | |\n",
				s->scene, s->file, s->error);
			continue;
		}
		fprintf(f, "| %s | %s | %zu x %zu | %zu | %.2f ms | %.2f ms | ",
			s->scene, s->file, s->n_ref, s->n_new, s->reps,
			1e3 * s->corr_s, 1e3 * s->plain_s);
		if (s->authors_s >= 0)
			fprintf(f, "%.2f s | %.0fx | ", s->authors_s,
				s->authors_s / s->corr_s);
		else
			fprintf(f, "- | - | ");
		fprintf(f, "%zu (%ld) |\n", s->n_pairs, s->authors_peaks);
	}
}

static void preview_table(FILE *f, const struct run *r)
{
	fprintf(f, "| N = M | take | band | rows | CPU per sample: median "
		"| p99 | max | mean | target median <= 0.2 ms | object memory "
		"| peak memory | matches (unmatched / ambiguous left) | on truth / "
		"true |\n"
		"|---:|---:|---|---:|---:|---:|---:|---:|:---:|---:|---:|---:"
		"|---:|\n");
	for (int i = 0; i < N_PREVIEW; i++) {
		const struct preview_row *row = &r->preview[i];
		const struct bench_preview_res *s = &row->res;
		size_t w = 2 * (size_t)ceil(s->band_s * RATE_HZ) + 1;
		char band[32] = "full rows";

		if (!row->ok) {
			fprintf(f, "| %zu | | | | **failed** | | | | | | | | |\n",
				previews[i].n);
			continue;
		}
		if (s->band_s > 0 && w < s->n)
			snprintf(band, sizeof(band), "± %.0f s", s->band_s);
		else
			w = s->n;
		fprintf(f, "| %zu | %.0f s | %s | %zu | **%.1f µs** | %.1f µs "
			"| %.0f µs | %.1f µs | %s | %.1f MiB | %.0f MiB "
			"| %zu (%zu / %zu) | %zu / %zu |\n", s->n,
			(double)s->n / RATE_HZ,
			band, w, s->med_us, s->p99_us, s->max_us, s->mean_us,
			s->med_us <= 200 ? "yes" : "**no**",
			(double)s->mem_bytes / (1024.0 * 1024.0),
			mib(peak_kib(&row->mem)), s->matches, s->unmatched,
			s->ambiguous, s->on_truth, s->n_truth);
	}
}

static void write_doc(FILE *f, const struct run *r)
{
	fprintf(f, "# Benchmarks\n\nGenerated by `build/tests/bench` "
		"(tests/bench/); do not edit by hand.\n\n"
		"- Machine: %s, %ld cores online, %.1f GiB RAM, %s\n"
		"- Compiler: gcc %s, the Makefile's default CFLAGS (-O2 -g)\n"
		"- Date: %s\n- Command: `make bench` (= `RT_SHARED=%s "
		"build/tests/bench --out docs/benchmarks.md`%s)\n\n",
		r->m.cpu, r->m.cores, r->m.mem_gib, r->m.kernel, r->m.compiler,
		r->m.date, r->shared, r->quick ? " --quick" : "");
	fprintf(f, "Each case runs in its own forked process; peak memory is "
		"that process's VmHWM (max with wait4's ru_maxrss), including "
		"the few MiB it inherits. Times are medians of interleaved "
		"repetitions; a ratio is taken per repetition between a plain "
		"pass and a correspondence run back to back, then the median "
		"is reported (the machine is shared and noisy). Inputs: the "
		"synthetic generator (tests/synth/synth_gen.c), impulses every "
		"0.6-2 s, local tempo changes, SNR 12-30, seed 2024 + N.\n\n");
	fprintf(f, "## Correspondence against one plain DTW pass\n\n"
		"*one plain DTW pass* = `rt_dtw_plain_cost()` over the same "
		"N x M table (two rolling columns, no path). *rt_correspond* = "
		"the whole analysis: z-score, DTW tables and path, exact ΔE, "
		"candidates, detours and areas, suppression, the §5 bar search "
		"and any rematch rounds. Target: within 3x.\n\n");
	size_table(f, r);
	memory_line(f, r);
	fprintf(f, "\n## Band against full tables\n\n"
		"The inputs of the table above, one correspondence pass "
		"(`fix_counts = 0`, so both modes see the same unedited "
		"reference), in the default mode and in the other one. "
		"*correct / true*: pairs within 2 samples of the generator's "
		"ground truth. *path within 2 of truth*: true pairs the DTW "
		"path itself passes within 2 samples of (new-take distance in "
		"the pair's reference column) - a band in the wrong place "
		"loses those whatever the peak selection does.\n\n");
	band_table(f, r);
	fprintf(f, "\n## Naive per-cell ΔE\n\nThe authors' method: for every "
		"path cell, a whole DTW with that cell blocked "
		"(`rt_dtw_naive_blocked_cost()`). *max abs ΔE diff* compares "
		"it with the exact O(NM) ΔE on the cells run.\n\n");
	naive_table(f, r);
	fprintf(f, "\n## Real pairs\n\n");
	real_table(f, r);
	fprintf(f, "\n## Live match preview, cost per sample\n\n"
		"`rt_preview_push()` (core/preview.h) fed the new take of the "
		"size cases' generator one sample at a time against its "
		"reference: CPU time of each call (CLOCK_THREAD_CPUTIME_ID, the "
		"clock read included). A call costs one row of the open-end DTW "
		"(*rows* reference cells, the band when the reference is longer "
		"than twice it); the call where a new-take candidate settles adds "
		"its ΔE and detours (B over the suppression window's rows): the "
		"p99 and max. *on truth*: matches within 2 samples of the "
		"generator's true pairs. Accuracy against the final "
		"correspondence: docs/accuracy.md, live match preview.\n\n");
	preview_table(f, r);
}

static int failed(const struct run *r)
{
	int bad = !r->naive[0].ok || !r->naive[1].ok;

	for (int i = 0; i < N_CMP; i++)
		bad |= !r->cmp[i].ok;

	for (int i = 0; i < N_SIZES; i++)
		bad |= !r->sizes[i].ok;
	for (size_t i = 0; i < r->n_real; i++)
		bad |= r->real[i].error != 0;
	for (int i = 0; i < N_PREVIEW; i++)
		bad |= !r->preview[i].ok;
	return bad || peak_kib(&r->sizes[N_SIZES - 1].mem) > MEM_LIMIT_KIB;
}

int main(int argc, char **argv)
{
	static struct run r;
	const char *env = getenv("RT_SHARED");
	int rc;

	r.shared = env && *env ? env : "../shared";
	for (int i = 1; i < argc; i++) {
		if (strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
			r.out = argv[++i];
		} else if (strcmp(argv[i], "--quick") == 0) {
			r.quick = 1;
		} else {
			fprintf(stderr, "usage: bench [--out FILE] [--quick]\n");
			return 2;
		}
	}
	run_all(&r);
	write_doc(stdout, &r);
	if (r.out) {
		FILE *f = fopen(r.out, "w");

		if (!f) {
			perror(r.out);
			return 1;
		}
		write_doc(f, &r);
		if (fclose(f) != 0)
			return 1;
		fprintf(stderr, "bench: wrote %s\n", r.out);
	}
	rc = failed(&r);
	free(r.real);
	return rc;
}
