/* cli/cmd_track.c: `kinetag track`, tagged videos of calibrated cameras -> marker tracks
 * (capture/tracker.h), written as the kinetag sidecar TRACKS and TRACKS.trc. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/pipeline.h"
#include "core/log.h"

static void kt__track_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag track --camera CAM.json VIDEO [--camera CAM2.json VIDEO2 ...] --markerset M.json\n"
            "                     -o TRACKS [options]\n"
            "\n"
            "Detects the markerset's AprilTags in every video, fuses the cameras and filters the\n"
            "tracks. Writes TRACKS (the kinetag tracks sidecar: positions, orientations, confidence,\n"
            "per-sample std dev; docs/formats.md) and TRACKS.trc (positions for OpenSim and others),\n"
            "each atomically. `kinetag solve TRACKS --markerset M.json` reads the sidecar.\n"
            "\n"
            "options:\n"
            "  --camera CAM.json VIDEO  one camera and its video (repeat for each camera, 1..16)\n"
            "  --markerset M.json       the tags worn\n"
            "  -o, --output TRACKS      the sidecar; the TRC goes to TRACKS.trc\n"
            "  --overlay DIR            also write DIR/cam<i>_overlay.avi with the detections drawn\n"
            "  --threads N              detection threads (default: min(cameras, 2))\n"
            "  --smooth HZ              low-pass the tracks at HZ (default: no smoothing)\n"
            "  --fps F                  the capture's frame rate, over what the videos state (for a\n"
            "                           variable-rate MP4, which states frames / duration; default:\n"
            "                           the first video's rate)\n"
            "  -q, --quiet / -v, --verbose / -h, --help\n"
            "\n"
            "example:\n"
            "  kinetag track --camera take1/cam0.json take1/cam0.avi --camera take1/cam1.json take1/cam1.avi \\\n"
            "      --markerset take1/markerset.json -o take1/tracks --smooth 8\n");
}

int kt_cmd_track(int argc, char **argv)
{
    const char *out = NULL, *ms = NULL, *overlay = NULL;
    long threads = 0;
    double smooth = 0.0, fps = 0.0;
    kt_arg_list cam_files = {{0}, 0};
    const kt_arg_option options[] = {
        {'o', "output", KT_ARG_STRING, &out},     {0, "markerset", KT_ARG_STRING, &ms},
        {0, "overlay", KT_ARG_STRING, &overlay},  {0, "threads", KT_ARG_INT, &threads},
        {0, "smooth", KT_ARG_DOUBLE, &smooth},    {0, "camera", KT_ARG_LIST, &cam_files},
        {0, "fps", KT_ARG_DOUBLE, &fps},
    };
    /* --camera takes two values (CAM.json VIDEO): the parser stores the first, the video is
     * the positional argument that follows it, matched here in order. */
    const kt_arg_spec spec = {"track", options, sizeof options / sizeof options[0], 0, KT_ARG_LIST_MAX,
                              kt__track_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    if (rc >= 0)
        return rc;
    kt_track_job job;
    memset(&job, 0, sizeof job);
    rc = -1;
    if (cam_files.count == 0)
        rc = kt_cli_usage_error("track", "expected at least one --camera CAM.json VIDEO");
    else if (npos != cam_files.count)
        rc = kt_cli_usage_error("track", "%zu --camera options but %zu videos: each --camera CAM.json is followed "
                                "by its VIDEO", cam_files.count, npos);
    else if (cam_files.count > KT_PROJECT_MAX_CAMERAS)
        rc = kt_cli_usage_error("track", "at most %d cameras", KT_PROJECT_MAX_CAMERAS);
    else if (!ms || !out)
        rc = kt_cli_usage_error("track", "--markerset M.json and -o TRACKS are required");
    else if (threads < 0 || threads > 64 || smooth < 0)
        rc = kt_cli_usage_error("track", "--threads must be in 0..64 and --smooth >= 0");
    else if (fps != 0.0 && !(fps >= 1.0 && fps <= 1000.0))
        rc = kt_cli_usage_error("track", "--fps %g: expected 1..1000", fps);
    if (rc >= 0) {
        free(pos);
        return rc;
    }
    /* The videos must follow their --camera in argv order: check it so a swapped pair
     * (VIDEO before --camera) is not silently paired with the wrong camera. */
    size_t seen = 0;
    for (int i = 1; i < argc && rc < 0; ++i) {
        if (strcmp(argv[i], "--camera") == 0 && i + 2 < argc) {
            if (strcmp(argv[i + 2], pos[seen]) != 0)
                rc = kt_cli_usage_error("track", "--camera %s must be followed by its video", argv[i + 1]);
            ++seen;
            i += 2;
        }
    }
    if (rc >= 0) {
        free(pos);
        return rc;
    }
    job.camera_count = cam_files.count;
    for (size_t i = 0; i < cam_files.count; ++i) {
        job.camera_files[i] = cam_files.items[i];
        job.videos[i] = pos[i];
    }
    char trc[4096];
    snprintf(trc, sizeof trc, "%s.trc", out);
    job.markerset = ms;
    job.smooth_hz = smooth;
    job.fps = fps;
    job.threads = (int)threads;
    job.overlay_dir = overlay;
    job.sidecar_path = out;
    job.trc_path = trc;
    kt_status s = kt_pipeline_track(&job, NULL);
    free(pos);
    if (s == KT_OK)
        KT_LOG_INFO("track: wrote %s and %s", out, trc);
    return s == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("track", s);
}
