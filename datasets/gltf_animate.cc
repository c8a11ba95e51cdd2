// datasets/gltf_animate.cc: the tinygltf shim behind gltf_animate.h, and the clip checks
// gltf_write.cc shares (kt_gltf_animation_check); the clips are written by gltf_encode.cc.
#include "datasets/gltf_animate.h"

#include <cmath>
#include <new>
#include <set>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "datasets/gltf_internal.hh"

namespace {

constexpr double kUnitTol = 1e-3;

} // namespace

extern "C" kt_status kt_gltf_animation_check(const kt_gltf_animation *an, size_t node_count)
{
    if (!an)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation is NULL");
    const char *nm = an->name ? an->name : "(unnamed)";
    if (!an->name || !an->name[0])
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: an animation has no name");
    if (!an->times || an->key_count == 0 || !an->channels || an->channel_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' needs key times and channels (%zu keys, %zu channels)",
                       nm, an->key_count, an->channel_count);
    if (an->times[0] != 0.0f)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s': first key at %g s, expected 0", nm,
                       (double)an->times[0]);
    for (size_t k = 1; k < an->key_count; ++k)
        if (!(an->times[k] > an->times[k - 1]) || !std::isfinite(an->times[k]))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s': key %zu at %g s does not follow %g s", nm, k,
                           (double)an->times[k], (double)an->times[k - 1]);
    for (size_t c = 0; c < an->channel_count; ++c) {
        const kt_gltf_channel &ch = an->channels[c];
        if (ch.node >= node_count)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu: node %zu, the file has %zu", nm, c,
                           ch.node, node_count);
        if (ch.path != KT_GLTF_TRANSLATION && ch.path != KT_GLTF_ROTATION && ch.path != KT_GLTF_SCALE)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu: unknown path %d", nm, c,
                           (int)ch.path);
        if (!ch.values)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu has no values", nm, c);
        for (size_t d = 0; d < c; ++d)
            if (an->channels[d].node == ch.node && an->channels[d].path == ch.path)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s': channels %zu and %zu both drive node %zu %s",
                               nm, d, c, ch.node, kt_gltf_internal::channel_path_name(ch.path));
        const int w = kt_gltf_internal::channel_width(ch.path);
        const size_t nk = ch.times ? ch.key_count : an->key_count;
        if (ch.times) {
            if (nk == 0)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu has its own times but no keys", nm,
                               c);
            for (size_t k = 0; k < nk; ++k)
                if (!std::isfinite(ch.times[k]) || ch.times[k] < an->times[0] ||
                    ch.times[k] > an->times[an->key_count - 1] || (k > 0 && !(ch.times[k] > ch.times[k - 1])))
                    return kt_fail(KT_ERR_INVALID_ARG,
                                   "gltf: animation '%s' channel %zu key %zu at %g s: expected increasing times "
                                   "within the clip's %g .. %g s",
                                   nm, c, k, (double)ch.times[k], (double)an->times[0],
                                   (double)an->times[an->key_count - 1]);
        }
        for (size_t k = 0; k < nk; ++k) {
            const float *v = ch.values + k * (size_t)w;
            for (int i = 0; i < w; ++i)
                if (!std::isfinite(v[i]))
                    return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu key %zu is not finite", nm, c,
                                   k);
            if (ch.path == KT_GLTF_ROTATION) {
                const double n = std::sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2] +
                                           (double)v[3] * v[3]);
                if (std::fabs(n - 1.0) > kUnitTol)
                    return kt_fail(KT_ERR_INVALID_ARG,
                                   "gltf: animation '%s' channel %zu key %zu: rotation norm %g, expected 1", nm, c, k,
                                   n);
                if (k > 0) {
                    const float *p = v - 4;
                    if (p[0] * v[0] + p[1] * v[1] + p[2] * v[2] + p[3] * v[3] < 0.0f)
                        return kt_fail(KT_ERR_INVALID_ARG,
                                       "gltf: animation '%s' channel %zu key %zu: rotation on the other hemisphere "
                                       "from key %zu (flip it so slerp takes the short way)",
                                       nm, c, k, k - 1);
                }
            } else if (ch.path == KT_GLTF_SCALE) {
                if (!(v[0] > 0.0f && v[1] > 0.0f && v[2] > 0.0f))
                    return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation '%s' channel %zu key %zu: scale not positive",
                                   nm, c, k);
            }
        }
    }
    return KT_OK;
}

extern "C" kt_gltf_animate_options kt_gltf_animate_options_default(void)
{
    kt_gltf_animate_options o;
    o.keep_existing = 0;
    o.format = KT_GLTF_AUTO;
    o.generator = nullptr;
    return o;
}

extern "C" kt_status kt_gltf_animate(const char *src, const kt_gltf_animation *anims, size_t anim_count,
                                     const kt_gltf_animate_options *opt, const char *dst)
{
    try {
        if (!src || !dst || !dst[0] || (anim_count && !anims))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: animate needs a source, a destination and the clips");
        const kt_gltf_animate_options o = opt ? *opt : kt_gltf_animate_options_default();
        if (o.format != KT_GLTF_AUTO && o.format != KT_GLTF_GLB && o.format != KT_GLTF_JSON)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: unknown format %d", (int)o.format);
        tinygltf::Model model;
        kt_status st = kt_gltf_internal::load_file(src, &model);
        if (st != KT_OK)
            return st;
        if (!o.keep_existing)
            model.animations.clear();
        std::set<std::string> names;
        for (const tinygltf::Animation &a : model.animations)
            if (!a.name.empty())
                names.insert(a.name);
        for (size_t a = 0; a < anim_count; ++a) {
            st = kt_gltf_animation_check(&anims[a], model.nodes.size());
            if (st != KT_OK) {
                const std::string why = kt_status_detail();
                return kt_fail(st, "%s: %s", src, why.c_str());
            }
            if (!names.insert(anims[a].name).second)
                return kt_fail(KT_ERR_INVALID_ARG, "%s: animation name '%s' is used twice (clip names must be unique)",
                               src, anims[a].name);
        }
        // glTF forbids animating a node given by a matrix: such nodes are rewritten as the
        // equivalent TRS (shear or mirroring cannot be, and is refused).
        for (size_t a = 0; a < anim_count; ++a)
            for (size_t c = 0; c < anims[a].channel_count; ++c) {
                const size_t n = anims[a].channels[c].node;
                tinygltf::Node &nd = model.nodes[n];
                if (nd.matrix.size() != 16)
                    continue;
                kt_gltf_internal::Mat4 mat;
                for (int k = 0; k < 16; ++k)
                    mat.m[k] = nd.matrix[(size_t)k];
                kt_xform x;
                kt_vec3 s;
                st = kt_gltf_internal::decompose_matrix(src, n, nd.name, mat, &x, &s);
                if (st != KT_OK)
                    return st;
                nd.matrix.clear();
                nd.translation = {x.t.x, x.t.y, x.t.z};
                nd.rotation = {x.q.x, x.q.y, x.q.z, x.q.w};
                nd.scale = {s.x, s.y, s.z};
            }
        // Every buffer is in memory now; writing embeds them (GLB: buffer 0 in the BIN chunk).
        for (tinygltf::Buffer &b : model.buffers)
            b.uri.clear();
        kt_gltf_internal::append_animations(model, anims, anim_count);
        if (o.generator)
            model.asset.generator = o.generator;
        return kt_gltf_internal::write_model(model, o.format, src, dst);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "gltf: out of memory animating %s", src ? src : "(null)");
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "gltf: animating %s: %s", src ? src : "(null)", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "gltf: unexpected exception animating %s", src ? src : "(null)");
    }
}
