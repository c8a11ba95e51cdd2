/* cli/cmd_inspect.c: `kinetag inspect`, a summary of any file kinetag reads, so a user can
 * check a file before feeding it to a stage (and see the exact error when it is broken). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/camera.h"
#include "capture/image.h"
#include "capture/markerset.h"
#include "capture/video.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "cli/file_kind.h"
#include "core/config.h"
#include "datasets/asf_amc.h"
#include "datasets/bvh.h"
#include "datasets/c3d.h"
#include "datasets/gltf_read.h"
#include "datasets/render.h"
#include "datasets/tracks_file.h"
#include "datasets/trc.h"
#include "core/log.h"
#include "solver/fk.h"

static void kt__inspect_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag inspect [options] FILE...\n"
            "\n"
            "Prints a summary of each FILE, or the exact error that stops kinetag reading it:\n"
            "  .bvh          joints, channels, frames, rate, duration, height, root travel\n"
            "  .asf / .amc   skeleton; an .amc needs --asf SKELETON.asf\n"
            "  .trc / .c3d   markers, frames, rate, units, missing samples per marker\n"
            "  .json         a camera (camera.json) or a markerset, recognised by its keys\n"
            "  .yml .xml     an OpenCV calibration file\n"
            "  .glb / .gltf  a character: skin, joints, rest pose, meshes, animations\n"
            "  video         size, rate, codec; every frame is decoded, so a cut or damaged\n"
            "                video shows the frame where it breaks (.avi .mp4 .mkv .mov .webm)\n"
            "  tracks        a kinetag tracks sidecar (recognised by its first line)\n"
            "\n"
            "options:\n"
            "  --asf FILE     the skeleton for .amc files\n"
            "  --scale S      BVH units: metres per file unit (default 0.01)\n"
            "  -q, --quiet    print errors only\n"
            "  -v, --verbose  print more (every joint or marker)\n"
            "  -h, --help     show this help\n"
            "\n"
            "examples:\n"
            "  kinetag inspect 01_01.bvh walking2.c3d camera.json\n"
            "  kinetag inspect --asf 01.asf 01_01.amc\n");
}

static void kt__print_skeleton(const kt_skeleton *sk, int verbose)
{
    printf("  skeleton: %zu joints, %zu degrees of freedom\n", sk->joint_count, sk->dof_count);
    if (!verbose)
        return;
    for (size_t j = 0; j < sk->joint_count; ++j) {
        const kt_joint *jt = &sk->joints[j];
        printf("    %-24s parent %-24s offset %.4f m\n", jt->name, jt->parent >= 0 ? sk->joints[jt->parent].name : "-",
               kt_vec3_norm(jt->rest.t));
    }
}

static kt_status kt__inspect_motion(const kt_motion *m, double scale, int verbose)
{
    const kt_skeleton *sk = m->skel;
    kt__print_skeleton(sk, verbose);
    printf("  frames: %zu at %g Hz (%.3f s)\n", m->frame_count, m->frame_rate, kt_motion_duration(m));
    kt_xform *world = malloc(sk->joint_count * sizeof *world);
    if (!world)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "inspect: out of memory");
    double lo = INFINITY, hi = -INFINITY, travel = 0.0;
    kt_vec3 first = {0, 0, 0}, prev = {0, 0, 0};
    for (size_t f = 0; f < m->frame_count; ++f) {
        kt_fk_run(sk, kt_motion_pose_const(m, f), world);
        if (f == 0) {
            for (size_t j = 0; j < sk->joint_count; ++j) {
                lo = fmin(lo, world[j].t.y);
                hi = fmax(hi, world[j].t.y);
            }
            first = prev = world[0].t;
        } else {
            travel += kt_vec3_norm(kt_vec3_sub(world[0].t, prev));
            prev = world[0].t;
        }
    }
    free(world);
    if (m->frame_count) {
        printf("  joint heights at frame 0: %.3f .. %.3f m (span %.3f m)\n", lo, hi, hi - lo);
        if (hi - lo > 0.0 && (hi - lo < 0.5 || hi - lo > 3.0))
            printf("  note: a %.3f m span is not a person's size; if this is a person, the file's units differ "
                   "(BVH: try --scale %.6g for a 1.6 m span)\n",
                   hi - lo, (scale > 0.0 ? scale : KT_BVH_SCALE_DEFAULT) * 1.6 / (hi - lo));
        printf("  root path: %.3f m travelled, %.3f m from start to end\n", travel,
               kt_vec3_norm(kt_vec3_sub(prev, first)));
    }
    return KT_OK;
}

static void kt__inspect_tracks(const kt_marker_tracks *t, int verbose)
{
    size_t valid = 0, total = t->frame_count * t->marker_count;
    for (size_t i = 0; i < total; ++i)
        valid += (t->samples[i].flags & KT_SAMPLE_VALID) != 0;
    printf("  markers: %zu; frames: %zu at %g Hz (%.3f s from %.3f s)\n", t->marker_count, t->frame_count,
           t->frame_rate, t->frame_count ? (double)(t->frame_count - 1) / t->frame_rate : 0.0, t->start_time);
    printf("  samples present: %zu of %zu (%.1f%%)\n", valid, total, total ? 100.0 * (double)valid / (double)total : 0.0);
    size_t incomplete = 0, listed = 0;
    for (size_t k = 0; k < t->marker_count; ++k) {
        size_t n = 0;
        for (size_t f = 0; f < t->frame_count; ++f)
            n += (kt_marker_tracks_at_const(t, f, k)->flags & KT_SAMPLE_VALID) != 0;
        incomplete += n < t->frame_count;
        if (verbose || (n < t->frame_count && listed < 8)) {
            ++listed;
            printf("    %-24s %5.1f%% present\n", t->names[k][0] ? t->names[k] : "(unnamed)",
                   t->frame_count ? 100.0 * (double)n / (double)t->frame_count : 0.0);
        }
    }
    if (!verbose && incomplete > listed)
        printf("    ... %zu more markers with gaps (-v lists every marker)\n", incomplete - listed);
}

static kt_status kt__inspect_json(const char *path, int verbose)
{
    kt_config *cfg = NULL;
    kt_status st = kt_config_load(path, &cfg);
    if (st != KT_OK)
        return st;
    const json_t *root = kt_config_root(cfg);
    int is_camera = json_is_object(root) && json_object_get(root, "intrinsics");
    int is_markerset = json_is_object(root) && json_object_get(root, "family") && json_object_get(root, "tag_size");
    int is_rig = json_is_object(root) && json_is_array(json_object_get(root, "cameras")) &&
                 json_is_string(json_array_get(json_object_get(root, "cameras"), 0));
    const char *other = !json_is_object(root)                      ? NULL
                        : json_object_get(root, "effectors")       ? "effector keys (docs/retarget.md)"
                        : json_object_get(root, "bones")           ? "a bone map (docs/formats.md, \"Bone maps\")"
                        : json_object_get(root, "takes")           ? "a batch manifest (docs/batch.md)"
                        : json_object_get(root, "characters")      ? "a project (docs/formats.md, \"Project\")"
                                                                   : NULL;
    if (is_rig) {
        kt_config_destroy(cfg);
        kt_camera cams[64];
        size_t n = 0;
        if ((st = kt_render_rig_read(path, cams, sizeof cams / sizeof cams[0], &n)) != KT_OK)
            return st;
        printf("  rig: %zu camera%s\n", n, n == 1 ? "" : "s");
        for (size_t i = 0; i < n; ++i)
            printf("    camera %zu: %dx%d px, fx %.1f, at (%.3f, %.3f, %.3f) m\n", i, cams[i].width, cams[i].height,
                   cams[i].fx, cams[i].world_from_camera.t.x, cams[i].world_from_camera.t.y,
                   cams[i].world_from_camera.t.z);
        return KT_OK;
    }
    if (other) {
        printf("  %s; the command that reads it checks it in full\n", other);
        kt_config_destroy(cfg);
        return KT_OK;
    }
    if (!is_camera && !is_markerset) {
        printf("  JSON, not a file kind kinetag knows (a camera has \"intrinsics\", a markerset \"family\" and "
               "\"tag_size\"); top-level keys:");
        if (json_is_object(root)) {
            const char *key;
            json_t *v;
            json_object_foreach((json_t *)root, key, v) printf(" %s", key);
        }
        printf("\n");
        kt_config_destroy(cfg);
        return KT_OK;
    }
    kt_config_destroy(cfg);
    if (is_camera) {
        kt_camera cam;
        if ((st = kt_camera_read(path, &cam)) != KT_OK)
            return st;
        printf("  camera: %dx%d px, fx %.2f fy %.2f cx %.2f cy %.2f, %d distortion coefficients, calibration RMS "
               "%.3f px\n",
               cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, (int)cam.distortion_count, cam.rms);
        printf("  horizontal field of view %.1f deg; position (%.3f, %.3f, %.3f) m\n",
               2.0 * atan2(0.5 * cam.width, cam.fx) * 180.0 / KT_PI, cam.world_from_camera.t.x, cam.world_from_camera.t.y, cam.world_from_camera.t.z);
        return KT_OK;
    }
    kt_markerset *ms = NULL;
    if ((st = kt_markerset_read(path, &ms)) != KT_OK)
        return st;
    printf("  markerset: family %s, tag size %.1f mm, %zu tags, %zu named markers\n", ms->family, 1e3 * ms->tag_size,
           ms->tag_count, ms->marker_count);
    if (verbose) {
        for (size_t i = 0; i < ms->tag_count; ++i)
            printf("    tag %-4d on %-20s%s\n", ms->tags[i].id, ms->tags[i].bone, ms->tags[i].calibrate ? " (calibrate)" : "");
        for (size_t i = 0; i < ms->marker_count; ++i)
            printf("    marker %-12s on %-20s%s\n", ms->markers[i].name, ms->markers[i].bone,
                   ms->markers[i].has_offset ? "" : " (offset to calibrate)");
    }
    kt_markerset_destroy(ms);
    return KT_OK;
}

/* The container's description, then every frame decoded: a cut or damaged video fails at
 * the frame where it breaks (capture/video.h) instead of looking fine. */
