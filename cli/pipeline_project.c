/* cli/pipeline_project.c: project.json (docs/formats.md, "Project") through core/config.h,
 * so every error reads "project.json:line:column: ...", and unknown keys are errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/config.h"

void kt_project_defaults(kt_project *p)
{
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "take");
    p->calibrate = 1;
    p->contacts = 1;
    p->report = 1;
    p->synth_cameras = 2;
    p->synth_width = 640;
    p->synth_height = 360;
    p->synth_fps = 30.0;
    p->synth_seed = 1;
}

void kt_project_release(kt_project *p)
{
    if (!p)
        return;
    free(p->synth_motion);
    free(p->synth_rig);
    for (size_t i = 0; i < KT_PROJECT_MAX_CAMERAS; ++i) {
        free(p->videos[i]);
        free(p->camera_files[i]);
    }
    free(p->markerset);
    free(p->axes);
    for (size_t i = 0; i < KT_PROJECT_MAX_CHARACTERS; ++i)
        free(p->characters[i]);
    memset(p, 0, sizeof *p);
}

/* base/rel unless rel is absolute or a "builtin:" name. */
static char *kt__resolve(const char *base, const char *rel)
{
    size_t nb = strlen(base), nr = strlen(rel);
    int keep = rel[0] == '/' || strncmp(rel, "builtin:", 8) == 0 || nb == 0 || strcmp(base, ".") == 0;
    char *s = malloc(keep ? nr + 1 : nb + nr + 2);
    if (!s)
        return NULL;
    if (keep)
        memcpy(s, rel, nr + 1);
    else
        snprintf(s, nb + nr + 2, "%s/%s", base, rel);
    return s;
}

typedef struct kt__pctx {
    kt_config *cfg;
    const char *base;
} kt__pctx;

static kt_status kt__path(kt__pctx *c, const json_t *obj, const char *key, int required, char **out)
{
    const char *v = NULL;
    kt_status s = required ? kt_config_get_string(c->cfg, obj, key, &v)
                           : kt_config_get_string_or(c->cfg, obj, key, NULL, &v);
    if (s != KT_OK || !v)
        return s;
    if (!v[0])
        return kt_config_fail_key(c->cfg, obj, key, KT_ERR_PARSE, "expected a path, got an empty string");
    char *r = kt__resolve(c->base, v);
    if (!r)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "project: out of memory");
    free(*out);
    *out = r;
    return KT_OK;
}

static kt_status kt__nonneg(kt__pctx *c, const json_t *obj, const char *key, double def, double *out)
{
    double v = def;
    kt_status s = kt_config_get_number_or(c->cfg, obj, key, def, &v);
    if (s == KT_OK && !(v >= 0.0 && isfinite(v)))
        s = kt_config_fail_key(c->cfg, obj, key, KT_ERR_PARSE, "must be a number >= 0, got %g", v);
    if (s == KT_OK)
        *out = v;
    return s;
}

static kt_status kt__flag(kt__pctx *c, const json_t *obj, const char *key, int *out)
{
    bool b = *out != 0;
    kt_status s = kt_config_get_bool_or(c->cfg, obj, key, b, &b);
    if (s == KT_OK)
        *out = b;
    return s;
}

