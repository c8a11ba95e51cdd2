/* tests/cli/test_pipeline.c: the whole chain on a rendered take (issue "retarget"): render,
 * track, calibrate the actor, solve, retarget onto the built-in characters, and compare the
 * actor with the ground truth; then the stamps: a second run skips every stage, and changing
 * one input or option re-runs only what depends on it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli/pipeline.h"
#include "tests/kt_test.h"

static char dir[512];
static int made = 0;

static void demo_like(kt_project *p)
{
    kt_project_defaults(p);
    snprintf(p->name, sizeof p->name, "walk");
    p->has_synth = 1;
    p->synth_motion = strdup("builtin:walk");
    p->synth_seconds = 1.6;
    p->synth_cameras = 4;
    p->synth_width = 1280;
    p->synth_height = 960;
    p->synth_large_tags = 1;
    p->quad_decimate = 1.0;
    p->synth_noise = 2.0;
    p->synth_seed = 7;
    p->character_count = 1;
    p->characters[0] = strdup("builtin:tall");
    p->report = 0;
}

static void setup(int *kt__failed)
{
    if (made)
        return;
    made = -1;
    snprintf(dir, sizeof dir, "%s/pipeline-%ld", KT_TEST_TMP, (long)getpid());
    kt_project p;
    demo_like(&p);
    kt_pipeline_result r;
    KT_ASSERT_OK(kt_pipeline_run(&p, dir, NULL, &r));
    kt_project_release(&p);
    KT_ASSERT(r.ran == 4 && r.skipped == 0); /* synth, track, actor, retarget:tall */
    /* Aim: every tag in view all the time and a contact on every foot plant (the walk has
     * four in 1.6 s on each foot); measured 90.2 % (the hands' tags are never decoded) and
     * 8 contacts. */
    printf("figures: tracked %.1f %% (aim 100 %%), contacts %zu (aim 8), foot sliding %.1f -> %.2f mm\n",
           100.0 * r.figures.tracked_fraction, r.figures.contacts[0], r.figures.sliding_before_mm[0],
           r.figures.sliding_after_mm[0]);
    KT_ASSERT(r.figures.tracked_fraction > 0.85);
    KT_ASSERT(r.figures.contacts[0] >= 7);
    KT_ASSERT(r.figures.sliding_after_mm[0] < 1.0);
    made = 1;
}

/* Bounds: measured on the demo's take (4 diagonal cameras at 1280x960 on a 3.2 m circle,
 * 1.6 s walk, large tags, full-resolution quads, noise 2): tag error 3.0 mm mean,
 * joint-angle RMS over the tagged bones 5.83 deg (5.64 deg without twist, 8.87 deg over all
 * joints; worst leftLowerArm 14.2 deg), hands/feet 1.33 cm mean; the bounds leave ~25 % for
 * other machines' codec rounding. The aim is a few mm, a few degrees and 1-2 cm: the trunk's,
 * head's and legs' tags are within a millimetre and those joints within about a degree, but
 * the forearms' and feet's tags are mostly seen by one camera at a time and the hands' never
 * decode, so forearms and hands carry 10-15 deg (docs/pipeline.md). */
KT_TEST(actor_matches_the_truth)
{
    setup(kt__failed);
    if (made <= 0)
        return;
    kt_pipeline_accuracy a;
    KT_ASSERT_OK(kt_pipeline_accuracy_measure(dir, &a));
    printf("accuracy: %zu frames; tag error mean %.1f mm p95 %.1f mm; joint angles RMS %.2f deg; hands/feet mean "
           "%.2f cm max %.2f cm\n",
           a.frames, a.tag_error_mm, a.tag_error_p95_mm, a.joint_rms_deg, a.effector_mean_cm, a.effector_max_cm);
    KT_ASSERT(a.frames == 49);
    printf("accuracy: joint angles without twist %.2f deg, all joints %.2f deg, worst %s %.1f deg\n",
           a.joint_swing_rms_deg, a.joint_all_rms_deg, a.worst_joint, a.worst_joint_rms_deg);
    printf("aim vs measured: tag error 3 mm / %.1f mm, joint angles 3 deg / %.2f deg, hands/feet 1.5 cm / %.2f cm\n",
           a.tag_error_mm, a.joint_rms_deg, a.effector_mean_cm);
    KT_ASSERT(a.tag_error_mm < 3.8);
    KT_ASSERT(a.joint_rms_deg < 7.3);
    KT_ASSERT(a.joint_swing_rms_deg <= a.joint_rms_deg + 1e-9);
    KT_ASSERT(a.joint_all_rms_deg < 11.0);
    KT_ASSERT(a.effector_mean_cm < 1.6);
}

static int stage_state(const kt_pipeline_result *r, const char *name)
{
    for (size_t i = 0; i < r->stage_count; ++i)
        if (strcmp(r->stages[i].name, name) == 0)
            return (int)r->stages[i].state;
    return -1;
}

