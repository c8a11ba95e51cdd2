/* cli/cmd_demo.c: `kinetag demo`, the main job until the capture pipeline exists: the
 * built-in humanoid keeps both feet planted (hard constraints, the lecture's KKT system)
 * while its right hand reaches a sequence of targets (soft, over-determined LSQ), its
 * head stays level and every joint is pulled gently toward the rest pose (the
 * lecture's natural-pose term). Each key is approached over a number of frames,
 * warm-started from the previous frame with a temporal prior, as a capture would be. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli/cli.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "solver/ik.h"

#define KT__DEMO_FRAMES_PER_KEY 30

typedef struct kt__demo_key {
    const char *label;
    kt_vec3 hand; /* right-hand target, world metres (the humanoid faces +Z, its right is -X) */
} kt__demo_key;

static const kt__demo_key kt__keys[] = {
    {"in front of the chest", {-0.25, 1.25, 0.45}},
    {"high, in front", {-0.10, 1.60, 0.40}},
    {"across the body", {0.15, 1.10, 0.35}},
    {"low, to the side", {-0.55, 0.85, 0.15}},
    {"overhead", {-0.20, 2.05, 0.05}},
    {"out of reach (2 m to the side)", {-2.50, 1.30, 0.50}},
    {"back beside the hip", {-0.30, 0.95, 0.00}},
};
#define KT__KEY_COUNT (sizeof kt__keys / sizeof kt__keys[0])

enum { KT__T_LEFT_FOOT, KT__T_RIGHT_FOOT, KT__T_HAND, KT__T_HEAD, KT__T_COUNT };

static void kt__demo_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag demo [-o DIR] [-q] [-v]\n"
            "\n"
            "Solves the built-in humanoid (22 joints, 57 DoF) reaching a sequence of targets with\n"
            "its right hand while both feet stay planted (hard constraints) and the head stays\n"
            "level, and prints the errors of every key. One key is out of reach on purpose: the\n"
            "solver returns the closest pose and flags it.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR  also write DIR/demo_frames.csv (one row per solved frame)\n"
            "  -q, --quiet       print errors only\n"
            "  -v, --verbose     print more\n"
            "  -h, --help        show this help\n"
            "\n"
            "example:\n"
            "  kinetag demo -o demo-out\n");
}

static double kt__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double kt__smoothstep(double t) { return t * t * (3.0 - 2.0 * t); }

static int kt__cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

typedef struct kt__demo_run {
    kt_skeleton *skel;
    kt_ik_workspace *ws;
    double *params, *prior;
    kt_xform *world;
    double *frame_us;
    kt_atomic_file *csv;
} kt__demo_run;

static void kt__demo_free(kt__demo_run *r)
{
    if (r->csv)
        kt_atomic_file_abort(r->csv);
    kt_ik_workspace_destroy(r->ws);
    kt_skeleton_destroy(r->skel);
    free(r->params);
    free(r->prior);
    free(r->world);
    free(r->frame_us);
}

