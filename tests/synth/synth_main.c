/* synth_main.c: build/tests/synth, the synthetic accuracy report.
 *
 *   synth [--seeds N] [--seed0 S] [--family NAME] [--report FILE]
 *         [--delta-e-min X] [--area-max-pct X] [--bar-cost X]
 *   synth --case FAMILY SEED          one case in detail
 *   synth --dump FAMILY SEED DIR      ref.csv, new.csv, truth.csv (retimectl)
 *
 * Runs rt_correspond() (default parameters unless overridden) on N seeds
 * of every scenario family (synth_gen.h), scores each (synth_eval.h),
 * prints a markdown table and, with --report, writes it with the method,
 * the families and the machine. Cost: one correspondence per case; the
 * default 50 seeds x 12 families take seconds. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "base/rt_err.h"
#include "core/correspond.h"
#include "formats/params_text.h"
#include "synth/synth_eval.h"
#include "synth/synth_gen.h"
#include "synth/synth_machine.h"
#include "synth/synth_pairs.h"
#include "synth/synth_preview.h"

struct opts {
	size_t	seeds;
	uint64_t seed0;
	int	family;		/* -1 = all */
	const char *report;
	const char *case_family;
	uint64_t case_seed;
	const char *dump_dir;
	int	overridden;	/* parameters differ from the defaults */
	int	preview_only;	/* --preview: the live preview section alone */
	struct rt_params p;
};

static void usage(FILE *f)
{
	fprintf(f,
		"usage: synth [--seeds N] [--seed0 S] [--family NAME] "
		"[--report FILE] [--preview]\n"
		"             [--delta-e-min X] [--area-max-pct X] "
		"[--bar-cost X] [--param NAME=VALUE]\n"
		"       synth --case FAMILY SEED\n"
		"       synth --dump FAMILY SEED DIR\n");
}

static int need(int argc, int i, int k)
{
	if (i + k >= argc) {
		usage(stderr);
		return 0;
	}
	return 1;
}

static int parse_param(struct opts *o, const char *name, const char *v)
{
	double x = strtod(v, NULL);
	struct rt_fmt_err e = { 0 };

	if (strcmp(name, "--delta-e-min") == 0)
		o->p.delta_e_min = x;
	else if (strcmp(name, "--area-max-pct") == 0)
		o->p.area_max_pct = x;
	else if (strcmp(name, "--bar-cost") == 0)
		o->p.bar_cost = x;
	else if (strcmp(name, "--param") != 0 ||
		 rt_params_set_kv(&o->p, v, &e) < 0)
		return 0;
	o->overridden = 1;
	return 1;
}

static int parse_family(const char *name)
{
	enum synth_family f = synth_family_by_name(name);

	if (f == SYNTH_N_FAMILIES) {
		fprintf(stderr, "synth: unknown family '%s'\n", name);
		return -1;
	}
	return (int)f;
}

static int parse_args(int argc, char **argv, struct opts *o)
{
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];

		if (strcmp(a, "--seeds") == 0 && need(argc, i, 1)) {
			o->seeds = strtoul(argv[++i], NULL, 10);
		} else if (strcmp(a, "--seed0") == 0 && need(argc, i, 1)) {
			o->seed0 = strtoull(argv[++i], NULL, 10);
		} else if (strcmp(a, "--family") == 0 && need(argc, i, 1)) {
			o->family = parse_family(argv[++i]);
			if (o->family < 0)
				return -1;
		} else if (strcmp(a, "--preview") == 0) {
			o->preview_only = 1;
		} else if (strcmp(a, "--report") == 0 && need(argc, i, 1)) {
			o->report = argv[++i];
		} else if (strcmp(a, "--case") == 0 && need(argc, i, 2)) {
			o->case_family = argv[++i];
			o->case_seed = strtoull(argv[++i], NULL, 10);
		} else if (strcmp(a, "--dump") == 0 && need(argc, i, 3)) {
			o->case_family = argv[++i];
			o->case_seed = strtoull(argv[++i], NULL, 10);
			o->dump_dir = argv[++i];
		} else if (i + 1 < argc && parse_param(o, a, argv[i + 1])) {
			i++;
		} else {
			usage(strcmp(a, "--help") == 0 ? stdout : stderr);
			return strcmp(a, "--help") == 0 ? 1 : -1;
		}
	}
	return o->seeds > 0 ? 0 : -1;
}

/* ---- the table ---- */

static void print_header(FILE *f)
{
	fprintf(f,
		"| family | cases | true pairs | predicted | precision | recall "
		"| err mean | err max | near misses (mean err) | extras right / "
		"wrong take / missed | spurious unmatched | repeat pairs "
		"| perfect cases | failed / refused runs | ms/case |\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:"
		"|---:|---:|---:|\n");
}

