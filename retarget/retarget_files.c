/* retarget/retarget_files.c: clips from files onto a character file (retarget_files.h). */
#include "retarget/retarget_files.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/clock.h"
#include "datasets/bvh.h"
#include "datasets/gltf_animate.h"
#include "datasets/gltf_read.h"
#include "retarget/bonemap.h"
#include "retarget/export.h"
#include "retarget/key_reduce.h"
#include "retarget/retarget.h"
#include "retarget/retarget_measure.h"

#define KT__PI 3.14159265358979323846

/* Re-fails with "what: <detail>"; a NOT_FOUND (no skin, no hips) becomes INVALID_ARG:
 * the file was read but cannot be retargeted. */
static kt_status kt__wrap(kt_status s, const char *what)
{
    char detail[1024];
    snprintf(detail, sizeof detail, "%s", kt_status_detail());
    if (s == KT_ERR_NOT_FOUND)
        s = KT_ERR_INVALID_ARG;
    return kt_fail(s, "%s: %s", what, detail);
}

kt_status kt_retarget_detect_bvh_scale(const char *path, double *scale, double *height)
{
    kt_bvh_options bo;
    memset(&bo, 0, sizeof bo);
    bo.scale = 1.0;
    kt_motion *m = NULL;
    kt_status s = kt_bvh_read(path, &bo, &m);
    if (s != KT_OK)
        return s;
    const double sc = kt_bvh_detect_scale(m->skel, height);
    kt_motion_destroy(m);
    if (scale)
        *scale = sc;
    return KT_OK;
}

/* The file's stem, truncated to fit a name. */
static void kt__stem(const char *path, char *out, size_t cap)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, cap, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out)
        *dot = '\0';
    if (!out[0])
        snprintf(out, cap, "clip");
}

/* The first `seconds` of m (a new clip), or NULL when m is no longer than that. */
static kt_status kt__cut(const kt_motion *m, double seconds, kt_motion **out)
{
    *out = NULL;
    if (!(seconds > 0.0) || kt_motion_duration(m) <= seconds)
        return KT_OK;
    const size_t n = (size_t)floor(seconds * m->frame_rate + 1e-9) + 1;
    kt_motion *c = NULL;
    kt_status s = kt_motion_create(m->skel, m->frame_rate, n, &c);
    if (s != KT_OK)
        return s;
    memcpy(c->poses, m->poses, n * m->skel->param_count * sizeof *c->poses);
    *out = c;
    return KT_OK;
}

typedef struct kt__clip {
    char name[KT_NAME_MAX];
    kt_motion *out;
    kt_export_anim *anim;
    kt_key_reduced *reduced;
} kt__clip;

static int kt__name_taken(const char *name, const kt__clip *clips, size_t n, const kt_gltf_character *ch, int keep)
{
    for (size_t i = 0; i < n; ++i)
        if (!strcmp(clips[i].name, name))
            return 1;
    for (size_t i = 0; keep && i < ch->animation_count; ++i)
        if (!strcmp(ch->animations[i].name, name))
            return 1;
    return 0;
}

