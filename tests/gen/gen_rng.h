/* gen_rng.h: the synthetic video generator's own deterministic randomness:
 * a seeded PRNG (xoshiro256** seeded through splitmix64) for draws, and a
 * stateless integer hash for lattice noise, so every texture is a pure
 * function of (seed, coordinates) and every clip a pure function of its
 * command line. No global state; all O(1) per call. */
#ifndef GEN_RNG_H
#define GEN_RNG_H

#include <stdint.h>

struct gen_rng {
	uint64_t s[4];
};

void gen_rng_seed(struct gen_rng *r, uint64_t seed);
uint64_t gen_rng_next(struct gen_rng *r);
/* Uniform in [0, 1), 53 bits. */
double gen_rng_unit(struct gen_rng *r);
/* Uniform in [lo, hi). */
double gen_rng_range(struct gen_rng *r, double lo, double hi);
/* Standard normal (Box-Muller; the second value is discarded, which keeps
 * the stream position independent of call parity). */
double gen_rng_gauss(struct gen_rng *r);

/* Stateless 32-bit hash of a lattice point and a seed, uniform in [0, 1). */
double gen_hash2(int32_t x, int32_t y, uint32_t seed);

/* Smooth value noise in [0, 1) at (x, y) (lattice spacing 1), and a sum of
 * octaves (each twice the frequency, half the amplitude), normalized to
 * [0, 1). Costs: 4 hashes per octave. */
double gen_vnoise(double x, double y, uint32_t seed);
double gen_fbm(double x, double y, int octaves, uint32_t seed);

/* How many octaves (at most max) of a noise whose first octave has
 * `cycles_per_px` keep every octave at periods of 3 pixels or more: finer
 * detail would alias, crawl as the hand moves, and bloat the JPEG, where a
 * real camera's optics would have blurred it away. 0 = even the first is
 * too fine (gen_fbm then returns 0.5, its mean). */
int gen_octaves(double cycles_per_px, int max);

#endif