static void print_row(FILE *f, const char *name, const struct synth_score *s)
{
	double near_mean = s->n_near ? s->near_err_sum / (double)s->n_near : 0;

	fprintf(f, "| %s | %zu | %zu | %zu | %.3f | %.3f | %.2f | %.0f "
		"| %zu (%.1f) | ", name, s->cases, s->n_true, s->n_pred,
		synth_precision(s), synth_recall(s),
		s->n_correct ? s->err_sum / (double)s->n_correct : 0.0,
		s->err_max, s->n_near, near_mean);
	if (s->n_extra)
		fprintf(f, "%zu / %zu / %zu of %zu", s->extra_right,
			s->extra_wrong_take, s->extra_missed, s->n_extra);
	else
		fprintf(f, "-");
	fprintf(f, " | %zu | %zu | %zu / %zu | %zu / %zu | %.1f |\n",
		s->unmatched_spurious, s->repeat_pairs, s->perfect, s->cases,
		s->runs_failed, s->runs_refused,
		s->cases ? 1e3 * s->seconds / (double)s->cases : 0.0);
}

static void print_stratum(FILE *f, const char *label, size_t hit,
			  size_t total)
{
	if (total)
		fprintf(f, "| %s | %zu | %.3f |\n", label, total,
			(double)hit / (double)total);
	else
		fprintf(f, "| %s | 0 | - |\n", label);
}

static void print_strata(FILE *f, const struct synth_score *s)
{
	static const char *wl[] = { "width <= 2 samples", "width 2-4",
				    "width 4-6" };
	static const char *rl[] = { "amplitude ratio < 0.5",
				    "amplitude ratio 0.5-2",
				    "amplitude ratio > 2" };

	fprintf(f, "| stratum (all families) | true pairs | recall |\n"
		"|---|---:|---:|\n");
	for (int k = 0; k < SYNTH_STRATA; k++)
		print_stratum(f, wl[k], s->width_hit[k], s->width_true[k]);
	for (int k = 0; k < SYNTH_STRATA; k++)
		print_stratum(f, rl[k], s->ratio_hit[k], s->ratio_true[k]);
}

static void print_tables(FILE *f, const struct synth_score *fam,
			 const struct opts *o)
{
	struct synth_score all = { 0 };

	print_header(f);
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		if (o->family >= 0 && o->family != k)
			continue;
		print_row(f, synth_family_name((enum synth_family)k), &fam[k]);
		synth_score_add(&all, &fam[k]);
	}
	print_row(f, "**overall**", &all);
	fprintf(f, "\n");
	print_strata(f, &all);
}

/* ---- the report ---- */

static void report_method(FILE *f, const struct opts *o)
{
	fprintf(f,
"# Accuracy on synthetic impulse pairs\n\n"
"Generated by `build/tests/synth` (tests/synth/); do not edit by hand.\n\n"
"## Method\n\n"
"Each case is a reference take and a new take at 59.94 Hz with known "
"ground truth, drawn deterministically from a seed (xoshiro256**, "
"tests/synth/synth_gen.c). Impulses are shaped like the real ones in "
"`../shared/data/pairs/*/ref.csv`: a Ricker wavelet plus a random share of "
"the first derivative of a Gaussian (sharp, biphasic or triphasic), main "
"lobe 1-6 samples wide, random sign, over noise that is half white, half "
"AR(1) (rho 0.85). SNR = median peak / noise std. Impulse times are drawn "
"on the reference, with spacing at least the family's minimum in *both* "
"takes; a monotone piecewise-linear tempo map (global speed, optional "
"local speed changes) gives the new take's times. Amplitude and width may "
"differ between the takes of one gesture; sign and skew do not.\n\n"
"Each case runs `rt_correspond()` (both takes at the same rate, series "
"built directly). Scoring (tests/synth/synth_eval.c):\n\n"
"- a predicted pair is **correct** when within %d samples on both axes of "
"a true pair, one-to-one (closest first); reference times on an edited "
"reference are mapped back through the edits;\n"
"- **precision** = correct / predicted, **recall** = correct / true pairs "
"(a failed run counts its truth as missed);\n"
"- **err** = max(|d ref|, |d new|) in samples (frames) over correct pairs;\n"
"- **near misses**: true pairs with no correct prediction but one within "
"%d samples (0.25 s) on both axes - found but misplaced; they count as "
"both a miss and a false prediction above;\n"
"- **extras**: an impulse in one take only is *right* when an unmatched "
"entry of that take lies within %d samples of it, *wrong take* when an "
"entry of the other take lies between the neighbouring shared impulses, "
"else *missed*; unmatched entries explaining no extra are *spurious*;\n"
"- **repeat pairs**: predictions landing on a new-take extra after the "
"reference had a segment repeated (the §5 handling): not scored as pairs;\n"
"- **perfect**: every true pair found, no false prediction, every extra "
"reported on the right take, nothing spurious.\n\n",
		SYNTH_TOL, SYNTH_NEAR_TOL, SYNTH_EXTRA_TOL);
	fprintf(f, "Parameters: %s (delta_e_min %.3g, area_max_pct %.3g, "
		"suppress_s %.3g, bar_cost %.3g, hypotheses %d, "
		"instant_radius_s %.3g, local_weight %.3g). Seeds %llu-%llu per "
		"family.\n\n",
		o->overridden ? "**overridden**" : "`rt_params_default()`",
		o->p.delta_e_min, o->p.area_max_pct, o->p.suppress_s,
		o->p.bar_cost, o->p.hypotheses, o->p.instant_radius_s,
		o->p.local_weight, (unsigned long long)o->seed0,
		(unsigned long long)(o->seed0 + o->seeds - 1));
}