KT_TEST(second_run_skips_every_stage)
{
    setup(kt__failed);
    if (made <= 0)
        return;
    kt_project p;
    demo_like(&p);
    kt_pipeline_result r;
    KT_ASSERT_OK(kt_pipeline_run(&p, dir, NULL, &r));
    KT_ASSERT(r.ran == 0 && r.skipped == 4);
    /* an option of one stage re-runs that stage only */
    p.contacts = 0;
    KT_ASSERT_OK(kt_pipeline_run(&p, dir, NULL, &r));
    KT_ASSERT(r.ran == 1 && stage_state(&r, "retarget:tall") == KT_STAGE_RAN);
    KT_ASSERT(stage_state(&r, "actor") == KT_STAGE_SKIPPED);
    kt_project_release(&p);
}

/* A take from files (the rendered videos): editing one camera file re-runs tracking; its
 * tracks come out identical, so the stages after it stay up to date (content stamps). */
KT_TEST(editing_an_input_reruns_downstream_only)
{
    setup(kt__failed);
    if (made <= 0)
        return;
    char proj[700], out[700];
    snprintf(proj, sizeof proj, "%s/files.json", dir);
    snprintf(out, sizeof out, "%s/files.out", dir);
    FILE *f = fopen(proj, "w");
    KT_ASSERT(f);
    fprintf(f, "{\"name\": \"files\", \"cameras\": [{\"video\": \"synth/cam0.avi\", \"camera\": \"synth/cam0.json\"},"
               "{\"video\": \"synth/cam1.avi\", \"camera\": \"synth/cam1.json\"}],"
               "\"markerset\": \"synth/markerset.json\", \"characters\": [\"builtin:tall\"], \"report\": false,"
               "\"actor\": {\"calibrate\": false}}\n");
    fclose(f);
    kt_project p;
    KT_ASSERT_OK(kt_project_read(proj, &p));
    kt_pipeline_result r;
    KT_ASSERT_OK(kt_pipeline_run(&p, out, NULL, &r));
    KT_ASSERT(r.ran == 3);
    KT_ASSERT_OK(kt_pipeline_run(&p, out, NULL, &r));
    KT_ASSERT(r.ran == 0 && r.skipped == 3);
    /* a camera file edited (same camera, one more newline): tracking runs again */
    char cam[800];
    snprintf(cam, sizeof cam, "%s/synth/cam1.json", dir);
    f = fopen(cam, "a");
    KT_ASSERT(f);
    fputc('\n', f);
    fclose(f);
    KT_ASSERT_OK(kt_pipeline_run(&p, out, NULL, &r));
    KT_ASSERT(stage_state(&r, "track") == KT_STAGE_RAN);
    KT_ASSERT(stage_state(&r, "actor") == KT_STAGE_SKIPPED);
    KT_ASSERT(stage_state(&r, "retarget:tall") == KT_STAGE_SKIPPED);
    /* the solve's output removed: the actor and what follows run again */
    char bvh[800];
    snprintf(bvh, sizeof bvh, "%s/actor.bvh", out);
    KT_ASSERT(unlink(bvh) == 0);
    KT_ASSERT_OK(kt_pipeline_run(&p, out, NULL, &r));
    KT_ASSERT(stage_state(&r, "track") == KT_STAGE_SKIPPED);
    KT_ASSERT(stage_state(&r, "actor") == KT_STAGE_RAN);
    kt_project_release(&p);
}

KT_TEST(project_errors_point_into_the_file)
{
    kt_project p;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"name\": \"a\",\n \"synth\": {},\n \"bogus\": 1,"
                                                          " \"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "p.json:3:") && strstr(kt_status_detail(), "bogus"));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {\"cameras\": 9}, \"characters\": "
                                                          "[\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "cameras"));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {}, \"characters\": [\"builtin:elf\"]}",
                                                          "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "builtin:elf"));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"cameras\": [{\"video\": \"a.avi\", \"camera\": "
                                                          "\"a.json\"}], \"characters\": [\"x.glb\"]}",
                                                          "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "markerset"));
    KT_ASSERT_OK(kt_project_read_string("{\"cameras\": [{\"video\": \"a.avi\", \"camera\": \"a.json\"}], "
                                        "\"markerset\": \"m.json\", \"characters\": [\"x.glb\", \"builtin:tall\"]}",
                                        "p.json", "base", &p));
    KT_ASSERT(strcmp(p.videos[0], "base/a.avi") == 0 && strcmp(p.characters[1], "builtin:tall") == 0);
    kt_project_release(&p);
    /* the demo's capture options: large tags, full-resolution quads */
    KT_ASSERT_OK(kt_project_read_string("{\"synth\": {\"large_tags\": true}, \"track\": {\"quad_decimate\": 1}, "
                                        "\"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(p.synth_large_tags == 1 && p.quad_decimate == 1.0);
    kt_project_release(&p);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {},\n \"track\": {\"quad_decimate\": 0.5}, "
                                                          "\"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "p.json:2:") && strstr(kt_status_detail(), "quad_decimate"));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {\"large_tags\": 3}, "
                                                          "\"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "large_tags"));
}

KT_TEST_MAIN(actor_matches_the_truth, second_run_skips_every_stage, editing_an_input_reruns_downstream_only,
             project_errors_point_into_the_file)
