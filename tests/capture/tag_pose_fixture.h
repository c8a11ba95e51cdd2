/* tests/capture/tag_pose_fixture.h: synthetic distorted cameras and tags for the tag-pose and
 * triangulation tests. */
#ifndef KT_TESTS_CAPTURE_TAG_POSE_FIXTURE_H
#define KT_TESTS_CAPTURE_TAG_POSE_FIXTURE_H

#include <math.h>

#include "capture/camera.h"
#include "capture/markerset.h"
#include "solver/math.h"
#include "solver/random.h"

/* A 640x480 camera with barrel distortion and a little decentering, at `eye` looking at
 * `target` (world Y up). */
static inline kt_camera fx_camera(kt_vec3 eye, kt_vec3 target)
{
    kt_camera c = kt_camera_make(640, 480, 600.0, 605.0, 322.5, 238.0);
    double d[5] = {-0.21, 0.06, 0.0012, -0.0007, -0.008};
    for (int i = 0; i < 5; ++i)
        c.distortion[i] = d[i];
    c.distortion_count = 5;
    c.world_from_camera = kt_camera_pose_look_at(eye, target, kt_vec3_make(0, 1, 0));
    return c;
}

/* A camera_from_tag with the face towards the camera: turned by pi about x (tag +z to camera
 * -z), spun about the normal by up to pi, tilted by up to max_tilt about a random in-plane axis. */
static inline kt_xform fx_tag_in_camera(kt_rng *rng, kt_vec3 t, double max_tilt)
{
    kt_quat face = kt_quat_from_axis_angle(kt_vec3_make(1, 0, 0), KT_PI);
    kt_quat spin = kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1), kt_rng_range(rng, -KT_PI, KT_PI));
    double a = kt_rng_range(rng, 0.0, 2.0 * KT_PI);
    kt_quat tilt = kt_quat_from_axis_angle(kt_vec3_make(cos(a), sin(a), 0), kt_rng_range(rng, 0.0, max_tilt));
    return kt_xform_make(t, kt_quat_mul(tilt, kt_quat_mul(face, spin)));
}

/* Pixels of the tag's corners; false when one does not project. */
static inline bool fx_project_tag(const kt_camera *cam, kt_xform world_from_tag, double size, double px[8])
{
    kt_vec3 c[4];
    kt_markerset_tag_corners(size, c);
    for (int k = 0; k < 4; ++k)
        if (!kt_camera_project(cam, kt_xform_point(world_from_tag, c[k]), px + 2 * k, NULL))
            return false;
    return true;
}

#endif
