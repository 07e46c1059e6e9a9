/* config.c: the virtual device's configuration, read once from the
 * environment (README.md lists every variable). A value that does not
 * parse is an error, logged, and the device stays absent: a test whose
 * fault silently did not apply would pass for the wrong reason.
 * Costs: one pass over a few getenv()s at first use. */
#define RT_LOG_TAG "vv4l2"
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/rt_log.h"
#include "vv4l2.h"

struct vv_config vv_cfg;

static int bad(const char *name, const char *v)
{
	rt_log(LOG_ERR, "%s: bad value '%s', the virtual device is disabled",
	       name, v);
	return -EINVAL;
}

static int parse_u64(const char *s, int base, uint64_t *ret)
{
	char *end;
	unsigned long long v;

	if (!*s || *s == '-' || *s == '+')
		return -EINVAL;
	errno = 0;
	v = strtoull(s, &end, base);
	if (errno || *end)
		return -EINVAL;
	*ret = v;
	return 0;
}

static int env_int(const char *name, int64_t def, int64_t lo, int64_t hi,
		   int64_t *ret)
{
	const char *v = getenv(name);
	char *end;
	long long x;

	*ret = def;
	if (!v || !*v)
		return 0;
	errno = 0;
	x = strtoll(v, &end, 10);
	if (errno || *end || x < lo || x > hi)
		return bad(name, v);
	*ret = x;
	return 0;
}

static int env_str(const char *name, const char *def, char *buf, size_t n)
{
	const char *v = getenv(name);

	if (!v || !*v)
		v = def;
	if (strlen(v) >= n)
		return bad(name, v);
	strcpy(buf, v);
	return 0;
}

/* One item of a frame set: "K", "K-L" or "every:N". */
static int frameset_item(struct vv_frameset *s, const char *item)
{
	char tmp[64];
	char *dash;
	uint64_t lo, hi;

	if (!strncmp(item, "every:", 6))
		return parse_u64(item + 6, 10, &s->every) < 0 || !s->every
			       ? -EINVAL : 0;
	if (strlen(item) >= sizeof(tmp) || s->n == VV_MAX_RANGES)
		return -EINVAL;
	strcpy(tmp, item);
	dash = strchr(tmp, '-');
	if (dash)
		*dash = '\0';
	if (parse_u64(tmp, 10, &lo) < 0)
		return -EINVAL;
	hi = lo;
	if (dash && parse_u64(dash + 1, 10, &hi) < 0)
		return -EINVAL;
	if (hi < lo)
		return -EINVAL;
	s->r[s->n].lo = lo;
	s->r[s->n].hi = hi;
	s->n++;
	return 0;
}

static int env_frameset(const char *name, struct vv_frameset *s)
{
	const char *v = getenv(name);
	char buf[1024];
	char *save = NULL;

	memset(s, 0, sizeof(*s));
	if (!v || !*v)
		return 0;
	if (strlen(v) >= sizeof(buf))
		return bad(name, v);
	strcpy(buf, v);
	for (char *t = strtok_r(buf, ",", &save); t;
	     t = strtok_r(NULL, ",", &save))
		if (frameset_item(s, t) < 0)
			return bad(name, v);
	return 0;
}

int vv_frameset_has(const struct vv_frameset *s, uint64_t k)
{
	if (s->every && k % s->every == s->every - 1)
		return 1;
	for (unsigned i = 0; i < s->n; i++)
		if (k >= s->r[i].lo && k <= s->r[i].hi)
			return 1;
	return 0;
}

/* "/dev/videoN" -> N: sysfs names and st_rdev need the minor. */
static int video_minor(const char *name, const char *path, unsigned *ret)
{
	uint64_t n;

	if (strncmp(path, "/dev/video", 10) || parse_u64(path + 10, 10, &n) < 0 ||
	    n > 255)
		return bad(name, path);
	*ret = (unsigned)n;
	return 0;
}

/* "VID:PID[:SERIAL]", hex ids as lsusb prints them. */
static int env_usb(const char *name)
{
	const char *v = getenv(name);
	char buf[128];
	char *pid, *serial;
	uint64_t vid_n, pid_n;

	if (!v || !*v)
		v = "1d6b:0102:VV4L2-0001";
	if (strlen(v) >= sizeof(buf))
		return bad(name, v);
	strcpy(buf, v);
	pid = strchr(buf, ':');
	if (!pid)
		return bad(name, v);
	*pid++ = '\0';
	serial = strchr(pid, ':');
	if (serial)
		*serial++ = '\0';
	if (parse_u64(buf, 16, &vid_n) < 0 || parse_u64(pid, 16, &pid_n) < 0 ||
	    vid_n > 0xffff || pid_n > 0xffff ||
	    (serial && strlen(serial) >= sizeof(vv_cfg.usb_serial)))
		return bad(name, v);
	vv_cfg.usb_vid = (uint16_t)vid_n;
	vv_cfg.usb_pid = (uint16_t)pid_n;
	strcpy(vv_cfg.usb_serial, serial ? serial : "");
	return 0;
}

