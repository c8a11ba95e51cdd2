/* datasets/render_rig.c: the default rig around the capture volume and the rig file
 * (render.h, docs/formats.md "Rig"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "core/config.h"
#include "datasets/render.h"

#define KT__PI 3.14159265358979323846

kt_status kt_render_rig_default(size_t count, const kt_render_rig_options *options, kt_camera *out)
{
    if (!out || count < 1 || count > 8)
        return kt_fail(KT_ERR_INVALID_ARG, "render rig: %zu cameras, expected 1..8", count);
    kt_render_rig_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    int w = o.width ? o.width : 1280, h = o.height ? o.height : 720;
    double fov = o.hfov_deg != 0.0 ? o.hfov_deg : 60.0, radius = o.radius != 0.0 ? o.radius : 3.5;
    double ch = o.camera_height != 0.0 ? o.camera_height : 1.4;
    kt_vec3 target = kt_vec3_norm(o.target) > 0.0 ? o.target : kt_vec3_make(0.0, 0.95, 0.0);
    double k1 = o.k1, k2 = o.k2;
    if (k1 == 0.0 && k2 == 0.0) {
        k1 = -0.08;
        k2 = 0.02;
    }
    if (w < 1 || h < 1 || w > KT_IMAGE_MAX_SIDE || h > KT_IMAGE_MAX_SIDE || !(fov > 1.0 && fov < 170.0) ||
        !(radius > 0.0) || !isfinite(radius) || !isfinite(ch) || !isfinite(k1) || !isfinite(k2) ||
        !isfinite(o.start_deg))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "render rig: size 1..%d, hfov (1, 170) degrees, radius > 0 and finite values expected",
                       KT_IMAGE_MAX_SIDE);
    double f = 0.5 * w / tan(0.5 * fov * KT__PI / 180.0);
    for (size_t i = 0; i < count; ++i) {
        double az = (o.start_deg + 360.0 * (double)i / (double)count) * KT__PI / 180.0;
        kt_camera c = kt_camera_make(w, h, f, f, 0.5 * (w - 1), 0.5 * (h - 1));
        c.distortion[0] = k1;
        c.distortion[1] = k2;
        c.distortion_count = 5;
        kt_vec3 eye = kt_vec3_make(target.x + radius * sin(az), ch, target.z + radius * cos(az));
        c.world_from_camera = kt_camera_pose_look_at(eye, target, kt_vec3_make(0, 1, 0));
        out[i] = c;
    }
    return KT_OK;
}

/* The folder part of path including its '/', or "" for a bare name. */
static void kt__dir_of(const char *path, char *dir, size_t cap)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) + 1 : 0;
    if (n >= cap)
        n = cap - 1;
    memcpy(dir, path, n);
    dir[n] = '\0';
}

kt_status kt_render_rig_read(const char *path, kt_camera *out, size_t capacity, size_t *count)
{
    if (!path || !out || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_render_rig_read: NULL argument");
    kt_config *cfg = NULL;
    kt_status s = kt_config_load(path, &cfg);
    if (s != KT_OK)
        return s;
    const json_t *root = kt_config_root(cfg), *arr = NULL;
    static const char *const keys[] = {"cameras"};
    char dir[4096];
    kt__dir_of(path, dir, sizeof dir);
    if (!json_is_object(root))
        s = kt_config_fail_value(cfg, root, KT_ERR_PARSE, "expected an object {\"cameras\": [...]}");
    if (s == KT_OK && (s = kt_config_check_keys(cfg, root, keys, 1)) == KT_OK)
        s = kt_config_get_array(cfg, root, "cameras", &arr);
    size_t n = arr ? json_array_size(arr) : 0;
    if (s == KT_OK && (n == 0 || n > capacity))
        s = kt_config_fail_key(cfg, root, "cameras", KT_ERR_PARSE, "%zu cameras, expected 1..%zu", n, capacity);
    kt_camera *tmp = s == KT_OK ? malloc(n * sizeof *tmp) : NULL;
    if (s == KT_OK && !tmp)
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    for (size_t i = 0; s == KT_OK && i < n; ++i) {
        const json_t *e = json_array_get(arr, i);
        if (!json_is_string(e) || json_string_length(e) == 0) {
            s = kt_config_fail_element(cfg, arr, i, KT_ERR_PARSE, "expected a camera.json path, got %s",
                                       kt_config_type_name(e));
            break;
        }
        const char *rel = json_string_value(e);
        char full[8192];
        snprintf(full, sizeof full, "%s%s", rel[0] == '/' ? "" : dir, rel);
        kt_status cs = kt_camera_read(full, &tmp[i]);
        if (cs != KT_OK) {
            char inner[KT_STATUS_DETAIL_MAX];
            snprintf(inner, sizeof inner, "%s", kt_status_detail());
            s = kt_config_fail_element(cfg, arr, i, cs, "%s", inner);
        }
    }
    kt_config_destroy(cfg);
    if (s == KT_OK) {
        memcpy(out, tmp, n * sizeof *tmp);
        *count = n;
    }
    free(tmp);
    return s;
}

kt_status kt_render_rig_write(const char *path, const kt_camera *cameras, size_t count)
{
    if (!path || !cameras || count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_render_rig_write: path and at least one camera expected");
    char dir[4096];
    kt__dir_of(path, dir, sizeof dir);
    for (size_t i = 0; i < count; ++i) {
        char p[8192];
        snprintf(p, sizeof p, "%scam%zu.json", dir, i);
        kt_status s = kt_camera_write(&cameras[i], p);
        if (s != KT_OK)
            return s;
    }
    kt_atomic_file *f = NULL;
    kt_status s = kt_atomic_file_open(path, &f);
    if (s != KT_OK)
        return s;
    FILE *fp = kt_atomic_file_stream(f);
    fprintf(fp, "{\n  \"cameras\": [");
    for (size_t i = 0; i < count; ++i)
        fprintf(fp, "%s\"cam%zu.json\"", i ? ", " : "", i);
    fprintf(fp, "]\n}\n");
    return kt_atomic_file_commit(f);
}
