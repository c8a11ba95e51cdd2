// datasets/gltf_read.cc: the tinygltf shim behind gltf_read.h. tinygltf parses the file;
// everything it does not check (buffer and accessor bounds, node graph, the skin) is checked
// here before a single byte is read, so a hostile file ends in KT_ERR_PARSE, never a crash.
#include "datasets/gltf_read.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "core/atomic_file.h"
#include "datasets/gltf_internal.hh"

namespace {

using kt_gltf_internal::Mat4;

// Relative tolerance on "uniform" scale and on orthogonality of a matrix's columns; the
// Khronos samples carry float noise of about 1e-7 in both.
constexpr double kScaleTol = 1e-4;

kt_status check_buffers(const char *name, const tinygltf::Model &m)
{
    for (size_t i = 0; i < m.bufferViews.size(); ++i) {
        const tinygltf::BufferView &v = m.bufferViews[i];
        if (v.buffer < 0 || (size_t)v.buffer >= m.buffers.size())
            return kt_fail(KT_ERR_PARSE, "%s: bufferView %zu names buffer %d, the file has %zu", name, i, v.buffer,
                           m.buffers.size());
        const size_t size = m.buffers[(size_t)v.buffer].data.size();
        if (v.byteOffset > size || v.byteLength > size - v.byteOffset)
            return kt_fail(KT_ERR_PARSE, "%s: bufferView %zu (offset %zu, length %zu) is outside buffer %d (%zu bytes)",
                           name, i, v.byteOffset, v.byteLength, v.buffer, size);
    }
    for (size_t i = 0; i < m.accessors.size(); ++i) {
        const tinygltf::Accessor &a = m.accessors[i];
        if (a.bufferView < 0)
            continue; // all zeros (sparse accessors are not read here)
        if ((size_t)a.bufferView >= m.bufferViews.size())
            return kt_fail(KT_ERR_PARSE, "%s: accessor %zu names bufferView %d, the file has %zu", name, i,
                           a.bufferView, m.bufferViews.size());
        const tinygltf::BufferView &v = m.bufferViews[(size_t)a.bufferView];
        const int comp = tinygltf::GetComponentSizeInBytes((uint32_t)a.componentType);
        const int ncomp = tinygltf::GetNumComponentsInType((uint32_t)a.type);
        if (comp <= 0 || ncomp <= 0)
            return kt_fail(KT_ERR_PARSE, "%s: accessor %zu has an unknown component type %d or type %d", name, i,
                           a.componentType, a.type);
        const size_t elem = (size_t)comp * (size_t)ncomp;
        const size_t stride = v.byteStride ? v.byteStride : elem;
        if (a.count == 0)
            continue;
        // Overflow-safe form of offset + stride * (count - 1) + elem <= length.
        if (a.byteOffset > v.byteLength || elem > v.byteLength - a.byteOffset ||
            (a.count - 1) > (v.byteLength - a.byteOffset - elem) / stride)
            return kt_fail(KT_ERR_PARSE,
                           "%s: accessor %zu (offset %zu, %zu elements of %zu bytes, stride %zu) is outside "
                           "bufferView %d (%zu bytes)",
                           name, i, a.byteOffset, a.count, elem, stride, a.bufferView, v.byteLength);
    }
    return KT_OK;
}

// Reads float element `k` (ncomp floats) of a checked accessor.
void read_floats(const tinygltf::Model &m, const tinygltf::Accessor &a, size_t k, float *out, int ncomp)
{
    if (a.bufferView < 0) {
        for (int c = 0; c < ncomp; ++c)
            out[c] = 0.0f;
        return;
    }
    const tinygltf::BufferView &v = m.bufferViews[(size_t)a.bufferView];
    const size_t elem = sizeof(float) * (size_t)ncomp;
    const size_t stride = v.byteStride ? v.byteStride : elem;
    const unsigned char *p = m.buffers[(size_t)v.buffer].data.data() + v.byteOffset + a.byteOffset + stride * k;
    std::memcpy(out, p, elem);
}

kt_status decompose(const char *name, size_t node, const std::string &nname, const Mat4 &w, kt_xform *rigid,
                    kt_vec3 *scale)
{
    if (std::fabs(w.m[3]) > 1e-6 || std::fabs(w.m[7]) > 1e-6 || std::fabs(w.m[11]) > 1e-6 ||
        std::fabs(w.m[15] - 1.0) > 1e-6)
        return kt_fail(KT_ERR_UNSUPPORTED, "%s: node %zu '%s' has a projective transform (last row not 0 0 0 1)",
                       name, node, nname.c_str());
    kt_vec3 col[3];
    double s[3];
    for (int c = 0; c < 3; ++c) {
        col[c] = kt_vec3_make(w.m[c * 4], w.m[c * 4 + 1], w.m[c * 4 + 2]);
        s[c] = kt_vec3_norm(col[c]);
        if (!(s[c] > 1e-12) || !std::isfinite(s[c]))
            return kt_fail(KT_ERR_UNSUPPORTED, "%s: node %zu '%s' has a zero or non-finite scale", name, node,
                           nname.c_str());
        col[c] = kt_vec3_scale(col[c], 1.0 / s[c]);
    }
    for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
            if (std::fabs(kt_vec3_dot(col[a], col[b])) > kScaleTol)
                return kt_fail(KT_ERR_UNSUPPORTED,
                               "%s: node %zu '%s': its transform has shear (axes %d and %d at cos %g), expected "
                               "translation, rotation and scale",
                               name, node, nname.c_str(), a, b, kt_vec3_dot(col[a], col[b]));
    if (kt_vec3_dot(kt_vec3_cross(col[0], col[1]), col[2]) < 0.0)
        return kt_fail(KT_ERR_UNSUPPORTED, "%s: node %zu '%s' has a negative scale (a mirroring transform)", name,
                       node, nname.c_str());
    kt_mat3 r;
    for (int c = 0; c < 3; ++c) {
        r.m[c * 3] = col[c].x;
        r.m[c * 3 + 1] = col[c].y;
        r.m[c * 3 + 2] = col[c].z;
    }
    rigid->q = kt_quat_normalize(kt_quat_from_mat3(&r));
    rigid->t = kt_vec3_make(w.m[12], w.m[13], w.m[14]);
    *scale = kt_vec3_make(s[0], s[1], s[2]);
    return KT_OK;
}

bool uniform(kt_vec3 s)
{
    const double mx = std::fmax(s.x, std::fmax(s.y, s.z)), mn = std::fmin(s.x, std::fmin(s.y, s.z));
    return mx - mn <= kScaleTol * mx;
}

std::string node_label(const tinygltf::Model &m, size_t i)
{
    return m.nodes[i].name.empty() ? "node" + std::to_string(i) : m.nodes[i].name;
}

struct Built {
    std::vector<kt_joint_desc> desc;
    std::vector<std::string> names, parents;
    std::vector<int> node;
    std::vector<size_t> skin_index;
    std::vector<kt_xform> offset;
    std::vector<double> pscale;
    std::vector<kt_vec3> nscale;
    std::vector<double> ibm;
};

kt_status choose_skin(const char *name, const tinygltf::Model &m, const kt_gltf_read_options &opt, size_t *skin)
{
    if (m.skins.empty())
        return kt_fail(KT_ERR_NOT_FOUND, "%s: the file has no skin (not a skinned character)", name);
    std::string list;
    for (size_t i = 0; i < m.skins.size(); ++i)
        list += (i ? ", " : "") + std::to_string(i) + " '" + m.skins[i].name + "'";
    if (opt.skin_index >= 0) {
        if ((size_t)opt.skin_index >= m.skins.size())
            return kt_fail(KT_ERR_NOT_FOUND, "%s: no skin %d; skins: %s", name, opt.skin_index, list.c_str());
        *skin = (size_t)opt.skin_index;
        return KT_OK;
    }
    if (opt.skin_name) {
        for (size_t i = 0; i < m.skins.size(); ++i)
            if (m.skins[i].name == opt.skin_name) {
                *skin = i;
                return KT_OK;
            }
        return kt_fail(KT_ERR_NOT_FOUND, "%s: no skin named '%s'; skins: %s", name, opt.skin_name, list.c_str());
    }
    if (m.skins.size() > 1)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: %zu skins, choose one by index or name: %s", name, m.skins.size(),
                       list.c_str());
    *skin = 0;
    return KT_OK;
}

