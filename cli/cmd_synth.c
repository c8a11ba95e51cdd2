/* cli/cmd_synth.c: `kinetag synth`, a synthetic tagged capture with exact ground truth
 * (datasets/render.h) from any humanoid motion: the input of `kinetag track` and tests. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/pipeline.h"
#include "core/log.h"

static void kt__synth_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag synth MOTION [options] -o DIR\n"
            "\n"
            "Renders MOTION (a .bvh with humanoid bone names, or builtin:walk / builtin:wave) as an\n"
            "actor wearing AprilTags, seen by a rig of cameras, into DIR:\n"
            "  cam<i>.avi cam<i>.json   video and calibration of camera i\n"
            "  rig.json                 the rig (lists the camera files)\n"
            "  markerset.json           the markerset worn\n"
            "  truth.json, actor.bvh    the ground truth (docs/formats.md)\n"
            "Files are renamed into place only when all are complete.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR     output folder (created)\n"
            "  --markerset M.json   tags worn (default: the built-in 36-tag set fitted to the actor)\n"
            "  --rig RIG.json       cameras (default: a circle of --cameras cameras around the actor)\n"
            "  --cameras N          cameras of the default rig, 1..8 (default 2)\n"
            "  --size WxH           image size of the default rig (default 640x360)\n"
            "  --seconds S          length (default: the whole BVH; 2 s for built-in motions)\n"
            "  --fps F              frame rate of built-in motions (default 30)\n"
            "  --scale S            BVH units in metres (default 0.01)\n"
            "  --seed N             noise and background seed (default 1)\n"
            "  --noise SIGMA        sensor noise, gray levels (default 0)\n"
            "  --blur N             motion-blur samples per frame (default 0: none)\n"
            "  --threads N          render threads, each rendering whole cameras (default 0: one per\n"
            "                       camera up to the processors; the files are the same for any N)\n"
            "  -q, --quiet / -v, --verbose / -h, --help\n"
            "\n"
            "example:\n"
            "  kinetag synth builtin:walk --cameras 3 --size 1280x720 --noise 2 -o take1\n"
            "  kinetag track --camera take1/cam0.json take1/cam0.avi --camera take1/cam1.json take1/cam1.avi \\\n"
            "      --camera take1/cam2.json take1/cam2.avi --markerset take1/markerset.json -o take1/tracks\n");
}

int kt_cmd_synth(int argc, char **argv)
{
    const char *out = NULL, *ms = NULL, *rig = NULL, *size = NULL;
    long cams = 0, seed = 1, blur = 0, threads = 0;
    double seconds = 0.0, fps = 30.0, scale = 0.0, noise = 0.0;
    const kt_arg_option options[] = {
        {'o', "output", KT_ARG_STRING, &out},   {0, "markerset", KT_ARG_STRING, &ms},
        {0, "rig", KT_ARG_STRING, &rig},        {0, "cameras", KT_ARG_INT, &cams},
        {0, "size", KT_ARG_STRING, &size},      {0, "seconds", KT_ARG_DOUBLE, &seconds},
        {0, "fps", KT_ARG_DOUBLE, &fps},        {0, "scale", KT_ARG_DOUBLE, &scale},
        {0, "seed", KT_ARG_INT, &seed},         {0, "noise", KT_ARG_DOUBLE, &noise},
        {0, "blur", KT_ARG_INT, &blur},         {0, "threads", KT_ARG_INT, &threads},
    };
    const kt_arg_spec spec = {"synth", options, sizeof options / sizeof options[0], 1, 1, kt__synth_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    const char *motion = pos ? pos[0] : NULL;
    free(pos);
    if (rc >= 0)
        return rc;
    if (!out)
        return kt_cli_usage_error("synth", "-o DIR is required");
    if (rig && cams)
        return kt_cli_usage_error("synth", "give --rig or --cameras, not both");
    if (cams < 0 || cams > 8)
        return kt_cli_usage_error("synth", "--cameras %ld: expected 1..8", cams);
    if (seconds < 0 || !(fps >= 1 && fps <= 1000) || scale < 0 || noise < 0 || seed < 0 || blur < 0 || blur > 16 ||
        threads < 0 || threads > 64)
        return kt_cli_usage_error("synth", "--seconds, --scale, --noise, --seed must be >= 0, --fps in [1, 1000], "
                                  "--blur in 0..16, --threads in 0..64");
    kt_project p;
    kt_project_defaults(&p);
    if (size) {
        int w = 0, h = 0;
        char tail = 0;
        if (sscanf(size, "%dx%d%c", &w, &h, &tail) != 2 || w < 64 || h < 64 || w > 8192 || h > 8192)
            return kt_cli_usage_error("synth", "--size %s: expected WxH, each 64..8192", size);
        p.synth_width = w;
        p.synth_height = h;
    }
    if (strncmp(motion, "builtin:", 8) == 0 && strcmp(motion, "builtin:walk") && strcmp(motion, "builtin:wave"))
        return kt_cli_usage_error("synth", "%s: expected builtin:walk, builtin:wave or a .bvh file", motion);
    p.has_synth = 1;
    p.synth_motion = strdup(motion);
    p.synth_rig = rig ? strdup(rig) : NULL;
    p.markerset = ms ? strdup(ms) : NULL;
    if (cams)
        p.synth_cameras = (size_t)cams;
    p.synth_seconds = seconds;
    p.synth_fps = fps;
    p.synth_bvh_scale = scale;
    p.synth_seed = (uint64_t)seed;
    p.synth_noise = noise;
    p.synth_blur = (int)blur;
    p.synth_threads = (int)threads;
    kt_status s = p.synth_motion ? kt_pipeline_synth(&p, out) : kt_fail(KT_ERR_OUT_OF_MEMORY, "synth: out of memory");
    if (s == KT_OK)
        KT_LOG_INFO("synth: wrote %s (cam<i>.avi, cam<i>.json, rig.json, markerset.json, truth.json, actor.bvh)", out);
    kt_project_release(&p);
    return s == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("synth", s);
}
