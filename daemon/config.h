/* config.h: retimed's effective configuration: built-in defaults, then
 * /etc/retimed/retimed.conf (INI, parsed with inih), then command-line
 * flags. Every key of the file is listed in retimed.conf(5); an unknown
 * section or key is an error naming FILE:LINE, never ignored, so a typo
 * cannot silently leave a default in force.
 *
 * Sections and keys:
 *   [camera]   device, backend, width, height, fps, format,
 *              auto_exposure_off, exposure_max_100us, focus_lock, realtime
 *   [analysis] size (WxH or W), preset, roi (NAME=X,Y,W,H; repeatable),
 *              fps_low_ratio
 *   [server]   socket, group, mode, max_line_bytes, max_clients,
 *              client_out_bytes, client_stall_s, max_clients_per_uid,
 *              first_request_s, partial_line_s, max_correspond_cells,
 *              max_input_bytes
 *   [storage]  state_dir, keep_frames, frame_queue, max_take_s,
 *              save_retry_s
 * The struct is plain data (no heap), copied freely. */
#ifndef RT_DAEMON_CONFIG_H
#define RT_DAEMON_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include "capture/capture.h"
#include "vision/flow.h"

#define RTD_DEFAULT_CONFIG	"/etc/retimed/retimed.conf"
#define RTD_DEFAULT_GROUP	"retimed"	/* the socket's, when it exists */
#define RTD_CONFIG_MAX_BYTES	(1 << 20)	/* a bigger file is not a configuration */
#define RTD_PATH_MAX		4096
#define RTD_SOCKET_PATH_MAX	108	/* sun_path */
#define RTD_MAX_EXTRA_ROIS	(RT_FLOW_MAX_ROIS - 1)	/* besides the whole frame */

struct rtd_config {
	/* [camera] */
	char		device[RTD_PATH_MAX];	/* "" or "none": no camera */
	enum rt_capture_kind backend;
	uint32_t	width;
	uint32_t	height;
	double		fps;
	enum rt_pixfmt	format;
	struct rt_capture_controls controls;
	int		realtime;		/* file sources: pace at their rate */

	/* [analysis] */
	uint32_t	analysis_width;		/* 0: RT_ANALYSIS_DEFAULT_WIDTH (256) */
	uint32_t	analysis_height;	/* 0: from the aspect ratio */
	enum rt_flow_preset preset;
	struct rt_roi	rois[RTD_MAX_EXTRA_ROIS];	/* besides the whole frame */
	size_t		n_rois;			/* 0: left and right halves */
	double		fps_low_ratio;

	/* [server] */
	char		socket_path[RTD_SOCKET_PATH_MAX];
	char		group[64];		/* socket group if it exists */
	char		admin_group[64];	/* may change anyone's takes; "" none */
	mode_t		socket_mode;
	size_t		max_line_bytes;
	unsigned	max_clients;
	size_t		client_out_bytes;
	double		client_stall_s;	/* output untaken that long: cut */
	unsigned	max_clients_per_uid;	/* uid 0 exempt */
	double		first_request_s;	/* no complete line yet: cut */
	double		partial_line_s;		/* a line begun that long ago */
	size_t		max_correspond_cells;	/* grid samples ref x new */
	size_t		max_input_bytes;	/* request bytes held, all clients */

	/* [storage] */
	char		state_dir[RTD_PATH_MAX];
	int		keep_frames;
	size_t		frame_queue_bytes;	/* frames waiting for the disk */
	double		max_take_s;		/* a take stops itself here */
	double		save_retry_s;		/* an unsaved take: saved again */

	/* Where it came from, for --check-config and the logs. */
	char		source[RTD_PATH_MAX];	/* the file read, "" = none */
};

/* Defaults for this user: the system paths as root, $XDG_STATE_HOME and
 * $XDG_RUNTIME_DIR otherwise; $STATE_DIRECTORY / $RUNTIME_DIRECTORY (set
 * by systemd's StateDirectory= / RuntimeDirectory=) win over both. */
void rtd_config_default(struct rtd_config *c);

/* Reads path into c (keys override what c holds). required = 0 makes a
 * missing file fine (the default path). On failure err says
 * "FILE:LINE: ..." and the return is -EINVAL (bad content: also a NUL
 * byte, an over-long line), -errno (cannot open, or cannot read to the
 * end: FILE:LINE of the failed read), -EISDIR / RT_ENOTREG (a directory,
 * FIFO or device: refused before reading) or -EFBIG (over
 * RTD_CONFIG_MAX_BYTES); c is then partly updated: callers stop. */
int rtd_config_load(struct rtd_config *c, const char *path, int required,
		    char *err, size_t err_size);

/* Sets one key of one section as the file would ("camera", "device",
 * "/dev/video2"): what command-line flags use. 0, -ENOENT (no such key),
 * -EINVAL (bad value); err says why. */
int rtd_config_set(struct rtd_config *c, const char *section,
		   const char *key, const char *value, char *err,
		   size_t err_size);

/* Cross-field checks after everything is applied; a [server] group other
 * than RTD_DEFAULT_GROUP must exist. 0 or -EINVAL. */
int rtd_config_check(const struct rtd_config *c, char *err, size_t err_size);

/* The effective configuration as a valid config file. */
void rtd_config_print(const struct rtd_config *c, FILE *f);

/* 1 when the configuration asks for no camera. */
int rtd_config_no_camera(const struct rtd_config *c);

#endif