kt_status build(const char *name, const tinygltf::Model &m, const kt_gltf_read_options &opt,
                kt_gltf_character **out)
{
    kt_status st = check_buffers(name, m);
    if (st != KT_OK)
        return st;
    const size_t nn = m.nodes.size();
    // Parents, rejecting a node with two parents and out-of-range children.
    std::vector<int> parent(nn, -1);
    for (size_t i = 0; i < nn; ++i)
        for (int c : m.nodes[i].children) {
            if (c < 0 || (size_t)c >= nn)
                return kt_fail(KT_ERR_PARSE, "%s: node %zu lists child %d, the file has %zu nodes", name, i, c, nn);
            if (parent[(size_t)c] != -1 || (size_t)c == i)
                return kt_fail(KT_ERR_PARSE, "%s: node %d '%s' has two parents or is its own child", name, c,
                               node_label(m, (size_t)c).c_str());
            parent[(size_t)c] = (int)i;
        }
    // World matrices by a walk down from the scene's roots; reached[] marks the scene.
    std::vector<Mat4> world(nn);
    std::vector<char> reached(nn, 0);
    std::vector<int> stack;
    const int scene = m.defaultScene >= 0 ? m.defaultScene : 0;
    if (!m.scenes.empty()) {
        if ((size_t)scene >= m.scenes.size())
            return kt_fail(KT_ERR_PARSE, "%s: default scene %d, the file has %zu", name, scene, m.scenes.size());
        for (int r : m.scenes[(size_t)scene].nodes) {
            if (r < 0 || (size_t)r >= nn)
                return kt_fail(KT_ERR_PARSE, "%s: scene %d lists node %d, the file has %zu nodes", name, scene, r, nn);
            if (parent[(size_t)r] != -1)
                return kt_fail(KT_ERR_PARSE, "%s: scene root node %d is also a child of node %d", name, r,
                               parent[(size_t)r]);
            stack.push_back(r);
        }
    } else {
        for (size_t i = 0; i < nn; ++i)
            if (parent[i] == -1)
                stack.push_back((int)i);
    }
    while (!stack.empty()) {
        const size_t i = (size_t)stack.back();
        stack.pop_back();
        if (reached[i])
            return kt_fail(KT_ERR_PARSE, "%s: node %zu is listed twice in the scene", name, i);
        reached[i] = 1;
        Mat4 local;
        st = kt_gltf_internal::node_local(m.nodes[i], &local);
        if (st != KT_OK)
            {
            const std::string why = kt_status_detail();
            return kt_fail(st, "%s: node %zu '%s': %s", name, i, node_label(m, i).c_str(), why.c_str());
        }
        world[i] = parent[i] >= 0 ? kt_gltf_internal::mul(world[(size_t)parent[i]], local) : local;
        for (int c : m.nodes[i].children)
            stack.push_back(c);
    }

    size_t skin = 0;
    st = choose_skin(name, m, opt, &skin);
    if (st != KT_OK)
        return st;
    const tinygltf::Skin &sk = m.skins[skin];
    if (sk.joints.empty())
        return kt_fail(KT_ERR_PARSE, "%s: skin %zu has no joints", name, skin);
    std::vector<int> joint_of_node(nn, -1);
    for (size_t j = 0; j < sk.joints.size(); ++j) {
        const int n = sk.joints[j];
        if (n < 0 || (size_t)n >= nn)
            return kt_fail(KT_ERR_PARSE, "%s: skin %zu joint %zu is node %d, the file has %zu nodes", name, skin, j, n,
                           nn);
        if (!reached[(size_t)n])
            return kt_fail(KT_ERR_PARSE, "%s: skin %zu joint %zu (node %d '%s') is not in the scene", name, skin, j, n,
                           node_label(m, (size_t)n).c_str());
        if (joint_of_node[(size_t)n] >= 0)
            return kt_fail(KT_ERR_PARSE, "%s: skin %zu lists node %d twice", name, skin, n);
        joint_of_node[(size_t)n] = (int)j;
    }
    std::vector<double> ibm(sk.joints.size() * 16, 0.0);
    for (size_t j = 0; j < sk.joints.size(); ++j)
        for (int k = 0; k < 4; ++k)
            ibm[j * 16 + (size_t)k * 5] = 1.0;
    if (sk.inverseBindMatrices >= 0) {
        if ((size_t)sk.inverseBindMatrices >= m.accessors.size())
            return kt_fail(KT_ERR_PARSE, "%s: skin %zu inverseBindMatrices accessor %d, the file has %zu", name, skin,
                           sk.inverseBindMatrices, m.accessors.size());
        const tinygltf::Accessor &a = m.accessors[(size_t)sk.inverseBindMatrices];
        if (a.type != TINYGLTF_TYPE_MAT4 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
            a.count != sk.joints.size())
            return kt_fail(KT_ERR_PARSE, "%s: skin %zu inverse bind accessor: expected %zu MAT4 floats, got %zu", name,
                           skin, sk.joints.size(), a.count);
        for (size_t j = 0; j < sk.joints.size(); ++j) {
            float f[16];
            read_floats(m, a, j, f, 16);
            for (int k = 0; k < 16; ++k)
                ibm[j * 16 + (size_t)k] = f[k];
        }
    }

    // Rigid world frames of the joints and of their glTF parents.
    Built b;
    const size_t nj = sk.joints.size();
    std::vector<kt_xform> frame(nn);
    std::vector<int> skel_parent(nj, -1);
    size_t roots = 0;
    std::string root_list;
    std::vector<std::string> used;
    for (size_t j = 0; j < nj; ++j) {
        const size_t n = (size_t)sk.joints[j];
        kt_vec3 s;
        st = decompose(name, n, node_label(m, n), world[n], &frame[n], &s);
        if (st != KT_OK)
            return st;
        int a = parent[n];
        while (a >= 0 && joint_of_node[(size_t)a] < 0)
            a = parent[(size_t)a];
        skel_parent[j] = a >= 0 ? joint_of_node[(size_t)a] : -1;
        if (a < 0) {
            ++roots;
            root_list += (root_list.empty() ? "'" : ", '") + node_label(m, n) + "'";
        }
    }
    if (roots != 1)
        return kt_fail(KT_ERR_UNSUPPORTED, "%s: skin %zu joints form %zu trees (roots %s), expected one", name, skin,
                       roots, root_list.c_str());
    double root_scale = 1.0;
    bool root_rotated = false;
    for (size_t j = 0; j < nj; ++j) {
        const size_t n = (size_t)sk.joints[j];
        kt_xform pf = kt_xform_identity();
        kt_vec3 ps = kt_vec3_make(1.0, 1.0, 1.0);
        if (parent[n] >= 0) {
            st = decompose(name, (size_t)parent[n], node_label(m, (size_t)parent[n]), world[(size_t)parent[n]], &pf,
                           &ps);
            if (st != KT_OK)
                return st;
        }
        if (!uniform(ps))
            return kt_fail(KT_ERR_UNSUPPORTED,
                           "%s: the parent of joint node %zu '%s' has a non-uniform world scale (%g, %g, %g); "
                           "animation cannot be written under it",
                           name, n, node_label(m, n).c_str(), ps.x, ps.y, ps.z);
        const kt_xform anc =
            skel_parent[j] >= 0 ? frame[(size_t)sk.joints[(size_t)skel_parent[j]]] : kt_xform_identity();
        const kt_xform ainv = kt_xform_inverse(anc);
        std::string nm = node_label(m, n);
        if (nm.size() >= KT_NAME_MAX)
            nm.resize(KT_NAME_MAX - 8);
        for (const std::string &u : used)
            if (u == nm) {
                nm += "#" + std::to_string(n);
                break;
            }
        used.push_back(nm);
        b.names.push_back(nm);
        b.node.push_back((int)n);
        b.skin_index.push_back(j);
        b.offset.push_back(kt_xform_mul(ainv, pf));
        b.pscale.push_back((ps.x + ps.y + ps.z) / 3.0);
        const tinygltf::Node &nd = m.nodes[n];
        kt_vec3 ls = kt_vec3_make(1.0, 1.0, 1.0);
        if (nd.scale.size() == 3)
            ls = kt_vec3_make(nd.scale[0], nd.scale[1], nd.scale[2]);
        else if (nd.matrix.size() == 16) {
            kt_xform dummy;
            Mat4 local;
            kt_gltf_internal::node_local(nd, &local);
            decompose(name, n, nm, local, &dummy, &ls);
        }
        b.nscale.push_back(ls);
        kt_joint_desc d;
        std::memset(&d, 0, sizeof d);
        d.type = skel_parent[j] < 0 ? KT_JOINT_FREE : KT_JOINT_BALL;
        d.rest = kt_xform_mul(ainv, frame[n]);
        b.desc.push_back(d);
        if (skel_parent[j] < 0) {
            kt_vec3 rs;
            kt_xform rf;
            decompose(name, n, nm, world[n], &rf, &rs);
            root_scale = (rs.x + rs.y + rs.z) / 3.0;
            root_rotated = std::fabs(std::fabs(pf.q.w) - 1.0) > 1e-9;
        }
    }
    for (size_t j = 0; j < nj; ++j) {
        b.desc[j].name = b.names[j].c_str();
        b.desc[j].parent = skel_parent[j] >= 0 ? b.names[(size_t)skel_parent[j]].c_str() : nullptr;
    }
    kt_skeleton_desc sd = {b.desc.data(), nj};
    kt_skeleton *skel = nullptr;
    st = kt_skeleton_create(&sd, &skel);
    if (st != KT_OK)
        {
        const std::string why = kt_status_detail();
        return kt_fail(st, "%s: skin %zu: %s", name, skin, why.c_str());
    }

    kt_gltf_character *c = (kt_gltf_character *)std::calloc(1, sizeof *c);
    if (!c) {
        kt_skeleton_destroy(skel);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", name);
    }
    c->skeleton = skel;
    c->joint_count = nj;
    c->joint_node = (int *)std::calloc(nj, sizeof(int));
    c->joint_skin = (size_t *)std::calloc(nj, sizeof(size_t));
    c->inverse_bind = (double *)std::calloc(nj * 16, sizeof(double));
    c->parent_offset = (kt_xform *)std::calloc(nj, sizeof(kt_xform));
    c->parent_scale = (double *)std::calloc(nj, sizeof(double));
    c->node_scale = (kt_vec3 *)std::calloc(nj, sizeof(kt_vec3));
    c->animations = (kt_gltf_clip_info *)std::calloc(m.animations.size() + 1, sizeof(kt_gltf_clip_info));
    if (!c->joint_node || !c->joint_skin || !c->inverse_bind || !c->parent_offset || !c->parent_scale ||
        !c->node_scale || !c->animations) {
        kt_gltf_character_destroy(c);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", name);
    }
    // kt_skeleton_create sorts parents first; map each sorted joint back by name.
    for (size_t k = 0; k < nj; ++k) {
        size_t j = 0;
        while (j < nj && b.names[j] != skel->joints[k].name)
            ++j;
        c->joint_node[k] = b.node[j];
        c->joint_skin[k] = b.skin_index[j];
        std::memcpy(c->inverse_bind + k * 16, ibm.data() + b.skin_index[j] * 16, 16 * sizeof(double));
        c->parent_offset[k] = b.offset[j];
        c->parent_scale[k] = b.pscale[j];
        c->node_scale[k] = b.nscale[j];
    }
    c->root_scale = root_scale;
    c->skin = skin;
    c->skin_count = m.skins.size();
    std::snprintf(c->skin_name, sizeof c->skin_name, "%s", sk.name.c_str());
    c->node_count = nn;
    c->mesh_count = m.meshes.size();
    for (const tinygltf::Mesh &me : m.meshes)
        for (const tinygltf::Primitive &p : me.primitives) {
            ++c->primitive_count;
            auto it = p.attributes.find("POSITION");
            if (it != p.attributes.end() && it->second >= 0 && (size_t)it->second < m.accessors.size())
                c->vertex_count += m.accessors[(size_t)it->second].count;
        }
    c->animation_count = m.animations.size();
    for (size_t i = 0; i < m.animations.size(); ++i) {
        const tinygltf::Animation &an = m.animations[i];
        kt_gltf_clip_info &ci = c->animations[i];
        if (an.name.empty())
            std::snprintf(ci.name, sizeof ci.name, "animation%zu", i);
        else
            std::snprintf(ci.name, sizeof ci.name, "%s", an.name.c_str());
        ci.channel_count = an.channels.size();
        for (const tinygltf::AnimationSampler &s : an.samplers) {
            if (s.input < 0 || (size_t)s.input >= m.accessors.size())
                continue;
            const tinygltf::Accessor &a = m.accessors[(size_t)s.input];
            if (a.maxValues.size() == 1)
                ci.duration = std::fmax(ci.duration, a.maxValues[0]);
            else if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT && a.type == TINYGLTF_TYPE_SCALAR)
                for (size_t k = 0; k < a.count; ++k) {
                    float t;
                    read_floats(m, a, k, &t, 1);
                    ci.duration = std::fmax(ci.duration, (double)t);
                }
        }
    }
    int len = std::snprintf(c->note, sizeof c->note, "Y up, metres");
    if (std::fabs(root_scale - 1.0) > 1e-6 && len > 0 && (size_t)len < sizeof c->note)
        len += std::snprintf(c->note + len, sizeof c->note - (size_t)len,
                             "; root joint world scale %g baked (%s)", root_scale,
                             std::fabs(root_scale - 0.01) < 1e-6 ? "a centimetre rig" : "scaled nodes");
    if (root_rotated && len > 0 && (size_t)len < sizeof c->note)
        std::snprintf(c->note + len, sizeof c->note - (size_t)len,
                      "; a rotation above the root joint baked (e.g. a Z-up armature)");
    *out = c;
    return KT_OK;
}

