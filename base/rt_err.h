/* rt_err.h: project error codes and their names.
 * Functions return 0 or a negative errno; project-specific failures use the
 * RT_E* codes below -4096 so they never collide with errno values. */
#ifndef RT_ERR_H
#define RT_ERR_H

enum {
	RT_EBASE = -5000,
	RT_EINPUT,		/* malformed input (file, JSON, CSV) */
	RT_ESHORT,		/* a signal too short to analyse */
	RT_ENONFINITE,		/* NaN or infinity where a number was needed */
	RT_EORDER,		/* times or keys out of order */
	RT_ENOKEYS,		/* a curve without keys */
	RT_ETOOBIG,		/* input past a documented limit */
	RT_ENOMATCH,		/* correspondence found nothing usable */
	RT_EFLOW,		/* optical flow failure */
	RT_EPROTO,		/* protocol violation */
	RT_ENOTREG,		/* a FIFO, socket or device where a file was needed */
	RT_ELAST
};

/* Name of a return code: errno text for -errno, ours for RT_E*. Never NULL. */
const char *rt_strerror(int r);

#endif