static kt_status kt__demo_solve(kt__demo_run *r, FILE *csv)
{
    kt_status st = kt_humanoid_create(&r->skel);
    if (st != KT_OK)
        return st;
    const kt_skeleton *skel = r->skel;
    size_t frames = KT__KEY_COUNT * KT__DEMO_FRAMES_PER_KEY;
    r->params = calloc(skel->param_count, sizeof *r->params);
    r->prior = calloc(skel->param_count, sizeof *r->prior);
    r->world = calloc(skel->joint_count, sizeof *r->world);
    r->frame_us = calloc(frames, sizeof *r->frame_us);
    if (!r->params || !r->prior || !r->world || !r->frame_us)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "demo: out of memory");
    if ((st = kt_ik_workspace_create(skel, &r->ws)) != KT_OK)
        return st;

    kt_skeleton_rest_pose(skel, r->params);
    kt_skeleton_rest_pose(skel, r->prior);
    kt_fk_run(skel, r->params, r->world);
    const size_t hand = KT_HUMANOID_RIGHT_HAND;
    const kt_xform hand_tip = kt_xform_make(kt_vec3_make(-0.08, 0.0, 0.0), kt_quat_identity());
    kt_vec3 hand_start = kt_fk_attached(r->world, hand, hand_tip).t;

    kt_ik_target targets[KT__T_COUNT];
    targets[KT__T_LEFT_FOOT] = kt_ik_target_pose(KT_HUMANOID_LEFT_FOOT, r->world[KT_HUMANOID_LEFT_FOOT], 1);
    targets[KT__T_RIGHT_FOOT] = kt_ik_target_pose(KT_HUMANOID_RIGHT_FOOT, r->world[KT_HUMANOID_RIGHT_FOOT], 1);
    targets[KT__T_HAND] = kt_ik_target_pose(hand, kt_xform_make(hand_start, kt_quat_identity()), 0);
    targets[KT__T_HAND].flags = KT_IK_POSITION;
    targets[KT__T_HAND].local = hand_tip;
    /* The reach dominates the gentle natural-pose and prior pulls, which then cost the
     * hand only micrometres where the target is reachable. */
    targets[KT__T_HAND].position_weight = 100.0;
    targets[KT__T_HEAD] = kt_ik_target_pose(KT_HUMANOID_HEAD, r->world[KT_HUMANOID_HEAD], 0);
    targets[KT__T_HEAD].flags = KT_IK_ORIENTATION;
    targets[KT__T_HEAD].orientation_weight = 0.05;

    kt_ik_report rep;
    kt_ik_job job;
    memset(&job, 0, sizeof job);
    job.skel = skel;
    job.targets = targets;
    job.target_count = KT__T_COUNT;
    job.natural_weight = 1e-3;
    job.prior_pose = r->prior;
    job.prior_weight = 1e-4;
    job.ws = r->ws;
    job.params = r->params;
    job.report = &rep;
    if ((st = kt_ik_job_validate(&job)) != KT_OK)
        return st;

    if (csv)
        /* No timings in the file: the same run gives the same bytes (the console shows them). */
        fprintf(csv, "frame,key,target_x,target_y,target_z,hand_error_m,feet_violation_m,iterations,converged\n");
    KT_LOG_INFO("kinetag demo: humanoid with %zu joints and %zu DoF; feet planted (hard), right hand reaching "
                "%zu keys (soft), %d frames each",
                skel->joint_count, skel->dof_count, KT__KEY_COUNT, KT__DEMO_FRAMES_PER_KEY);
    KT_LOG_INFO("%-3s %-32s %8s %8s %8s %12s %12s %6s %8s", "key", "target", "x", "y", "z", "hand err mm",
                "feet err mm", "iters", "us/frame");

    kt_progress bar;
    kt_progress_begin(&bar, "solving", frames);
    kt_vec3 from = hand_start;
    double worst_feet = 0.0;
    size_t frame = 0, unreached = 0;
    for (size_t k = 0; k < KT__KEY_COUNT; ++k) {
        int iterations = 0;
        double key_us = 0.0;
        for (int f = 1; f <= KT__DEMO_FRAMES_PER_KEY; ++f, ++frame) {
            double s = kt__smoothstep((double)f / KT__DEMO_FRAMES_PER_KEY);
            targets[KT__T_HAND].position = kt_vec3_lerp(from, kt__keys[k].hand, s);
            memcpy(r->prior, r->params, skel->param_count * sizeof *r->params);
            double t0 = kt__now();
            if ((st = kt_ik_job_run(&job)) != KT_OK) {
                kt_progress_end(&bar);
                return st;
            }
            r->frame_us[frame] = 1e6 * (kt__now() - t0);
            key_us += r->frame_us[frame];
            iterations += rep.iterations;
            if (rep.hard_violation > worst_feet)
                worst_feet = rep.hard_violation;
            kt_fk_run(skel, r->params, r->world);
            double err = kt_vec3_norm(
                kt_vec3_sub(kt_fk_attached(r->world, hand, hand_tip).t, targets[KT__T_HAND].position));
            if (csv)
                fprintf(csv, "%zu,%zu,%.6f,%.6f,%.6f,%.9g,%.9g,%d,%d\n", frame, k, targets[KT__T_HAND].position.x,
                        targets[KT__T_HAND].position.y, targets[KT__T_HAND].position.z, err, rep.hard_violation,
                        rep.iterations, rep.converged);
            kt_progress_update(&bar, frame + 1);
            if (f == KT__DEMO_FRAMES_PER_KEY) {
                int reached = err < 1e-3;
                unreached += !reached;
                KT_LOG_INFO("%-3zu %-32s %8.3f %8.3f %8.3f %12.4f %12.2e %6.1f %8.1f%s", k + 1, kt__keys[k].label,
                            kt__keys[k].hand.x, kt__keys[k].hand.y, kt__keys[k].hand.z, 1e3 * err,
                            1e3 * rep.hard_violation, (double)iterations / KT__DEMO_FRAMES_PER_KEY,
                            key_us / KT__DEMO_FRAMES_PER_KEY, reached ? "" : "  unreachable: closest pose");
            }
        }
        from = kt__keys[k].hand;
    }
    kt_progress_end(&bar);

    qsort(r->frame_us, frames, sizeof *r->frame_us, kt__cmp_double);
    KT_LOG_INFO("solved %zu frames: median %.1f us, p99 %.1f us per frame; feet held to %.2e mm; %zu of %zu keys "
                "out of reach (flagged)",
                frames, r->frame_us[frames / 2], r->frame_us[(frames * 99) / 100], 1e3 * worst_feet, unreached,
                KT__KEY_COUNT);
    return KT_OK;
}

