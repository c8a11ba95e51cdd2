/* retarget/actor.c: binding tracks to a markerset on a skeleton (actor.h). */
#include "retarget/actor.h"

#include <stdio.h>
#include <stdlib.h>
#include <strings.h>

#include "core/log.h"

static int kt__track_for_name(const kt_marker_tracks *t, const char *name)
{
    for (size_t i = 0; i < t->marker_count; ++i)
        if (t->names[i][0] != '\0' && strcasecmp(t->names[i], name) == 0)
            return (int)i;
    return -1;
}

kt_status kt_actor_bind(const kt_marker_tracks *tracks, const kt_markerset *ms, const kt_skeleton *skel,
                        kt_actor_binding **out)
{
    if (!tracks || !ms || !skel || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_bind: tracks, markerset, skeleton and out are required");
    kt_status st = kt_markerset_validate(ms, skel);
    if (st != KT_OK)
        return kt_fail(st, "kt_actor_bind: markerset: %s", kt_status_detail());
    size_t cap = ms->tag_count + ms->marker_count;
    kt_actor_binding *b = calloc(1, sizeof *b);
    char *used = calloc(tracks->marker_count + 1, 1);
    if (!b || !used || (cap && !(b->items = calloc(cap, sizeof *b->items)))) {
        free(used);
        kt_actor_binding_destroy(b);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_bind: out of memory");
    }
    for (size_t i = 0; i < ms->tag_count; ++i) {
        const kt_markerset_tag *tag = &ms->tags[i];
        int tr = kt_marker_tracks_find_tag(tracks, tag->id);
        if (tr < 0 || used[tr]) {
            kt_log(KT_LOG_WARN, "actor: tag %d (bone %s) has no track", tag->id, tag->bone);
            b->unmatched_set++;
            continue;
        }
        kt_actor_bound *e = &b->items[b->count++];
        used[tr] = 1;
        e->track = (size_t)tr;
        e->joint = (size_t)kt_skeleton_find(skel, tag->bone);
        e->local = tag->pose;
        e->is_tag = 1;
        e->item = i;
        e->has_offset = 1;
        snprintf(e->name, sizeof e->name, "tag%d", tag->id);
    }
    for (size_t i = 0; i < ms->marker_count; ++i) {
        const kt_markerset_marker *m = &ms->markers[i];
        int tr = kt__track_for_name(tracks, m->name);
        if (tr < 0 || used[tr]) {
            kt_log(KT_LOG_WARN, "actor: marker '%s' (bone %s) has no track", m->name, m->bone);
            b->unmatched_set++;
            continue;
        }
        kt_actor_bound *e = &b->items[b->count++];
        used[tr] = 1;
        e->track = (size_t)tr;
        e->joint = (size_t)kt_skeleton_find(skel, m->bone);
        e->local = kt_xform_identity();
        if (m->has_offset)
            e->local.t = m->offset;
        e->is_tag = 0;
        e->item = i;
        e->has_offset = m->has_offset;
        snprintf(e->name, sizeof e->name, "%s", m->name);
        if (!m->has_offset) {
            kt_log(KT_LOG_WARN, "actor: marker '%s' has no offset; bone origin used until calibrated", m->name);
            b->missing_offsets++;
        }
    }
    for (size_t i = 0; i < tracks->marker_count; ++i)
        if (!used[i]) {
            if (tracks->tag_ids[i] >= 0)
                kt_log(KT_LOG_WARN, "actor: track %zu (tag %d) is not in the markerset", i, tracks->tag_ids[i]);
            else
                kt_log(KT_LOG_WARN, "actor: track %zu ('%s') is not in the markerset", i, tracks->names[i]);
            b->unmatched_tracks++;
        }
    free(used);
    if (b->count == 0) {
        char set0[96] = "none", tr0[96] = "none";
        if (ms->tag_count)
            snprintf(set0, sizeof set0, "tag %d", ms->tags[0].id);
        else if (ms->marker_count)
            snprintf(set0, sizeof set0, "'%s'", ms->markers[0].name);
        if (tracks->marker_count)
            snprintf(tr0, sizeof tr0, "'%s' (tag id %d)", tracks->names[0], tracks->tag_ids[0]);
        kt_actor_binding_destroy(b);
        return kt_fail(KT_ERR_NOT_FOUND,
                       "kt_actor_bind: no markerset entry matches a track (markerset: %zu tags, %zu markers, first %s; "
                       "tracks: %zu, first %s)",
                       ms->tag_count, ms->marker_count, set0, tracks->marker_count, tr0);
    }
    *out = b;
    return KT_OK;
}

kt_status kt_actor_binding_update(kt_actor_binding *b, const kt_markerset *ms)
{
    if (!b || !ms)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_binding_update: binding and markerset are required");
    for (size_t i = 0; i < b->count; ++i) {
        kt_actor_bound *e = &b->items[i];
        if (e->is_tag) {
            if (e->item >= ms->tag_count)
                return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_binding_update: tag item %zu of %zu", e->item,
                               ms->tag_count);
            e->local = ms->tags[e->item].pose;
        } else {
            if (e->item >= ms->marker_count)
                return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_binding_update: marker item %zu of %zu", e->item,
                               ms->marker_count);
            e->local = kt_xform_identity();
            e->local.t = ms->markers[e->item].offset;
            e->has_offset = ms->markers[e->item].has_offset;
        }
    }
    return KT_OK;
}

void kt_actor_binding_destroy(kt_actor_binding *b)
{
    if (!b)
        return;
    free(b->items);
    free(b);
}

void kt_actor_tracks_transform(kt_marker_tracks *tracks, kt_xform x)
{
    if (!tracks)
        return;
    size_t n = tracks->marker_count * tracks->frame_count;
    for (size_t i = 0; i < n; ++i) {
        kt_marker_sample *s = &tracks->samples[i];
        if (!(s->flags & KT_SAMPLE_VALID))
            continue;
        s->position = kt_xform_point(x, s->position);
        if (s->flags & KT_SAMPLE_HAS_ORIENTATION)
            s->orientation = kt_quat_normalize(kt_quat_mul(x.q, s->orientation));
    }
}

kt_xform kt_actor_opensim_to_kinetag(void)
{
    return kt_xform_make(kt_vec3_zero(), kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), -KT_PI / 2.0));
}
