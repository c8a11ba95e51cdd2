/* cli/cmd_calibrate.c: `kinetag calibrate`, a camera's intrinsics and lens distortion from
 * images or a video of a chessboard or an AprilGrid (capture/calibrate_run.h: detection,
 * view selection, Zhang's calibration with outlier-view rejection), written as camera.json
 * (capture/camera.h). The camera file and the optional per-frame report are written only
 * after the calibration succeeded, each atomically. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "capture/calibrate_run.h"
#include "capture/camera.h"
#include "capture/video.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/file_kind.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "core/progress.h"

static void kt__calibrate_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag calibrate --board SPEC -o camera.json [options] IMAGE...\n"
            "       kinetag calibrate --board SPEC -o camera.json [options] VIDEO\n"
            "\n"
            "Calibrates a camera (focal lengths, principal point, lens distortion) from pictures\n"
            "of a calibration board: 10 to 40 views, the board filling different parts of the\n"
            "image and tilted in different directions. Inputs ending in .avi .mp4 .mkv .mov .m4v\n"
            ".webm are videos (every --frame-step-th frame is examined), the rest images. When\n"
            "there are more usable views than --max-views (and always for a video) the sharpest,\n"
            "most varied views covering the image are chosen. Views whose reprojection error is\n"
            "far above the median are dropped and the fit redone.\n"
            "\n"
            "Board specs:\n"
            "  chessboard:COLSxROWS:SQUARE          inner corners (a 10x7-square board is 9x6),\n"
            "                                       square edge in metres\n"
            "  aprilgrid:COLSxROWS:TAGSIZE:SPACING[:FIRST_ID]\n"
            "                                       Kalibr's AprilGrid (kinetag tags --board ...)\n"
            "\n"
            "Writes camera.json (image size, fx fy cx cy, distortion, RMS reprojection error in\n"
            "px) atomically: a failed run leaves an existing camera.json untouched.\n"
            "\n"
            "options:\n"
            "  --board SPEC          the board (required)\n"
            "  -o, --output FILE     the camera file to write (required, .json)\n"
            "  --model 5|8           distortion coefficients: 5 (k1 k2 p1 p2 k3, default) or 8\n"
            "                        (rational model, for wide-angle lenses)\n"
            "  --max-views N         views used at most (default 40)\n"
            "  --frame-step N        videos: examine every N-th frame (default 1)\n"
            "  --outlier-factor F    drop views with RMS > F x median RMS (default 3; < 0: never)\n"
            "  --subpix N            AprilGrid: refine tag corners with an N px half-window\n"
            "                        (default off)\n"
            "  --fix-aspect          fx = fy\n"
            "  --fix-principal-point cx, cy at the image centre\n"
            "  --zero-tangent        no tangential distortion (p1 = p2 = 0)\n"
            "  --report FILE         a CSV line per examined frame: input, frame, points found,\n"
            "                        sharpness, tilt, new coverage cells, view RMS, fate\n"
            "  -q, --quiet           print errors only\n"
            "  -v, --verbose         print more\n"
            "  -h, --help            show this help\n"
            "\n"
            "examples:\n"
            "  kinetag calibrate --board chessboard:9x6:0.025 -o camera.json left*.jpg\n"
            "  kinetag calibrate --board aprilgrid:6x6:0.04:0.3 --max-views 30 -o camera.json board.mp4\n");
}

static int kt__same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* Quotes a field for CSV when it holds a comma, quote or line break (RFC 4180). */
static void kt__csv_field(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; ++s) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static kt_status kt__write_report(const char *path, const kt_calibrate_report *rep, const char *const *inputs)
{
    kt_atomic_file *af = NULL;
    kt_status st = kt_atomic_file_open(path, &af);
    if (st != KT_OK)
        return st;
    FILE *f = kt_atomic_file_stream(af);
    fprintf(f, "input,frame,points,sharpness,tilt_deg,new_cells,rms_px,fate\n");
    for (size_t i = 0; i < rep->frame_count; ++i) {
        const kt_calib_frame *fr = &rep->frames[i];
        kt__csv_field(f, inputs[fr->input]);
        fprintf(f, ",%zu,%zu,%.6g,%.4f,%zu,", fr->frame, fr->points, fr->sharpness, fr->tilt * 180.0 / KT_PI,
                fr->new_cells);
        if (fr->fate == KT_FRAME_SELECTED || fr->fate == KT_FRAME_REJECTED)
            fprintf(f, "%.6f", fr->rms);
        fputc(',', f);
        kt__csv_field(f, kt_calib_frame_fate_name(fr->fate));
        fputc('\n', f);
    }
    return kt_atomic_file_commit(af);
}