static kt_status kt__synth(kt__pctx *c, const json_t *o, kt_project *p)
{
    static const char *const keys[] = {"motion", "bvh_scale", "seconds", "fps",  "rig",  "cameras",
                                       "width",  "height",    "seed",    "noise", "blur", "large_tags",
                                       "threads"};
    kt_status s = kt_config_check_keys(c->cfg, o, keys, sizeof keys / sizeof keys[0]);
    int64_t cams = (int64_t)p->synth_cameras, w = p->synth_width, h = p->synth_height, seed = 1, blur = 0,
            threads = p->synth_threads;
    if (s == KT_OK)
        s = kt__path(c, o, "motion", 0, &p->synth_motion);
    if (s == KT_OK && !p->synth_motion && !(p->synth_motion = kt__resolve(".", "builtin:walk")))
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "project: out of memory");
    if (s == KT_OK && strncmp(p->synth_motion, "builtin:", 8) == 0 && strcmp(p->synth_motion, "builtin:walk") != 0 &&
        strcmp(p->synth_motion, "builtin:wave") != 0)
        s = kt_config_fail_key(c->cfg, o, "motion", KT_ERR_PARSE,
                               "unknown built-in motion '%s' (expected builtin:walk or builtin:wave)", p->synth_motion);
    if (s == KT_OK)
        s = kt__nonneg(c, o, "bvh_scale", 0.0, &p->synth_bvh_scale);
    if (s == KT_OK)
        s = kt__nonneg(c, o, "seconds", 0.0, &p->synth_seconds);
    if (s == KT_OK && p->synth_seconds > 3600.0)
        s = kt_config_fail_key(c->cfg, o, "seconds", KT_ERR_PARSE, "at most 3600, got %g", p->synth_seconds);
    if (s == KT_OK)
        s = kt__nonneg(c, o, "fps", p->synth_fps, &p->synth_fps);
    if (s == KT_OK && !(p->synth_fps >= 1.0 && p->synth_fps <= 1000.0))
        s = kt_config_fail_key(c->cfg, o, "fps", KT_ERR_PARSE, "must be in [1, 1000], got %g", p->synth_fps);
    if (s == KT_OK)
        s = kt__path(c, o, "rig", 0, &p->synth_rig);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "cameras", 1, 8, cams, &cams);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "width", 64, 8192, w, &w);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "height", 64, 8192, h, &h);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "seed", 0, INT64_MAX, seed, &seed);
    if (s == KT_OK)
        s = kt__nonneg(c, o, "noise", 0.0, &p->synth_noise);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "blur", 0, 16, blur, &blur);
    if (s == KT_OK)
        s = kt__flag(c, o, "large_tags", &p->synth_large_tags);
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "threads", 0, 64, threads, &threads);
    if (s == KT_OK) {
        p->synth_cameras = (size_t)cams;
        p->synth_width = (int)w;
        p->synth_height = (int)h;
        p->synth_seed = (uint64_t)seed;
        p->synth_blur = (int)blur;
        p->synth_threads = (int)threads;
        p->has_synth = 1;
    }
    return s;
}

static kt_status kt__cameras(kt__pctx *c, const json_t *root, const json_t *arr, kt_project *p)
{
    size_t n = json_array_size(arr);
    if (n == 0 || n > KT_PROJECT_MAX_CAMERAS)
        return kt_config_fail_key(c->cfg, root, "cameras", KT_ERR_PARSE, "expected 1 to %d cameras, got %zu",
                                  KT_PROJECT_MAX_CAMERAS, n);
    static const char *const keys[] = {"video", "camera"};
    for (size_t i = 0; i < n; ++i) {
        const json_t *o = NULL;
        kt_status s = kt_config_get_element_object(c->cfg, arr, i, &o);
        if (s == KT_OK)
            s = kt_config_check_keys(c->cfg, o, keys, 2);
        if (s == KT_OK)
            s = kt__path(c, o, "video", 1, &p->videos[i]);
        if (s == KT_OK)
            s = kt__path(c, o, "camera", 1, &p->camera_files[i]);
        if (s != KT_OK)
            return s;
    }
    p->camera_count = n;
    return KT_OK;
}

static kt_status kt__actor(kt__pctx *c, const json_t *o, kt_project *p)
{
    static const char *const keys[] = {"calibrate", "window", "window_frames", "height", "axes"};
    kt_status s = kt_config_check_keys(c->cfg, o, keys, sizeof keys / sizeof keys[0]);
    if (s == KT_OK)
        s = kt__flag(c, o, "calibrate", &p->calibrate);
    const json_t *w = NULL;
    if (s == KT_OK)
        s = kt_config_get_array_or(c->cfg, o, "window", NULL, &w);
    if (s == KT_OK && w) {
        double v[2];
        size_t n = 0;
        s = kt_config_get_numbers(c->cfg, o, "window", 2, 2, v, &n);
        if (s == KT_OK && !(v[0] >= 0.0 && v[1] > v[0] && isfinite(v[1])))
            s = kt_config_fail_key(c->cfg, o, "window", KT_ERR_PARSE,
                                   "expected [start, end] seconds with 0 <= start < end, got [%g, %g]", v[0], v[1]);
        if (s == KT_OK) {
            p->window_start = v[0];
            p->window_end = v[1];
        }
    }
    int64_t wf = 0;
    if (s == KT_OK)
        s = kt_config_get_int_or(c->cfg, o, "window_frames", 2, 100000, 0, &wf);
    if (s == KT_OK)
        p->window_frames = (size_t)wf;
    if (s == KT_OK)
        s = kt__nonneg(c, o, "height", 0.0, &p->actor_height);
    if (s == KT_OK && p->actor_height != 0.0 && !(p->actor_height >= 0.5 && p->actor_height <= 3.0))
        s = kt_config_fail_key(c->cfg, o, "height", KT_ERR_PARSE, "must be in [0.5, 3] m, got %g", p->actor_height);
    const char *axes = NULL;
    if (s == KT_OK)
        s = kt_config_get_string_or(c->cfg, o, "axes", NULL, &axes);
    if (s == KT_OK && axes) {
        if (strcmp(axes, "kinetag") && strcmp(axes, "auto") && strcmp(axes, "opensim") && strcmp(axes, "z-up"))
            return kt_config_fail_key(c->cfg, o, "axes", KT_ERR_PARSE,
                                      "expected \"kinetag\", \"auto\", \"opensim\" or \"z-up\", got \"%s\"", axes);
        free(p->axes);
        if (!(p->axes = kt__resolve(".", axes)))
            return kt_fail(KT_ERR_OUT_OF_MEMORY, "project: out of memory");
    }
    return s;
}

