/* cli/cmd_convert.c: `kinetag convert`, between motion and marker file formats by extension.
 *
 *   motion in:  .bvh, .asf + .amc        motion out: .bvh
 *   markers in: .trc, .c3d               markers out: .trc, .c3d
 * A motion written as markers (.trc/.c3d) gives one marker per joint at the joint's world
 * position (forward kinematics), the usual way to look at a clip in marker tools. Markers
 * cannot become a motion here: that is a solve (`kinetag solve`). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/file_kind.h"
#include "core/log.h"
#include "datasets/asf_amc.h"
#include "datasets/bvh.h"
#include "datasets/c3d.h"
#include "datasets/trc.h"
#include "solver/fk.h"

static void kt__convert_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag convert [options] IN OUT\n"
            "       kinetag convert [options] SKELETON.asf MOTION.amc OUT\n"
            "\n"
            "Converts between motion and marker formats, chosen by extension:\n"
            "  .bvh, .asf + .amc  ->  .bvh, or .trc/.c3d (one marker per joint centre)\n"
            "  .trc, .c3d         ->  .trc, .c3d\n"
            "OUT is written atomically: a failed conversion leaves an existing OUT untouched.\n"
            "\n"
            "options:\n"
            "  --scale S          BVH input units: metres per file unit (default 0.01, centimetres;\n"
            "                     CMU clips: 0.056444); also used for BVH output\n"
            "  --order ORDER      BVH output rotation order: ZXY (default), XYZ, XZY, YXZ, YZX, ZYX\n"
            "  --units U          TRC/C3D output units: m (default for TRC), cm, mm (default for C3D)\n"
            "  --rate HZ          AMC frame rate (default 120)\n"
            "  -q, --quiet        print errors only\n"
            "  -v, --verbose      print more\n"
            "  -h, --help         show this help\n"
            "\n"
            "examples:\n"
            "  kinetag convert walking2.c3d walking2.trc\n"
            "  kinetag convert 01.asf 01_01.amc 01_01.bvh\n"
            "  kinetag convert --scale 0.056444 01_01.bvh 01_01_joints.trc\n");
}

/* Joint centres of every frame of m as marker tracks named after the joints. */
static kt_status kt__motion_to_tracks(const kt_motion *m, kt_marker_tracks **out)
{
    const kt_skeleton *sk = m->skel;
    kt_marker_tracks *t = NULL;
    kt_status st = kt_marker_tracks_create(sk->joint_count, m->frame_count, m->frame_rate, &t);
    if (st != KT_OK)
        return st;
    kt_xform *world = malloc(sk->joint_count * sizeof *world);
    if (!world) {
        kt_marker_tracks_destroy(t);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "convert: out of memory");
    }
    for (size_t j = 0; j < sk->joint_count && st == KT_OK; ++j)
        st = kt_marker_tracks_set_name(t, j, sk->joints[j].name);
    for (size_t f = 0; f < m->frame_count && st == KT_OK; ++f) {
        kt_fk_run(sk, kt_motion_pose_const(m, f), world);
        for (size_t j = 0; j < sk->joint_count; ++j) {
            kt_marker_sample *s = kt_marker_tracks_at(t, f, j);
            s->position = world[j].t;
            s->confidence = 1.0f;
            s->flags = KT_SAMPLE_VALID;
        }
    }
    free(world);
    if (st != KT_OK) {
        kt_marker_tracks_destroy(t);
        return st;
    }
    *out = t;
    return KT_OK;
}

static int kt__parse_units(const char *s, kt_trc_units *trc)
{
    if (!strcmp(s, "m"))
        *trc = KT_TRC_METRES;
    else if (!strcmp(s, "cm"))
        *trc = KT_TRC_CENTIMETRES;
    else if (!strcmp(s, "mm"))
        *trc = KT_TRC_MILLIMETRES;
    else
        return 0;
    return 1;
}

