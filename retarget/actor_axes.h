/* retarget/actor_axes.h: the input frame of marker files. kinetag's world is Y up, the
 * actor facing +Z with its left on +X (solver/humanoid.h); OpenSim's lab is X forward,
 * Y up, Z right; many C3D labs are Z up with X along the walkway and Y left. Tracks from
 * the kinetag tracker are already in kinetag's frame.
 *
 * Detection (KT_ACTOR_AXES_AUTO) reads the markerset: the mean of the samples bound to
 * the head and neck minus that of the feet, shanks and toes gives "up", the mean of
 * left-side bones minus right-side bones gives "left", each snapped to the nearest
 * signed file axis; forward is left x up. It needs samples on both ends of both pairs
 * and two distinct axes, else KT_ERR_NOT_FOUND (name the frame explicitly then).
 * Snapping keeps the result a lab-frame change (an axis permutation), not the actor's
 * heading: a walk along the lab's -X still walks along -X's image.
 */
#ifndef KT_RETARGET_ACTOR_AXES_H
#define KT_RETARGET_ACTOR_AXES_H

#include "capture/markerset.h"
#include "capture/tracks.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kt_actor_axes {
    KT_ACTOR_AXES_AUTO = 0, /* detect from the markerset (above) */
    KT_ACTOR_AXES_KINETAG,  /* X left, Y up, Z forward: no change */
    KT_ACTOR_AXES_OPENSIM,  /* X forward, Y up, Z right */
    KT_ACTOR_AXES_Z_UP      /* X forward, Y left, Z up (Vicon-style C3D labs) */
} kt_actor_axes;

/* The rotation taking a named file frame into kinetag's (identity for KINETAG);
 * KT_ERR_INVALID_ARG for AUTO or an unknown value. */
kt_status kt_actor_axes_xform(kt_actor_axes axes, kt_xform *out);

/* Detects the file frame of `tracks` from `ms` (see above): *out the rotation into
 * kinetag's frame, *detected (optional) the named frame it equals or AUTO when it is
 * none of them. Outputs untouched on failure. */
kt_status kt_actor_axes_detect(const kt_marker_tracks *tracks, const kt_markerset *ms, kt_xform *out,
                               kt_actor_axes *detected);

/* Parses "auto", "kinetag", "opensim", "z-up" (case-insensitive) for command lines;
 * KT_ERR_INVALID_ARG naming the accepted words. */
kt_status kt_actor_axes_parse(const char *text, kt_actor_axes *out);

#ifdef __cplusplus
}
#endif

#endif
