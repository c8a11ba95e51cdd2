/* capture/markerset_json.c: the markerset JSON file (schema in markerset.h), read
 * through core/config.h so every error points at file:line:column, written through
 * core/atomic_file.h. */
#include "capture/markerset.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "core/atomic_file.h"
#include "core/config.h"

/* Hand-typed quaternions such as (0, 0.7071, 0, 0.7071) are off by ~1e-5. */
#define KT__QUAT_NORM_TOL 1e-3

/* Re-raises the last failure as `s` with "<where>: " in front of its detail (copied
 * first: kt_fail writes the buffer kt_status_detail returns). */
static kt_status kt__prefix_detail(kt_status s, const char *where)
{
    char detail[KT_STATUS_DETAIL_MAX];
    snprintf(detail, sizeof detail, "%s", kt_status_detail());
    return kt_fail(s, "%s: %s", where, detail);
}

static kt_status kt__read_name(const kt_config *cfg, const json_t *obj, const char *key, char *dst, size_t cap)
{
    const char *s;
    kt_status st = kt_config_get_string(cfg, obj, key, &s);
    if (st != KT_OK)
        return st;
    size_t n = strlen(s);
    if (n == 0 || n >= cap)
        return kt_config_fail_key(cfg, obj, key, KT_ERR_PARSE, "'%.80s' has %zu bytes, expected 1..%zu", s, n,
                                  cap - 1);
    memcpy(dst, s, n + 1);
    return KT_OK;
}

static kt_status kt__read_vec3(const kt_config *cfg, const json_t *obj, const char *key, kt_vec3 *out)
{
    double v[3];
    size_t n;
    kt_status st = kt_config_get_numbers(cfg, obj, key, 3, 3, v, &n);
    if (st == KT_OK)
        *out = kt_vec3_make(v[0], v[1], v[2]);
    return st;
}

static kt_status kt__read_size(const kt_config *cfg, const json_t *obj, const char *key, double *out)
{
    double s;
    kt_status st = kt_config_get_number(cfg, obj, key, &s);
    if (st != KT_OK)
        return st;
    if (!(s > 0.0 && s <= KT_MARKERSET_SIZE_MAX))
        return kt_config_fail_key(cfg, obj, key, KT_ERR_PARSE, "size %g m, expected a size in (0, %g] m", s,
                                  KT_MARKERSET_SIZE_MAX);
    *out = s;
    return KT_OK;
}

/* "rotation" or "rotation_deg" (at most one); *given says whether either was there. */
static kt_status kt__read_rotation(const kt_config *cfg, const json_t *tag, kt_quat *q, int *given)
{
    int has_q = json_object_get(tag, "rotation") != NULL, has_deg = json_object_get(tag, "rotation_deg") != NULL;
    *given = has_q || has_deg;
    if (has_q && has_deg)
        return kt_config_fail_key(cfg, tag, "rotation_deg", KT_ERR_PARSE,
                                  "give either 'rotation' (quaternion) or 'rotation_deg', not both");
    double v[4];
    size_t n;
    kt_status st;
    if (has_deg) {
        if ((st = kt_config_get_numbers(cfg, tag, "rotation_deg", 3, 3, v, &n)) != KT_OK)
            return st;
        *q = kt_markerset_rotation_from_deg(v[0], v[1], v[2]);
    } else if (has_q) {
        if ((st = kt_config_get_numbers(cfg, tag, "rotation", 4, 4, v, &n)) != KT_OK)
            return st;
        kt_quat r = kt_quat_make(v[0], v[1], v[2], v[3]);
        double norm = kt_quat_norm(r);
        if (!(fabs(norm - 1.0) <= KT__QUAT_NORM_TOL))
            return kt_config_fail_key(cfg, tag, "rotation", KT_ERR_PARSE,
                                      "quaternion [x, y, z, w] has norm %g, expected 1 (within %g)", norm,
                                      KT__QUAT_NORM_TOL);
        /* Quaternions unit to rounding stay bit for bit, so write -> read is lossless
         * (renormalising would move their last bits on every round trip). */
        *q = fabs(norm - 1.0) <= 1e-15 ? r : kt_quat_scale(r, 1.0 / norm);
    }
    return KT_OK;
}