static int load_paths(void)
{
	char def[32];
	char byid[VV_NAME_MAX];
	int e = 0;

	e |= env_str("RT_VV4L2_PATH", "/dev/video0", vv_cfg.path,
		     sizeof(vv_cfg.path));
	if (e || video_minor("RT_VV4L2_PATH", vv_cfg.path, &vv_cfg.minor) < 0)
		return -EINVAL;
	snprintf(def, sizeof(def), "/dev/video%u", vv_cfg.minor + 1);
	e |= env_str("RT_VV4L2_REPLUG_PATH", def, vv_cfg.replug_path,
		     sizeof(vv_cfg.replug_path));
	if (e || video_minor("RT_VV4L2_REPLUG_PATH", vv_cfg.replug_path,
			     &vv_cfg.replug_minor) < 0)
		return -EINVAL;
	if (vv_cfg.replug_minor == vv_cfg.minor)
		return bad("RT_VV4L2_REPLUG_PATH", vv_cfg.replug_path);
	e |= env_str("RT_VV4L2_BYID", "", byid, sizeof(byid));
	if (!e && strchr(byid, '/'))
		e = bad("RT_VV4L2_BYID", byid);
	if (!e && *byid)
		snprintf(vv_cfg.byid, sizeof(vv_cfg.byid), "/dev/v4l/by-id/%s",
			 byid);
	return e ? -EINVAL : 0;
}

static int load_faults(void)
{
	int64_t fps;
	int e = 0;

	e |= env_frameset("RT_VV4L2_DROP", &vv_cfg.drop);
	e |= env_frameset("RT_VV4L2_CORRUPT", &vv_cfg.corrupt);
	e |= env_frameset("RT_VV4L2_TRUNCATE", &vv_cfg.truncate);
	e |= env_frameset("RT_VV4L2_ERROR", &vv_cfg.error);
	e |= env_frameset("RT_VV4L2_SLOW", &vv_cfg.slow);
	e |= env_int("RT_VV4L2_SLOW_MS", 100, 0, 60000, &vv_cfg.slow_ms);
	e |= env_frameset("RT_VV4L2_TS_JUMP", &vv_cfg.ts_jump);
	e |= env_int("RT_VV4L2_TS_JUMP_MS", -100, -3600000, 3600000,
		     &vv_cfg.ts_jump_ms);
	e |= env_int("RT_VV4L2_MAX_FPS", 0, 0, 1000, &fps);
	vv_cfg.max_fps = (uint32_t)fps;
	e |= env_int("RT_VV4L2_UNPLUG_AT", -1, -1, INT64_MAX, &vv_cfg.unplug_at);
	e |= env_int("RT_VV4L2_REPLUG_MS", -1, -1, 3600000, &vv_cfg.replug_ms);
	return e ? -EINVAL : 0;
}

void vv_config_load(void)
{
	int64_t v;
	int e = 0;

	memset(&vv_cfg, 0, sizeof(vv_cfg));
	if (env_str("RT_VV4L2_SOURCE", "", vv_cfg.source,
		    sizeof(vv_cfg.source)) < 0 || !*vv_cfg.source)
		return;
	e |= load_paths();
	e |= env_str("RT_VV4L2_CARD", "VV4L2 Virtual Camera", vv_cfg.card,
		     sizeof(vv_cfg.card));
	e |= env_str("RT_VV4L2_SYSFS", "", vv_cfg.sysfs, sizeof(vv_cfg.sysfs));
	e |= env_usb("RT_VV4L2_USB");
	e |= env_int("RT_VV4L2_REALTIME", 1, 0, 1, &v);
	vv_cfg.realtime = (int)v;
	e |= env_int("RT_VV4L2_LOOP", 1, 0, 1, &v);
	vv_cfg.loop = (int)v;
	e |= env_int("RT_VV4L2_DIM", 0, 0, 1, &v);
	vv_cfg.dim = (int)v;
	e |= load_faults();
	vv_cfg.enabled = !e;
}
