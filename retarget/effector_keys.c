/* retarget/effector_keys.c: the effector keys file and its curves (effector_keys.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/config.h"
#include "datasets/euler.h"
#include "retarget/effector_keys.h"
#include "solver/humanoid.h"
#include "solver/quat_curve.h"

typedef struct kt__effector {
    int bone;
    double blend;
    size_t count;
    double *times;        /* [count] */
    kt_vec3 *pos;         /* [count] */
    kt_vec3 *tangent;     /* [count], metres per second */
    double (*hold)[2];    /* [count] */
    kt_quat_spline *orient; /* NULL when the keys have no orientation */
} kt__effector;

struct kt_effector_keys {
    size_t count;
    kt__effector *eff;
};

void kt_effector_keys_destroy(kt_effector_keys *k)
{
    if (!k)
        return;
    for (size_t i = 0; i < k->count; ++i) {
        free(k->eff[i].times);
        free(k->eff[i].pos);
        free(k->eff[i].tangent);
        free(k->eff[i].hold);
        kt_quat_spline_destroy(k->eff[i].orient);
    }
    free(k->eff);
    free(k);
}

size_t kt_effector_keys_count(const kt_effector_keys *k) { return k ? k->count : 0; }
int kt_effector_keys_bone(const kt_effector_keys *k, size_t i) { return k && i < k->count ? k->eff[i].bone : -1; }

/* Bessel tangents: the time-weighted mean of the two neighbouring chord slopes, one-sided
 * at the ends (Catmull-Rom for non-uniform spacing). */
static void kt__tangents(kt__effector *e)
{
    size_t n = e->count;
    for (size_t i = 0; i < n; ++i) {
        if (n < 2) {
            e->tangent[i] = kt_vec3_zero();
            continue;
        }
        if (i == 0 || i == n - 1) {
            size_t a = i == 0 ? 0 : n - 2;
            e->tangent[i] = kt_vec3_scale(kt_vec3_sub(e->pos[a + 1], e->pos[a]), 1.0 / (e->times[a + 1] - e->times[a]));
            continue;
        }
        double h0 = e->times[i] - e->times[i - 1], h1 = e->times[i + 1] - e->times[i];
        kt_vec3 v0 = kt_vec3_scale(kt_vec3_sub(e->pos[i], e->pos[i - 1]), 1.0 / h0);
        kt_vec3 v1 = kt_vec3_scale(kt_vec3_sub(e->pos[i + 1], e->pos[i]), 1.0 / h1);
        e->tangent[i] = kt_vec3_scale(kt_vec3_add(kt_vec3_scale(v0, h1), kt_vec3_scale(v1, h0)), 1.0 / (h0 + h1));
    }
}

