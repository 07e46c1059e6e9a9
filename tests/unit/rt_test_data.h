/* rt_test_data.h: helpers shared by the unit tests: where the authors' data
 * lives, a deterministic PRNG, synthetic impulse series and textures. */
#ifndef RT_TEST_DATA_H
#define RT_TEST_DATA_H

#include <stddef.h>
#include <stdint.h>

/* $RT_SHARED/data/pairs/<scene>/<file> (RT_SHARED defaults to ../shared);
 * fails the running test when the file is missing. Static buffer. */
const char *rt_test_pair_file(const char *scene, const char *file);

/* splitmix64-based uniform [0, 1), seeded per test. */
void rt_test_seed(uint64_t seed);
double rt_test_urand(void);

/* Adds to v[0..n) a biphasic spike of amplitude amp at sample at. */
void rt_test_spike(double *v, size_t n, size_t at, double amp);
/* Fills v with small noise (uniform, peak-to-peak noise). */
void rt_test_noise(double *v, size_t n, double noise);
/* Fills tex (tw x tw, row-major) with uniform noise smoothed once by its
 * 4 neighbours, in place (rows and columns in order, as a texture for
 * optical flow), from seed. */
void rt_test_texture(uint8_t *tex, int tw, uint64_t seed);

#endif
