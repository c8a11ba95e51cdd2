/* tests/cli/test_pipeline.c: the pipeline library (cli/pipeline.h) on a small rendered take:
 * render, track, calibrate the actor, solve, retarget; then the stamps: a second run skips
 * every stage, and changing one input or option re-runs only what depends on it. The actor's
 * accuracy against the truth on the demo's take is tests/cli/test_demo.c's. */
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

/* A small take (2 cameras at 960x540, 0.8 s, the demo's large tags): the stamps do not depend
 * on the take's size. The demo's own take, and its accuracy against the truth, is
 * tests/cli/test_demo.c's. */
static void small_take(kt_project *p)
{
    kt_project_defaults(p);
    snprintf(p->name, sizeof p->name, "walk");
    p->has_synth = 1;
    p->synth_motion = strdup("builtin:walk");
    p->synth_seconds = 0.8;
    p->synth_cameras = 2;
    p->synth_width = 960;
    p->synth_height = 540;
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
    small_take(&p);
    kt_pipeline_result r;
    KT_ASSERT_OK(kt_pipeline_run(&p, dir, NULL, &r));
    kt_project_release(&p);
    KT_ASSERT(r.ran == 4 && r.skipped == 0); /* synth, track, actor, retarget:tall */
    printf("small take: tracked %.1f %%, contacts %zu, foot sliding %.1f -> %.2f mm\n",
           100.0 * r.figures.tracked_fraction, r.figures.contacts[0], r.figures.sliding_before_mm[0],
           r.figures.sliding_after_mm[0]);
    /* measured 45.9 % (the hands' and many limb tags are too small at 960x540) and 1 contact */
    KT_ASSERT(r.figures.tracked_fraction > 0.35);
    KT_ASSERT(r.figures.contacts[0] >= 1 && r.figures.sliding_after_mm[0] < 1.0);
    made = 1;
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
    small_take(&p);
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
    /* render threads: 0..64, 0 (one per camera) by default */
    KT_ASSERT_OK(kt_project_read_string("{\"synth\": {\"threads\": 3}, \"characters\": [\"builtin:tall\"]}", "p.json",
                                        ".", &p));
    KT_ASSERT(p.synth_threads == 3);
    kt_project_release(&p);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {\"threads\": 65}, "
                                                          "\"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "threads"));
    /* the capture's frame rate over the containers' (a variable-rate MP4's) */
    KT_ASSERT_OK(kt_project_read_string("{\"synth\": {}, \"track\": {\"fps\": 30}, \"characters\": [\"builtin:tall\"]}",
                                        "p.json", ".", &p));
    KT_ASSERT(p.track_fps == 30.0);
    kt_project_release(&p);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_project_read_string("{\"synth\": {}, \"track\": {\"fps\": 0.5}, "
                                                          "\"characters\": [\"builtin:tall\"]}", "p.json", ".", &p));
    KT_ASSERT(strstr(kt_status_detail(), "fps"));
}

KT_TEST_MAIN(second_run_skips_every_stage, editing_an_input_reruns_downstream_only,
             project_errors_point_into_the_file)
