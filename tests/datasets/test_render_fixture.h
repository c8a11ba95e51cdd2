/* tests/datasets/test_render_fixture.h: the built-in walk, the default markerset and a
 * rig around the walk, shared by the renderer's tests. */
#ifndef KT_TESTS_RENDER_FIXTURE_H
#define KT_TESTS_RENDER_FIXTURE_H

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "capture/detect.h"
#include "datasets/render.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "solver/fk.h"
#include "solver/humanoid.h"

typedef struct fixture {
    kt_motion *motion;
    kt_markerset *ms;
    kt_camera cams[8];
    size_t cam_count;
} fixture;

static inline double fixture_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of this process: render timings that a loaded shared machine does not
 * inflate as much as wall time. */
static inline double fixture_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The hips' world position at time t. */
static kt_vec3 fixture_hips(const kt_motion *m, double t)
{
    double *pose = malloc(m->skel->param_count * sizeof *pose);
    kt_xform *w = malloc(m->skel->joint_count * sizeof *w);
    kt_vec3 p = kt_vec3_zero();
    if (pose && w) {
        kt_motion_sample(m, t, pose);
        kt_fk_run(m->skel, pose, w);
        p = w[0].t;
    }
    free(pose);
    free(w);
    return p;
}

/* Walk of `seconds` at 30 fps, sample markerset, `cams` cameras at `radius` around the
 * walk's middle. Returns 0 on failure. */
static int fixture_make(fixture *f, double seconds, size_t cams, double radius, int width, int height)
{
    memset(f, 0, sizeof *f);
    kt_skeleton *skel = NULL;
    if (kt_humanoid_create(&skel) != KT_OK)
        return 0;
    kt_status s = kt_sample_motion_create(KT_SAMPLE_WALK, skel, 30.0, seconds, &f->motion);
    if (s == KT_OK)
        s = kt_sample_markerset_create(skel, &f->ms);
    kt_skeleton_destroy(skel);
    if (s != KT_OK)
        return 0;
    kt_render_rig_options ro = {0};
    ro.width = width;
    ro.height = height;
    ro.hfov_deg = 50.0;
    ro.radius = radius;
    ro.camera_height = 1.3;
    ro.start_deg = 30.0;
    kt_vec3 mid = fixture_hips(f->motion, 0.5 * kt_motion_duration(f->motion));
    ro.target = kt_vec3_make(mid.x, 0.95, mid.z);
    f->cam_count = cams;
    return kt_render_rig_default(cams, &ro, f->cams) == KT_OK;
}

static void fixture_free(fixture *f)
{
    kt_motion_destroy(f->motion);
    kt_markerset_destroy(f->ms);
}

#endif
