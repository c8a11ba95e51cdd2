/* cli/cmd_solve.c: `kinetag solve`, the actor's motion from marker tracks (a kinetag tracks
 * sidecar, TRC or C3D) and a markerset through the actor stage (retarget/actor_run.h):
 * optionally calibrate the actor's segment lengths and marker placements on a window of
 * frames, then solve every frame by weighted least squares, and write the clip as BVH;
 * the stage's progress hook drives a per-frame progress bar. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "capture/markerset.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/file_kind.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"
#include "datasets/bvh.h"
#include "datasets/c3d.h"
#include "datasets/tracks_file.h"
#include "retarget/actor.h"
#include "retarget/actor_run.h"
#include "solver/humanoid.h"

static void kt__solve_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag solve [options] TRACKS|FILE.trc|FILE.c3d --markerset M.json -o ACTOR.bvh\n"
            "\n"
            "Solves the actor's pose at every frame from marker tracks: a kinetag tracks file\n"
            "(kinetag track), a TRC or a C3D file. Tracks bind to the markerset by tag id and by\n"
            "marker name (case-insensitive); each frame is an over-determined least-squares fit\n"
            "of the humanoid skeleton to the markers (robust to outliers), warm-started from the\n"
            "previous frame. With --calibrate, the actor's segment lengths and the markers'\n"
            "places on the bones are first estimated from a window of frames, then every frame\n"
            "is solved with them. Writes the clip as BVH (centimetres) atomically: a failed run\n"
            "leaves an existing output untouched.\n"
            "\n"
            "options:\n"
            "  --markerset FILE     the markerset (required; kinetag inspect shows one)\n"
            "  -o, --output FILE    the BVH to write (required)\n"
            "  --frame F            the input's axes: kinetag (default: Y up, the actor faces +Z),\n"
            "                       opensim (X forward, Y up, Z right: -90 deg about Y), or zup\n"
            "                       (Z up: -90 deg about X, (x, y, z) -> (x, z, -y))\n"
            "  --height H           the template actor's height in metres (default %.2f)\n"
            "  --calibrate[=WINDOW] calibrate the actor first; WINDOW is N (N frames spread over\n"
            "                       the clip, default 40) or A:B (frames A to B-1, at most 40 of\n"
            "                       them, evenly spaced). Also written as --calibrate WINDOW.\n"
            "  --save-markerset F   with --calibrate: write the calibrated markerset to F\n"
            "  --robust R           cauchy (default), huber or none\n"
            "  --sigma S            marker position noise in metres (default 0.01)\n"
            "  --scale S            BVH units: metres per file unit (default 0.01, centimetres)\n"
            "  --report FILE        a CSV line per frame: frame, time, markers used, RMS and max\n"
            "                       marker error in metres, the worst marker, converged\n"
            "  -q, --quiet          print errors only\n"
            "  -v, --verbose        print more\n"
            "  -h, --help           show this help\n"
            "\n"
            "examples:\n"
            "  kinetag solve walk.tracks --markerset markerset.json -o walk.bvh\n"
            "  kinetag solve subject01_walk1.trc --markerset data/markersets/opensim_gait.json \\\n"
            "      --frame opensim --height 1.8 --calibrate --report walk.csv -o walk.bvh\n",
            KT_HUMANOID_DEFAULT_HEIGHT);
}

#define KT__WINDOW_MAX 40

/* "" (default), "N" or "A:B". Returns 1 on success. */
static int kt__parse_window(const char *s, size_t frame_count, size_t *max_frames, size_t **frames, size_t *count)
{
    *max_frames = 0;
    *frames = NULL;
    *count = 0;
    if (!*s)
        return 1;
    char *end = NULL;
    if (!isdigit((unsigned char)s[0]))
        return 0;
    unsigned long a = strtoul(s, &end, 10);
    if (*end == '\0') {
        if (a < 2 || a > 100000)
            return 0;
        *max_frames = a;
        return 1;
    }
    if (*end != ':' || !isdigit((unsigned char)end[1]))
        return 0;
    const char *q = end + 1;
    unsigned long b = strtoul(q, &end, 10);
    if (*end || b <= a + 1 || b > frame_count)
        return 0;
    const size_t span = b - a, n = span < KT__WINDOW_MAX ? span : KT__WINDOW_MAX;
    size_t *w = malloc(n * sizeof *w);
    if (!w)
        return 0;
    for (size_t i = 0; i < n; ++i)
        w[i] = a + (n > 1 ? i * (span - 1) / (n - 1) : 0);
    *frames = w;
    *count = n;
    return 1;
}

