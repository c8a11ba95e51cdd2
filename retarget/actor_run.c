/* retarget/actor_run.c: the actor stage in one call (actor_run.h). */
#include "retarget/actor_run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "datasets/c3d.h"
#include "datasets/tracks_file.h"
#include "retarget/actor.h"
#include "solver/humanoid.h"

kt_status kt_actor_tracks_clone(const kt_marker_tracks *t, kt_marker_tracks **out)
{
    if (!t || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_tracks_clone: tracks and out are required");
    kt_marker_tracks *c = NULL;
    kt_status st = kt_marker_tracks_create(t->marker_count, t->frame_count, t->frame_rate, &c);
    if (st != KT_OK)
        return st;
    c->start_time = t->start_time;
    if (t->marker_count) {
        memcpy(c->names, t->names, t->marker_count * sizeof *c->names);
        memcpy(c->tag_ids, t->tag_ids, t->marker_count * sizeof *c->tag_ids);
    }
    if (t->marker_count && t->frame_count)
        memcpy(c->samples, t->samples, t->marker_count * t->frame_count * sizeof *c->samples);
    *out = c;
    return KT_OK;
}

/* A copy of `in` in kinetag's frame by `axes` (AUTO: detected from ms). */
static kt_status kt__to_kinetag(const kt_marker_tracks *in, const kt_markerset *ms, kt_actor_axes axes,
                                kt_marker_tracks **out, kt_xform *x, kt_actor_axes *used)
{
    kt_status st;
    if (axes == KT_ACTOR_AXES_AUTO)
        st = kt_actor_axes_detect(in, ms, x, used);
    else {
        st = kt_actor_axes_xform(axes, x);
        *used = axes;
    }
    if (st != KT_OK)
        return kt_fail(st, "input frame: %s", kt_status_detail());
    if ((st = kt_actor_tracks_clone(in, out)) != KT_OK)
        return st;
    kt_actor_tracks_transform(*out, *x);
    return KT_OK;
}

void kt_actor_result_release(kt_actor_result *r)
{
    if (!r)
        return;
    kt_motion_destroy(r->motion);
    kt_skeleton_destroy(r->skeleton);
    kt_markerset_destroy(r->markerset);
    free(r->reports);
    kt_actor_binding_destroy(r->binding);
    memset(r, 0, sizeof *r);
}

kt_status kt_actor_run(const kt_marker_tracks *tracks, const kt_markerset *ms, const kt_actor_run_options *options,
                       kt_actor_result *out)
{
    if (!tracks || !ms || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_run: tracks, markerset and out are required");
    static const kt_actor_run_options zero;
    const kt_actor_run_options *o = options ? options : &zero;
    if (tracks->frame_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_run: the tracks have no frames");
    kt_actor_result r;
    memset(&r, 0, sizeof r);
    kt_marker_tracks *t = NULL, *ct = NULL;
    kt_actor_binding *b = NULL;
    kt_status st = kt__to_kinetag(tracks, ms, o->axes, &t, &r.world_from_file, &r.axes);
    if (st != KT_OK)
        goto done;
    if (!o->no_calibration) {
        const kt_marker_tracks *cal = t;
        if (o->calibration) {
            kt_xform cx;
            kt_actor_axes ca;
            if ((st = kt__to_kinetag(o->calibration, ms, o->axes, &ct, &cx, &ca)) != KT_OK) {
                st = kt_fail(st, "calibration trial: %s", kt_status_detail());
                goto done;
            }
            cal = ct;
        }
        /* The calibration's window poses obey the final solve's limits and natural pose
         * (actor_calibrate.h), so the calibrated actor fits as well in the solve. */
        kt_actor_calibrate_options co = o->calibrate;
        co.solve = o->solve;
        co.solve.progress = NULL; /* the hook reports the final solve only */
        if ((st = kt_actor_calibrate(cal, ms, &co, &r.markerset, &r.skeleton, &r.calibration)) != KT_OK) {
            st = kt_fail(st, "calibration: %s", kt_status_detail());
            goto done;
        }
        r.calibrated = 1;
    } else {
        const double h = o->calibrate.height > 0.0 ? o->calibrate.height : KT_HUMANOID_DEFAULT_HEIGHT;
        if ((st = kt_humanoid_create_scaled(h, NULL, &r.skeleton)) != KT_OK ||
            (st = kt_markerset_clone(ms, &r.markerset)) != KT_OK)
            goto done;
    }
    if (!(r.reports = calloc(t->frame_count, sizeof *r.reports))) {
        st = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_run: out of memory");
        goto done;
    }
    r.frame_count = t->frame_count;
    if ((st = kt_actor_bind(t, r.markerset, r.skeleton, &b)) != KT_OK ||
        (st = kt_actor_solve_clip(r.skeleton, b, t, &o->solve, &r.motion, r.reports, &r.summary)) != KT_OK) {
        st = kt_fail(st, "solve: %s", kt_status_detail());
        goto done;
    }
    r.binding = b;
    b = NULL;
    *out = r;
    memset(&r, 0, sizeof r);
done:
    kt_actor_result_release(&r);
    kt_actor_binding_destroy(b);
    kt_marker_tracks_destroy(t);
    kt_marker_tracks_destroy(ct);
    return st;
}

kt_status kt_actor_tracks_load(const char *path, kt_marker_tracks **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_tracks_load: path and out are required");
    FILE *f = fopen(path, "rb");
    if (!f)
        return kt_fail(KT_ERR_IO, "%s: cannot open", path);
    unsigned char head[2] = {0, 0};
    size_t n = fread(head, 1, 2, f);
    fclose(f);
    /* C3D: byte 1 of the header block is 0x50 (80), the file's key; no text format of
     * ours starts with a byte then 'P'. */
    if (n == 2 && head[1] == 0x50)
        return kt_c3d_read(path, NULL, out, NULL);
    return kt_tracks_read(path, out);
}