int kt_cmd_demo(int argc, char **argv)
{
    const char *out_dir = NULL;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            kt__demo_help(stdout);
            return KT_EXIT_OK;
        } else if (kt_cli_common_flag(a)) {
            continue;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            if (i + 1 >= argc)
                return kt_cli_usage_error("demo", "%s needs a folder", a);
            out_dir = argv[++i];
        } else {
            return kt_cli_usage_error("demo", "unknown argument '%s'", a);
        }
    }

    kt__demo_run run;
    memset(&run, 0, sizeof run);
    kt_status st = KT_OK;
    char csv_path[4096];
    if (out_dir) {
        if (mkdir(out_dir, 0777) != 0) {
            const int err = errno;
            struct stat sb;
            if (stat(out_dir, &sb) == 0 && !S_ISDIR(sb.st_mode))
                return kt_cli_report_failure(
                    "demo", kt_fail(KT_ERR_IO, "-o %s: is not a folder (a file of that name exists), expected a "
                                               "folder to write demo_frames.csv into", out_dir));
            if (err != EEXIST)
                return kt_cli_report_failure(
                    "demo", kt_fail(KT_ERR_IO, "cannot create output folder '%s': %s", out_dir,
                                    err == ENOTDIR ? "a part of its path is not a folder" : strerror(err)));
        }
        snprintf(csv_path, sizeof csv_path, "%s/demo_frames.csv", out_dir);
        st = kt_atomic_file_open(csv_path, &run.csv);
    }
    if (st == KT_OK)
        st = kt__demo_solve(&run, run.csv ? kt_atomic_file_stream(run.csv) : NULL);
    if (st == KT_OK && run.csv) {
        kt_atomic_file *csv = run.csv;
        run.csv = NULL;
        if ((st = kt_atomic_file_commit(csv)) == KT_OK)
            KT_LOG_INFO("wrote %s", csv_path);
    }
    kt__demo_free(&run);
    return st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("demo", st);
}
