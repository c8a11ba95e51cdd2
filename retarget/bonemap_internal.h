/* retarget/bonemap_internal.h: the convention tables shared by bonemap.c and bonemap_names.c. */
#ifndef KT_RETARGET_BONEMAP_INTERNAL_H
#define KT_RETARGET_BONEMAP_INTERNAL_H

#include <stddef.h>

#include "retarget/bonemap.h"

#define KT__BONEMAP_PATTERNS 4

/* Left-side and central bones; right bones come from the mirror (kt_humanoid_bone_mirror).
 * A pattern without "$" on a left bone names the left bone only, unless it starts with
 * "R:", which makes it name the mirrored right bone only (CesiumMan numbers its arms
 * differently per side). */
typedef struct kt__bonemap_entry {
    int bone;
    const char *patterns[KT__BONEMAP_PATTERNS + 1];
} kt__bonemap_entry;

typedef struct kt__bonemap_convention {
    const char *name;
    const kt__bonemap_entry *entries;
    size_t entry_count;
} kt__bonemap_convention;

const kt__bonemap_convention *kt__bonemap_conventions(size_t *count);

#endif
