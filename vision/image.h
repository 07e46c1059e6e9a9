/* image.h: an 8-bit grayscale image at the analysis size. */
#ifndef RT_VISION_IMAGE_H
#define RT_VISION_IMAGE_H

#include <stdint.h>

struct rt_gray {
	uint8_t		*data;	/* width * height bytes, row-major, no padding */
	uint32_t	width;
	uint32_t	height;
};

#endif
