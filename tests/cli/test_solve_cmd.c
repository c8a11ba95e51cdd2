/* tests/cli/test_solve_cmd.c: `kinetag solve` through the real binary on OpenSim's gait
 * example (subject01_walk1.trc, 41 markers, 151 frames at 60 Hz, X forward, Y up) with
 * data/markersets/opensim_gait.json: the BVH reads back with the TRC's frames and rate, the
 * per-frame report's RMS stays under the bounds tests/retarget/test_actor_solve.c asserts on
 * the same solve, --calibrate lowers it, and a markerset that names nothing in the file
 * is invalid data (exit 3). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/markerset.h"
#include "core/atomic_file.h"
#include "datasets/bvh.h"
#include "datasets/trc.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

#define TRC KT_SHARED_DATA "/opensim/subject01_walk1.trc"
#define GAIT_MARKERSET KT_SOURCE_DIR "/data/markersets/opensim_gait.json"
/* tests/retarget/test_actor_solve.c's bounds for this uncalibrated solve at 1.80 m. */
#define OPENSIM_UNCALIBRATED_RMS_MEAN 0.025
#define OPENSIM_UNCALIBRATED_RMS_MAX 0.030

KT_TEST(opensim_walk_to_bvh_with_report)
{
    const char *dir = kt_run_scratch("solve");
    char args[4096], bvh[600], csv[600];
    snprintf(bvh, sizeof bvh, "%s/walk.bvh", dir);
    snprintf(csv, sizeof csv, "%s/walk.csv", dir);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --frame opensim --height 1.8 --report '%s' -o '%s'", TRC,
             GAIT_MARKERSET, csv, bvh);
    KT_ASSERT_MSG(kt_run(args) == 0, "%s", kt_run_out);
    kt_marker_tracks *t = NULL;
    kt_trc_info info;
    KT_ASSERT_OK(kt_trc_read(TRC, &t, &info));
    kt_motion *m = NULL;
    KT_ASSERT_OK(kt_bvh_read(bvh, NULL, &m));
    printf("bvh: %zu joints, %zu frames at %g Hz (TRC: %zu at %g Hz)\n", m->skel->joint_count, m->frame_count,
           m->frame_rate, t->frame_count, info.data_rate);
    KT_ASSERT(m->frame_count == t->frame_count && t->frame_count == 151);
    KT_ASSERT_NEAR(m->frame_rate, info.data_rate, 1e-9);
    KT_ASSERT(m->skel->joint_count >= 22);

    /* The report: header, one line per frame, every frame solved with all 41 markers. */
    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(csv, &text, &size));
    KT_ASSERT(strncmp(text, "frame,time_s,markers_used,rms_m,max_m,worst_marker,converged\n", 61) == 0);
    size_t rows = 0;
    double rms_sum = 0.0, rms_max = 0.0, max_max = 0.0;
    const char *p = strchr(text, '\n') + 1;
    while (*p) {
        size_t frame = 0, used = 0;
        double time = 0.0, rms = NAN, mx = NAN;
        int consumed = 0;
        KT_ASSERT(sscanf(p, "%zu,%lf,%zu,%lf,%lf,%n", &frame, &time, &used, &rms, &mx, &consumed) == 5);
        KT_ASSERT(frame == rows && used == 41);
        KT_ASSERT_NEAR(time, (double)frame / 60.0, 1e-6);
        KT_ASSERT(isfinite(rms) && rms > 0.0 && mx >= rms);
        rms_sum += rms;
        rms_max = fmax(rms_max, rms);
        max_max = fmax(max_max, mx);
        ++rows;
        const char *nl = strchr(p, '\n');
        KT_ASSERT(nl != NULL);
        p = nl + 1;
    }
    printf("report: %zu frames, RMS mean %.1f mm (< %.0f), max %.1f mm (< %.0f), worst marker %.1f mm\n", rows,
           1e3 * rms_sum / (double)rows, 1e3 * OPENSIM_UNCALIBRATED_RMS_MEAN, 1e3 * rms_max,
           1e3 * OPENSIM_UNCALIBRATED_RMS_MAX, 1e3 * max_max);
    KT_ASSERT(rows == t->frame_count);
    KT_ASSERT(rms_sum / (double)rows < OPENSIM_UNCALIBRATED_RMS_MEAN);
    KT_ASSERT(rms_max < OPENSIM_UNCALIBRATED_RMS_MAX);
    free(text);
    kt_motion_destroy(m);
    kt_trc_info_release(&info);
    kt_marker_tracks_destroy(t);
}