static kt_status kt__inspect_video(const char *path)
{
    kt_video_reader *r = NULL;
    kt_status st = kt_video_open(path, &r);
    if (st != KT_OK)
        return st;
    const kt_video_info info = kt_video_reader_info(r);
    printf("  video: %dx%d px, %g fps, codec %s, %zu frames stated\n", info.width, info.height, info.frame_rate,
           info.fourcc[0] ? info.fourcc : "unknown", info.frame_count);
    kt_image *img = NULL;
    if ((st = kt_image_create(info.width, info.height, &img)) != KT_OK) {
        kt_video_close(r);
        return st;
    }
    size_t frames = 0;
    double first = 0.0, last = 0.0;
    for (int end = 0; st == KT_OK;) {
        double t = 0.0;
        if ((st = kt_video_read_gray(r, img, &t, &end)) != KT_OK || end)
            break;
        if (frames == 0)
            first = t;
        last = t;
        ++frames;
    }
    kt_image_destroy(img);
    kt_video_close(r);
    if (st != KT_OK)
        return st;
    printf("  frames decoded: %zu, timestamps %.3f .. %.3f s\n", frames, first, last);
    if (info.frame_count && frames != info.frame_count)
        printf("  note: the container states %zu frames (an estimate in some formats)\n", info.frame_count);
    return KT_OK;
}