static void report_families(FILE *f)
{
	fprintf(f, "## Families\n\n| family | what |\n|---|---|\n");
	for (int k = 0; k < SYNTH_N_FAMILIES; k++)
		fprintf(f, "| %s | %s |\n", synth_family_name(k),
			synth_family_what(k));
	fprintf(f, "\nAll families: 3-8 shared impulses (close: 4-10; "
		"two_extras, miss_plus_extra: 4-8), lead "
		"and tail 0.3-1 s, width jitter between takes x e^U(-0.2,0.2), "
		"amplitudes within a take x e^U(-0.47,0.47) (1/1.6-1.6). For "
		"scale, the ten real takes of ../shared/data/pairs measure SNR "
		"7.6-28 (median peak over the std away from impulses) and main "
		"lobes 1-2 samples wide.\n\n");
}

/* Issue 12's acceptance: precision and recall >= 0.93 in every family,
 * mixed >= 0.9, snr4 only no worse (shown in the tables). */
static double family_bar(int k)
{
	const char *name = synth_family_name(k);

	return !strcmp(name, "snr4") ? 0 : !strcmp(name, "mixed") ? 0.9 : 0.93;
}

static void report_weak(FILE *f, const struct synth_score *fam,
			const struct opts *o)
{
	int any = 0;

	fprintf(f, "\nFamilies below issue 12's acceptance (precision and "
		"recall 0.93, mixed 0.9, snr4 aside):");
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		if (o->family >= 0 && o->family != k)
			continue;
		if (synth_recall(&fam[k]) < family_bar(k) ||
		    synth_precision(&fam[k]) < family_bar(k)) {
			fprintf(f, "%s %s (P %.3f, R %.3f)", any ? "," : "",
				synth_family_name(k),
				synth_precision(&fam[k]), synth_recall(&fam[k]));
			any = 1;
		}
	}
	fprintf(f, "%s\n", any ? "." : " none.");
}

/* The spec's single-cell test beside the default (the 3x3 square's ΔE
 * added where no cell-scale peak is near: core/correspond.c). */
static void report_scales(FILE *f, const struct synth_score *fam,
			  const struct synth_score *cell,
			  const struct opts *o)
{
	struct synth_score a = { 0 }, b = { 0 };

	fprintf(f, "\n## Two scales\n\nThe spec's peaks block one path cell; "
		"a broad impulse (a few samples wide) leaves a wide passage "
		"where that costs little. The default also blocks the 3x3 "
		"square around each cell (exact in the same O(cells): a path "
		"avoiding the square crosses column x0+1 entirely below it or "
		"column x0-1 entirely above it; tests/unit/test_dtw.c checks it "
		"against the naive recomputation), weights that ΔE by "
		"`square_weight` (%.2g) where both takes exceed |z| %.2g within "
		"±2 samples, and adds the peaks it finds where no cell-scale "
		"peak is near, so every cell-scale match keeps its place (the "
		"real scenes' matches are unchanged). Same seeds, "
		"`square_weight=0` (the spec alone) beside the default:\n\n"
		"| family | precision, cell only | recall, cell only | "
		"precision | recall |\n|---|---:|---:|---:|---:|\n",
		o->p.square_weight, o->p.square_gate);
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		if (o->family >= 0 && o->family != k)
			continue;
		fprintf(f, "| %s | %.3f | %.3f | %.3f | %.3f |\n",
			synth_family_name(k), synth_precision(&cell[k]),
			synth_recall(&cell[k]), synth_precision(&fam[k]),
			synth_recall(&fam[k]));
		synth_score_add(&a, &cell[k]);
		synth_score_add(&b, &fam[k]);
	}
	fprintf(f, "| **overall** | %.3f | %.3f | %.3f | %.3f |\n",
		synth_precision(&a), synth_recall(&a), synth_precision(&b),
		synth_recall(&b));
}

static void before_after_row(FILE *f, const char *name,
			     const struct synth_score *b,
			     const struct synth_score *a)
{
	fprintf(f, "| %s | %.3f | %.3f | %.3f | %.3f | ", name,
		synth_precision(b), synth_recall(b), synth_precision(a),
		synth_recall(a));
	if (a->n_extra)
		fprintf(f, "%zu / %zu of %zu | ", b->extra_right,
			a->extra_right, a->n_extra);
	else
		fprintf(f, "- | ");
	fprintf(f, "%zu (%zu) / %zu (%zu) | %zu / %zu |\n",
		b->unmatched_spurious, b->cases_spurious,
		a->unmatched_spurious, a->cases_spurious, b->perfect,
		a->perfect);
}