static kt_status kt__parse_key(const kt_config *cfg, const json_t *keys, size_t i, kt__effector *e, int *orient,
                               kt_quat *q)
{
    const json_t *k;
    kt_status s = kt_config_get_element_object(cfg, keys, i, &k);
    static const char *const allowed[] = {"time", "position", "orientation", "orientation_deg", "hold"};
    if (s != KT_OK || (s = kt_config_check_keys(cfg, k, allowed, 5)) != KT_OK)
        return s;
    double p[4];
    size_t n;
    if ((s = kt_config_get_number(cfg, k, "time", &e->times[i])) != KT_OK ||
        (s = kt_config_get_numbers(cfg, k, "position", 3, 3, p, &n)) != KT_OK)
        return s;
    e->pos[i] = kt_vec3_make(p[0], p[1], p[2]);
    if (i > 0 && !(e->times[i] > e->times[i - 1]))
        return kt_config_fail_key(cfg, k, "time", KT_ERR_PARSE, "key times must increase: %g after %g", e->times[i],
                                  e->times[i - 1]);
    int has_q = json_object_get(k, "orientation") != NULL, has_e = json_object_get(k, "orientation_deg") != NULL;
    if (has_q && has_e)
        return kt_config_fail_key(cfg, k, "orientation_deg", KT_ERR_PARSE, "give orientation or orientation_deg, not both");
    int has = has_q || has_e;
    if (i == 0)
        *orient = has;
    else if (has != *orient)
        return kt_config_fail_element(cfg, keys, i, KT_ERR_PARSE,
                                      "every key of an effector has an orientation or none does");
    if (has_q) {
        if ((s = kt_config_get_numbers(cfg, k, "orientation", 4, 4, p, &n)) != KT_OK)
            return s;
        *q = kt_quat_make(p[0], p[1], p[2], p[3]);
        if (!(kt_quat_norm(*q) > 1e-6))
            return kt_config_fail_key(cfg, k, "orientation", KT_ERR_PARSE, "expected a unit quaternion, got zero");
        *q = kt_quat_normalize(*q);
    } else if (has_e) {
        if ((s = kt_config_get_numbers(cfg, k, "orientation_deg", 3, 3, p, &n)) != KT_OK)
            return s;
        double a[3] = {p[0] * KT_PI / 180.0, p[1] * KT_PI / 180.0, p[2] * KT_PI / 180.0};
        *q = kt_euler_to_quat(KT_EULER_XYZ, a);
    }
    e->hold[i][0] = e->hold[i][1] = e->times[i];
    if (json_object_get(k, "hold")) {
        if ((s = kt_config_get_numbers(cfg, k, "hold", 2, 2, e->hold[i], &n)) != KT_OK)
            return s;
        if (!(e->hold[i][0] <= e->hold[i][1]))
            return kt_config_fail_key(cfg, k, "hold", KT_ERR_PARSE, "expected [t0, t1] with t0 <= t1, got [%g, %g]",
                                      e->hold[i][0], e->hold[i][1]);
    }
    return KT_OK;
}

static kt_status kt__parse_effector(const kt_config *cfg, const json_t *arr, size_t index, kt__effector *e,
                                    const kt_effector_keys *done)
{
    const json_t *obj, *keys;
    kt_status s = kt_config_get_element_object(cfg, arr, index, &obj);
    static const char *const allowed[] = {"bone", "blend", "keys"};
    const char *bone;
    if (s != KT_OK || (s = kt_config_check_keys(cfg, obj, allowed, 3)) != KT_OK ||
        (s = kt_config_get_string(cfg, obj, "bone", &bone)) != KT_OK ||
        (s = kt_config_get_number_or(cfg, obj, "blend", 0.2, &e->blend)) != KT_OK ||
        (s = kt_config_get_array(cfg, obj, "keys", &keys)) != KT_OK)
        return s;
    e->bone = kt_humanoid_bone_find(bone);
    if (e->bone < 0)
        return kt_config_fail_key(cfg, obj, "bone", KT_ERR_PARSE, "unknown canonical bone '%s' (VRM names, e.g. rightHand)",
                                  bone);
    for (size_t i = 0; i < done->count; ++i)
        if (done->eff[i].bone == e->bone)
            return kt_config_fail_key(cfg, obj, "bone", KT_ERR_PARSE, "bone '%s' has keys already", bone);
    if (!(e->blend >= 0.0))
        return kt_config_fail_key(cfg, obj, "blend", KT_ERR_PARSE, "expected >= 0, got %g", e->blend);
    size_t n = json_array_size(keys);
    if (n == 0)
        return kt_config_fail_key(cfg, obj, "keys", KT_ERR_PARSE, "expected at least one key");
    e->count = n;
    e->times = malloc(n * sizeof *e->times);
    e->pos = malloc(n * sizeof *e->pos);
    e->tangent = malloc(n * sizeof *e->tangent);
    e->hold = malloc(n * sizeof *e->hold);
    kt_quat *q = malloc(n * sizeof *q);
    if (!e->times || !e->pos || !e->tangent || !e->hold || !q) {
        free(q);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: %zu keys", kt_config_name(cfg), n);
    }
    int orient = 0;
    for (size_t i = 0; i < n && s == KT_OK; ++i)
        s = kt__parse_key(cfg, keys, i, e, &orient, &q[i]);
    if (s == KT_OK && orient)
        s = kt_quat_spline_create(e->times, q, n, &e->orient);
    free(q);
    if (s == KT_OK)
        kt__tangents(e);
    return s;
}