/* Turns "--calibrate" (alone or followed by a window) into "--calibrate=WINDOW" so the
 * shared parser, which has no optional values, reads it as a string option. The copies
 * are owned by `store` (argc entries). */
static void kt__rewrite_calibrate(int *argc, char **argv, char **store)
{
    int w = 1;
    for (int i = 1; i < *argc; ++i) {
        if (strcmp(argv[i], "--") == 0) {
            for (; i < *argc; ++i)
                argv[w++] = argv[i];
            break;
        }
        if (strcmp(argv[i], "--calibrate") != 0) {
            argv[w++] = argv[i];
            continue;
        }
        const char *v = "";
        if (i + 1 < *argc && argv[i + 1][0] && strspn(argv[i + 1], "0123456789:") == strlen(argv[i + 1]))
            v = argv[++i];
        size_t len = strlen("--calibrate=") + strlen(v) + 1;
        store[i] = malloc(len);
        if (!store[i])
            continue; /* dropped: a later usage check reports nothing calibrated */
        snprintf(store[i], len, "--calibrate=%s", v);
        argv[w++] = store[i];
    }
    *argc = w;
}

static void kt__free_store(char **store, int argc)
{
    if (!store)
        return;
    for (int i = 0; i < argc; ++i)
        free(store[i]);
    free(store);
}

static kt_status kt__read_tracks(const char *path, kt_marker_tracks **out)
{
    if (kt_file_kind_of(path) == KT_FILE_C3D)
        return kt_c3d_read(path, NULL, out, NULL);
    return kt_tracks_read(path, out);
}

static kt_status kt__write_report(const char *path, const kt_marker_tracks *t, const kt_actor_frame_report *rep,
                                  size_t min_markers)
{
    kt_atomic_file *af = NULL;
    kt_status st = kt_atomic_file_open(path, &af);
    if (st != KT_OK)
        return st;
    FILE *f = kt_atomic_file_stream(af);
    fprintf(f, "frame,time_s,markers_used,rms_m,max_m,worst_marker,converged\n");
    for (size_t i = 0; i < t->frame_count; ++i) {
        const kt_actor_frame_report *r = &rep[i];
        fprintf(f, "%zu,%.6f,%zu,", i, t->start_time + (double)i / t->frame_rate, r->used);
        if (r->used >= min_markers)
            fprintf(f, "%.6f,%.6f,%s,%d\n", r->marker_rms, r->marker_max, r->worst_name, r->converged);
        else
            fprintf(f, ",,,0\n"); /* not solved: too few markers */
    }
    return kt_atomic_file_commit(af);
}

/* The per-frame progress bar, begun at the first frame the stage reports. */
typedef struct kt__solve_progress {
    kt_progress bar;
    int begun;
} kt__solve_progress;

static void kt__on_frame(void *user, size_t done, size_t total)
{
    kt__solve_progress *p = user;
    if (!p->begun) {
        kt_progress_begin(&p->bar, "solve", total);
        p->begun = 1;
    }
    kt_progress_update(&p->bar, done);
}

