/* gen_rng.c: PRNG, lattice hash and value noise for the video generator
 * (see gen_rng.h). xoshiro256** by Blackman & Vigna; the hash is Chris
 * Wellons' "lowbias32" finalizer over a mix of the coordinates. */
#include <math.h>

#include "gen/gen_rng.h"

static uint64_t splitmix64(uint64_t *x)
{
	uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	return z ^ (z >> 31);
}

void gen_rng_seed(struct gen_rng *r, uint64_t seed)
{
	for (int i = 0; i < 4; i++)
		r->s[i] = splitmix64(&seed);
}

static uint64_t rotl(uint64_t x, int k)
{
	return (x << k) | (x >> (64 - k));
}

uint64_t gen_rng_next(struct gen_rng *r)
{
	uint64_t *s = r->s;
	uint64_t out = rotl(s[1] * 5, 7) * 9;
	uint64_t t = s[1] << 17;

	s[2] ^= s[0];
	s[3] ^= s[1];
	s[1] ^= s[2];
	s[0] ^= s[3];
	s[2] ^= t;
	s[3] = rotl(s[3], 45);
	return out;
}

double gen_rng_unit(struct gen_rng *r)
{
	return (double)(gen_rng_next(r) >> 11) * 0x1.0p-53;
}

double gen_rng_range(struct gen_rng *r, double lo, double hi)
{
	return lo + (hi - lo) * gen_rng_unit(r);
}

double gen_rng_gauss(struct gen_rng *r)
{
	double u = 1.0 - gen_rng_unit(r);	/* (0, 1]: log is finite */
	double v = gen_rng_unit(r);

	return sqrt(-2.0 * log(u)) * cos(2.0 * M_PI * v);
}

static uint32_t lowbias32(uint32_t x)
{
	x ^= x >> 16;
	x *= 0x7feb352dU;
	x ^= x >> 15;
	x *= 0x846ca68bU;
	x ^= x >> 16;
	return x;
}

double gen_hash2(int32_t x, int32_t y, uint32_t seed)
{
	uint32_t h = lowbias32((uint32_t)x * 0x27d4eb2dU ^
			       lowbias32((uint32_t)y + 0x165667b1U) ^ seed);

	return (double)h * 0x1.0p-32;
}

/* Quintic fade: C2 continuity, so the texture has no lattice creases for
 * the optical flow to lock onto. */
static double fade(double t)
{
	return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

double gen_vnoise(double x, double y, uint32_t seed)
{
	double fx = floor(x), fy = floor(y);
	int32_t ix = (int32_t)fx, iy = (int32_t)fy;
	double tx = fade(x - fx), ty = fade(y - fy);
	double a = gen_hash2(ix, iy, seed), b = gen_hash2(ix + 1, iy, seed);
	double c = gen_hash2(ix, iy + 1, seed);
	double d = gen_hash2(ix + 1, iy + 1, seed);
	double top = a + (b - a) * tx, bot = c + (d - c) * tx;

	return top + (bot - top) * ty;
}

double gen_fbm(double x, double y, int octaves, uint32_t seed)
{
	double sum = 0, amp = 1, norm = 0;

	if (octaves <= 0)
		return 0.5;
	for (int o = 0; o < octaves; o++) {
		sum += amp * gen_vnoise(x, y, seed + (uint32_t)o * 0x9e37U);
		norm += amp;
		amp *= 0.5;
		x *= 2.0;
		y *= 2.0;
	}
	return sum / norm;
}

int gen_octaves(double cycles_per_px, int max)
{
	int n = 0;

	for (double f = cycles_per_px; n < max && f <= 1.0 / 3; f *= 2)
		n++;
	return n;
}