// Image bytes are kept in the file, never decoded: the loader only needs geometry.
bool keep_image(tinygltf::Image *, const int, std::string *, std::string *, int, int, const unsigned char *, int,
                void *)
{
    return true;
}

bool is_glb(const unsigned char *d, size_t n) { return n >= 4 && std::memcmp(d, "glTF", 4) == 0; }

kt_status load(const char *name, const unsigned char *data, size_t size, const std::string &base,
               const kt_gltf_read_options &opt, kt_gltf_character **out)
{
    if (size > 0xFFFFFFFFu)
        return kt_fail(KT_ERR_PARSE, "%s: %zu bytes, larger than glTF's 4 GiB limit", name, size);
    tinygltf::Model model;
    kt_status st = kt_gltf_internal::parse(name, data, size, base, &model);
    if (st != KT_OK)
        return st;
    return build(name, model, opt, out);
}

} // namespace

namespace kt_gltf_internal {

kt_status decompose_matrix(const char *name, size_t node, const std::string &node_name, const Mat4 &m,
                           kt_xform *rigid, kt_vec3 *scale)
{
    return decompose(name, node, node_name, m, rigid, scale);
}

kt_status node_local(const tinygltf::Node &n, Mat4 *out)
{
    if (n.matrix.size() == 16) {
        for (int k = 0; k < 16; ++k) {
            out->m[k] = n.matrix[(size_t)k];
            if (!std::isfinite(out->m[k]))
                return kt_fail(KT_ERR_PARSE, "non-finite matrix element %d", k);
        }
        return KT_OK;
    }
    if (!n.matrix.empty())
        return kt_fail(KT_ERR_PARSE, "matrix has %zu elements, expected 16", n.matrix.size());
    if ((!n.translation.empty() && n.translation.size() != 3) || (!n.rotation.empty() && n.rotation.size() != 4) ||
        (!n.scale.empty() && n.scale.size() != 3))
        return kt_fail(KT_ERR_PARSE, "translation/rotation/scale of the wrong length");
    kt_vec3 t = kt_vec3_zero(), s = kt_vec3_make(1, 1, 1);
    kt_quat q = kt_quat_identity();
    if (n.translation.size() == 3)
        t = kt_vec3_make(n.translation[0], n.translation[1], n.translation[2]);
    if (n.rotation.size() == 4)
        q = kt_quat_make(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]);
    if (n.scale.size() == 3)
        s = kt_vec3_make(n.scale[0], n.scale[1], n.scale[2]);
    const double qn = kt_quat_norm(q);
    if (!std::isfinite(t.x + t.y + t.z + s.x + s.y + s.z) || !(qn > 1e-6) || !std::isfinite(qn))
        return kt_fail(KT_ERR_PARSE, "non-finite TRS or a zero rotation");
    if (s.x <= 0.0 || s.y <= 0.0 || s.z <= 0.0)
        return kt_fail(KT_ERR_UNSUPPORTED, "scale (%g, %g, %g) is not positive (a negative or zero scale; mirroring is not supported)", s.x,
                       s.y, s.z);
    const kt_mat3 r = kt_mat3_from_quat(kt_quat_scale(q, 1.0 / qn));
    const double sc[3] = {s.x, s.y, s.z};
    for (int c = 0; c < 3; ++c) {
        for (int row = 0; row < 3; ++row)
            out->m[c * 4 + row] = kt_mat3_at(&r, row, c) * sc[c];
        out->m[c * 4 + 3] = 0.0;
    }
    out->m[12] = t.x;
    out->m[13] = t.y;
    out->m[14] = t.z;
    out->m[15] = 1.0;
    return KT_OK;
}