/* Nonzero when the file starts with the tracks sidecar's magic (datasets/tracks_file.h). */
static int kt__is_sidecar(const char *path)
{
    char head[sizeof KT_TRACKS_MAGIC] = "";
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    size_t n = fread(head, 1, sizeof head - 1, f);
    fclose(f);
    head[n] = '\0';
    return strcmp(head, KT_TRACKS_MAGIC) == 0;
}

static kt_status kt__inspect_one(const char *path, const char *asf_path, double scale, int verbose)
{
    kt_file_kind kind = kt_file_kind_of(path);
    kt_status st = KT_OK;
    if (kind == KT_FILE_UNKNOWN && kt__is_sidecar(path)) {
        printf("%s: kinetag tracks\n", path);
        kt_marker_tracks *t = NULL;
        if ((st = kt_tracks_sidecar_read(path, &t)) == KT_OK) {
            size_t oriented = 0;
            for (size_t i = 0; i < t->frame_count * t->marker_count; ++i)
                oriented += (t->samples[i].flags & KT_SAMPLE_HAS_ORIENTATION) != 0;
            printf("  samples with an orientation: %zu\n", oriented);
            kt__inspect_tracks(t, verbose);
        }
        kt_marker_tracks_destroy(t);
        return st;
    }
    printf("%s: %s\n", path, kt_file_kind_name(kind));
    switch (kind) {
    case KT_FILE_BVH: {
        kt_bvh_options o = {scale, 0, KT_EULER_ZXY};
        kt_motion *m = NULL;
        if ((st = kt_bvh_read(path, &o, &m)) == KT_OK)
            st = kt__inspect_motion(m, scale, verbose);
        kt_motion_destroy(m);
        break;
    }
    case KT_FILE_ASF: {
        kt_asf *asf = NULL;
        if ((st = kt_asf_read(path, NULL, &asf)) == KT_OK)
            kt__print_skeleton(kt_asf_skeleton(asf), verbose);
        kt_asf_destroy(asf);
        break;
    }
    case KT_FILE_AMC: {
        if (!asf_path)
            return kt_fail(KT_ERR_INVALID_ARG, "%s: an AMC motion needs its skeleton: --asf SKELETON.asf", path);
        kt_motion *m = NULL;
        if ((st = kt_asf_amc_read(asf_path, path, NULL, &m)) == KT_OK)
            st = kt__inspect_motion(m, scale, verbose);
        kt_motion_destroy(m);
        break;
    }
    case KT_FILE_TRC: {
        kt_marker_tracks *t = NULL;
        kt_trc_info info;
        if ((st = kt_trc_read(path, &t, &info)) == KT_OK) {
            static const char *const units[] = {"m", "mm", "cm"};
            printf("  units: %s; rows %s\n", units[info.units],
                   info.uniform ? "every frame" : "a subset of the source frames");
            kt__inspect_tracks(t, verbose);
            kt_trc_info_release(&info);
        }
        kt_marker_tracks_destroy(t);
        break;
    }
    case KT_FILE_C3D: {
        kt_marker_tracks *t = NULL;
        kt_c3d_info info;
        if ((st = kt_c3d_read(path, NULL, &t, &info)) == KT_OK) {
            static const char *const proc[] = {"Intel", "DEC", "MIPS"};
            int pi = info.processor == KT_C3D_INTEL ? 0 : info.processor == KT_C3D_DEC ? 1 : 2;
            printf("  processor %s, %s points, units %s, frames %u..%u, analog: %zu channels at %g Hz\n", proc[pi],
                   info.float_data ? "float" : "integer", info.units, (unsigned)info.first_frame,
                   (unsigned)info.last_frame, info.analog_channels, info.analog_rate);
            kt__inspect_tracks(t, verbose);
        }
        kt_marker_tracks_destroy(t);
        break;
    }
    case KT_FILE_JSON:
        st = kt__inspect_json(path, verbose);
        break;
    case KT_FILE_OPENCV_YAML: {
        kt_camera cam;
        if ((st = kt_camera_read(path, &cam)) == KT_OK)
            printf("  camera: %dx%d px, fx %.2f fy %.2f cx %.2f cy %.2f, %d distortion coefficients\n", cam.width,
                   cam.height, cam.fx, cam.fy, cam.cx, cam.cy, (int)cam.distortion_count);
        break;
    }
    case KT_FILE_GLTF: {
        kt_gltf_character *c = NULL;
        if ((st = kt_gltf_read(path, NULL, &c)) == KT_OK)
            kt_gltf_character_print(c, stdout);
        kt_gltf_character_destroy(c);
        break;
    }
    case KT_FILE_VIDEO:
        st = kt__inspect_video(path);
        break;
    default:
        return kt_fail(KT_ERR_UNSUPPORTED,
                       "%s: unknown file type, expected .bvh .asf .amc .trc .c3d .json .yml .xml .glb .gltf, a video "
                       "or a kinetag tracks file",
                       path);
    }
    return st;
}

