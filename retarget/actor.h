/* retarget/actor.h: binding marker tracks to a markerset on the actor's skeleton
 * (DESIGN.md, "the actor"): which track feeds which bone, at which point/frame.
 *
 * Tags match by id (kt_marker_tracks.tag_ids against kt_markerset_tag.id), named
 * markers by name, case-insensitively (TRC/C3D writers differ in case). A tag binding
 * carries the tag's pose on its bone and uses the sample's orientation when the sample
 * has one; a named marker carries its offset (zero, the bone origin, when the markerset
 * leaves it to calibration: has_offset = 0, reported as a warning).
 *
 * Unmatched items are reported (a warning each through core/log.h, and counted);
 * binding nothing at all is an error, as is a markerset bone missing from the skeleton.
 */
#ifndef KT_RETARGET_ACTOR_H
#define KT_RETARGET_ACTOR_H

#include <stddef.h>

#include "capture/markerset.h"
#include "capture/tracks.h"
#include "core/status.h"
#include "solver/math.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_actor_bound {
    size_t track;           /* marker index in the tracks */
    size_t joint;           /* skeleton joint it is attached to */
    kt_xform local;         /* tag pose / marker offset (identity rotation) in the joint's frame */
    int is_tag;             /* 1: a tag (orientation used when the sample has one), 0: a named marker */
    size_t item;            /* index into ms->tags (is_tag) or ms->markers */
    int has_offset;         /* 0 for a named marker whose offset is still unknown */
    char name[KT_NAME_MAX]; /* for reports: the marker name, or "tag<id>" */
} kt_actor_bound;

typedef struct kt_actor_binding {
    kt_actor_bound *items;     /* owned [count] */
    size_t count;
    size_t unmatched_set;      /* markerset tags/markers with no track */
    size_t unmatched_tracks;   /* tracks with no markerset entry */
    size_t missing_offsets;    /* bound named markers without an offset */
} kt_actor_binding;

/* Binds `tracks` to `ms` on `skel` (all borrowed, not kept). Errors: KT_ERR_INVALID_ARG
 * for NULL arguments or a markerset that fails kt_markerset_validate(ms, skel) (an
 * unknown bone is named); KT_ERR_NOT_FOUND when nothing matches (the detail gives the
 * first names/ids of both sides). *out untouched on failure. */
kt_status kt_actor_bind(const kt_marker_tracks *tracks, const kt_markerset *ms, const kt_skeleton *skel,
                        kt_actor_binding **out);
/* Re-reads the local poses from `ms` (same markerset layout as at binding, e.g. after
 * calibration wrote new poses into a clone); KT_ERR_INVALID_ARG when an item index
 * is out of range. */
kt_status kt_actor_binding_update(kt_actor_binding *b, const kt_markerset *ms);
void kt_actor_binding_destroy(kt_actor_binding *b);

/* Applies a rigid world transform to every valid sample (position and orientation), e.g.
 * OpenSim's X-forward, Y-up frame into kinetag's Z-forward, Y-up frame. */
void kt_actor_tracks_transform(kt_marker_tracks *tracks, kt_xform world_from_file);

/* The rotation taking OpenSim's lab frame (X forward, Y up, Z right) to kinetag's
 * (Z forward, Y up, X left): -90 degrees about Y. */
kt_xform kt_actor_opensim_to_kinetag(void);

#ifdef __cplusplus
}
#endif

#endif