Mat4 mul(const Mat4 &a, const Mat4 &b)
{
    Mat4 o;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k)
                s += a.m[k * 4 + r] * b.m[c * 4 + k];
            o.m[c * 4 + r] = s;
        }
    return o;
}

uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

// The glb container (glTF 2.0 specification, "Binary glTF Layout"): a 12-byte header
// (magic, version 2, total length) and chunks of (length, type, data), the first JSON.
// Checked here so a cut or corrupted file names the byte and what was expected, where
// tinygltf says only "Invalid glTF binary".
kt_status check_glb(const char *name, const unsigned char *d, size_t size)
{
    if (size < 20)
        return kt_fail(KT_ERR_PARSE, "%s: %zu bytes, expected a 12-byte glb header and a JSON chunk", name, size);
    const uint32_t version = le32(d + 4), total = le32(d + 8);
    if (version != 2)
        return kt_fail(KT_ERR_PARSE, "%s: byte 4: glb version %u, expected 2", name, (unsigned)version);
    if (total != size)
        return kt_fail(KT_ERR_PARSE, "%s: byte 8: the glb header states %u bytes, expected the file's %zu (%s)", name,
                       (unsigned)total, size, total > size ? "cut short?" : "corrupted?");
    size_t at = 12;
    for (int chunk = 0; at < size; ++chunk) {
        if (size - at < 8)
            return kt_fail(KT_ERR_PARSE, "%s: byte %zu: %zu bytes left, expected an 8-byte chunk header", name, at,
                           size - at);
        const uint32_t len = le32(d + at), type = le32(d + at + 4);
        if (len > size - at - 8)
            return kt_fail(KT_ERR_PARSE, "%s: byte %zu: chunk %d states %u bytes, expected at most the %zu left in the "
                           "file (corrupted chunk length?)", name, at, chunk, (unsigned)len, size - at - 8);
        if (chunk == 0 && type != 0x4E4F534Au) // "JSON"
            return kt_fail(KT_ERR_PARSE, "%s: byte %zu: the first chunk is not JSON, expected type 'JSON'", name,
                           at + 4);
        at += 8 + (size_t)len;
    }
    return KT_OK;
}

