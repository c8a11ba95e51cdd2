/* capture/camera_json.c: camera.json read through core/config.h, written through
 * core/atomic_file.h (schema in capture/camera.h and docs/formats.md). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "capture/camera.h"
#include "core/atomic_file.h"
#include "core/config.h"

static kt_status read_image_size(const kt_config *cfg, const json_t *root, kt_camera *cam)
{
    double v[2];
    size_t n;
    kt_status s = kt_config_get_numbers(cfg, root, "image_size", 2, 2, v, &n);
    if (s != KT_OK)
        return s;
    const json_t *arr = json_object_get(root, "image_size");
    for (size_t i = 0; i < 2; ++i)
        if (!(v[i] >= 1.0 && v[i] <= 1e6 && v[i] == floor(v[i])))
            return kt_config_fail_element(cfg, arr, i, KT_ERR_PARSE,
                                          "image %s must be a whole number of pixels in [1, 1000000], got %g",
                                          i == 0 ? "width" : "height", v[i]);
    cam->width = (int)v[0];
    cam->height = (int)v[1];
    return KT_OK;
}

static kt_status read_intrinsics(const kt_config *cfg, const json_t *root, kt_camera *cam)
{
    static const char *const keys[] = {"fx", "fy", "cx", "cy"};
    const json_t *in;
    kt_status s = kt_config_get_object(cfg, root, "intrinsics", &in);
    if (s == KT_OK)
        s = kt_config_check_keys(cfg, in, keys, 4);
    double *dst[4] = {&cam->fx, &cam->fy, &cam->cx, &cam->cy};
    /* 1e7 px bounds both: a focal length of 1e7 px is a field of view of 0.006 deg across
     * 1000 px, past any lens, so a larger value is a broken file (1e308 would overflow the
     * projection to infinity), not a camera. */
    for (size_t i = 0; s == KT_OK && i < 4; ++i) {
        if ((s = kt_config_get_number(cfg, in, keys[i], dst[i])) != KT_OK)
            break;
        if (i < 2 && !(*dst[i] > 0.0 && *dst[i] <= 1e7))
            s = kt_config_fail_key(cfg, in, keys[i], KT_ERR_PARSE, "focal length %g px, expected (0, 1e7] pixels",
                                   *dst[i]);
        else if (i >= 2 && !(fabs(*dst[i]) <= 1e7))
            s = kt_config_fail_key(cfg, in, keys[i], KT_ERR_PARSE, "principal point %g px, expected within 1e7 pixels",
                                   *dst[i]);
    }
    return s;
}

static kt_status read_distortion(const kt_config *cfg, const json_t *root, kt_camera *cam)
{
    if (!json_object_get(root, "distortion"))
        return KT_OK;
    double k[14];
    size_t n;
    kt_status s = kt_config_get_numbers(cfg, root, "distortion", 0, 14, k, &n);
    if (s != KT_OK)
        return s;
    if (n != 0 && n != 4 && n != 5 && n != 8)
        return kt_config_fail_key(cfg, root, "distortion", KT_ERR_PARSE,
                                  "expected 0, 4, 5 or 8 coefficients k1 k2 p1 p2 [k3 [k4 k5 k6]], got %zu%s", n,
                                  n == 12 || n == 14 ? " (thin-prism and tilt terms are not supported)" : "");
    for (size_t i = 0; i < n; ++i)
        cam->distortion[i] = k[i];
    cam->distortion_count = n;
    return KT_OK;
}

static kt_status read_pose(const kt_config *cfg, const json_t *root, kt_camera *cam)
{
    static const char *const keys[] = {"position", "rotation"};
    const json_t *pose;
    double p[3], q[4];
    size_t n;
    kt_status s = kt_config_get_object(cfg, root, "pose", &pose);
    if (s == KT_OK && (s = kt_config_check_keys(cfg, pose, keys, 2)) == KT_OK &&
        (s = kt_config_get_numbers(cfg, pose, "position", 3, 3, p, &n)) == KT_OK &&
        (s = kt_config_get_numbers(cfg, pose, "rotation", 4, 4, q, &n)) == KT_OK) {
        double qn = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(fabs(qn - 1.0) <= 1e-6))
            return kt_config_fail_key(cfg, pose, "rotation", KT_ERR_PARSE,
                                      "expected a unit quaternion [x, y, z, w] (|q| within 1e-6 of 1), got |q| = %.9g",
                                      qn);
        cam->world_from_camera = kt_xform_make(kt_vec3_make(p[0], p[1], p[2]), kt_quat_make(q[0], q[1], q[2], q[3]));
    }
    return s;
}