static kt_status kt__parse(kt_config *cfg, kt_effector_keys **out)
{
    const json_t *root = kt_config_root(cfg), *arr;
    static const char *const allowed[] = {"effectors"};
    kt_status s;
    if ((s = kt_config_check_keys(cfg, root, allowed, 1)) != KT_OK ||
        (s = kt_config_get_array(cfg, root, "effectors", &arr)) != KT_OK)
        return s;
    kt_effector_keys *k = calloc(1, sizeof *k);
    size_t n = json_array_size(arr);
    if (!k || (n && !(k->eff = calloc(n, sizeof *k->eff)))) {
        free(k);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: %zu effectors", kt_config_name(cfg), n);
    }
    for (size_t i = 0; i < n; ++i) {
        s = kt__parse_effector(cfg, arr, i, &k->eff[i], k);
        k->count = i + 1; /* so destroy frees the partial one */
        if (s != KT_OK) {
            kt_effector_keys_destroy(k);
            return s;
        }
    }
    *out = k;
    return KT_OK;
}

kt_status kt_effector_keys_read(const char *path, kt_effector_keys **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_effector_keys_read: NULL argument");
    kt_config *cfg;
    kt_status s = kt_config_load(path, &cfg);
    if (s != KT_OK)
        return s;
    s = kt__parse(cfg, out);
    kt_config_destroy(cfg);
    return s;
}

kt_status kt_effector_keys_parse(const char *text, const char *name, kt_effector_keys **out)
{
    if (!text || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_effector_keys_parse: NULL argument");
    kt_config *cfg;
    kt_status s = kt_config_load_string(text, name, &cfg);
    if (s != KT_OK)
        return s;
    s = kt__parse(cfg, out);
    kt_config_destroy(cfg);
    return s;
}

static kt_vec3 kt__hermite(const kt__effector *e, double t)
{
    size_t n = e->count;
    if (n == 1 || !(t > e->times[0]))
        return e->pos[0];
    if (t >= e->times[n - 1])
        return e->pos[n - 1];
    size_t i = 0;
    while (i + 2 < n && t >= e->times[i + 1])
        ++i;
    double h = e->times[i + 1] - e->times[i], u = (t - e->times[i]) / h;
    double u2 = u * u, u3 = u2 * u;
    double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    kt_vec3 p = kt_vec3_scale(e->pos[i], h00);
    p = kt_vec3_madd(p, e->tangent[i], h10 * h);
    p = kt_vec3_madd(p, e->pos[i + 1], h01);
    return kt_vec3_madd(p, e->tangent[i + 1], h11 * h);
}

void kt_effector_keys_eval(const kt_effector_keys *k, size_t i, double t, double frame_time, kt_effector_sample *out)
{
    memset(out, 0, sizeof *out);
    out->orientation = kt_quat_identity();
    if (!k || i >= k->count)
        return;
    const kt__effector *e = &k->eff[i];
    double half = 0.5 * (frame_time > 0.0 ? frame_time : 0.0);
    double dist = INFINITY;
    for (size_t j = 0; j < e->count; ++j) {
        double a = e->hold[j][0] - half, b = e->hold[j][1] + half;
        double d = t < a ? a - t : (t >= b ? t - b : 0.0);
        dist = fmin(dist, d);
    }
    if (dist == 0.0)
        out->weight = 1.0;
    else if (dist < e->blend) {
        double u = 1.0 - dist / e->blend;
        out->weight = u * u * (3.0 - 2.0 * u);
    }
    out->position = kt__hermite(e, t);
    if (e->orient) {
        out->has_orientation = 1;
        out->orientation = kt_quat_spline_eval(e->orient, t);
    }
}