kt_status parse(const char *name, const unsigned char *data, size_t size, const std::string &base,
                tinygltf::Model *model)
{
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keep_image, nullptr);
    std::string err, warn;
    bool ok;
    if (is_glb(data, size)) {
        kt_status st = check_glb(name, data, size);
        if (st != KT_OK)
            return st;
    } else {
        const size_t n = std::strlen(name);
        if (n > 4 && (std::strcmp(name + n - 4, ".glb") == 0 || std::strcmp(name + n - 4, ".GLB") == 0))
            return kt_fail(KT_ERR_PARSE, "%s: byte 0: expected the glb magic 'glTF' (a .glb file), found none", name);
    }
    if (is_glb(data, size))
        ok = loader.LoadBinaryFromMemory(model, &err, &warn, data, (unsigned int)size, base);
    else
        ok = loader.LoadASCIIFromString(model, &err, &warn, (const char *)data, (unsigned int)size, base);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == '\r'))
            err.pop_back();
        for (char &ch : err) // the parser quotes raw bytes of a binary file: keep the message text
            if (ch == '\n')
                ch = ';';
            else if ((unsigned char)ch < 0x20 || (unsigned char)ch >= 0x7f)
                ch = '?';
        return kt_fail(KT_ERR_PARSE, "%s: tinygltf: %s", name, err.empty() ? "could not parse the file" : err.c_str());
    }
    return KT_OK;
}

