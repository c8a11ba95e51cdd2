/* retarget/bonemap.h: which joint of a character (or of a source skeleton) plays which
 * canonical humanoid bone (DESIGN.md, kt_bonemap). Canonical bones are the VRM humanoid names
 * of solver/humanoid.h (KT_HUMANOID_HIPS .. KT_HUMANOID_RIGHT_TOES), so maps are portable
 * between rigs.
 *
 * kt_bonemap_auto recognises the common naming conventions (Mixamo, the Unreal mannequin, VRM,
 * the CMU BVH and ASF names, Blender Rigify deform bones, the Khronos CesiumMan / RiggedFigure
 * rig) and confirms the result by topology (two legs below the hips, arms below the chest, a
 * head above the neck). A JSON override file (kt_bonemap_read) maps canonical names to joint
 * names explicitly:
 *
 *   { "convention": "custom",              optional, informational
 *     "bones": { "hips": "pelvis", "leftUpperLeg": "thigh_l", ... } }
 *                                          canonical name -> joint name; null unmaps a bone
 *
 * Canonical names are the VRM names of solver/humanoid.h ("hips" .. "rightToes"), spelled
 * exactly; joint names are matched exactly too. Unknown keys, unknown canonical names (the
 * error lists the valid ones), unknown joint names, two bones on one joint and a non-string
 * value are KT_ERR_PARSE with the file's line:column. The file is applied on top of a map
 * (the automatic one) or instead of it (starting from an empty map).
 *
 * A map may leave bones unmapped (a rig without toes or upper chest); the transfer treats an
 * unmapped canonical bone as folded into its mapped parent. hips must be mapped.
 */
#ifndef KT_RETARGET_BONEMAP_H
#define KT_RETARGET_BONEMAP_H

#include <stddef.h>
#include <stdio.h>

#include "core/status.h"
#include "solver/humanoid.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_BONEMAP_CONVENTION_MAX 32

typedef struct kt_bonemap {
    /* Skeleton joint index playing each canonical bone, -1 when unmapped. */
    int joint[KT_HUMANOID_BONE_COUNT];
    /* The convention recognised ("mixamo", "unreal", "vrm", "cmu_bvh", "cmu_3dsmax", "cmu_asf", "rigify",
     * "khronos", "kinetag"), or "custom" for a file, "" when none. */
    char convention[KT_BONEMAP_CONVENTION_MAX];
} kt_bonemap;

#define KT_BONEMAP_ISSUE_MAX 16
#define KT_BONEMAP_ISSUE_LEN 192
#define KT_BONEMAP_JOINTS_LISTED 256

/* What kt_bonemap_auto found. */
typedef struct kt_bonemap_report {
    char convention[KT_BONEMAP_CONVENTION_MAX];
    size_t mapped_count;
    int unmapped_bones[KT_HUMANOID_BONE_COUNT]; /* canonical bones left unmapped */
    size_t unmapped_bone_count;
    size_t unmapped_joints[KT_BONEMAP_JOINTS_LISTED]; /* skeleton joints playing no bone (first 256) */
    size_t unmapped_joint_count;                      /* all of them */
    int sides_contradict; /* nonzero: left/right names disagree with the rest pose */
    int ambiguous;        /* nonzero: another convention matched as many bones, or a bone matched twice */
    char issues[KT_BONEMAP_ISSUE_MAX][KT_BONEMAP_ISSUE_LEN]; /* one line each */
    size_t issue_count;
} kt_bonemap_report;

/* A map with every bone unmapped and no convention. */
void kt_bonemap_clear(kt_bonemap *map);

/* Recognises the naming convention of `skel` (case- and separator-insensitive, namespaces
 * such as "mixamorig:" stripped), maps the bones it names, then confirms by topology: each
 * mapped bone must lie below its nearest mapped canonical ancestor (lower leg below upper
 * leg, arms below the spine chain, ...); a bone that does not is unmapped and reported.
 * Left/right are checked against the rest pose: with up from hips to head and forward from
 * the feet to the toes (+Z when there are no toes), the character's left is up x forward
 * (+X for a character facing +Z), and each mapped left limb must lie on that side of its
 * right twin; names that contradict it set sides_contradict and are reported (the map keeps
 * the names). report may be NULL. Errors: KT_ERR_NOT_FOUND when no convention maps hips (the
 * detail names the joints seen); KT_ERR_INVALID_ARG for NULL arguments. *map untouched on
 * failure; the report is filled either way. */
kt_status kt_bonemap_auto(const kt_skeleton *skel, kt_bonemap *map, kt_bonemap_report *report);

/* Fills the report's lists for an existing map (after kt_bonemap_read, say). */
void kt_bonemap_report_fill(const kt_skeleton *skel, const kt_bonemap *map, kt_bonemap_report *report);

/* Prints the report (convention, bone -> joint lines, unmapped lists, issues). */
void kt_bonemap_report_print(const kt_skeleton *skel, const kt_bonemap *map, const kt_bonemap_report *report,
                             FILE *f);

/* Reads an override file (format above). on_top nonzero: applied on top of *map as given;
 * zero: instead of it. *map is changed only on success; convention becomes "custom" unless
 * the file names one. */
kt_status kt_bonemap_read(const char *path, const kt_skeleton *skel, int on_top, kt_bonemap *map);
/* The same from a string; `name` labels errors. */
kt_status kt_bonemap_read_string(const char *text, const char *name, const kt_skeleton *skel, int on_top,
                                 kt_bonemap *map);

/* Writes `map` in the file format (every canonical bone, null when unmapped), atomically. */
kt_status kt_bonemap_write(const char *path, const kt_skeleton *skel, const kt_bonemap *map);

#ifdef __cplusplus
}
#endif

#endif
