// datasets/gltf_sample.cc: the animation sampling of gltf_read.h (kt_gltf_sample_nodes):
// every node's local TRS at one time of a clip already in a file, for tests and inspect.
#include "datasets/gltf_read.h"

#include <new>
#include <string>

#include <tiny_gltf.h>

#include "datasets/gltf_internal.hh"

extern "C" kt_status kt_gltf_sample_nodes(const char *path, const char *animation, double time, kt_gltf_trs *out,
                                          size_t node_count)
{
    try {
        if (!path || !animation || !out)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: NULL path, animation or out");
        tinygltf::Model m;
        kt_status st = kt_gltf_internal::load_file(path, &m);
        if (st != KT_OK)
            return st;
        if ((st = kt_gltf_internal::check_buffers(path, m)) != KT_OK)
            return st;
        if (node_count != m.nodes.size())
            return kt_fail(KT_ERR_INVALID_ARG, "%s: %zu nodes, out has room for %zu", path, m.nodes.size(),
                           node_count);
        for (size_t i = 0; i < node_count; ++i) {
            kt_gltf_internal::Mat4 local;
            if ((st = kt_gltf_internal::node_local(m.nodes[i], &local)) != KT_OK)
                return st;
            kt_xform x;
            if ((st = kt_gltf_internal::decompose_matrix(path, i, kt_gltf_internal::node_label(m, i), local, &x, &out[i].s)) != KT_OK)
                return st;
            out[i].t = x.t;
            out[i].q = x.q;
        }
        const tinygltf::Animation *an = nullptr;
        for (size_t i = 0; i < m.animations.size() && !an; ++i)
            if (m.animations[i].name == animation ||
                (m.animations[i].name.empty() && ("animation" + std::to_string(i)) == animation))
                an = &m.animations[i];
        if (!an)
            return kt_fail(KT_ERR_NOT_FOUND, "%s: no animation '%s'", path, animation);
        for (const tinygltf::AnimationChannel &ch : an->channels) {
            if (ch.sampler < 0 || (size_t)ch.sampler >= an->samplers.size() || ch.target_node < 0 ||
                (size_t)ch.target_node >= node_count)
                return kt_fail(KT_ERR_PARSE, "%s: animation '%s': a channel names a missing sampler or node", path,
                               animation);
            const tinygltf::AnimationSampler &s = an->samplers[(size_t)ch.sampler];
            if (s.interpolation == "CUBICSPLINE")
                return kt_fail(KT_ERR_UNSUPPORTED, "%s: animation '%s': CUBICSPLINE samplers are not sampled", path,
                               animation);
            const int w = ch.target_path == "rotation" ? 4 : ch.target_path == "weights" ? 0 : 3;
            if (w == 0)
                continue;
            if (s.input < 0 || s.output < 0 || (size_t)s.input >= m.accessors.size() ||
                (size_t)s.output >= m.accessors.size())
                return kt_fail(KT_ERR_PARSE, "%s: animation '%s': a sampler names a missing accessor", path, animation);
            const tinygltf::Accessor &in = m.accessors[(size_t)s.input], &o = m.accessors[(size_t)s.output];
            if (in.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || o.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
                in.type != TINYGLTF_TYPE_SCALAR || tinygltf::GetNumComponentsInType((uint32_t)o.type) != w ||
                in.count == 0 || o.count < in.count)
                return kt_fail(KT_ERR_UNSUPPORTED, "%s: animation '%s': sampler accessors are not float keys/values",
                               path, animation);
            size_t k = 0;
            float t0 = 0.0f, t1 = 0.0f;
            kt_gltf_internal::read_floats(m, in, 0, &t0, 1);
            double u = 0.0;
            if (time > t0) {
                for (k = 0; k + 1 < in.count; ++k) {
                    kt_gltf_internal::read_floats(m, in, k + 1, &t1, 1);
                    if (time < t1)
                        break;
                    t0 = t1;
                }
                if (k + 1 < in.count && s.interpolation != "STEP")
                    u = (time - t0) / ((double)t1 - t0);
            }
            float a[4] = {0, 0, 0, 0}, b[4] = {0, 0, 0, 0};
            kt_gltf_internal::read_floats(m, o, k, a, w);
            kt_gltf_internal::read_floats(m, o, k + 1 < in.count ? k + 1 : k, b, w);
            kt_gltf_trs &r = out[(size_t)ch.target_node];
            if (w == 4) {
                const kt_quat qa = kt_quat_normalize(kt_quat_make(a[0], a[1], a[2], a[3]));
                const kt_quat qb = kt_quat_normalize(kt_quat_make(b[0], b[1], b[2], b[3]));
                r.q = u > 0.0 ? kt_quat_slerp(qa, qb, u) : qa;
            } else {
                const kt_vec3 v = kt_vec3_lerp(kt_vec3_make(a[0], a[1], a[2]), kt_vec3_make(b[0], b[1], b[2]), u);
                if (ch.target_path == "translation")
                    r.t = v;
                else
                    r.s = v;
            }
        }
        return KT_OK;
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path ? path : "(null)");
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "%s: unexpected exception sampling", path ? path : "(null)");
    }
}