kt_status load_file(const char *path, tinygltf::Model *model)
{
    char *data = nullptr;
    size_t size = 0;
    kt_status st = kt_file_read_all(path, &data, &size);
    if (st != KT_OK) {
        const std::string why = kt_status_detail();
        return kt_fail(KT_ERR_PARSE, "%s", why.c_str());
    }
    std::string p(path), base;
    const size_t slash = p.find_last_of('/');
    base = slash == std::string::npos ? "." : p.substr(0, slash);
    try {
        st = parse(path, (const unsigned char *)data, size, base, model);
    } catch (...) {
        std::free(data);
        throw;
    }
    std::free(data);
    return st;
}

} // namespace kt_gltf_internal

extern "C" kt_gltf_read_options kt_gltf_read_options_default(void)
{
    kt_gltf_read_options o;
    o.skin_index = -1;
    o.skin_name = nullptr;
    return o;
}

extern "C" kt_status kt_gltf_read_memory(const void *data, size_t size, const char *name, const char *base_dir,
                                         const kt_gltf_read_options *opt, kt_gltf_character **out)
{
    const char *nm = name ? name : "(memory)";
    try {
        if ((!data && size) || !out)
            return kt_fail(KT_ERR_INVALID_ARG, "%s: NULL data or out", nm);
        const kt_gltf_read_options o = opt ? *opt : kt_gltf_read_options_default();
        return load(nm, (const unsigned char *)data, size, base_dir ? base_dir : "", o, out);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", nm);
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_PARSE, "%s: %s", nm, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "%s: unexpected exception", nm);
    }
}