/* Issue 12: the previous defaults (no hypotheses, no instant refinement:
 * exactly the figures this report had before) beside the current ones. */
static void report_before_after(FILE *f, const struct synth_score *fam,
				const struct synth_score *old,
				const struct opts *o)
{
	struct synth_score a = { 0 }, b = { 0 };

	fprintf(f, "\n## Before and after issue 12\n\n*Before*: the previous "
		"defaults, `hypotheses=0 instant_radius_s=0 local_weight=0` and "
		"the noise-relative evidence below off (unmatched impulses "
		"by bars on the path, matches on the path cell of largest ΔE): "
		"the figures this report had, family for family. *After*: the "
		"defaults above (unmatched impulses decided as hypotheses on "
		"impulse candidates, core/hypotheses.h; impulse instants where "
		"both takes peak; noise-relative evidence). Same seeds. Spurious: entries (cases).\n\n"
		"| family | precision before | recall before | precision | "
		"recall | extras right before / after | spurious before / "
		"after | perfect before / after |\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|\n");
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		if (o->family >= 0 && o->family != k)
			continue;
		before_after_row(f, synth_family_name(k), &old[k], &fam[k]);
		synth_score_add(&b, &old[k]);
		synth_score_add(&a, &fam[k]);
	}
	before_after_row(f, "**overall**", &b, &a);
	fprintf(f, "\nExtras reported on the right take: %.1f %% before, "
		"%.1f %% after; cases with a spurious unmatched entry: %.1f %% "
		"before, %.1f %% after.\n",
		b.n_extra ? 100.0 * (double)b.extra_right / (double)b.n_extra : 0,
		a.n_extra ? 100.0 * (double)a.extra_right / (double)a.n_extra : 0,
		b.cases ? 100.0 * (double)b.cases_spurious / (double)b.cases : 0,
		a.cases ? 100.0 * (double)a.cases_spurious / (double)a.cases : 0);
}

static void pr_row(FILE *f, const char *name, const struct synth_score *s[4])
{
	fprintf(f, "| %s |", name);
	for (int i = 0; i < 4; i++)
		fprintf(f, " %.3f | %.3f |", synth_precision(s[i]),
			synth_recall(s[i]));
	fprintf(f, "\n");
}

/* The noise-relative evidence (core/correspond.c: the peak gate, the
 * rescue tier, the guided pass, sure hypotheses) off and on, on the
 * report's seeds and on as many held-out ones. */
static void report_evidence(FILE *f, const struct synth_score *fam,
			    const struct synth_score *prev,
			    const struct synth_score *held,
			    const struct synth_score *held_prev,
			    const struct opts *o)
{
	struct synth_score t[4] = { { 0 } };
	const struct synth_score *all[4] = { &t[0], &t[1], &t[2], &t[3] };

	fprintf(f, "\n## Noise-relative evidence\n\nΔE is in std units of "
		"the z-scored takes; at low SNR noise alone passes the threshold "
		"and a faint impulse may not. Each take's noise level (1.4826 "
		"median |z|) and typical impulse height H now count with it: a "
		"match needs both takes `peak_gate_sigmas` (%.3g) noise levels "
		"high within 2 samples; a cell both takes show `rescue_sigmas` "
		"(%.3g) high passes at ΔE above `rescue_delta_e` (%.3g) when "
		"the lower take's SNR is under `rescue_snr_max` (%.3g), added "
		"where no regular match is near and with no vote against a "
		"hypothesis; a path that misses a clear pair of the hypothesis "
		"is matched again within `guide_radius_s` (%.3g s) of its pairs; "
		"and a hypothesis that leaves out no candidate `hyp_sure_sigmas` "
		"(%.3g) noise levels high is not outvoted. *Off*: those four "
		"at 0 (the defaults before them). Held-out: seeds %llu-%llu, "
		"never used to choose the values.\n\n"
		"| family | P off | R off | P | R | P off, held-out | "
		"R off, held-out | P, held-out | R, held-out |\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
		o->p.peak_gate_sigmas, o->p.rescue_sigmas, o->p.rescue_delta_e,
		o->p.rescue_snr_max, o->p.guide_radius_s, o->p.hyp_sure_sigmas,
		(unsigned long long)(o->seed0 + o->seeds),
		(unsigned long long)(o->seed0 + 2 * o->seeds - 1));
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		const struct synth_score *row[4] = { &prev[k], &fam[k],
						     &held_prev[k], &held[k] };

		if (o->family >= 0 && o->family != k)
			continue;
		pr_row(f, synth_family_name(k), row);
		for (int i = 0; i < 4; i++)
			synth_score_add(&t[i], row[i]);
	}
	pr_row(f, "**overall**", all);
}