int kt_cmd_solve(int argc, char **argv)
{
    const char *ms_path = NULL, *out = NULL, *frame_s = NULL, *calib_s = NULL, *save_ms = NULL, *robust_s = NULL,
               *report_path = NULL;
    double height = 0.0, sigma = 0.0, scale = 0.0;
    const kt_arg_option options[] = {
        {0, "markerset", KT_ARG_STRING, &ms_path}, {'o', "output", KT_ARG_STRING, &out},
        {0, "frame", KT_ARG_STRING, &frame_s},     {0, "height", KT_ARG_DOUBLE, &height},
        {0, "calibrate", KT_ARG_STRING, &calib_s}, {0, "save-markerset", KT_ARG_STRING, &save_ms},
        {0, "robust", KT_ARG_STRING, &robust_s},   {0, "sigma", KT_ARG_DOUBLE, &sigma},
        {0, "scale", KT_ARG_DOUBLE, &scale},       {0, "report", KT_ARG_STRING, &report_path},
    };
    const kt_arg_spec spec = {"solve", options, sizeof options / sizeof options[0], 1, 1, kt__solve_help};
    char **args = calloc((size_t)argc + 1, sizeof *args), **store = calloc((size_t)argc + 1, sizeof *store);
    const char **pos = NULL;
    int rc = -1;
    if (!args || !store)
        rc = KT_EXIT_FAILURE;
    size_t npos = 0;
    int nargs = argc;
    if (rc < 0) {
        memcpy(args, argv, (size_t)argc * sizeof *args);
        kt__rewrite_calibrate(&nargs, args, store);
        rc = kt_args_parse(&spec, nargs, args, &pos, &npos);
    }
    const char *in = rc < 0 ? pos[0] : NULL;
    kt_xform world_from_file = kt_xform_identity();
    kt_actor_solve_options so;
    memset(&so, 0, sizeof so);
    if (rc < 0) {
        if (!ms_path)
            rc = kt_cli_usage_error("solve", "no markerset: give --markerset M.json");
        else if (!out)
            rc = kt_cli_usage_error("solve", "no output: give -o ACTOR.bvh");
        else if (kt_file_kind_of(out) != KT_FILE_BVH)
            rc = kt_cli_usage_error("solve", "%s: the actor is written as BVH, expected a .bvh name", out);
        else if (kt_file_kind_of(in) == KT_FILE_BVH || kt_file_kind_of(in) == KT_FILE_JSON)
            rc = kt_cli_usage_error("solve", "%s: expected marker tracks (a tracks file, .trc or .c3d)", in);
        else if (!strcmp(in, out) || !strcmp(ms_path, out) || (report_path && !strcmp(report_path, out)) ||
                 (save_ms && (!strcmp(save_ms, out) || !strcmp(save_ms, in) || !strcmp(save_ms, ms_path))))
            rc = kt_cli_usage_error("solve", "an output would overwrite an input or another output");
        else if (height != 0.0 && !(height >= 0.5 && height <= 3.0))
            rc = kt_cli_usage_error("solve", "--height %g: expected a person's height in metres (0.5..3)", height);
        else if (sigma < 0.0 || sigma > 1.0)
            rc = kt_cli_usage_error("solve", "--sigma %g: expected a marker noise in metres, in (0, 1]", sigma);
        else if (scale < 0.0 || scale > 1e3)
            rc = kt_cli_usage_error("solve", "--scale %g: expected metres per BVH unit in (0, 1000]", scale);
        else if (save_ms && !calib_s)
            rc = kt_cli_usage_error("solve", "--save-markerset needs --calibrate");
        else if ((rc = kt_cli_check_output("solve", out)) < 0 && (rc = kt_cli_check_output("solve", report_path)) < 0)
            rc = kt_cli_check_output("solve", save_ms);
    }
    if (rc < 0 && frame_s) {
        if (!strcasecmp(frame_s, "opensim"))
            world_from_file = kt_actor_opensim_to_kinetag();
        else if (!strcasecmp(frame_s, "zup"))
            world_from_file.q = kt_quat_from_axis_angle((kt_vec3){1.0, 0.0, 0.0}, -0.5 * KT_PI);
        else if (strcasecmp(frame_s, "kinetag") != 0)
            rc = kt_cli_usage_error("solve", "--frame %s: expected kinetag, opensim or zup", frame_s);
    }
    if (rc < 0 && robust_s) {
        if (!strcasecmp(robust_s, "cauchy"))
            so.robust = KT_ACTOR_ROBUST_CAUCHY;
        else if (!strcasecmp(robust_s, "huber"))
            so.robust = KT_ACTOR_ROBUST_HUBER;
        else if (!strcasecmp(robust_s, "none"))
            so.robust = KT_ACTOR_ROBUST_NONE;
        else
            rc = kt_cli_usage_error("solve", "--robust %s: expected cauchy, huber or none", robust_s);
    }
    so.position_sigma = sigma;
    const size_t min_markers = 3; /* actor_solve.h's default, as so.min_markers is 0 */
    free(args);
    free(pos);
    if (rc >= 0) {
        kt__free_store(store, argc);
        return rc;
    }

    const double h = height > 0.0 ? height : KT_HUMANOID_DEFAULT_HEIGHT;
    kt_marker_tracks *t = NULL;
    kt_markerset *ms = NULL;
    kt_actor_result r;
    memset(&r, 0, sizeof r);
    size_t *window = NULL, window_count = 0, max_frames = 0;
    kt_status st = kt__read_tracks(in, &t);
    if (st == KT_OK) {
        KT_LOG_INFO("read %s: %zu markers, %zu frames at %g Hz", in, t->marker_count, t->frame_count, t->frame_rate);
        if (t->frame_count == 0)
            st = kt_fail(KT_ERR_INVALID_ARG, "%s: no frames to solve", in);
    }
    if (st == KT_OK)
        st = kt_markerset_read(ms_path, &ms);
    if (st == KT_OK && calib_s && !kt__parse_window(calib_s, t->frame_count, &max_frames, &window, &window_count)) {
        rc = kt_cli_usage_error("solve", "--calibrate %s: expected N (2 or more frames) or A:B (frames A..B-1, "
                                         "B <= %zu)", calib_s, t->frame_count);
        kt_marker_tracks_destroy(t);
        kt_markerset_destroy(ms);
        kt__free_store(store, argc);
        return rc;
    }
    /* --frame's rotations are the command's own (zup here is -90 deg about X, not
     * actor_axes.h's Z_UP), so the tracks turn here and the stage sees kinetag's frame. */
    if (st == KT_OK)
        kt_actor_tracks_transform(t, world_from_file);
    kt__solve_progress progress;
    memset(&progress, 0, sizeof progress);
    if (st == KT_OK) {
        kt_actor_run_options ro;
        memset(&ro, 0, sizeof ro);
        ro.axes = KT_ACTOR_AXES_KINETAG;
        ro.no_calibration = calib_s == NULL;
        ro.calibrate.frames = window;
        ro.calibrate.frame_count = window_count;
        ro.calibrate.max_frames = max_frames;
        ro.calibrate.height = h;
        ro.calibrate.position_sigma = sigma;
        ro.solve = so;
        ro.solve.progress = kt__on_frame;
        ro.solve.progress_user = &progress;
        if (calib_s)
            KT_LOG_INFO("calibrating the actor on %zu frames", window ? window_count : max_frames ? max_frames : 40);
        st = kt_actor_run(t, ms, &ro, &r);
        if (progress.begun)
            kt_progress_end(&progress.bar);
        /* Nothing binds: the markerset and the tracks are each fine but do not belong
         * together, invalid input data (exit 3). */
        if (st == KT_ERR_NOT_FOUND)
            st = kt_fail(KT_ERR_INVALID_ARG, "%s names no marker or tag of %s: %s", ms_path, in, kt_status_detail());
    }
    if (st == KT_OK && r.calibrated) {
        const kt_actor_calibration *cr = &r.calibration;
        KT_LOG_INFO("calibrated on %zu frames (%zu observations, %d iterations, %.1f s): marker RMS %.1f -> %.1f mm, "
                    "max %.1f -> %.1f mm",
                    cr->frames, cr->observations, cr->iterations, cr->seconds, 1e3 * cr->rms_before,
                    1e3 * cr->rms_after, 1e3 * cr->max_before, 1e3 * cr->max_after);
    }
    if (st == KT_OK) {
        const kt_actor_solve_summary *sum = &r.summary;
        KT_LOG_INFO("bound %zu markers; %zu markerset entries have no track, %zu tracks are not in the markerset",
                    r.binding->count, r.binding->unmatched_set, r.binding->unmatched_tracks);
        KT_LOG_INFO("solved %zu of %zu frames (%zu converged): marker RMS mean %.1f mm, max %.1f mm; worst "
                    "marker %.1f mm (%s, frame %zu)",
                    sum->solved, sum->frames, sum->converged, 1e3 * sum->rms_mean, 1e3 * sum->rms_max,
                    1e3 * sum->marker_max, sum->worst_name, sum->worst_frame);
        if (sum->solved < sum->frames)
            KT_LOG_WARN("%zu frames had fewer than %zu markers and keep the previous pose", sum->frames - sum->solved,
                        min_markers);
        kt_bvh_options bo = {scale, 0, KT_EULER_ZXY};
        st = kt_bvh_write(out, r.motion, &bo);
        if (st == KT_OK)
            KT_LOG_INFO("wrote %s", out);
    }
    if (st == KT_OK && report_path && (st = kt__write_report(report_path, t, r.reports, min_markers)) == KT_OK)
        KT_LOG_INFO("wrote %s", report_path);
    if (st == KT_OK && save_ms && (st = kt_markerset_write(r.markerset, save_ms)) == KT_OK)
        KT_LOG_INFO("wrote %s", save_ms);
    free(window);
    kt_actor_result_release(&r);
    kt_markerset_destroy(ms);
    kt_marker_tracks_destroy(t);
    rc = st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("solve", st);
    kt__free_store(store, argc); /* after the last use of calib_s, which points into it */
    return rc;
}