static kt_status kt__characters(kt__pctx *c, const json_t *root, const json_t *arr, kt_project *p)
{
    size_t n = json_array_size(arr);
    if (n == 0 || n > KT_PROJECT_MAX_CHARACTERS)
        return kt_config_fail_key(c->cfg, root, "characters", KT_ERR_PARSE, "expected 1 to %d characters, got %zu",
                                  KT_PROJECT_MAX_CHARACTERS, n);
    for (size_t i = 0; i < n; ++i) {
        const json_t *v = json_array_get(arr, i);
        if (!json_is_string(v) || !json_string_value(v)[0])
            return kt_config_fail_element(c->cfg, arr, i, KT_ERR_PARSE,
                                          "expected a character path or \"builtin:tall\" / \"builtin:stocky\"");
        const char *name = json_string_value(v);
        if (strncmp(name, "builtin:", 8) == 0 && strcmp(name, "builtin:tall") && strcmp(name, "builtin:stocky"))
            return kt_config_fail_element(c->cfg, arr, i, KT_ERR_PARSE,
                                          "unknown built-in character '%s' (expected builtin:tall or builtin:stocky)",
                                          name);
        if (!(p->characters[i] = kt__resolve(c->base, name)))
            return kt_fail(KT_ERR_OUT_OF_MEMORY, "project: out of memory");
    }
    p->character_count = n;
    return KT_OK;
}