static int kt__same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int kt_cmd_convert(int argc, char **argv)
{
    double scale = 0.0, rate = 0.0;
    const char *order_s = NULL, *units_s = NULL;
    const kt_arg_option options[] = {
        {0, "scale", KT_ARG_DOUBLE, &scale},
        {0, "order", KT_ARG_STRING, &order_s},
        {0, "units", KT_ARG_STRING, &units_s},
        {0, "rate", KT_ARG_DOUBLE, &rate},
    };
    const kt_arg_spec spec = {"convert", options, sizeof options / sizeof options[0], 2, 3, kt__convert_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    if (rc >= 0)
        return rc;
    const char *asf_path = NULL, *in = pos[0], *out = pos[npos - 1];
    if (npos == 3) {
        asf_path = pos[0];
        in = pos[1];
    }
    free(pos);
    kt_file_kind ik = kt_file_kind_of(in), ok = kt_file_kind_of(out);
    if (npos == 3 && (kt_file_kind_of(asf_path) != KT_FILE_ASF || ik != KT_FILE_AMC))
        return kt_cli_usage_error("convert", "with three arguments, expected SKELETON.asf MOTION.amc OUT");
    if (ik == KT_FILE_AMC && !asf_path)
        return kt_cli_usage_error("convert", "%s: an AMC motion needs its skeleton: kinetag convert SKELETON.asf %s OUT",
                                  in, in);
    int in_motion = ik == KT_FILE_BVH || ik == KT_FILE_AMC, in_markers = ik == KT_FILE_TRC || ik == KT_FILE_C3D;
    if (!in_motion && !in_markers)
        return kt_cli_usage_error("convert", "%s: unknown input type, expected .bvh, .amc (with .asf), .trc or .c3d", in);
    if (ok != KT_FILE_BVH && ok != KT_FILE_TRC && ok != KT_FILE_C3D)
        return kt_cli_usage_error("convert", "%s: unknown output type, expected .bvh, .trc or .c3d", out);
    if (in_markers && ok == KT_FILE_BVH)
        return kt_cli_usage_error("convert", "%s -> %s: markers become a motion by solving, not converting "
                                  "(kinetag solve %s --markerset M.json -o %s)", in, out, in, out);
    if (scale < 0.0 || scale > 1e3)
        return kt_cli_usage_error("convert", "--scale %g: expected metres per file unit in (0, 1000]", scale);
    if (rate < 0.0 || rate > 1e6)
        return kt_cli_usage_error("convert", "--rate %g: expected frames per second in (0, 1e6]", rate);
    kt_euler_order order = KT_EULER_ZXY;
    if (order_s) {
        int found = -1;
        for (int o = 0; o < KT_EULER_ORDER_COUNT; ++o)
            if (!strcmp(order_s, kt_euler_order_str((kt_euler_order)o)))
                found = o;
        if (found < 0)
            return kt_cli_usage_error("convert", "--order %s: expected ZXY, XYZ, XZY, YXZ, YZX or ZYX", order_s);
        order = (kt_euler_order)found;
    }
    kt_trc_units trc_units = ok == KT_FILE_C3D ? KT_TRC_MILLIMETRES : KT_TRC_METRES;
    if (units_s && !kt__parse_units(units_s, &trc_units))
        return kt_cli_usage_error("convert", "--units %s: expected m, cm or mm", units_s);
    if (kt__same_file(in, out) || (asf_path && kt__same_file(asf_path, out)))
        return kt_cli_usage_error("convert", "%s: the output would overwrite an input", out);
    if ((rc = kt_cli_check_output("convert", out)) >= 0)
        return rc;

    kt_status st = KT_OK;
    kt_motion *motion = NULL;
    kt_marker_tracks *tracks = NULL;
    kt_trc_info trc_info;
    memset(&trc_info, 0, sizeof trc_info);
    int have_trc_info = 0;
    kt_bvh_options bvh = {scale, 0, order};
    if (ik == KT_FILE_BVH) {
        st = kt_bvh_read(in, &bvh, &motion);
    } else if (ik == KT_FILE_AMC) {
        kt_asf_options ao = {0.0, rate};
        st = kt_asf_amc_read(asf_path, in, &ao, &motion);
    } else if (ik == KT_FILE_TRC) {
        st = kt_trc_read(in, &tracks, &trc_info);
        have_trc_info = st == KT_OK;
    } else {
        st = kt_c3d_read(in, NULL, &tracks, NULL);
    }
    if (st == KT_OK && motion)
        KT_LOG_INFO("read %s: %zu joints, %zu frames at %g Hz", in, motion->skel->joint_count, motion->frame_count,
                    motion->frame_rate);
    if (st == KT_OK && tracks)
        KT_LOG_INFO("read %s: %zu markers, %zu frames at %g Hz", in, tracks->marker_count, tracks->frame_count,
                    tracks->frame_rate);
    if (st == KT_OK && motion && ok != KT_FILE_BVH)
        st = kt__motion_to_tracks(motion, &tracks);
    if (st == KT_OK) {
        if (ok == KT_FILE_BVH) {
            st = kt_bvh_write(out, motion, &bvh);
        } else if (ok == KT_FILE_TRC) {
            kt_trc_write_options to;
            memset(&to, 0, sizeof to);
            to.units = trc_units;
            if (have_trc_info) { /* keep the rows' own frame numbers and times */
                to.frame_numbers = trc_info.frame_numbers;
                to.times = trc_info.times;
            }
            st = kt_trc_write(out, tracks, &to);
        } else {
            kt_c3d_write_options co = {trc_units == KT_TRC_METRES ? "m" : trc_units == KT_TRC_CENTIMETRES ? "cm" : "mm"};
            st = kt_c3d_write(out, tracks, &co);
        }
    }
    if (st == KT_OK)
        KT_LOG_INFO("wrote %s", out);
    if (have_trc_info)
        kt_trc_info_release(&trc_info);
    kt_marker_tracks_destroy(tracks);
    kt_motion_destroy(motion);
    return st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("convert", st);
}
