// datasets/gltf_animate.cc: the tinygltf shim behind gltf_animate.h, and the animation
// writer shared with gltf_write.cc (kt_gltf_internal::append_animations).
#include "datasets/gltf_animate.h"

#include <cmath>
#include <cstring>
#include <new>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "core/atomic_file.h"
#include "datasets/gltf_internal.hh"

namespace {

constexpr double kUnitTol = 1e-3;

int width(kt_gltf_path p) { return p == KT_GLTF_ROTATION ? 4 : 3; }
const char *path_name(kt_gltf_path p)
{
    return p == KT_GLTF_TRANSLATION ? "translation" : p == KT_GLTF_ROTATION ? "rotation" : "scale";
}

int add_view(tinygltf::Model &model, const void *data, size_t bytes)
{
    std::vector<unsigned char> &buf = model.buffers[0].data;
    while (buf.size() % 4 != 0)
        buf.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    const unsigned char *p = static_cast<const unsigned char *>(data);
    buf.insert(buf.end(), p, p + bytes);
    model.bufferViews.push_back(view);
    return (int)model.bufferViews.size() - 1;
}

int add_accessor(tinygltf::Model &model, int view, int type, size_t count, std::vector<double> minv = {},
                 std::vector<double> maxv = {})
{
    tinygltf::Accessor acc;
    acc.bufferView = view;
    acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    acc.type = type;
    acc.count = count;
    acc.minValues = std::move(minv);
    acc.maxValues = std::move(maxv);
    model.accessors.push_back(acc);
    return (int)model.accessors.size() - 1;
}

bool ends_with_gltf(const char *s)
{
    const size_t n = std::strlen(s);
    if (n < 5)
        return false;
    const char *e = s + n - 5;
    const char *want = ".gltf";
    for (int i = 0; i < 5; ++i) {
        char c = e[i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != want[i])
            return false;
    }
    return true;
}

// Leaves every image as it was in the source (never re-encoded from decoded pixels).
bool keep_image_uri(const std::string *, const std::string *, const tinygltf::Image *, bool, std::string *, void *)
{
    return false;
}

} // namespace

namespace kt_gltf_internal {

void append_animations(tinygltf::Model &model, const kt_gltf_animation *anims, size_t count)
{
    if (model.buffers.empty())
        model.buffers.resize(1);
    for (size_t a = 0; a < count; ++a) {
        const kt_gltf_animation &an = anims[a];
        tinygltf::Animation out;
        out.name = an.name;
        int input = -1; // the shared key times, added when a channel uses them (no unused accessor)
        for (size_t c = 0; c < an.channel_count; ++c) {
            const kt_gltf_channel &ch = an.channels[c];
            const int w = width(ch.path);
            const size_t nk = ch.times ? ch.key_count : an.key_count;
            if (!ch.times && input < 0)
                input = add_accessor(model, add_view(model, an.times, an.key_count * sizeof(float)),
                                     TINYGLTF_TYPE_SCALAR, an.key_count, {(double)an.times[0]},
                                     {(double)an.times[an.key_count - 1]});
            int in = input;
            if (ch.times)
                in = add_accessor(model, add_view(model, ch.times, nk * sizeof(float)), TINYGLTF_TYPE_SCALAR, nk,
                                  {(double)ch.times[0]}, {(double)ch.times[nk - 1]});
            std::vector<float> v(ch.values, ch.values + nk * (size_t)w);
            if (ch.path == KT_GLTF_ROTATION)
                for (size_t k = 0; k < nk; ++k) {
                    float *q = &v[k * 4];
                    const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
                    for (int i = 0; i < 4; ++i)
                        q[i] /= n;
                }
            tinygltf::AnimationSampler s;
            s.input = in;
            s.output = add_accessor(model, add_view(model, v.data(), v.size() * sizeof(float)),
                                    w == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, nk);
            s.interpolation = "LINEAR";
            out.samplers.push_back(s);
            tinygltf::AnimationChannel tc;
            tc.sampler = (int)out.samplers.size() - 1;
            tc.target_node = (int)ch.node;
            tc.target_path = path_name(ch.path);
            out.channels.push_back(tc);
        }
        model.animations.push_back(out);
    }
    std::vector<unsigned char> &buf = model.buffers[0].data;
    while (buf.size() % 4 != 0)
        buf.push_back(0);
}

} // namespace kt_gltf_internal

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
                               nm, d, c, ch.node, path_name(ch.path));
        const int w = width(ch.path);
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
        const bool binary = o.format == KT_GLTF_GLB || (o.format == KT_GLTF_AUTO && !ends_with_gltf(dst));
        tinygltf::TinyGLTF gltf;
        gltf.SetImageWriter(keep_image_uri, nullptr);
        std::ostringstream out;
        if (!gltf.WriteGltfSceneToStream(&model, out, !binary, binary) || !out)
            return kt_fail(KT_ERR_DEPENDENCY, "gltf: tinygltf could not serialise %s for %s", src, dst);
        const std::string bytes = out.str();
        return kt_file_write_atomic(dst, bytes.data(), bytes.size());
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "gltf: out of memory animating %s", src ? src : "(null)");
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "gltf: animating %s: %s", src ? src : "(null)", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "gltf: unexpected exception animating %s", src ? src : "(null)");
    }
}
