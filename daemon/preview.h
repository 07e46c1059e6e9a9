/* preview.h: the live match preview of a recording take (issue 19):
 * take.start's preview_ref, fed by record.c sample by sample on the loop,
 * its settled matches sent as event.match / event.match_unmatched /
 * event.match_ambiguous to the `match` subscribers, event.match_stopped
 * when it ends (docs/protocol.md, "Events"). The alignment itself is
 * core/preview.h's.
 *
 * Ownership: made at take.start on the loop (rtd_preview_new), then owned
 * by the recording (record.c), which feeds it and ends it at take.stop,
 * an interruption or the daemon's exit. A refused sample stops the
 * preview, never the recording. */
#ifndef RT_DAEMON_PREVIEW_H
#define RT_DAEMON_PREVIEW_H

#include <jansson.h>
#include <stddef.h>

#include "core/params.h"
#include "daemon/daemon.h"
#include "daemon/take.h"

struct rtd_preview;

/* The reference take ref's column resampled at its own rate and the core
 * object made from it, with p (copied). 0, or -EINVAL (no such column:
 * field "preview_column", listing ref's), RT_ESHORT, RT_ENONFINITE,
 * -ENOMEM, with err said. O(N_ref log N_ref). */
int rtd_preview_new(const struct rtd_take *ref, const char *column,
		    const struct rt_params *p, struct rtd_preview **ret,
		    struct rt_rpc_err *err);
void rtd_preview_free(struct rtd_preview *pv);

/* The new take's columns (n names): the preview's column among them
 * (-EINVAL with field "preview_column" when the new take lacks it). */
int rtd_preview_bind(struct rtd_preview *pv,
		     const char (*names)[RT_EXTRACT_NAME_MAX], size_t n,
		     struct rt_rpc_err *err);

/* One row of the new take's table (t on its timeline): pushed, and the
 * matches it settles sent. After a refused sample the preview settles
 * what it had seen and is stopped (logged once, event.match_stopped
 * "error"); later rows are ignored.
 * O(band) per sample, O(suppression window x band) when one settles. */
void rtd_preview_feed(struct rtd *d, struct rtd_preview *pv,
		      const char *take_id, double t, const double *row);

/* The take ended: the candidates the end cut short settled and sent,
 * then event.match_stopped "ended" (unless it stopped earlier). */
void rtd_preview_end(struct rtd *d, struct rtd_preview *pv,
		     const char *take_id);

/* The reference take's id, for messages. */
const char *rtd_preview_ref_id(const struct rtd_preview *pv);

/* {ref, column, ref_impulses}, take.start's result's "preview". */
json_t *rtd_preview_json(const struct rtd_preview *pv);

#endif