int kt_cmd_inspect(int argc, char **argv)
{
    const char *asf_path = NULL;
    double scale = 0.0;
    const kt_arg_option options[] = {
        {0, "asf", KT_ARG_STRING, &asf_path},
        {0, "scale", KT_ARG_DOUBLE, &scale},
    };
    const kt_arg_spec spec = {"inspect", options, sizeof options / sizeof options[0], 1, (size_t)argc,
                              kt__inspect_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    if (rc >= 0)
        return rc;
    if (scale < 0.0 || scale > 1e3) {
        free(pos);
        return kt_cli_usage_error("inspect", "--scale %g: expected metres per file unit in (0, 1000]", scale);
    }
    int verbose = kt_log_get_level() > KT_LOG_INFO;
    int exit_code = KT_EXIT_OK;
    for (size_t i = 0; i < npos; ++i) {
        if (kt_file_kind_of(pos[i]) == KT_FILE_UNKNOWN && !kt__is_sidecar(pos[i])) {
            int e = kt_cli_usage_error("inspect", "%s: unknown file type, expected .bvh .asf .amc .trc .c3d .json "
                                                  ".yml .xml .glb .gltf, a video (.avi .mp4 .mkv .mov .webm) or a "
                                                  "kinetag tracks file", pos[i]);
            if (exit_code == KT_EXIT_OK)
                exit_code = e;
            continue;
        }
        kt_status st = kt__inspect_one(pos[i], asf_path, scale, verbose);
        fflush(stdout); /* the summary before the error, in a pipe too */
        if (st != KT_OK) {
            int e = kt_cli_report_failure("inspect", st);
            if (exit_code == KT_EXIT_OK || e == KT_EXIT_FAILURE)
                exit_code = e;
        }
    }
    free(pos);
    return exit_code;
}