static kt_status read_config(const kt_config *cfg, kt_camera *out)
{
    static const char *const keys[] = {"image_size", "intrinsics", "distortion", "pose", "rms", "frame_offset"};
    const json_t *root = kt_config_root(cfg);
    kt_camera cam = kt_camera_make(0, 0, 0.0, 0.0, 0.0, 0.0);
    kt_status s;
    if (!json_is_object(root))
        return kt_config_fail_value(cfg, root, KT_ERR_PARSE, "expected an object with the camera's keys, got %s",
                                    kt_config_type_name(root));
    if ((s = kt_config_check_keys(cfg, root, keys, sizeof keys / sizeof keys[0])) != KT_OK ||
        (s = read_image_size(cfg, root, &cam)) != KT_OK || (s = read_intrinsics(cfg, root, &cam)) != KT_OK ||
        (s = read_distortion(cfg, root, &cam)) != KT_OK || (s = read_pose(cfg, root, &cam)) != KT_OK ||
        (s = kt_config_get_number_or(cfg, root, "rms", 0.0, &cam.rms)) != KT_OK ||
        (s = kt_config_get_int_or(cfg, root, "frame_offset", INT64_MIN, INT64_MAX, 0, &cam.frame_offset)) != KT_OK)
        return s;
    if (!(cam.rms >= 0.0))
        return kt_config_fail_key(cfg, root, "rms", KT_ERR_PARSE, "reprojection RMS must be >= 0 (pixels), got %g",
                                  cam.rms);
    /* Every field was checked with its position above; this catches only what the
     * per-key checks do not express, and names the file. */
    if ((s = kt_camera_validate(&cam)) != KT_OK) {
        char why[KT_STATUS_DETAIL_MAX];
        snprintf(why, sizeof why, "%s", kt_status_detail());
        return kt_fail(KT_ERR_PARSE, "%s: %s", kt_config_name(cfg), why);
    }
    *out = cam;
    return KT_OK;
}

kt_status kt_camera_read_string(const char *text, const char *display_name, kt_camera *out)
{
    if (!text || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_camera_read_string: text and out must be given");
    kt_config *cfg;
    kt_status s = kt_config_load_string(text, display_name, &cfg);
    if (s != KT_OK)
        return s;
    s = read_config(cfg, out);
    kt_config_destroy(cfg);
    return s;
}

static int is_opencv_file(const char *path)
{
    static const char *const ext[] = {".yml", ".yaml", ".xml"};
    const char *dot = strrchr(path, '.');
    if (!dot || strchr(dot, '/'))
        return 0;
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; ++i)
        if (strcasecmp(dot, ext[i]) == 0)
            return 1;
    return 0;
}

kt_status kt_camera_read(const char *path, kt_camera *out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_camera_read: path and out must be given");
    if (is_opencv_file(path))
        return kt_camera_read_opencv(path, out);
    kt_config *cfg;
    kt_status s = kt_config_load(path, &cfg);
    if (s != KT_OK)
        return s;
    s = read_config(cfg, out);
    kt_config_destroy(cfg);
    return s;
}

/* %.17g prints every double so that strtod gives it back bit for bit. */
static void write_numbers(FILE *f, const double *v, size_t n)
{
    fputc('[', f);
    for (size_t i = 0; i < n; ++i)
        fprintf(f, "%s%.17g", i ? ", " : "", v[i]);
    fputc(']', f);
}

kt_status kt_camera_write(const kt_camera *cam, const char *path)
{
    if (!path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_camera_write: path must be given");
    kt_status s = kt_camera_validate(cam);
    if (s != KT_OK)
        return s;
    kt_atomic_file *af;
    if ((s = kt_atomic_file_open(path, &af)) != KT_OK)
        return s;
    FILE *f = kt_atomic_file_stream(af);
    kt_vec3 t = cam->world_from_camera.t;
    kt_quat q = cam->world_from_camera.q;
    double pos[3] = {t.x, t.y, t.z}, rot[4] = {q.x, q.y, q.z, q.w};
    fprintf(f, "{\n  \"image_size\": [%d, %d],\n", cam->width, cam->height);
    fprintf(f, "  \"intrinsics\": {\"fx\": %.17g, \"fy\": %.17g, \"cx\": %.17g, \"cy\": %.17g},\n", cam->fx, cam->fy,
            cam->cx, cam->cy);
    fputs("  \"distortion\": ", f);
    write_numbers(f, cam->distortion, cam->distortion_count);
    fputs(",\n  \"pose\": {\"position\": ", f);
    write_numbers(f, pos, 3);
    fputs(", \"rotation\": ", f);
    write_numbers(f, rot, 4);
    fprintf(f, "},\n  \"rms\": %.17g,\n  \"frame_offset\": %lld\n}\n", cam->rms, (long long)cam->frame_offset);
    return kt_atomic_file_commit(af);
}