static kt_status kt__read_tag(const kt_config *cfg, const json_t *tags, size_t i, kt_markerset *ms)
{
    static const char *const keys[] = {"id", "bone", "size", "position", "rotation", "rotation_deg", "calibrate"};
    const json_t *tag;
    int64_t id;
    bool calibrate = false;
    int has_rot = 0;
    char bone[KT_NAME_MAX];
    kt_markerset_tag_desc d;
    memset(&d, 0, sizeof d);
    d.pose = kt_xform_identity();
    kt_status st;
    if ((st = kt_config_get_element_object(cfg, tags, i, &tag)) != KT_OK ||
        (st = kt_config_check_keys(cfg, tag, keys, sizeof keys / sizeof keys[0])) != KT_OK ||
        (st = kt_config_get_int(cfg, tag, "id", 0, INT32_MAX, &id)) != KT_OK ||
        (st = kt__read_name(cfg, tag, "bone", bone, sizeof bone)) != KT_OK ||
        (st = kt_config_get_bool_or(cfg, tag, "calibrate", false, &calibrate)) != KT_OK)
        return st;
    int found = kt_markerset_find_tag(ms, (int)id);
    if (found >= 0)
        return kt_config_fail_key(cfg, tag, "id", KT_ERR_PARSE, "duplicate tag id %d (also tags[%d])", (int)id, found);
    if (json_object_get(tag, "size") && (st = kt__read_size(cfg, tag, "size", &d.size)) != KT_OK)
        return st;
    int has_pos = json_object_get(tag, "position") != NULL;
    if (has_pos && (st = kt__read_vec3(cfg, tag, "position", &d.pose.t)) != KT_OK)
        return st;
    if ((st = kt__read_rotation(cfg, tag, &d.pose.q, &has_rot)) != KT_OK)
        return st;
    if (!calibrate && (!has_pos || !has_rot))
        return kt_config_fail_element(cfg, tags, i, KT_ERR_PARSE,
                                      "tag %d has no '%s'; a tag's pose must be given (position and rotation or "
                                      "rotation_deg) unless \"calibrate\": true",
                                      (int)id, has_pos ? "rotation" : "position");
    d.id = (int)id;
    d.bone = bone;
    d.calibrate = calibrate;
    return kt_markerset_add_tag(ms, &d);
}

static kt_status kt__read_marker(const kt_config *cfg, const json_t *markers, size_t i, kt_markerset *ms)
{
    static const char *const keys[] = {"name", "bone", "offset"};
    const json_t *m;
    char name[KT_NAME_MAX], bone[KT_NAME_MAX];
    kt_vec3 offset = kt_vec3_zero();
    kt_status st;
    if ((st = kt_config_get_element_object(cfg, markers, i, &m)) != KT_OK ||
        (st = kt_config_check_keys(cfg, m, keys, sizeof keys / sizeof keys[0])) != KT_OK ||
        (st = kt__read_name(cfg, m, "name", name, sizeof name)) != KT_OK ||
        (st = kt__read_name(cfg, m, "bone", bone, sizeof bone)) != KT_OK)
        return st;
    int found = kt_markerset_find_marker(ms, name);
    if (found >= 0)
        return kt_config_fail_key(cfg, m, "name", KT_ERR_PARSE, "duplicate marker name '%s' (also markers[%d])", name,
                                  found);
    int has_offset = json_object_get(m, "offset") != NULL;
    if (has_offset && (st = kt__read_vec3(cfg, m, "offset", &offset)) != KT_OK)
        return st;
    return kt_markerset_add_marker(ms, name, bone, has_offset ? &offset : NULL);
}

static kt_status kt__read_config(const kt_config *cfg, kt_markerset **out)
{
    static const char *const keys[] = {"family", "tag_size", "tags", "markers"};
    const json_t *root = kt_config_root(cfg), *tags = NULL, *markers = NULL;
    if (!json_is_object(root))
        return kt_config_fail_value(cfg, root, KT_ERR_PARSE, "a markerset must be an object, got %s",
                                    kt_config_type_name(root));
    char family[KT_TAG_FAMILY_MAX];
    double tag_size = 0.0;
    kt_status st;
    if ((st = kt_config_check_keys(cfg, root, keys, sizeof keys / sizeof keys[0])) != KT_OK ||
        (st = kt__read_name(cfg, root, "family", family, sizeof family)) != KT_OK ||
        (st = kt__read_size(cfg, root, "tag_size", &tag_size)) != KT_OK ||
        (st = kt_config_get_array_or(cfg, root, "tags", NULL, &tags)) != KT_OK ||
        (st = kt_config_get_array_or(cfg, root, "markers", NULL, &markers)) != KT_OK)
        return st;
    kt_markerset *ms = NULL;
    if ((st = kt_markerset_create(family, tag_size, &ms)) != KT_OK)
        return st;
    for (size_t i = 0; st == KT_OK && i < json_array_size(tags); ++i)
        st = kt__read_tag(cfg, tags, i, ms);
    for (size_t i = 0; st == KT_OK && i < json_array_size(markers); ++i)
        st = kt__read_marker(cfg, markers, i, ms);
    /* The file checks above are positioned; this backstop catches what they do not
     * (non-finite numbers cannot come from JSON, but keep the two in step). */
    if (st == KT_OK && (st = kt_markerset_validate(ms, NULL)) != KT_OK)
        st = kt__prefix_detail(KT_ERR_PARSE, kt_config_name(cfg));
    if (st != KT_OK) {
        kt_markerset_destroy(ms);
        return st;
    }
    *out = ms;
    return KT_OK;
}