static int report_preview(FILE *f, const struct opts *o);

static int write_report(const char *path, const struct synth_score *fam,
			const struct synth_score *cell,
			const struct synth_score *old,
			const struct synth_score *prev,
			const struct synth_score *held,
			const struct synth_score *held_prev,
			const struct opts *o)
{
	struct synth_machine m;
	FILE *f = fopen(path, "w");

	if (!f) {
		fprintf(stderr, "synth: %s: %s\n", path, strerror(errno));
		return -1;
	}
	synth_machine_get(&m);
	report_method(f, o);
	report_families(f);
	fprintf(f, "## Results\n\n");
	print_tables(f, fam, o);
	report_weak(f, fam, o);
	if (old)
		report_before_after(f, fam, old, o);
	report_evidence(f, fam, prev, held, held_prev, o);
	if (cell)
		report_scales(f, fam, cell, o);
	if (report_preview(f, o) < 0) {
		fclose(f);
		return -1;
	}
	fprintf(f, "\n## Reproduce\n\n```\nmake accuracy    # = build/tests/synth "
		"--report docs/accuracy.md\nbuild/tests/synth --seeds %zu "
		"--seed0 %llu --report docs/accuracy.md\n"
		"build/tests/synth --case FAMILY SEED      # one case in detail\n"
		"build/tests/synth --dump FAMILY SEED DIR  # CSVs for retimectl\n"
		"```\n\n", o->seeds, (unsigned long long)o->seed0);
	fprintf(f, "## Machine\n\n%s, %ld cores, %.1f GiB, %s; gcc %s; %s.\n",
		m.cpu, m.cores, m.mem_gib, m.kernel, m.compiler, m.date);
	if (fclose(f) != 0) {
		fprintf(stderr, "synth: %s: %s\n", path, strerror(errno));
		return -1;
	}
	return 0;
}

/* ---- the live preview (issue 19, core/preview.h) ---- */

static void preview_row(FILE *f, const char *name,
			const struct synth_preview_score *s)
{
	fprintf(f, "| %s | %zu | %zu | %zu (**%.1f %%**) | %zu | %zu | %zu "
		"(**%.1f %%**) | %zu | %zu (%zu) | %zu (%zu) of %zu | %zu "
		"(%zu / %zu) | %zu (%zu) | %.3f / %.3f s | %.1f | %zu / %zu |\n", name,
		s->cases, s->n_final,
		s->n_found, 100 * synth_preview_found(s), s->n_preview,
		s->n_agree, s->n_contra, 100 * synth_preview_contra(s),
		s->n_other, s->n_repeat, s->n_repeat_unmatched, s->n_unmatched,
		s->n_unmatched_right, s->n_final_unmatched, s->n_ambiguous,
		s->n_ambiguous_pair, s->n_ambiguous_extra, s->n_resolved,
		s->n_resolved_agree,
		synth_preview_latency(s, 0.5), synth_preview_latency(s, 0.9),
		s->samples ? 1e6 * s->push_s / (double)s->samples : 0.0,
		s->failed, s->refused);
}

static void preview_header(FILE *f)
{
	fprintf(f, "| pairs | cases | final pairs | found within %d frames | "
		"preview matches | agree | contradict | other | repeat pairs "
		"(preview: unmatched or ambiguous) | unmatched events (right) "
		"of final "
		"new-take unmatched | ambiguous events (final: that pair / an "
		"extra) | resolved as matches (agree) | latency median / p90 | "
		"µs CPU per sample | failed / final refused |\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:"
		"|---:|---:|---:|\n", SYNTH_TOL);
}

/* Real pairs of $RT_SHARED, one row per scene; into *all. */
static int preview_real(FILE *f, const struct rt_params *p,
			struct synth_preview_score *all)
{
	const char *env = getenv("RT_SHARED");
	char dir[1024];
	char **scenes = NULL;
	size_t ns = 0, rows = 0;

	snprintf(dir, sizeof(dir), "%s/data/pairs", env && *env ? env : "../shared");
	if (synth_pairs_scenes(dir, &scenes, &ns) < 0) {
		fprintf(f, "| real pairs: **skipped**, no %s (set RT_SHARED) "
			"| | | | | | | | | | | | | | |\n", dir);
		return 0;
	}
	for (size_t i = 0; i < ns; i++) {
		struct synth_preview_score s = { 0 };
		char name[300];

		if (synth_preview_scene(dir, scenes[i], p, NULL, &s) != -ENOENT) {
			snprintf(name, sizeof(name), "real: %s", scenes[i]);
			preview_row(f, name, &s);
			synth_preview_add(all, &s);
			rows++;
		}
		synth_preview_clear(&s);
		free(scenes[i]);
	}
	free(scenes);
	return (int)rows;
}

/* The stress row (synth_stress_config), the families' seeds. */
static int preview_stress(FILE *f, const struct opts *o,
			  struct synth_preview_score *s)
{
	int r = synth_preview_stress(o->seed0, o->seeds, &o->p, NULL, s);