/* The mean of the report's rms_m column; -1 when unreadable. */
static double report_rms_mean(const char *csv)
{
    char *text = NULL;
    size_t size = 0, rows = 0;
    if (kt_file_read_all(csv, &text, &size) != KT_OK)
        return -1.0;
    double sum = 0.0;
    const char *p = strchr(text, '\n');
    while (p && p[1]) {
        size_t frame = 0, used = 0;
        double time = 0.0, rms = NAN;
        if (sscanf(p + 1, "%zu,%lf,%zu,%lf,", &frame, &time, &used, &rms) == 4 && isfinite(rms))
            sum += rms, ++rows;
        p = strchr(p + 1, '\n');
    }
    free(text);
    return rows ? sum / (double)rows : -1.0;
}

/* --calibrate (default window: 40 frames over the walk) then the solve on the calibrated
 * actor: a lower per-frame RMS than the template's, and the calibrated markerset saved. */
KT_TEST(calibrate_lowers_rms)
{
    const char *dir = kt_run_scratch("solve");
    char args[4096], bvh[600], csv0[600], csv1[600], msout[600];
    snprintf(bvh, sizeof bvh, "%s/cal.bvh", dir);
    snprintf(csv0, sizeof csv0, "%s/plain.csv", dir);
    snprintf(csv1, sizeof csv1, "%s/cal.csv", dir);
    snprintf(msout, sizeof msout, "%s/cal_markerset.json", dir);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --frame opensim --height 1.8 --report '%s' -o '%s'", TRC,
             GAIT_MARKERSET, csv0, bvh);
    KT_ASSERT_MSG(kt_run(args) == 0, "%s", kt_run_out);
    snprintf(args, sizeof args,
             "solve '%s' --markerset '%s' --frame opensim --height 1.8 --calibrate --save-markerset '%s' "
             "--report '%s' -o '%s'",
             TRC, GAIT_MARKERSET, msout, csv1, bvh);
    KT_ASSERT_MSG(kt_run(args) == 0, "%s", kt_run_out);
    const double plain = report_rms_mean(csv0), cal = report_rms_mean(csv1);
    printf("RMS mean: template %.1f mm, calibrated %.1f mm\n", 1e3 * plain, 1e3 * cal);
    KT_ASSERT(plain > 0.0 && cal > 0.0);
    KT_ASSERT(cal < plain);
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(kt_markerset_read(msout, &ms));
    KT_ASSERT(ms->marker_count > 0);
    kt_markerset_destroy(ms);
}

KT_TEST(mismatched_markerset_and_usage_errors)
{
    const char *dir = kt_run_scratch("solve");
    char args[4096], bvh[600], ms[600];
    snprintf(bvh, sizeof bvh, "%s/keep.bvh", dir);
    static const char keep[] = "an existing output\n";
    KT_ASSERT_OK(kt_file_write_atomic(bvh, keep, sizeof keep - 1));
    /* A valid markerset whose markers are not in the TRC. */
    snprintf(ms, sizeof ms, "%s/other.json", dir);
    static const char other[] =
        "{\"family\": \"tag36h11\", \"tag_size\": 0.05, \"tags\": [],\n"
        " \"markers\": [{\"name\": \"Nowhere\", \"bone\": \"hips\", \"offset\": [0, 0, 0]}]}\n";
    KT_ASSERT_OK(kt_file_write_atomic(ms, other, sizeof other - 1));
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --frame opensim -o '%s'", TRC, ms, bvh);
    const int rc = kt_run(args);
    KT_ASSERT_MSG(rc == 3, "exit %d: %s", rc, kt_run_out);
    KT_ASSERT(strstr(kt_run_out, "names no marker") != NULL);
    KT_ASSERT(strstr(kt_run_out, "other.json") != NULL);
    /* A missing input: exit 1. */
    snprintf(args, sizeof args, "solve '%s/none.trc' --markerset '%s' -o '%s'", dir, GAIT_MARKERSET, bvh);
    KT_ASSERT(kt_run(args) == 1);
    KT_ASSERT(strstr(kt_run_out, "none.trc") != NULL);
    /* Usage errors: exit 2. */
    snprintf(args, sizeof args, "solve '%s' -o '%s'", TRC, bvh);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --frame yup -o '%s'", TRC, GAIT_MARKERSET, bvh);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' -o '%s/walk.trc'", TRC, GAIT_MARKERSET, dir);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --calibrate 5:2 -o '%s'", TRC, GAIT_MARKERSET, bvh);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "solve '%s' --markerset '%s' --save-markerset x.json -o '%s'", TRC, GAIT_MARKERSET,
             bvh);
    KT_ASSERT(kt_run(args) == 2);
    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(bvh, &text, &size));
    KT_ASSERT(size == sizeof keep - 1 && memcmp(text, keep, size) == 0);
    free(text);
}

KT_TEST_MAIN(opensim_walk_to_bvh_with_report, calibrate_lowers_rms, mismatched_markerset_and_usage_errors)