kt_status kt_markerset_read_string(const char *text, const char *display_name, kt_markerset **out)
{
    if (!text || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_markerset_read_string: NULL argument");
    kt_config *cfg;
    kt_status st = kt_config_load_string(text, display_name, &cfg);
    if (st != KT_OK)
        return st;
    st = kt__read_config(cfg, out);
    kt_config_destroy(cfg);
    return st;
}

kt_status kt_markerset_read(const char *path, kt_markerset **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_markerset_read: NULL argument");
    kt_config *cfg;
    kt_status st = kt_config_load(path, &cfg);
    if (st != KT_OK)
        return st;
    st = kt__read_config(cfg, out);
    kt_config_destroy(cfg);
    return st;
}

/* A JSON string literal: quotes, backslashes and control characters escaped; other
 * bytes (UTF-8) as they are. */
static void kt__write_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; ++s) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* 17 significant digits reproduce every double; -0 is written as 0. */
static void kt__write_number(FILE *f, double v) { fprintf(f, "%.17g", v == 0.0 ? 0.0 : v); }

static void kt__write_numbers(FILE *f, const double *v, size_t n)
{
    fputc('[', f);
    for (size_t i = 0; i < n; ++i) {
        if (i)
            fputs(", ", f);
        kt__write_number(f, v[i]);
    }
    fputc(']', f);
}

kt_status kt_markerset_write_stream(const kt_markerset *ms, FILE *f)
{
    if (!ms || !f)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_markerset_write_stream: NULL argument");
    kt_status st = kt_markerset_validate(ms, NULL);
    if (st != KT_OK)
        return st;
    fputs("{\n  \"family\": ", f);
    kt__write_string(f, ms->family);
    fputs(",\n  \"tag_size\": ", f);
    kt__write_number(f, ms->tag_size);
    fputs(",\n  \"tags\": [", f);
    for (size_t i = 0; i < ms->tag_count; ++i) {
        const kt_markerset_tag *t = &ms->tags[i];
        fprintf(f, "%s\n    {\"id\": %d, \"bone\": ", i ? "," : "", t->id);
        kt__write_string(f, t->bone);
        if (t->size > 0.0) {
            fputs(", \"size\": ", f);
            kt__write_number(f, t->size);
        }
        double p[3] = {t->pose.t.x, t->pose.t.y, t->pose.t.z};
        double q[4] = {t->pose.q.x, t->pose.q.y, t->pose.q.z, t->pose.q.w};
        fputs(",\n     \"position\": ", f);
        kt__write_numbers(f, p, 3);
        fputs(",\n     \"rotation\": ", f);
        kt__write_numbers(f, q, 4);
        if (t->calibrate)
            fputs(", \"calibrate\": true", f);
        fputc('}', f);
    }
    fputs(ms->tag_count ? "\n  ],\n  \"markers\": [" : "],\n  \"markers\": [", f);
    for (size_t i = 0; i < ms->marker_count; ++i) {
        const kt_markerset_marker *m = &ms->markers[i];
        fputs(i ? ",\n    {\"name\": " : "\n    {\"name\": ", f);
        kt__write_string(f, m->name);
        fputs(", \"bone\": ", f);
        kt__write_string(f, m->bone);
        if (m->has_offset) {
            double o[3] = {m->offset.x, m->offset.y, m->offset.z};
            fputs(", \"offset\": ", f);
            kt__write_numbers(f, o, 3);
        }
        fputc('}', f);
    }
    fputs(ms->marker_count ? "\n  ]\n}\n" : "]\n}\n", f);
    if (ferror(f))
        return kt_fail(KT_ERR_IO, "markerset: write error");
    return KT_OK;
}

kt_status kt_markerset_write(const kt_markerset *ms, const char *path)
{
    if (!ms || !path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_markerset_write: NULL argument");
    kt_status st = kt_markerset_validate(ms, NULL);
    if (st != KT_OK)
        return st;
    kt_atomic_file *af = NULL;
    if ((st = kt_atomic_file_open(path, &af)) != KT_OK)
        return st;
    if ((st = kt_markerset_write_stream(ms, kt_atomic_file_stream(af))) == KT_ERR_IO)
        return kt_atomic_file_fail_write(af);
    if (st != KT_OK) {
        kt_atomic_file_abort(af);
        return kt__prefix_detail(st, path);
    }
    return kt_atomic_file_commit(af);
}
