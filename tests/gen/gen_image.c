/* gen_image.c: allocation of the generator's RGB images (gen_image.h). */
#include <errno.h>
#include <stdlib.h>

#include "gen/gen_image.h"

int gen_image_alloc(struct gen_image *im, int w, int h)
{
	if (w <= 0 || h <= 0)
		return -EINVAL;
	im->rgb = calloc((size_t)w * (size_t)h, 3);
	if (!im->rgb)
		return -ENOMEM;
	im->w = w;
	im->h = h;
	return 0;
}

void gen_image_free(struct gen_image *im)
{
	free(im->rgb);
	im->rgb = NULL;
}
