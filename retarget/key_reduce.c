/* retarget/key_reduce.c: Douglas-Peucker key reduction per channel (key_reduce.h). */
#include "retarget/key_reduce.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int kt__width(kt_gltf_path p) { return p == KT_GLTF_ROTATION ? 4 : 3; }

/* LINEAR glTF interpolation between two keys at fraction u: lerp, or slerp on the short
 * arc for unit quaternions (the writer keeps consecutive keys on one hemisphere). */
static void kt__interp(const float *a, const float *b, int w, double u, double *out)
{
    if (w == 3) {
        for (int i = 0; i < 3; ++i)
            out[i] = (1.0 - u) * a[i] + u * b[i];
        return;
    }
    double d = 0.0;
    for (int i = 0; i < 4; ++i)
        d += (double)a[i] * b[i];
    const double s = d < 0.0 ? -1.0 : 1.0;
    d = fabs(d);
    double wa = 1.0 - u, wb = u;
    if (d < 1.0 - 1e-9) {
        const double th = acos(d > 1.0 ? 1.0 : d), st = sin(th);
        wa = sin((1.0 - u) * th) / st;
        wb = sin(u * th) / st;
    }
    double n = 0.0;
    for (int i = 0; i < 4; ++i) {
        out[i] = wa * a[i] + s * wb * b[i];
        n += out[i] * out[i];
    }
    n = sqrt(n);
    for (int i = 0; i < 4; ++i)
        out[i] /= n;
}

static double kt__err(const double *p, const float *v, int w)
{
    if (w == 3) {
        const double dx = p[0] - v[0], dy = p[1] - v[1], dz = p[2] - v[2];
        return sqrt(dx * dx + dy * dy + dz * dz);
    }
    double d = 0.0, n = 0.0;
    for (int i = 0; i < 4; ++i) {
        d += p[i] * v[i];
        n += (double)v[i] * v[i];
    }
    d = fabs(d) / sqrt(n);
    return 2.0 * acos(d > 1.0 ? 1.0 : d);
}

void kt_key_channel_sample(const float *times, const float *values, size_t n, kt_gltf_path path, double t,
                           double *out)
{
    const int w = kt__width(path);
    if (n == 1 || t <= times[0]) {
        kt__interp(values, values, w, 0.0, out);
        return;
    }
    if (t >= times[n - 1]) {
        kt__interp(values + (n - 1) * (size_t)w, values + (n - 1) * (size_t)w, w, 0.0, out);
        return;
    }
    size_t k = 0;
    while (k + 1 < n && times[k + 1] < t)
        ++k;
    const double u = (t - times[k]) / ((double)times[k + 1] - times[k]);
    kt__interp(values + k * (size_t)w, values + (k + 1) * (size_t)w, w, u, out);
}

/* Marks the keys to keep in keep[n] (Douglas-Peucker with an explicit stack [2n]). */
static void kt__reduce_channel(const float *t, const float *v, size_t n, int w, double tol, unsigned char *keep,
                               size_t *stack)
{
    memset(keep, 0, n);
    keep[0] = 1;
    keep[n - 1] = 1;
    size_t top = 0;
    if (n > 2) {
        stack[top++] = 0;
        stack[top++] = n - 1;
    }
    while (top > 0) {
        const size_t b = stack[--top], a = stack[--top];
        double worst = -1.0;
        size_t at = a;
        for (size_t k = a + 1; k < b; ++k) {
            double p[4];
            const double u = ((double)t[k] - t[a]) / ((double)t[b] - t[a]);
            kt__interp(v + a * (size_t)w, v + b * (size_t)w, w, u, p);
            const double e = kt__err(p, v + k * (size_t)w, w);
            if (e > worst) {
                worst = e;
                at = k;
            }
        }
        if (worst > tol) {
            keep[at] = 1;
            if (at - a > 1) {
                stack[top++] = a;
                stack[top++] = at;
            }
            if (b - at > 1) {
                stack[top++] = at;
                stack[top++] = b;
            }
        }
    }
}

void kt_key_reduced_destroy(kt_key_reduced *r)
{
    if (!r)
        return;
    free(r->channels);
    free(r->times);
    free(r->values);
    free(r);
}

kt_status kt_key_reduce(const kt_gltf_animation *anim, const kt_key_reduce_options *o, kt_key_reduced **out)
{
    if (!anim || !o || !out || !anim->channels || !anim->times)
        return kt_fail(KT_ERR_INVALID_ARG, "key reduction: NULL clip, options or out");
    if (!(o->rotation_tolerance >= 0.0) || !isfinite(o->rotation_tolerance) || !(o->translation_tolerance >= 0.0) ||
        !isfinite(o->translation_tolerance))
        return kt_fail(KT_ERR_INVALID_ARG, "key reduction: tolerances must be finite and >= 0 (got %g rad, %g m)",
                       o->rotation_tolerance, o->translation_tolerance);
    const size_t nc = anim->channel_count;
    size_t total_keys = 0, total_vals = 0, max_keys = 0;
    for (size_t c = 0; c < nc; ++c) {
        const size_t n = anim->channels[c].times ? anim->channels[c].key_count : anim->key_count;
        total_keys += n;
        total_vals += n * (size_t)kt__width(anim->channels[c].path);
        max_keys = n > max_keys ? n : max_keys;
    }
    kt_key_reduced *r = calloc(1, sizeof *r);
    unsigned char *keep = malloc(max_keys + 1);
    size_t *stack = malloc((2 * max_keys + 2) * sizeof *stack);
    if (r) {
        r->channels = calloc(nc + 1, sizeof *r->channels);
        r->times = malloc((total_keys + 1) * sizeof *r->times);
        r->values = malloc((total_vals + 1) * sizeof *r->values);
    }
    if (!r || !keep || !stack || !r->channels || !r->times || !r->values) {
        kt_key_reduced_destroy(r);
        free(keep);
        free(stack);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "key reduction: out of memory for clip '%s'",
                       anim->name ? anim->name : "");
    }
    float *tp = r->times, *vp = r->values;
    for (size_t c = 0; c < nc; ++c) {
        const kt_gltf_channel *ch = &anim->channels[c];
        const int w = kt__width(ch->path);
        const float *t = ch->times ? ch->times : anim->times;
        const size_t n = ch->times ? ch->key_count : anim->key_count;
        double tol = o->rotation_tolerance;
        if (ch->path != KT_GLTF_ROTATION) {
            const double s = o->translation_scale ? o->translation_scale[c] : 1.0;
            tol = ch->path == KT_GLTF_TRANSLATION && s > 0.0 ? o->translation_tolerance / s : 0.0;
        }
        kt__reduce_channel(t, ch->values, n, w, tol, keep, stack);
        kt_gltf_channel *rc = &r->channels[c];
        *rc = *ch;
        rc->times = tp;
        rc->values = vp;
        size_t kept = 0;
        for (size_t k = 0; k < n; ++k) {
            if (!keep[k])
                continue;
            tp[kept] = t[k];
            memcpy(vp + kept * (size_t)w, ch->values + k * (size_t)w, (size_t)w * sizeof(float));
            ++kept;
        }
        rc->key_count = kept;
        tp += kept;
        vp += kept * (size_t)w;
        r->keys_before += n;
        r->keys_after += kept;
    }
    free(keep);
    free(stack);
    r->anim = *anim;
    r->anim.channels = r->channels;
    *out = r;
    return KT_OK;
}
