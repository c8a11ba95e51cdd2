/* cli/pipeline_report.c: the data of the run's report.html (cli/report.h) gathered from
 * the run's files: foot contacts and foot traces of the first character before and after
 * the contact solve, and thumbnails grabbed from the tracker's overlay videos. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/image.h"
#include "capture/video.h"
#include "cli/pipeline_internal.h"
#include "cli/pipeline_report.h"
#include "core/log.h"
#include "datasets/bvh.h"
#include "datasets/gltf_read.h"
#include "retarget/bonemap.h"
#include "retarget/contacts.h"
#include "retarget/transfer.h"
#include "solver/fk.h"
#include "solver/humanoid.h"

static const int kt__feet[2] = {KT_HUMANOID_LEFT_FOOT, KT_HUMANOID_RIGHT_FOOT};

/* Sole height above the ground (the foot joint's height less the ground and its own rest
 * clearance, as retarget/contacts.h measures it) and horizontal speed (central
 * differences) of both feet of m, into h[2][n] and v[2][n]. */
static kt_status kt__traces(const kt_motion *m, double ground, double *h[2], double *v[2], size_t n)
{
    kt_bonemap map;
    kt_status s = kt_bonemap_auto(m->skel, &map, NULL);
    if (s != KT_OK)
        return s;
    double clr[KT_HUMANOID_BONE_COUNT];
    kt_transfer_clearance(m->skel, &map, NULL, clr, NULL);
    kt_xform *w = malloc(m->skel->joint_count * sizeof *w);
    kt_vec3 *p = malloc(2 * n * sizeof *p);
    if (!w || !p) {
        free(w);
        free(p);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "report: out of memory");
    }
    for (size_t f = 0; f < n; ++f) {
        kt_fk_run(m->skel, kt_motion_pose_const(m, f < m->frame_count ? f : m->frame_count - 1), w);
        for (int i = 0; i < 2; ++i)
            p[2 * f + (size_t)i] = map.joint[kt__feet[i]] >= 0 ? w[map.joint[kt__feet[i]]].t : kt_vec3_make(NAN, NAN, NAN);
    }
    for (int i = 0; i < 2; ++i)
        for (size_t f = 0; f < n; ++f) {
            size_t a = f > 0 ? f - 1 : f, b = f + 1 < n ? f + 1 : f;
            kt_vec3 d = kt_vec3_sub(p[2 * b + (size_t)i], p[2 * a + (size_t)i]);
            h[i][f] = p[2 * f + (size_t)i].y - ground - clr[kt__feet[i]];
            v[i][f] = b > a ? hypot(d.x, d.z) * m->frame_rate / (double)(b - a) : 0.0;
        }
    free(w);
    free(p);
    return KT_OK;
}

kt_status kt_pipeline__report_feet(const char *actor_bvh, const char *character, const char *target_bvh,
                                   kt_pipeline__feet *out)
{
    memset(out, 0, sizeof *out);
    kt_motion *actor = NULL, *after = NULL, *before = NULL;
    kt_gltf_character *ch = NULL;
    kt_bonemap am, tm;
    kt_status s = kt_bvh_read(actor_bvh, NULL, &actor);
    if (s == KT_OK)
        s = kt_bvh_read(target_bvh, NULL, &after);
    if (s == KT_OK)
        s = kt_gltf_read(character, NULL, &ch);
    if (s == KT_OK)
        s = kt_bonemap_auto(actor->skel, &am, NULL);
    if (s == KT_OK)
        s = kt_bonemap_auto(ch->skeleton, &tm, NULL);
    double ground = 0.0;
    if (s == KT_OK)
        s = kt_transfer_ground(actor, &am, NULL, &ground);
    /* The plain transfer is the clip before the contact solve (retarget/retarget.h). */
    kt_transfer_options to;
    memset(&to, 0, sizeof to);
    to.has_ground = 1;
    to.ground_height = ground;
    if (s == KT_OK)
        s = kt_transfer_run(actor, &am, ch->skeleton, &tm, &to, &before, NULL);
    kt_contact *c = NULL;
    size_t nc = 0;
    if (s == KT_OK)
        s = kt_contacts_detect(actor, &am, NULL, ground, NULL, &c, &nc);
    size_t n = actor ? actor->frame_count : 0;
    if (s == KT_OK && !(out->data = calloc(8 * n, sizeof *out->data)))
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "report: out of memory");
    if (s == KT_OK && nc && !(out->intervals = calloc(nc, sizeof *out->intervals)))
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "report: out of memory");
    if (s == KT_OK) {
        double *hb[2] = {out->data, out->data + n}, *vb[2] = {out->data + 2 * n, out->data + 3 * n};
        double *ha[2] = {out->data + 4 * n, out->data + 5 * n}, *va[2] = {out->data + 6 * n, out->data + 7 * n};
        s = kt__traces(before, ground, hb, vb, n);
        if (s == KT_OK)
            s = kt__traces(after, ground, ha, va, n);
        size_t k = 0;
        static const char *const names[2] = {"left", "right"};
        for (int i = 0; s == KT_OK && i < 2; ++i) {
            kt_report_foot *ft = &out->feet[i];
            ft->name = names[i];
            ft->contacts = out->intervals + k;
            /* The foot (ankle) point's contacts: the toes' are held too but shown with the foot. */
            for (size_t j = 0; j < nc; ++j)
                if (c[j].bone == kt__feet[i]) {
                    out->intervals[k].begin = c[j].start;
                    out->intervals[k].end = c[j].end + 1;
                    ++k;
                    ft->contact_count++;
                }
            ft->height_before = hb[i];
            ft->height_after = ha[i];
            ft->slide_before = vb[i];
            ft->slide_after = va[i];
        }
        out->count = 2;
    }
    free(c);
    kt_motion_destroy(before);
    kt_gltf_character_destroy(ch);
    kt_motion_destroy(after);
    kt_motion_destroy(actor);
    if (s != KT_OK)
        kt_pipeline__feet_release(out);
    return s;
}

void kt_pipeline__feet_release(kt_pipeline__feet *f)
{
    free(f->data);
    free(f->intervals);
    memset(f, 0, sizeof *f);
}

kt_status kt_pipeline__grab_thumbnails(const char *video, const char *png_prefix, size_t count, size_t *written)
{
    *written = 0;
    kt_video_reader *rd = NULL;
    kt_status s = kt_video_open(video, &rd);
    if (s != KT_OK)
        return s;
    kt_video_info info = kt_video_reader_info(rd);
    kt_image *img = NULL;
    s = kt_image_create(info.width, info.height, &img);
    size_t frames = info.frame_count, next = 0, grabbed = 0;
    char path[KT_PATH_MAX];
    /* Evenly spread frames: the 1st, ..., of count equal parts' middles. Read in order
     * (seeking is not supported by every backend). */
    for (size_t f = 0; s == KT_OK && grabbed < count && frames; ++f) {
        int end = 0;
        if ((s = kt_video_read_gray(rd, img, NULL, &end)) != KT_OK || end)
            break;
        next = (2 * grabbed + 1) * frames / (2 * count);
        if (f != next)
            continue;
        snprintf(path, sizeof path, "%s%zu.png", png_prefix, grabbed);
        if ((s = kt_image_write_png(img, path, 0.0)) == KT_OK)
            ++grabbed;
    }
    kt_image_destroy(img);
    kt_video_close(rd);
    *written = grabbed;
    return s;
}