/* Retargets one clip into c and fills its report. */
static kt_status kt__one(const kt_retarget_source *src, const kt_gltf_character *ch, const kt_bonemap *tm,
                         const kt_retarget_files_options *o, kt__clip *c, kt_retarget_clip_report *r)
{
    const double t0 = kt_clock_seconds();
    char what[1200];
    snprintf(what, sizeof what, "%s", src->path ? src->path : c->name);
    kt_motion *read = NULL, *cut = NULL;
    kt_status s = KT_OK;
    const kt_motion *m = src->motion;
    if (!m) {
        kt_bvh_options bo;
        memset(&bo, 0, sizeof bo);
        bo.scale = o->bvh_scale;
        r->scale_detected = !(o->bvh_scale > 0.0);
        if (r->scale_detected && (s = kt_retarget_detect_bvh_scale(src->path, &bo.scale, NULL)) != KT_OK)
            return s; /* the reader's detail names the file */
        r->bvh_scale = bo.scale;
        if ((s = kt_bvh_read(src->path, &bo, &read)) != KT_OK)
            return s;
        m = read;
    }
    if ((s = kt_motion_validate(m)) != KT_OK) {
        s = kt__wrap(s, what);
        goto done;
    }
    r->source_height = kt_measure_rest_extent(m->skel);
    if ((s = kt__cut(m, o->max_seconds, &cut)) != KT_OK)
        goto done;
    if (cut)
        m = cut;
    kt_bonemap sm;
    kt_bonemap_report brep;
    if ((s = kt_bonemap_auto(m->skel, &sm, &brep)) != KT_OK) {
        s = kt__wrap(s, what);
        goto done;
    }
    if (o->source_map_path && (s = kt_bonemap_read(o->source_map_path, m->skel, 1, &sm)) != KT_OK)
        goto done;

    kt_retarget_options ro;
    memset(&ro, 0, sizeof ro);
    ro.contacts = !o->no_contacts;
    ro.keys_path = o->keys_path;
    kt_retarget_report rep;
    if ((s = kt_retarget_run(m, &sm, ch->skeleton, tm, &ro, &c->out, &rep)) != KT_OK) {
        s = kt__wrap(s, what);
        goto done;
    }
    kt_contact *contacts = rep.contacts;
    size_t nc = rep.contact_count;
    kt_contact_metrics before = rep.before, after = rep.after;
    kt_contact *measured = NULL;
    if (o->no_contacts) { /* detect them anyway, to measure the sliding they would have held */
        if ((s = kt_contacts_detect(m, &sm, NULL, rep.transfer.ground, NULL, &measured, &nc)) == KT_OK &&
            (s = kt_contacts_measure(c->out, tm, rep.transfer.ground, rep.transfer.target_clearance, measured, nc,
                                     &after)) == KT_OK)
            before = after;
        contacts = measured;
    }
    double speed_after = 0.0, contact_time = 0.0;
    kt_direction_error de;
    memset(&de, 0, sizeof de);
    if (s == KT_OK)
        s = kt_measure_sliding_speed(c->out, tm, contacts, nc, &speed_after);
    if (s == KT_OK)
        s = kt_measure_directions(m, &sm, c->out, tm, &de);
    for (size_t i = 0; i < nc; ++i)
        contact_time += (double)(contacts[i].end - contacts[i].start) / m->frame_rate;
    r->frames = m->frame_count;
    r->frame_rate = m->frame_rate;
    r->bones_mapped = rep.transfer.mapped_bones;
    snprintf(r->source_convention, sizeof r->source_convention, "%s", sm.convention);
    snprintf(r->target_convention, sizeof r->target_convention, "%s", tm->convention);
    r->contacts = nc;
    r->sliding_before_mm = 1e3 * before.sliding_max;
    r->sliding_after_mm = 1e3 * after.sliding_max;
    /* kt_contacts_measure's paths run over the same frames as the speed's. */
    r->sliding_speed_before = o->no_contacts ? 100.0 * speed_after
                                             : (contact_time > 0.0 ? 100.0 * before.sliding_mean *
                                                                         (double)before.intervals / contact_time
                                                                   : 0.0);
    r->sliding_speed_after = 100.0 * speed_after;
    r->penetration_before_mm = 1e3 * before.penetration;
    r->penetration_after_mm = 1e3 * after.penetration;
    r->direction_mean_deg = de.mean * 180.0 / KT__PI;
    r->direction_p95_deg = de.p95 * 180.0 / KT__PI;
    r->direction_max_deg = de.max * 180.0 / KT__PI;
    r->unreachable_frames = rep.unreachable_frames;
    free(measured);
    kt_retarget_report_free(&rep);
    if (s != KT_OK)
        goto done;

    if ((s = kt_export_animation(ch, c->out, c->name, &c->anim)) != KT_OK)
        goto done;
    r->keys_before = c->anim->anim.key_count * c->anim->anim.channel_count;
    r->keys_after = r->keys_before;
    if (o->reduce_deg > 0.0 || o->reduce_mm > 0.0) {
        double *scale = malloc((c->anim->anim.channel_count + 1) * sizeof *scale);
        if (!scale) {
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "retarget: out of memory");
            goto done;
        }
        for (size_t i = 0; i < c->anim->anim.channel_count; ++i) {
            scale[i] = 1.0;
            for (size_t j = 0; j < ch->joint_count; ++j)
                if ((size_t)ch->joint_node[j] == c->anim->anim.channels[i].node)
                    scale[i] = ch->parent_scale[j];
        }
        kt_key_reduce_options ko = {o->reduce_deg * KT__PI / 180.0, 1e-3 * o->reduce_mm, scale};
        s = kt_key_reduce(&c->anim->anim, &ko, &c->reduced);
        free(scale);
        if (s != KT_OK)
            goto done;
        r->keys_after = c->reduced->keys_after;
    }
    r->seconds = kt_clock_seconds() - t0;
done:
    kt_motion_destroy(cut);
    kt_motion_destroy(read);
    return s;
}

