/* A program built against an installed kinetag only (tests/install/run_installed_package.cmake
 * builds it twice: find_package(kinetag) and pkg-config). It uses the solver (the
 * humanoid, forward kinematics, one IK solve) and the datasets layer (a BVH read), and
 * prints one line the test script checks:
 *   consumer ok: ik_error=<m> iterations=<n> bvh_frames=<n> bvh_joints=<n>
 * Usage: consumer FILE.bvh. Exit 0 only when every check here passed. */
#include <stdio.h>
#include <stdlib.h>

#include "core/status.h"
#include "datasets/bvh.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "solver/ik.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

static int fail(const char *what, kt_status s)
{
    fprintf(stderr, "consumer: %s: %s (%s)\n", what, kt_status_str(s), kt_status_detail());
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: consumer FILE.bvh\n");
        return 2;
    }
    kt_skeleton *skel = NULL;
    kt_status s = kt_humanoid_create(&skel);
    if (s != KT_OK)
        return fail("humanoid", s);
    int hand = kt_skeleton_find(skel, "leftHand");
    double *params = malloc(skel->param_count * sizeof *params);
    kt_xform *world = malloc(skel->joint_count * sizeof *world);
    kt_ik_workspace *ws = NULL;
    int rc = 1;
    if (hand < 0 || !params || !world) {
        fprintf(stderr, "consumer: no leftHand joint or out of memory\n");
        goto done;
    }
    kt_skeleton_rest_pose(skel, params);
    kt_fk_run(skel, params, world);
    /* The T-pose hand lies at shoulder height, off the body's midline. */
    if (!(world[hand].t.y > 1.0 && world[hand].t.x * world[hand].t.x > 0.25)) {
        fprintf(stderr, "consumer: rest-pose hand at (%g %g %g)\n", world[hand].t.x, world[hand].t.y,
                world[hand].t.z);
        goto done;
    }
    kt_vec3 goal = kt_vec3_add(world[hand].t, kt_vec3_make(0.0, -0.15, 0.2));
    if ((s = kt_ik_workspace_create(skel, &ws)) != KT_OK) {
        rc = fail("workspace", s);
        goto done;
    }
    kt_ik_target target = {0};
    target.joint = (size_t)hand;
    target.flags = KT_IK_POSITION;
    target.position = goal;
    target.position_weight = 1.0;
    kt_ik_report report = {0};
    kt_ik_job job = {0};
    job.skel = skel;
    job.targets = &target;
    job.target_count = 1;
    job.natural_weight = 1e-4;
    job.ws = ws;
    job.params = params;
    job.report = &report;
    if ((s = kt_ik_job_run(&job)) != KT_OK) {
        rc = fail("ik", s);
        goto done;
    }
    kt_fk_run(skel, params, world);
    double err = kt_vec3_norm(kt_vec3_sub(world[hand].t, goal));
    if (!(err < 1e-4)) {
        fprintf(stderr, "consumer: ik missed the goal by %g m\n", err);
        goto done;
    }
    kt_motion *clip = NULL;
    if ((s = kt_bvh_read(argv[1], NULL, &clip)) != KT_OK) {
        rc = fail("bvh", s);
        goto done;
    }
    printf("consumer ok: ik_error=%.3g iterations=%d bvh_frames=%zu bvh_joints=%zu\n", err, report.iterations,
           clip->frame_count, clip->skel->joint_count);
    kt_motion_destroy(clip);
    rc = 0;
done:
    kt_ik_workspace_destroy(ws);
    free(world);
    free(params);
    kt_skeleton_destroy(skel);
    return rc;
}
