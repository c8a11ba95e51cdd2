// datasets/gltf_read.cc: the tinygltf shim behind gltf_read.h: the skinned character, i.e.
// the node graph, the chosen skin and the skeleton built from its joints. gltf_load.cc reads
// and parses the file and checks buffer and accessor bounds; what tinygltf does not check
// about the node graph and the skin is checked here before a single byte is read, so a
// hostile file ends in KT_ERR_PARSE, never a crash. Animation sampling is gltf_sample.cc.
#include "datasets/gltf_read.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "datasets/gltf_internal.hh"

namespace {

using kt_gltf_internal::check_buffers;
using kt_gltf_internal::decompose_matrix;
using kt_gltf_internal::Mat4;
using kt_gltf_internal::node_label;
using kt_gltf_internal::read_floats;
using kt_gltf_internal::uniform;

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

// The node graph: each node's parent (rejecting a node with two parents and out-of-range
// children), and world matrices by a walk down from the default scene's roots (every
// parentless node without scenes); reached[] marks the nodes of the scene.
kt_status node_graph(const char *name, const tinygltf::Model &m, std::vector<int> &parent, std::vector<Mat4> &world,
                     std::vector<char> &reached)
{
    const size_t nn = m.nodes.size();
    parent.assign(nn, -1);
    for (size_t i = 0; i < nn; ++i)
        for (int c : m.nodes[i].children) {
            if (c < 0 || (size_t)c >= nn)
                return kt_fail(KT_ERR_PARSE, "%s: node %zu lists child %d, the file has %zu nodes", name, i, c, nn);
            if (parent[(size_t)c] != -1 || (size_t)c == i)
                return kt_fail(KT_ERR_PARSE, "%s: node %d '%s' has two parents or is its own child", name, c,
                               node_label(m, (size_t)c).c_str());
            parent[(size_t)c] = (int)i;
        }
    world.assign(nn, Mat4());
    reached.assign(nn, 0);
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
        const kt_status st = kt_gltf_internal::node_local(m.nodes[i], &local);
        if (st != KT_OK) {
            const std::string why = kt_status_detail();
            return kt_fail(st, "%s: node %zu '%s': %s", name, i, node_label(m, i).c_str(), why.c_str());
        }
        world[i] = parent[i] >= 0 ? kt_gltf_internal::mul(world[(size_t)parent[i]], local) : local;
        for (int c : m.nodes[i].children)
            stack.push_back(c);
    }
    return KT_OK;
}

// The joints of skin `skin`, each a node of the scene listed once (joint_of_node: the
// joint index of each node, -1 for the others), and their inverse bind matrices
// (column-major, skin order; identity when the skin has none).
kt_status skin_joints(const char *name, const tinygltf::Model &m, size_t skin, const std::vector<char> &reached,
                      std::vector<int> &joint_of_node, std::vector<double> &ibm)
{
    const size_t nn = m.nodes.size();
    const tinygltf::Skin &sk = m.skins[skin];
    if (sk.joints.empty())
        return kt_fail(KT_ERR_PARSE, "%s: skin %zu has no joints", name, skin);
    joint_of_node.assign(nn, -1);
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
    ibm.assign(sk.joints.size() * 16, 0.0);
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
    return KT_OK;
}

// Name, duration and channel count of every animation in the file (for inspect).
void clip_infos(const tinygltf::Model &m, kt_gltf_character *c)
{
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
}

kt_status build(const char *name, const tinygltf::Model &m, const kt_gltf_read_options &opt,
                kt_gltf_character **out)
{
    kt_status st = check_buffers(name, m);
    if (st != KT_OK)
        return st;
    const size_t nn = m.nodes.size();
    std::vector<int> parent;
    std::vector<Mat4> world;
    std::vector<char> reached;
    st = node_graph(name, m, parent, world, reached);
    if (st != KT_OK)
        return st;

    size_t skin = 0;
    st = choose_skin(name, m, opt, &skin);
    if (st != KT_OK)
        return st;
    const tinygltf::Skin &sk = m.skins[skin];
    std::vector<int> joint_of_node;
    std::vector<double> ibm;
    st = skin_joints(name, m, skin, reached, joint_of_node, ibm);
    if (st != KT_OK)
        return st;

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
        st = decompose_matrix(name, n, node_label(m, n), world[n], &frame[n], &s);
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
            st = decompose_matrix(name, (size_t)parent[n], node_label(m, (size_t)parent[n]), world[(size_t)parent[n]], &pf,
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
            decompose_matrix(name, n, nm, local, &dummy, &ls);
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
            decompose_matrix(name, n, nm, world[n], &rf, &rs);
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
    clip_infos(m, c);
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