	if (r < 0) {
		fprintf(stderr, "synth: preview stress: %s\n", rt_strerror(r));
		return -1;
	}
	preview_row(f, "stress: pace changes up to 2x (not in the overall)", s);
	return 0;
}

static int report_preview(FILE *f, const struct opts *o)
{
	struct synth_preview_score syn = { 0 }, real = { 0 }, all = { 0 };
	struct synth_preview_score stress = { 0 };
	struct rt_preview_params pp;

	rt_preview_params_default(&pp);
	fprintf(f, "\n## Live match preview (issue 19)\n\n"
		"Each pair replayed sample by sample through the live preview "
		"(core/preview.h: open-end DTW updated per sample, a new-take "
		"impulse matched once the %.2f s suppression window after it has "
		"passed, ΔE and detour area restricted to the rows fed so far), "
		"then compared with the final correspondence: `rt_correspond()` "
		"with default parameters on the whole takes "
		"(tests/synth/synth_preview.c). *found*: final pairs with a "
		"preview match within %d frames on both axes (target >= 90 %%). "
		"A preview match *agrees* within %d frames of a final pair on "
		"both axes, *contradicts* one when within %d frames on one axis "
		"only (target <= 5 %% of preview matches; of a repeat pair only "
		"its new-take impulse counts), else is *other* "
		"(impulses the final correspondence leaves unpaired). *Repeat "
		"pairs*: final pairs holding a new-take extra, on a segment the "
		"final correspondence repeated for it (§5): a pair whose new "
		"impulse the final correspondence itself reports unmatched, and "
		"of a reference impulse paired twice with neither reported, the "
		"later pairs; no gesture correspondence, online that gesture has "
		"no counterpart so far; counted apart (not in *final pairs*), with "
		"how many the preview reports unmatched or ambiguous (within %d "
		"samples); a preview match on one agrees. *Ambiguous events*: a "
		"strong gesture that matches a reference impulse only at a pace "
		"change past the preview's prior (an extra, or a retiming), with "
		"how many offer a final pair (within %d frames on both axes) and "
		"how many lie on a final extra (unmatched, or a repeat pair's new "
		"impulse); *resolved*: preview matches that settle an ambiguous "
		"gesture as a pace change when the next one settles (counted in "
		"*preview matches* too), with how many agree. *Latency*: "
		"new-take time at which a found pair's match was emitted, minus "
		"the final pair's new-take time (target median <= 0.35 s). "
		"Preview parameters: `rt_preview_params_default()` (band %.0f s, "
		"candidates |z| >= %.2g), analysis parameters as above.\n\n",
		o->p.suppress_s, SYNTH_TOL, SYNTH_TOL, SYNTH_TOL,
		SYNTH_EXTRA_TOL, SYNTH_TOL, pp.band_s, pp.cand_z);
	preview_header(f);
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		struct synth_preview_score s = { 0 };
		int r;

		if (o->family >= 0 && o->family != k)
			continue;
		r = synth_preview_family((enum synth_family)k, o->seed0,
					 o->seeds, &o->p, NULL, &s);
		if (r < 0) {
			fprintf(stderr, "synth: preview %s: %s\n",
				synth_family_name(k), rt_strerror(r));
			synth_preview_clear(&s);
			return -1;
		}
		preview_row(f, synth_family_name(k), &s);
		synth_preview_add(&syn, &s);
		synth_preview_clear(&s);
	}
	preview_row(f, "**synthetic, overall**", &syn);
	if (preview_real(f, &o->p, &real) > 0)
		preview_row(f, "**real, overall**", &real);
	synth_preview_add(&all, &syn);
	synth_preview_add(&all, &real);
	preview_row(f, "**all**", &all);
	if (o->family < 0 && preview_stress(f, o, &stress) < 0)
		return -1;
	fprintf(f, "\nOverall: %.1f %% of the final pairs found within %d "
		"frames, %.1f %% of preview matches contradict a final pair, "
		"latency median %.3f s.\n", 100 * synth_preview_found(&all),
		SYNTH_TOL, 100 * synth_preview_contra(&all),
		synth_preview_latency(&all, 0.5));
	if (stress.cases)
		fprintf(f, "\n*Stress* (not in any overall): %s. The preview "
			"expects the tempo so far, and pace changes this large "
			"mostly send a gesture to the reference impulse after "
			"its own: matches the final correspondence contradicts, "
			"sent as matches, without a warning: a known limit.\n",
			synth_stress_what);
	synth_preview_clear(&stress);
	synth_preview_clear(&syn);
	synth_preview_clear(&real);
	synth_preview_clear(&all);
	return 0;
}

/* ---- one case in detail, or dumped ---- */

