/* rt_err.c: names of the RT_E* codes; errno codes go to strerror(). */
#include <string.h>

#include "base/rt_err.h"

static const char *const names[] = {
	[RT_EINPUT - RT_EBASE] = "malformed input",
	[RT_ESHORT - RT_EBASE] = "signal too short",
	[RT_ENONFINITE - RT_EBASE] = "non-finite number",
	[RT_EORDER - RT_EBASE] = "values out of order",
	[RT_ENOKEYS - RT_EBASE] = "curve has no keys",
	[RT_ETOOBIG - RT_EBASE] = "input exceeds a limit",
	[RT_ENOMATCH - RT_EBASE] = "no correspondence found",
	[RT_EFLOW - RT_EBASE] = "optical flow failed",
	[RT_EPROTO - RT_EBASE] = "protocol error",
	[RT_ENOTREG - RT_EBASE] = "not a regular file (a FIFO, socket or device)",
};

const char *rt_strerror(int r)
{
	if (r > RT_EBASE && r < RT_ELAST && names[r - RT_EBASE])
		return names[r - RT_EBASE];
	if (r < 0 && r > -4096)
		return strerror(-r);
	return r == 0 ? "success" : "unknown error";
}