kt_status kt_retarget_files(const kt_retarget_source *clips, size_t clip_count, const char *character,
                            const kt_retarget_files_options *options, const char *out,
                            kt_retarget_clip_report *reports)
{
    if (!clips || clip_count == 0 || !character || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "retarget: need clips, a character and an output");
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    if (!(o.reduce_deg >= 0.0) || !isfinite(o.reduce_deg) || !(o.reduce_mm >= 0.0) || !isfinite(o.reduce_mm) ||
        !(o.bvh_scale >= 0.0) || !isfinite(o.bvh_scale) || !(o.max_seconds >= 0.0) || !isfinite(o.max_seconds))
        return kt_fail(KT_ERR_INVALID_ARG, "retarget: reduction tolerances, BVH scale and cut must be finite and >= 0 "
                       "(got %g deg, %g mm, scale %g, %g s)", o.reduce_deg, o.reduce_mm, o.bvh_scale, o.max_seconds);
    for (size_t i = 0; i < clip_count; ++i)
        if (!clips[i].path && (!clips[i].motion || !clips[i].name || !clips[i].name[0]))
            return kt_fail(KT_ERR_INVALID_ARG, "retarget: clip %zu has neither a file nor a named motion", i);

    FILE *probe = fopen(character, "rb");
    if (!probe)
        return kt_fail(KT_ERR_IO, "%s: cannot read the character file", character);
    fclose(probe);
    kt_gltf_character *ch = NULL;
    kt_status s = kt_gltf_read(character, NULL, &ch);
    if (s != KT_OK)
        return kt__wrap(s, character);
    kt_bonemap tm;
    kt_bonemap_report trep;
    if ((s = kt_bonemap_auto(ch->skeleton, &tm, &trep)) != KT_OK) {
        s = kt__wrap(s, character);
        kt_gltf_character_destroy(ch);
        return s;
    }
    if (o.target_map_path && (s = kt_bonemap_read(o.target_map_path, ch->skeleton, 1, &tm)) != KT_OK) {
        kt_gltf_character_destroy(ch);
        return s;
    }

    kt__clip *cs = calloc(clip_count, sizeof *cs);
    kt_retarget_clip_report *reps = calloc(clip_count, sizeof *reps);
    kt_gltf_animation *anims = calloc(clip_count, sizeof *anims);
    if (!cs || !reps || !anims)
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "retarget: out of memory for %zu clips", clip_count);
    for (size_t i = 0; s == KT_OK && i < clip_count; ++i) {
        char base[KT_NAME_MAX - 12], name[KT_NAME_MAX + 16];
        if (clips[i].name)
            snprintf(base, sizeof base, "%s", clips[i].name);
        else
            kt__stem(clips[i].path, base, sizeof base);
        snprintf(name, sizeof name, "%s", base);
        for (unsigned k = 2; k < 100000 && kt__name_taken(name, cs, i, ch, !o.replace_animations); ++k)
            snprintf(name, sizeof name, "%s_%u", base, k);
        name[KT_NAME_MAX - 1] = '\0'; /* base leaves room for "_99999": never cut in practice */
        memcpy(cs[i].name, name, KT_NAME_MAX);
        memcpy(reps[i].name, name, KT_NAME_MAX);
        s = kt__one(&clips[i], ch, &tm, &o, &cs[i], &reps[i]);
        if (s == KT_OK)
            anims[i] = cs[i].reduced ? cs[i].reduced->anim : cs[i].anim->anim;
        if (o.progress)
            kt_progress_update(o.progress, i + 1);
    }
    if (s == KT_OK) {
        kt_gltf_animate_options go = kt_gltf_animate_options_default();
        go.keep_existing = !o.replace_animations;
        if ((s = kt_gltf_animate(character, anims, clip_count, &go, out)) != KT_OK)
            s = kt__wrap(s, out);
    }
    for (size_t i = 0; s == KT_OK && o.bvh_dir && i < clip_count; ++i) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s.bvh", o.bvh_dir, cs[i].name);
        kt_bvh_options bo;
        memset(&bo, 0, sizeof bo);
        bo.scale = KT_BVH_SCALE_DEFAULT;
        if ((s = kt_bvh_write(path, cs[i].out, &bo)) != KT_OK)
            s = kt__wrap(s, path);
    }
    if (s == KT_OK && reports)
        memcpy(reports, reps, clip_count * sizeof *reps);
    for (size_t i = 0; cs && i < clip_count; ++i) {
        kt_motion_destroy(cs[i].out);
        kt_export_anim_destroy(cs[i].anim);
        kt_key_reduced_destroy(cs[i].reduced);
    }
    free(cs);
    free(reps);
    free(anims);
    kt_gltf_character_destroy(ch);
    return s;
}