static void show_case_truth(const struct synth_case *c)
{
	printf("n_ref %zu, n_new %zu, tempo %.3f, snr %.1f / %.1f\ntruth:",
	       c->n_ref, c->n_new, c->tempo, c->snr_ref, c->snr_new);
	for (size_t i = 0; i < c->n_truth; i++)
		printf(" (%zu,%zu w%.1f r%.2f)", c->truth[i].ref_index,
		       c->truth[i].new_index, c->truth[i].width,
		       c->truth[i].amp_ratio);
	printf("\nextras:");
	for (size_t i = 0; i < c->n_extra; i++)
		printf(" %s@%zu%s [%zu..%zu]",
		       c->extra[i].take == SYNTH_REF ? "ref" : "new",
		       c->extra[i].index, c->extra[i].at_end ? "(end)" : "",
		       c->extra[i].other_lo, c->extra[i].other_hi);
	printf("\n");
}

static void show_corr(const struct rt_corr *r)
{
	printf("pairs (edited ref idx, new idx, dE, area%%):");
	for (size_t i = 0; i < r->n_pairs; i++)
		printf(" (%zu,%zu %.2f %.3f)", r->pairs[i].ref_index,
		       r->pairs[i].new_index, r->pairs[i].delta_e,
		       r->pairs[i].area_pct);
	printf("\nunmatched:");
	for (size_t i = 0; i < r->n_unmatched; i++)
		printf(" %s@%zu(C %.1f)",
		       r->unmatched[i].take == RT_TAKE_REF ? "ref" : "new",
		       r->unmatched[i].index, r->unmatched[i].cost);
	printf("\nedits:");
	for (size_t i = 0; i < r->n_edits; i++)
		printf(" %s[%.3f,%.3f]", rt_edit_kind_name(r->edits[i].kind),
		       r->edits[i].t0_s, r->edits[i].t1_s);
	printf("\nrounds %zu, banded %d, dtw_cost %.2f\n", r->rounds,
	       r->banded, r->dtw_cost);
}

/* Why a true pair was missed: the largest ΔE on the final path within
 * SYNTH_TOL + 1 samples of it (only meaningful without reference edits). */
static void show_path_delta_e(const struct synth_case *c,
			      const struct rt_corr *r)
{
	printf("max path dE near each truth:");
	for (size_t t = 0; t < c->n_truth; t++) {
		double best = -1;

		for (size_t k = 0; k < r->n_path; k++) {
			long dx = (long)r->path[k].x - (long)c->truth[t].ref_index;
			long dy = (long)r->path[k].y - (long)c->truth[t].new_index;

			if (labs(dx) <= SYNTH_TOL + 1 && labs(dy) <= SYNTH_TOL + 1 &&
			    r->path_delta_e[k] > best)
				best = r->path_delta_e[k];
		}
		printf(" %.2f", best);
	}
	printf("%s\n", r->n_edits ? " (edited reference: approximate)" : "");
}

static int show_case(const struct synth_case *c, const struct opts *o)
{
	struct rt_series a = { .rate_hz = c->rate_hz, .v = c->ref,
			       .n = c->n_ref };
	struct rt_series b = { .rate_hz = c->rate_hz, .v = c->new_,
			       .n = c->n_new };
	struct rt_corr *r = NULL;
	struct synth_score s = { 0 };
	int rc;

	show_case_truth(c);
	rc = rt_correspond(&a, &b, &o->p, &r);
	if (rc < 0) {
		printf("rt_correspond: %s\n", rt_strerror(rc));
		return 1;
	}
	show_corr(r);
	if (r->path && r->path_delta_e)
		show_path_delta_e(c, r);
	rt_corr_free(r);
	synth_eval_case(c, &o->p, &s);
	printf("score: correct %zu of %zu true, %zu predicted, near %zu, "
	       "extras right %zu wrong %zu missed %zu, spurious %zu, "
	       "perfect %zu\n", s.n_correct, s.n_true, s.n_pred, s.n_near,
	       s.extra_right, s.extra_wrong_take, s.extra_missed,
	       s.unmatched_spurious, s.perfect);
	return 0;
}

static int dump_series(const char *dir, const char *name, const double *v,
		       size_t n, double rate, const char *what)
{
	char path[4096];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	f = fopen(path, "w");
	if (!f) {
		fprintf(stderr, "synth: %s: %s\n", path, strerror(errno));
		return -1;
	}
	fprintf(f, "# synthetic %s; t = frame / %.6f\nframe,t,s\n", what, rate);
	for (size_t i = 0; i < n; i++)
		fprintf(f, "%zu,%.6f,%.17g\n", i, (double)i / rate, v[i]);
	return fclose(f) == 0 ? 0 : -1;
}