/* Frames to examine, for the progress bar: 1 per image, a video's frame count (0 when
 * any count is unknown: the bar then shows the count and rate only). */
static size_t kt__work_total(const char *const *inputs, size_t count)
{
    size_t total = 0;
    for (size_t i = 0; i < count; ++i) {
        if (kt_file_kind_of(inputs[i]) != KT_FILE_VIDEO &&
            !(strlen(inputs[i]) > 4 && strcasecmp(inputs[i] + strlen(inputs[i]) - 4, ".m4v") == 0)) {
            ++total;
            continue;
        }
        kt_video_reader *r = NULL;
        if (kt_video_open(inputs[i], &r) != KT_OK)
            return 0; /* kt_calibrate_run reports the error */
        const size_t n = kt_video_reader_info(r).frame_count;
        kt_video_close(r);
        if (n == 0)
            return 0;
        total += n;
    }
    return total;
}

int kt_cmd_calibrate(int argc, char **argv)
{
    const char *board = NULL, *out = NULL, *report_path = NULL;
    long model = 5, max_views = 0, frame_step = 0, subpix = 0;
    double outlier = 0.0;
    int fix_aspect = 0, fix_pp = 0, zero_tangent = 0;
    const kt_arg_option options[] = {
        {0, "board", KT_ARG_STRING, &board},
        {'o', "output", KT_ARG_STRING, &out},
        {0, "model", KT_ARG_INT, &model},
        {0, "max-views", KT_ARG_INT, &max_views},
        {0, "frame-step", KT_ARG_INT, &frame_step},
        {0, "outlier-factor", KT_ARG_DOUBLE, &outlier},
        {0, "subpix", KT_ARG_INT, &subpix},
        {0, "fix-aspect", KT_ARG_FLAG, &fix_aspect},
        {0, "fix-principal-point", KT_ARG_FLAG, &fix_pp},
        {0, "zero-tangent", KT_ARG_FLAG, &zero_tangent},
        {0, "report", KT_ARG_STRING, &report_path},
    };
    const kt_arg_spec spec = {"calibrate", options, sizeof options / sizeof options[0], 1, (size_t)-1,
                              kt__calibrate_help};
    const char **inputs = NULL;
    size_t n = 0;
    int rc = kt_args_parse(&spec, argc, argv, &inputs, &n);
    if (rc < 0) {
        kt_calib_board parsed;
        if (!board)
            rc = kt_cli_usage_error("calibrate", "no board: give --board chessboard:COLSxROWS:SQUARE or "
                                                 "--board aprilgrid:COLSxROWS:TAGSIZE:SPACING");
        else if (kt_calib_board_parse(board, &parsed) != KT_OK)
            rc = kt_cli_usage_error("calibrate", "--board %s: %s", board, kt_status_detail());
        else if (!out)
            rc = kt_cli_usage_error("calibrate", "no output: give -o camera.json");
        else if (kt_file_kind_of(out) != KT_FILE_JSON)
            rc = kt_cli_usage_error("calibrate", "%s: the camera is written as JSON, expected a .json name", out);
        else if (model != 5 && model != 8)
            rc = kt_cli_usage_error("calibrate", "--model %ld: expected 5 or 8 distortion coefficients", model);
        else if (max_views < 0 || (max_views > 0 && max_views < KT_CALIB_MIN_VIEWS) || max_views > 10000)
            rc = kt_cli_usage_error("calibrate", "--max-views %ld: expected %d..10000", max_views, KT_CALIB_MIN_VIEWS);
        else if (frame_step < 0 || subpix < 0 || subpix > 100)
            rc = kt_cli_usage_error("calibrate", "--frame-step and --subpix must be >= 0 (--subpix at most 100)");
        else if (report_path && (!strcmp(report_path, out) || kt__same_file(report_path, out)))
            rc = kt_cli_usage_error("calibrate", "--report %s: the report would overwrite the camera file", report_path);
        for (size_t i = 0; rc < 0 && i < n; ++i)
            if (kt__same_file(inputs[i], out) || (report_path && kt__same_file(inputs[i], report_path)))
                rc = kt_cli_usage_error("calibrate", "%s: an output would overwrite this input", inputs[i]);
        if (rc < 0 && (rc = kt_cli_check_output("calibrate", out)) < 0)
            rc = kt_cli_check_output("calibrate", report_path);
    }
    if (rc >= 0) {
        free(inputs);
        return rc;
    }

    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = board;
    o.flags = (model == 8 ? KT_CALIB_RATIONAL_MODEL : 0u) | (fix_aspect ? KT_CALIB_FIX_ASPECT_RATIO : 0u) |
              (fix_pp ? KT_CALIB_FIX_PRINCIPAL_POINT : 0u) | (zero_tangent ? KT_CALIB_ZERO_TANGENT_DIST : 0u);
    o.outlier_factor = outlier;
    o.max_views = (size_t)max_views;
    o.frame_step = (size_t)frame_step;
    o.subpix_half_window = (int)subpix;
    kt_progress bar;
    kt_progress_begin(&bar, "calibrate", kt__work_total(inputs, n));
    o.progress = &bar;
    kt_camera cam;
    kt_calibrate_report rep;
    kt_status st = kt_calibrate_run(&o, inputs, n, &cam, &rep);
    kt_progress_end(&bar);
    if (st != KT_OK) {
        free(inputs);
        return kt_cli_report_failure("calibrate", st);
    }
    for (size_t i = 0; i < rep.frame_count; ++i) {
        const kt_calib_frame *fr = &rep.frames[i];
        if (fr->fate == KT_FRAME_SELECTED || fr->fate == KT_FRAME_REJECTED)
            KT_LOG_DEBUG("%s frame %zu: %zu points, RMS %.3f px, %s", inputs[fr->input], fr->frame, fr->points,
                         fr->rms, kt_calib_frame_fate_name(fr->fate));
        else
            KT_LOG_DEBUG("%s frame %zu: %s", inputs[fr->input], fr->frame, kt_calib_frame_fate_name(fr->fate));
    }
    KT_LOG_INFO("%zu frames examined, board in %zu, %zu views used, %zu rejected as outliers; image coverage %.0f %%",
                rep.frame_count, rep.candidates, rep.selected, rep.rejected, 100.0 * rep.coverage);
    KT_LOG_INFO("camera %dx%d: fx %.3f fy %.3f cx %.3f cy %.3f, %d distortion coefficients, RMS %.4f px", cam.width,
                cam.height, cam.fx, cam.fy, cam.cx, cam.cy, (int)cam.distortion_count, cam.rms);
    /* The camera first: a report without its camera would describe a calibration that
     * was never saved. */
    st = kt_camera_write(&cam, out);
    if (st == KT_OK) {
        KT_LOG_INFO("wrote %s", out);
        if (report_path && (st = kt__write_report(report_path, &rep, inputs)) == KT_OK)
            KT_LOG_INFO("wrote %s", report_path);
    }
    kt_calibrate_report_free(&rep);
    free(inputs);
    return st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("calibrate", st);
}