static kt_status kt__project(kt__pctx *c, kt_project *p)
{
    const json_t *root = kt_config_root(c->cfg);
    if (!json_is_object(root))
        return kt_config_fail_value(c->cfg, root, KT_ERR_PARSE, "expected an object");
    static const char *const keys[] = {"name",       "synth",   "cameras", "markerset", "track",
                                       "actor",      "characters", "retarget", "report"};
    kt_status s = kt_config_check_keys(c->cfg, root, keys, sizeof keys / sizeof keys[0]);
    const char *name = NULL;
    if (s == KT_OK)
        s = kt_config_get_string_or(c->cfg, root, "name", NULL, &name);
    if (s == KT_OK && name) {
        size_t n = strlen(name);
        int ok = n > 0 && n < KT_PROJECT_NAME_MAX;
        for (size_t i = 0; ok && i < n; ++i)
            ok = (name[i] >= 'a' && name[i] <= 'z') || (name[i] >= 'A' && name[i] <= 'Z') ||
                 (name[i] >= '0' && name[i] <= '9') || name[i] == '_' || name[i] == '-' || name[i] == '.';
        if (!ok)
            return kt_config_fail_key(c->cfg, root, "name", KT_ERR_PARSE,
                                      "expected 1 to %d letters, digits, '_', '-' or '.'", KT_PROJECT_NAME_MAX - 1);
        snprintf(p->name, sizeof p->name, "%s", name);
    }
    const json_t *o = NULL;
    if (s == KT_OK)
        s = kt_config_get_object_or(c->cfg, root, "synth", NULL, &o);
    if (s == KT_OK && o)
        s = kt__synth(c, o, p);
    const json_t *arr = NULL;
    if (s == KT_OK)
        s = kt_config_get_array_or(c->cfg, root, "cameras", NULL, &arr);
    if (s == KT_OK && arr && p->has_synth)
        return kt_config_fail_key(c->cfg, root, "cameras", KT_ERR_PARSE,
                                  "give either \"synth\" (render the cameras) or \"cameras\", not both");
    if (s == KT_OK && arr)
        s = kt__cameras(c, root, arr, p);
    if (s == KT_OK && !arr && !p->has_synth)
        return kt_config_fail_value(c->cfg, root, KT_ERR_PARSE, "expected \"cameras\" or \"synth\"");
    if (s == KT_OK)
        s = kt__path(c, root, "markerset", 0, &p->markerset);
    if (s == KT_OK && !p->markerset && !p->has_synth)
        return kt_config_fail_value(c->cfg, root, KT_ERR_PARSE, "expected \"markerset\" (required with \"cameras\")");
    if (s == KT_OK)
        s = kt_config_get_object_or(c->cfg, root, "track", NULL, &o);
    if (s == KT_OK && o) {
        static const char *const tk[] = {"smooth_hz", "threads", "overlay", "quad_decimate", "fps"};
        int64_t th = 0;
        s = kt_config_check_keys(c->cfg, o, tk, sizeof tk / sizeof tk[0]);
        if (s == KT_OK)
            s = kt__nonneg(c, o, "smooth_hz", 0.0, &p->smooth_hz);
        if (s == KT_OK)
            s = kt_config_get_int_or(c->cfg, o, "threads", 0, 64, 0, &th);
        if (s == KT_OK)
            s = kt__flag(c, o, "overlay", &p->overlay);
        if (s == KT_OK)
            s = kt__nonneg(c, o, "quad_decimate", 0.0, &p->quad_decimate);
        if (s == KT_OK && p->quad_decimate != 0.0 && !(p->quad_decimate >= 1.0 && p->quad_decimate <= 8.0))
            s = kt_config_fail_key(c->cfg, o, "quad_decimate", KT_ERR_PARSE, "must be 0 (default) or in [1, 8], got %g",
                                   p->quad_decimate);
        if (s == KT_OK)
            s = kt__nonneg(c, o, "fps", 0.0, &p->track_fps);
        if (s == KT_OK && p->track_fps != 0.0 && !(p->track_fps >= 1.0 && p->track_fps <= 1000.0))
            s = kt_config_fail_key(c->cfg, o, "fps", KT_ERR_PARSE, "must be 0 (the videos' own) or in [1, 1000], got %g",
                                   p->track_fps);
        p->threads = (int)th;
    }
    if (s == KT_OK)
        s = kt_config_get_object_or(c->cfg, root, "actor", NULL, &o);
    if (s == KT_OK && o)
        s = kt__actor(c, o, p);
    if (s == KT_OK)
        s = kt_config_get_array(c->cfg, root, "characters", &arr);
    if (s == KT_OK)
        s = kt__characters(c, root, arr, p);
    if (s == KT_OK)
        s = kt_config_get_object_or(c->cfg, root, "retarget", NULL, &o);
    if (s == KT_OK && o) {
        static const char *const rk[] = {"contacts"};
        s = kt_config_check_keys(c->cfg, o, rk, 1);
        if (s == KT_OK)
            s = kt__flag(c, o, "contacts", &p->contacts);
    }
    if (s == KT_OK)
        s = kt__flag(c, root, "report", &p->report);
    return s;
}

kt_status kt_project_read_string(const char *text, const char *display_name, const char *base_dir, kt_project *out)
{
    if (!text || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_project_read_string: NULL argument");
    kt__pctx c = {NULL, base_dir ? base_dir : "."};
    kt_status s = kt_config_load_string(text, display_name ? display_name : "project.json", &c.cfg);
    if (s != KT_OK)
        return s;
    kt_project p;
    kt_project_defaults(&p);
    s = kt__project(&c, &p);
    kt_config_destroy(c.cfg);
    if (s != KT_OK) {
        kt_project_release(&p);
        return s;
    }
    *out = p;
    return KT_OK;
}

kt_status kt_project_read(const char *path, kt_project *out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_project_read: NULL argument");
    char *text = NULL;
    size_t n = 0;
    kt_status s = kt_file_read_all(path, &text, &n);
    if (s != KT_OK)
        return s;
    if (strlen(text) != n) {
        free(text);
        return kt_fail(KT_ERR_PARSE, "%s: holds a NUL byte", path);
    }
    char base[4096];
    const char *slash = strrchr(path, '/');
    if (slash)
        snprintf(base, sizeof base, "%.*s", (int)(slash - path), path);
    else
        snprintf(base, sizeof base, ".");
    if (slash && slash == path)
        snprintf(base, sizeof base, "/");
    s = kt_project_read_string(text, path, base, out);
    free(text);
    return s;
}