static int dump_truth(const char *dir, const struct synth_case *c)
{
	char path[4096];
	FILE *f;

	snprintf(path, sizeof(path), "%s/truth.csv", dir);
	f = fopen(path, "w");
	if (!f)
		return -1;
	fprintf(f, "kind,take,ref_index,new_index,ref_t,new_t\n");
	for (size_t i = 0; i < c->n_truth; i++)
		fprintf(f, "pair,both,%zu,%zu,%.6f,%.6f\n",
			c->truth[i].ref_index, c->truth[i].new_index,
			c->truth[i].ref_t_s, c->truth[i].new_t_s);
	for (size_t i = 0; i < c->n_extra; i++)
		fprintf(f, "extra,%s,%zu,,%.6f,\n",
			c->extra[i].take == SYNTH_REF ? "ref" : "new",
			c->extra[i].index, c->extra[i].t_s);
	return fclose(f) == 0 ? 0 : -1;
}

static int dump_case(const struct synth_case *c, const struct opts *o)
{
	char what[128];

	snprintf(what, sizeof(what), "%s seed %llu", o->case_family,
		 (unsigned long long)o->case_seed);
	if (mkdir(o->dump_dir, 0777) < 0 && errno != EEXIST) {
		fprintf(stderr, "synth: %s: %s\n", o->dump_dir, strerror(errno));
		return 1;
	}
	if (dump_series(o->dump_dir, "ref.csv", c->ref, c->n_ref, c->rate_hz,
			what) < 0 ||
	    dump_series(o->dump_dir, "new.csv", c->new_, c->n_new, c->rate_hz,
			what) < 0 ||
	    dump_truth(o->dump_dir, c) < 0)
		return 1;
	printf("synth: wrote %s/{ref,new,truth}.csv\n", o->dump_dir);
	return 0;
}

static int one_case(const struct opts *o)
{
	int f = parse_family(o->case_family);
	struct synth_case c;
	int rc;

	if (f < 0)
		return 2;
	if (synth_generate_family((enum synth_family)f, o->case_seed, &c) < 0) {
		fprintf(stderr, "synth: cannot generate the case\n");
		return 1;
	}
	rc = o->dump_dir ? dump_case(&c, o) : show_case(&c, o);
	synth_case_clear(&c);
	return rc;
}

/* ---- all families ---- */

/* Every family (or the one asked for) with params p, seeds seed0 on. */
static int eval_all(const struct opts *o, const struct rt_params *p,
		    unsigned long long seed0, struct synth_score *out)
{
	for (int k = 0; k < SYNTH_N_FAMILIES; k++) {
		int rc;

		if (o->family >= 0 && o->family != k)
			continue;
		rc = synth_eval_family((enum synth_family)k, seed0, o->seeds, p,
				       &out[k]);
		if (rc < 0) {
			fprintf(stderr, "synth: %s: %s\n", synth_family_name(k),
				rt_strerror(rc));
			return -1;
		}
	}
	return 0;
}

/* The noise-relative evidence of this round off: the defaults before it. */
static void evidence_off(struct rt_params *p)
{
	p->peak_gate_sigmas = 0;
	p->rescue_sigmas = 0;
	p->guide_radius_s = 0;
	p->hyp_sure_sigmas = 0;
}

static int write_all(const struct opts *o, const struct synth_score *fam)
{
	static struct synth_score cell[SYNTH_N_FAMILIES], old[SYNTH_N_FAMILIES];
	static struct synth_score prev[SYNTH_N_FAMILIES];
	static struct synth_score held[SYNTH_N_FAMILIES];
	static struct synth_score held_prev[SYNTH_N_FAMILIES];
	struct rt_params pc = o->p, po = o->p, pp = o->p;
	unsigned long long seed_h = o->seed0 + o->seeds;
	int with_cell = pc.square_weight > 0;

	pc.square_weight = 0;
	po.hypotheses = 0;
	po.instant_radius_s = 0;
	po.local_weight = 0;
	evidence_off(&po);
	evidence_off(&pp);
	if ((with_cell && eval_all(o, &pc, o->seed0, cell) < 0) ||
	    eval_all(o, &po, o->seed0, old) < 0 ||
	    eval_all(o, &pp, o->seed0, prev) < 0 ||
	    eval_all(o, &o->p, seed_h, held) < 0 ||
	    eval_all(o, &pp, seed_h, held_prev) < 0)
		return -1;
	return write_report(o->report, fam, with_cell ? cell : NULL, old,
			    prev, held, held_prev, o);
}

static int run_all(const struct opts *o)
{
	struct synth_score fam[SYNTH_N_FAMILIES] = { 0 };

	if (eval_all(o, &o->p, o->seed0, fam) < 0)
		return 1;
	print_tables(stdout, fam, o);
	if (o->report) {
		if (write_all(o, fam) < 0)
			return 1;
		printf("\nsynth: wrote %s\n", o->report);
	}
	return 0;
}

int main(int argc, char **argv)
{
	struct opts o = { .seeds = 50, .seed0 = 1, .family = -1 };
	int rc;

	rt_params_default(&o.p);
	rc = parse_args(argc, argv, &o);
	if (rc != 0)
		return rc < 0 ? 2 : 0;
	if (o.preview_only)
		return report_preview(stdout, &o) < 0 ? 1 : 0;
	return o.case_family ? one_case(&o) : run_all(&o);
}