extern "C" kt_status kt_gltf_read(const char *path, const kt_gltf_read_options *opt, kt_gltf_character **out)
{
    try {
        if (!path || !out)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: NULL path or out");
        tinygltf::Model model;
        kt_status st = kt_gltf_internal::load_file(path, &model);
        if (st != KT_OK)
            return st;
        const kt_gltf_read_options o = opt ? *opt : kt_gltf_read_options_default();
        return build(path, model, o, out);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_PARSE, "%s: %s", path, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "%s: unexpected exception", path);
    }
}

extern "C" void kt_gltf_character_destroy(kt_gltf_character *c)
{
    if (!c)
        return;
    kt_skeleton_destroy(c->skeleton);
    std::free(c->joint_node);
    std::free(c->joint_skin);
    std::free(c->inverse_bind);
    std::free(c->parent_offset);
    std::free(c->parent_scale);
    std::free(c->node_scale);
    std::free(c->animations);
    std::free(c);
}

extern "C" void kt_gltf_character_print(const kt_gltf_character *c, FILE *f)
{
    if (!c || !f)
        return;
    std::fprintf(f, "skin %zu of %zu '%s': %zu joints; %zu nodes, %zu meshes, %zu primitives, %zu vertices\n",
                 c->skin, c->skin_count, c->skin_name, c->joint_count, c->node_count, c->mesh_count,
                 c->primitive_count, c->vertex_count);
    std::fprintf(f, "frame: %s\n", c->note);
    for (size_t j = 0; j < c->joint_count; ++j) {
        const kt_joint &jt = c->skeleton->joints[j];
        std::fprintf(f, "  %2zu %-32s node %3d parent %3d  rest t (%.4f %.4f %.4f)\n", j, jt.name, c->joint_node[j],
                     jt.parent, jt.rest.t.x, jt.rest.t.y, jt.rest.t.z);
    }
    for (size_t i = 0; i < c->animation_count; ++i)
        std::fprintf(f, "animation %zu '%s': %.3f s, %zu channels\n", i, c->animations[i].name,
                     c->animations[i].duration, c->animations[i].channel_count);
}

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
        if ((st = check_buffers(path, m)) != KT_OK)
            return st;
        if (node_count != m.nodes.size())
            return kt_fail(KT_ERR_INVALID_ARG, "%s: %zu nodes, out has room for %zu", path, m.nodes.size(),
                           node_count);
        for (size_t i = 0; i < node_count; ++i) {
            Mat4 local;
            if ((st = kt_gltf_internal::node_local(m.nodes[i], &local)) != KT_OK)
                return st;
            kt_xform x;
            if ((st = decompose(path, i, node_label(m, i), local, &x, &out[i].s)) != KT_OK)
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
            read_floats(m, in, 0, &t0, 1);
            double u = 0.0;
            if (time > t0) {
                for (k = 0; k + 1 < in.count; ++k) {
                    read_floats(m, in, k + 1, &t1, 1);
                    if (time < t1)
                        break;
                    t0 = t1;
                }
                if (k + 1 < in.count && s.interpolation != "STEP")
                    u = (time - t0) / ((double)t1 - t0);
            }
            float a[4] = {0, 0, 0, 0}, b[4] = {0, 0, 0, 0};
            read_floats(m, o, k, a, w);
            read_floats(m, o, k + 1 < in.count ? k + 1 : k, b, w);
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
