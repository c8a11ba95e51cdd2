/* cli/cmd_retarget.c: `kinetag retarget`, BVH clips onto a character's own glTF file
 * (retarget/retarget_files.h), with a table of figures per clip. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "core/log.h"
#include "core/progress.h"
#include "retarget/retarget_files.h"

static void kt__retarget_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag retarget [options] CLIP.bvh [CLIP2.bvh ...] --character CHAR.glb -o OUT.glb\n"
            "\n"
            "Retargets motion clips onto a skinned character (.glb or .gltf) and writes the character's\n"
            "own file with one animation per clip, named after the clip file (made unique). Bones are\n"
            "mapped automatically (Mixamo, Unreal, VRM, CMU, Rigify, Khronos, kinetag names); foot\n"
            "contacts of the source are held on the target unless --no-contacts. Nothing is written\n"
            "unless every clip succeeds; OUT is replaced atomically.\n"
            "\n"
            "options:\n"
            "  --character FILE     the target character (.glb/.gltf with a skin); required\n"
            "  -o, --output FILE    the output (.glb, or .gltf by extension); required\n"
            "  --map FILE           bone map JSON for the character, applied on the automatic map\n"
            "  --source-map FILE    bone map JSON for the clips\n"
            "  --keys FILE          effector keys JSON (hands/feet held at key times)\n"
            "  --no-contacts        plain transfer: do not hold foot contacts\n"
            "  --replace-animations drop the character's own animations (default: keep them)\n"
            "  --reduce DEG,MM      drop keys while linear interpolation stays within DEG degrees\n"
            "                       (rotations) and MM millimetres (translations); default: off\n"
            "  --scale S            BVH units, metres per unit (CMU clips: 0.056444); default:\n"
            "                       detected from the skeleton's size (a person is about 1.75 m)\n"
            "  --bvh-dir DIR        also write each retargeted clip as DIR/<clip>.bvh (centimetres)\n"
            "  --max-seconds T      cut each clip to its first T seconds\n"
            "  -q, --quiet          print errors only\n"
            "  -v, --verbose        print more\n"
            "  -h, --help           show this help\n"
            "\n"
            "exit codes: 0 success; 2 usage error; 3 invalid input data (unparsable clip or map,\n"
            "a character without a skin, a clip without hips or feet to map, NaN in a motion);\n"
            "1 other failure (a file that cannot be read or written).\n"
            "\n"
            "examples:\n"
            "  kinetag retarget 131_01.bvh 131_03.bvh --character CesiumMan.glb -o cesium_walks.glb\n"
            "  kinetag retarget --scale 0.056444 --reduce 0.5,1 --bvh-dir out 01_01.bvh \\\n"
            "      --character RiggedFigure.glb --map figure_map.json -o figure.glb\n");
}

static int kt__parse_reduce(const char *s, double *deg, double *mm)
{
    char *end = NULL;
    errno = 0;
    *deg = strtod(s, &end);
    if (end == s || *end != ',' || errno)
        return 0;
    const char *t = end + 1;
    *mm = strtod(t, &end);
    return end != t && *end == '\0' && !errno && *deg >= 0.0 && *mm >= 0.0 && (*deg > 0.0 || *mm > 0.0);
}

static void kt__print_table(const kt_retarget_clip_report *r, size_t n, const char *out)
{
    printf("%-14s %6s %5s %8s %5s %4s %15s %15s %13s %15s %5s %13s %6s\n", "clip", "frames", "fps", "scale",
           "bones", "cont", "slide cm/s b>a", "slide mm b>a", "pen mm b>a", "dir deg m/95/mx", "unrch", "keys",
           "s");
    for (size_t i = 0; i < n; ++i)
        printf("%-14s %6zu %5.0f %8.5f%s %5zu %4zu %7.2f>%-7.2f %7.1f>%-7.1f %6.1f>%-6.1f %4.1f/%4.1f/%5.1f %5zu "
               "%6zu>%-6zu %6.2f\n",
               r[i].name, r[i].frames, r[i].frame_rate, r[i].bvh_scale, r[i].scale_detected ? "*" : " ",
               r[i].bones_mapped, r[i].contacts, r[i].sliding_speed_before, r[i].sliding_speed_after,
               r[i].sliding_before_mm, r[i].sliding_after_mm, r[i].penetration_before_mm, r[i].penetration_after_mm,
               r[i].direction_mean_deg, r[i].direction_p95_deg, r[i].direction_max_deg, r[i].unreachable_frames,
               r[i].keys_before, r[i].keys_after, r[i].seconds);
    for (size_t i = 0; i < n; ++i)
        if (r[i].scale_detected)
            printf("%s: BVH scale %.6g m per unit detected (source %.2f m tall); give --scale to override\n",
                   r[i].name, r[i].bvh_scale, r[i].source_height);
    printf("wrote %s (%zu clip%s)\n", out, n, n == 1 ? "" : "s");
}

int kt_cmd_retarget(int argc, char **argv)
{
    const char *character = NULL, *out = NULL, *map = NULL, *src_map = NULL, *keys = NULL, *reduce = NULL,
               *bvh_dir = NULL;
    int no_contacts = 0, replace = 0;
    double scale = 0.0, max_seconds = 0.0;
    const kt_arg_option options[] = {
        {0, "character", KT_ARG_STRING, &character},
        {'o', "output", KT_ARG_STRING, &out},
        {0, "map", KT_ARG_STRING, &map},
        {0, "source-map", KT_ARG_STRING, &src_map},
        {0, "keys", KT_ARG_STRING, &keys},
        {0, "no-contacts", KT_ARG_FLAG, &no_contacts},
        {0, "replace-animations", KT_ARG_FLAG, &replace},
        {0, "reduce", KT_ARG_STRING, &reduce},
        {0, "scale", KT_ARG_DOUBLE, &scale},
        {0, "bvh-dir", KT_ARG_STRING, &bvh_dir},
        {0, "max-seconds", KT_ARG_DOUBLE, &max_seconds},
    };
    const kt_arg_spec spec = {"retarget", options, sizeof options / sizeof options[0], 1, (size_t)argc,
                              kt__retarget_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    if (rc >= 0)
        return rc;
    double deg = 0.0, mm = 0.0;
    if (!character)
        rc = kt_cli_usage_error("retarget", "--character CHAR.glb is required");
    else if (!out)
        rc = kt_cli_usage_error("retarget", "-o OUT.glb is required");
    else if (reduce && !kt__parse_reduce(reduce, &deg, &mm))
        rc = kt_cli_usage_error("retarget", "--reduce %s: expected DEG,MM (two numbers >= 0, not both 0), e.g. 0.5,1",
                                reduce);
    else if (scale < 0.0 || max_seconds < 0.0)
        rc = kt_cli_usage_error("retarget", "--scale and --max-seconds must be positive");
    if (rc < 0 && bvh_dir) {
        struct stat st;
        if (stat(bvh_dir, &st) != 0 || !S_ISDIR(st.st_mode))
            rc = kt_cli_usage_error("retarget", "--bvh-dir %s: not a folder", bvh_dir);
    }
    if (rc >= 0) {
        free(pos);
        return rc;
    }
    kt_retarget_source *clips = calloc(npos, sizeof *clips);
    kt_retarget_clip_report *reps = calloc(npos, sizeof *reps);
    if (!clips || !reps) {
        free(pos);
        free(clips);
        free(reps);
        return KT_EXIT_FAILURE;
    }
    for (size_t i = 0; i < npos; ++i)
        clips[i].path = pos[i];
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    o.no_contacts = no_contacts;
    o.keys_path = keys;
    o.replace_animations = replace;
    o.reduce_deg = deg;
    o.reduce_mm = mm;
    o.bvh_scale = scale;
    o.source_map_path = src_map;
    o.target_map_path = map;
    o.bvh_dir = bvh_dir;
    o.max_seconds = max_seconds;
    kt_progress prog;
    kt_progress_begin(&prog, "retarget", npos);
    o.progress = &prog;
    kt_status st = kt_retarget_files(clips, npos, character, &o, out, reps);
    kt_progress_end(&prog);
    if (st == KT_OK && kt_log_get_level() >= KT_LOG_INFO)
        kt__print_table(reps, npos, out);
    free(pos);
    free(clips);
    free(reps);
    return st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("retarget", st);
}
