/* store.h: takes on disk under the state directory.
 *
 * Layout:
 *   STATE/takes/<id>/meta.json     TakeMeta plus "format" and "columns"
 *   STATE/takes/<id>/signals.csv   t, the value columns, gap (docs/formats.md)
 *   STATE/takes/<id>/frames.rtv    the raw frames, when kept
 *   STATE/tmp/                     staging and deletion; wiped at start
 * Guarantees (each write: temp file or staging directory, fsync, rename,
 * fsync of the directory): a take is written whole in tmp/<id>/ (a live
 * take's frames stream there while it records) and
 * appears in takes/ by one rename, so after a crash or kill -9 at any
 * moment it is either whole or absent; a rename rewrites meta.json by
 * temp file + rename; a delete renames the take into tmp/ first. Full
 * disk or any I/O error is returned (-ENOSPC, -EIO, ...), the staging
 * directory removed, nothing half-written left in takes/.
 *
 * Threads: these functions touch only the files named by their
 * arguments; the daemon calls the writers from its worker thread, one at
 * a time, and the scan from the main thread before serving. */
#ifndef RT_DAEMON_STORE_H
#define RT_DAEMON_STORE_H

#include <stdio.h>

#include "daemon/take.h"

#define RTD_PATH_BUF	4608	/* a state dir of up to 4 KiB plus our names */

/* Creates STATE, STATE/takes and STATE/tmp (mode 0750) as needed and
 * empties STATE/tmp (leftovers of a crash). 0 or -errno. */
int rtd_store_init(const char *state_dir);

/* Calls found for every valid take (taking ownership of s); a broken one
 * (unreadable, missing file, inconsistent) is logged once and skipped,
 * counted in *ret_skipped. 0 or -errno when takes/ cannot be read. */
typedef void (*rtd_store_found_fn)(void *user, const struct rtd_take_meta *m,
				   struct rtd_signals *s);
int rtd_store_scan(const char *state_dir, rtd_store_found_fn found,
		   void *user, size_t *ret_skipped);

/* Writes a new take; frames_from (may be NULL) is an .rtv file copied in
 * as frames.rtv, or the staged path of rtd_store_stage_frames (then it is
 * already in place and stays). 0 or -errno (-EEXIST when the id is taken). */
int rtd_store_save(const char *state_dir, const struct rtd_take_meta *m,
		   const struct rtd_signals *s, const char *frames_from);

/* For a recording that streams its frames: makes the staging directory
 * STATE/tmp/<id>/ afresh (a leftover there is removed first) and puts its
 * frames.rtv path into buf. The take's save later renames that directory,
 * frames included, into takes/; a crash before leaves it in tmp/, which
 * the next start empties. 0 or -errno. */
int rtd_store_stage_frames(const char *state_dir, const char *id, char *buf,
			   size_t size);
/* The same path, for the save: the directory is left as it is. */
int rtd_store_staged_frames(const char *state_dir, const char *id, char *buf,
			    size_t size);

/* Removes the staging directory of a take that will not be saved. */
void rtd_store_unstage(const char *state_dir, const char *id);

/* Rewrites meta.json of an existing take. 0 or -errno. */
int rtd_store_write_meta(const char *state_dir, const struct rtd_take_meta *m);

/* Removes a take. 0, -ENOENT, -errno. */
int rtd_store_delete(const char *state_dir, const char *id);

/* Path of a take's file into buf ("takes/<id>/<file>"). 0 or -ENAMETOOLONG. */
int rtd_store_path(const char *state_dir, const char *id, const char *file,
		   char *buf, size_t size);

/* The signals as signal CSV text, as signals.csv holds them: first the
 * take's metadata as comments ("# name = ...", role, frame_at_t0 and
 * scene_fps when set: formats/signal_csv.h reads them back). 0, -errno. */
int rtd_store_write_csv(const struct rtd_signals *s,
			const struct rtd_take_meta *m, FILE *f);

#endif
