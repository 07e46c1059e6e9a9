/* rt_test_data.c: see rt_test_data.h. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include <cmocka.h>

#include "rt_test_data.h"

static uint64_t state;

const char *rt_test_pair_file(const char *scene, const char *file)
{
	static char path[4096];
	const char *root = getenv("RT_SHARED");

	snprintf(path, sizeof(path), "%s/data/pairs/%s/%s",
		 root && *root ? root : "../shared", scene, file);
	if (access(path, R_OK) != 0)
		fail_msg("missing test data %s (set RT_SHARED)", path);
	return path;
}

void rt_test_seed(uint64_t seed)
{
	state = seed;
}

double rt_test_urand(void)
{
	uint64_t z = (state += 0x9e3779b97f4a7c15ull);

	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
	z ^= z >> 31;
	return (double)(z >> 11) / 9007199254740992.0;
}

void rt_test_spike(double *v, size_t n, size_t at, double amp)
{
	if (at + 1 < n) {
		v[at] += amp;
		v[at + 1] -= 0.6 * amp;
	}
}

void rt_test_noise(double *v, size_t n, double noise)
{
	for (size_t i = 0; i < n; i++)
		v[i] = noise * (rt_test_urand() - 0.5);
}

void rt_test_texture(uint8_t *tex, int tw, uint64_t seed)
{
	rt_test_seed(seed);
	for (int i = 0; i < tw * tw; i++)
		tex[i] = (uint8_t)(rt_test_urand() * 255);
	for (int y = 1; y < tw - 1; y++)
		for (int x = 1; x < tw - 1; x++)
			tex[y * tw + x] = (uint8_t)((tex[(y - 1) * tw + x] +
						     tex[(y + 1) * tw + x] +
						     tex[y * tw + x - 1] +
						     tex[y * tw + x + 1]) / 4);
}
