// datasets/gltf_write.cc: the tinygltf shim behind gltf_write.h. Checks the C document and
// builds a tinygltf::Model from it; gltf_encode.cc serialises it to memory and writes it with
// core/atomic_file.h. No exception leaves this file: every entry point catches them
// and returns a kt_status.
#include "datasets/gltf_write.h"

#include <cmath>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "datasets/gltf_internal.hh"

namespace {

using kt_gltf_internal::add_accessor;
using kt_gltf_internal::add_view;

// Tolerances of the checks in gltf_write.h; the validator itself allows about 5e-4
// on unit lengths and weight sums after float rounding, and we renormalise in float.
constexpr double kUnitTol = 1e-3;
constexpr double kIbmTol = 1e-4;

bool finite3(kt_vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Column-major T * R * S of one node.
void node_local(const kt_gltf_node &n, double *m)
{
    kt_quat q = kt_quat_normalize(n.rotation);
    kt_mat3 r = kt_mat3_from_quat(q);
    kt_vec3 s = n.scale;
    if (s.x == 0.0 && s.y == 0.0 && s.z == 0.0)
        s = kt_vec3_make(1.0, 1.0, 1.0);
    const double sc[3] = {s.x, s.y, s.z};
    for (int c = 0; c < 3; ++c) {
        for (int row = 0; row < 3; ++row)
            m[c * 4 + row] = kt_mat3_at(&r, row, c) * sc[c];
        m[c * 4 + 3] = 0.0;
    }
    m[12] = n.translation.x;
    m[13] = n.translation.y;
    m[14] = n.translation.z;
    m[15] = 1.0;
}

void mat4_mul(const double *a, const double *b, double *out)
{
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k)
                s += a[k * 4 + r] * b[c * 4 + k];
            out[c * 4 + r] = s;
        }
}

// Inverse of an affine column-major matrix (last row 0 0 0 1); false when singular.
bool affine_inverse(const double *m, double *out)
{
    const double a = m[0], b = m[4], c = m[8];
    const double d = m[1], e = m[5], f = m[9];
    const double g = m[2], h = m[6], i = m[10];
    const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    if (!(std::fabs(det) > 1e-12))
        return false;
    const double inv[9] = {(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det,
                           (f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det,
                           (d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det};
    // inv is row-major; out is column-major.
    for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col)
            out[col * 4 + r] = inv[r * 3 + col];
        out[12 + r] = -(inv[r * 3 + 0] * m[12] + inv[r * 3 + 1] * m[13] + inv[r * 3 + 2] * m[14]);
        out[r * 4 + 3] = 0.0;
    }
    out[15] = 1.0;
    return true;
}

kt_status check_nodes(const kt_gltf_node *nodes, size_t count)
{
    if (!nodes || count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: no nodes (expected at least the skin's joints)");
    for (size_t i = 0; i < count; ++i) {
        const kt_gltf_node &n = nodes[i];
        if (!n.name || !n.name[0])
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: node %zu has no name", i);
        if (n.parent < -1 || (n.parent >= 0 && (size_t)n.parent >= i))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: node %zu '%s': parent %d, expected -1 or an index < %zu", i,
                           n.name, n.parent, i);
        const kt_quat q = n.rotation;
        if (!finite3(n.translation) || !finite3(n.scale) || !std::isfinite(q.w) || !std::isfinite(q.x) ||
            !std::isfinite(q.y) || !std::isfinite(q.z))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: node %zu '%s' has a non-finite transform", i, n.name);
        if (std::fabs(kt_quat_norm(q) - 1.0) > kUnitTol)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: node %zu '%s': rotation norm %g, expected 1", i, n.name,
                           kt_quat_norm(q));
    }
    return KT_OK;
}

void world_transforms(const kt_gltf_node *nodes, size_t count, double *world)
{
    for (size_t i = 0; i < count; ++i) {
        double local[16];
        node_local(nodes[i], local);
        if (nodes[i].parent < 0)
            std::memcpy(world + i * 16, local, sizeof local);
        else
            mat4_mul(world + (size_t)nodes[i].parent * 16, local, world + i * 16);
    }
}

kt_status check_skin(const kt_gltf_document &doc, const std::vector<double> &world, std::vector<double> &ibm)
{
    const kt_gltf_skin &s = doc.skin;
    if (!s.joints || s.joint_count == 0 || s.joint_count > 65535)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: skin has %zu joints, expected 1..65535", s.joint_count);
    if (s.skeleton < -1 || (s.skeleton >= 0 && (size_t)s.skeleton >= doc.node_count))
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: skin skeleton root %d is not a node", s.skeleton);
    std::vector<char> used(doc.node_count, 0);
    ibm.assign(s.joint_count * 16, 0.0);
    for (size_t j = 0; j < s.joint_count; ++j) {
        const size_t node = s.joints[j];
        if (node >= doc.node_count)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: skin joint %zu is node %zu, expected < %zu", j, node,
                           doc.node_count);
        if (used[node])
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: skin lists node %zu '%s' twice", node, doc.nodes[node].name);
        used[node] = 1;
        if (s.skeleton >= 0) {
            // The skeleton root must be a common ancestor (or the joint itself).
            int a = (int)node;
            while (a >= 0 && a != s.skeleton)
                a = doc.nodes[a].parent;
            if (a != s.skeleton)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: joint node %zu '%s' is not under the skeleton root %d",
                               node, doc.nodes[node].name, s.skeleton);
        }
        double *out = ibm.data() + j * 16;
        if (!affine_inverse(world.data() + node * 16, out))
            return kt_fail(KT_ERR_DEGENERATE, "gltf: joint node %zu '%s' has a singular world transform", node,
                           doc.nodes[node].name);
        if (s.inverse_bind) {
            const double *given = s.inverse_bind + j * 16;
            double prod[16];
            mat4_mul(given, world.data() + node * 16, prod);
            for (int k = 0; k < 16; ++k) {
                const double id = (k % 5 == 0) ? 1.0 : 0.0;
                if (!std::isfinite(prod[k]) || std::fabs(prod[k] - id) > kIbmTol)
                    return kt_fail(KT_ERR_INVALID_ARG,
                                   "gltf: inverse bind matrix %zu (node '%s') times the joint's world transform "
                                   "differs from identity at element %d by %g",
                                   j, doc.nodes[node].name, k, prod[k] - id);
            }
            std::memcpy(out, given, 16 * sizeof(double));
            out[3] = out[7] = out[11] = 0.0; // affine, exactly as the validator requires
            out[15] = 1.0;
        }
    }
    return KT_OK;
}

kt_status check_mesh(const kt_gltf_document &doc)
{
    const kt_gltf_mesh &m = doc.mesh;
    if (!m.positions || !m.normals || !m.joints || !m.weights || m.vertex_count == 0 ||
        m.vertex_count > 0xFFFFFFFEu)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: mesh needs positions, normals, joints, weights and 1..2^32-2 "
                                           "vertices (got %zu)", m.vertex_count);
    for (size_t v = 0; v < m.vertex_count; ++v) {
        const float *p = m.positions + v * 3, *n = m.normals + v * 3, *w = m.weights + v * 4;
        const uint16_t *j = m.joints + v * 4;
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu has a non-finite position", v);
        const double nn = std::sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        if (!(std::fabs(nn - 1.0) <= kUnitTol))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu: normal length %g, expected 1", v, nn);
        double sum = 0.0;
        for (int k = 0; k < 4; ++k) {
            if (!(w[k] >= 0.0f) || !std::isfinite(w[k]))
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu: weight %d is %g, expected >= 0", v, k,
                               (double)w[k]);
            if (w[k] > 0.0f && j[k] >= doc.skin.joint_count)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu: joint %u, the skin has %zu joints", v,
                               (unsigned)j[k], doc.skin.joint_count);
            for (int l = 0; l < k; ++l)
                if (w[k] > 0.0f && w[l] > 0.0f && j[k] == j[l])
                    return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu names joint %u twice", v, (unsigned)j[k]);
            sum += w[k];
        }
        if (!(std::fabs(sum - 1.0) <= kUnitTol))
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: vertex %zu: weights sum to %g, expected 1", v, sum);
    }
    if (!m.primitives || m.primitive_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: mesh has no primitives");
    for (size_t p = 0; p < m.primitive_count; ++p) {
        const kt_gltf_primitive &pr = m.primitives[p];
        if (!pr.indices || pr.index_count == 0 || pr.index_count % 3 != 0)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: primitive %zu has %zu indices, expected a positive multiple of 3",
                           p, pr.index_count);
        if (pr.material >= doc.material_count)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: primitive %zu: material %zu, there are %zu", p, pr.material,
                           doc.material_count);
        for (size_t i = 0; i < pr.index_count; ++i)
            if (pr.indices[i] >= m.vertex_count)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: primitive %zu: index %zu is %u, expected < %zu", p, i,
                               (unsigned)pr.indices[i], m.vertex_count);
    }
    return KT_OK;
}

kt_status check_materials(const kt_gltf_document &doc)
{
    if (!doc.materials || doc.material_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: no materials");
    for (size_t i = 0; i < doc.material_count; ++i) {
        const kt_gltf_material &mt = doc.materials[i];
        const float v[6] = {mt.base_color[0], mt.base_color[1], mt.base_color[2],
                            mt.base_color[3], mt.metallic,      mt.roughness};
        for (float x : v)
            if (!(x >= 0.0f && x <= 1.0f))
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: material %zu: colour, metallic and roughness must be in "
                                                   "[0, 1]", i);
    }
    return KT_OK;
}

kt_status check_all(const kt_gltf_document *doc, std::vector<double> &world, std::vector<double> &ibm)
{
    if (!doc)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: document is NULL");
    kt_status st = check_nodes(doc->nodes, doc->node_count);
    if (st != KT_OK)
        return st;
    if (doc->animation_count && !doc->animations)
        return kt_fail(KT_ERR_INVALID_ARG, "gltf: %zu animations but no array", doc->animation_count);
    // The mesh node follows the document's nodes; clips may not target it.
    for (size_t a = 0; a < doc->animation_count; ++a) {
        if ((st = kt_gltf_animation_check(&doc->animations[a], doc->node_count)) != KT_OK)
            return st;
        for (size_t b = 0; b < a; ++b)
            if (std::strcmp(doc->animations[a].name, doc->animations[b].name) == 0)
                return kt_fail(KT_ERR_INVALID_ARG, "gltf: animation name '%s' is used twice", doc->animations[a].name);
    }
    world.assign(doc->node_count * 16, 0.0);
    world_transforms(doc->nodes, doc->node_count, world.data());
    if ((st = check_skin(*doc, world, ibm)) != KT_OK)
        return st;
    if ((st = check_materials(*doc)) != KT_OK)
        return st;
    return check_mesh(*doc);
}

void build_model(const kt_gltf_document &doc, const std::vector<double> &ibm, tinygltf::Model &model)
{
    model.asset.version = "2.0";
    model.asset.generator = doc.generator ? doc.generator : "kinetag";
    model.buffers.resize(1);

    // Nodes: the document's, then one root node that instantiates the skinned mesh
    // (glTF ignores a skinned mesh node's own transform, so it carries none).
    for (size_t i = 0; i < doc.node_count; ++i) {
        const kt_gltf_node &n = doc.nodes[i];
        tinygltf::Node node;
        node.name = n.name;
        node.translation = {n.translation.x, n.translation.y, n.translation.z};
        const kt_quat q = kt_quat_normalize(n.rotation);
        node.rotation = {q.x, q.y, q.z, q.w};
        if (!(n.scale.x == 0.0 && n.scale.y == 0.0 && n.scale.z == 0.0))
            node.scale = {n.scale.x, n.scale.y, n.scale.z};
        model.nodes.push_back(node);
    }
    tinygltf::Scene scene;
    scene.name = "scene";
    for (size_t i = 0; i < doc.node_count; ++i) {
        if (doc.nodes[i].parent >= 0)
            model.nodes[(size_t)doc.nodes[i].parent].children.push_back((int)i);
        else
            scene.nodes.push_back((int)i);
    }
    tinygltf::Node mesh_node;
    mesh_node.name = doc.mesh.name ? doc.mesh.name : "mesh";
    mesh_node.mesh = 0;
    mesh_node.skin = 0;
    model.nodes.push_back(mesh_node);
    scene.nodes.push_back((int)model.nodes.size() - 1);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    // Vertex attributes, normals and weights renormalised in float so the validator's
    // float checks hold exactly.
    const kt_gltf_mesh &m = doc.mesh;
    const size_t nv = m.vertex_count;
    std::vector<float> normals(m.normals, m.normals + nv * 3);
    std::vector<float> weights(m.weights, m.weights + nv * 4);
    std::vector<uint16_t> joints(m.joints, m.joints + nv * 4);
    std::vector<double> pmin(3, INFINITY), pmax(3, -INFINITY);
    for (size_t v = 0; v < nv; ++v) {
        float *n = &normals[v * 3];
        const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; ++k)
            n[k] /= len;
        float *w = &weights[v * 4];
        const float sum = w[0] + w[1] + w[2] + w[3];
        for (int k = 0; k < 4; ++k) {
            w[k] /= sum;
            if (w[k] == 0.0f)
                joints[v * 4 + k] = 0;
        }
        for (int k = 0; k < 3; ++k) {
            const double p = m.positions[v * 3 + k];
            pmin[k] = p < pmin[k] ? p : pmin[k];
            pmax[k] = p > pmax[k] ? p : pmax[k];
        }
    }
    const int pos = add_accessor(model, add_view(model, m.positions, nv * 3 * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv, pmin, pmax);
    const int nrm = add_accessor(model, add_view(model, normals.data(), nv * 3 * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
    const int jnt = add_accessor(model, add_view(model, joints.data(), nv * 4 * sizeof(uint16_t), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, nv);
    const int wgt = add_accessor(model, add_view(model, weights.data(), nv * 4 * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, nv);

    tinygltf::Mesh mesh;
    mesh.name = mesh_node.name;
    // 16-bit indices while every index fits below the primitive-restart value 65535.
    const bool small = nv < 65535;
    for (size_t p = 0; p < m.primitive_count; ++p) {
        const kt_gltf_primitive &pr = m.primitives[p];
        int view;
        if (small) {
            std::vector<uint16_t> idx(pr.indices, pr.indices + pr.index_count);
            view = add_view(model, idx.data(), idx.size() * sizeof(uint16_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        } else {
            view = add_view(model, pr.indices, pr.index_count * sizeof(uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        }
        tinygltf::Primitive prim;
        prim.attributes["POSITION"] = pos;
        prim.attributes["NORMAL"] = nrm;
        prim.attributes["JOINTS_0"] = jnt;
        prim.attributes["WEIGHTS_0"] = wgt;
        prim.indices = add_accessor(model, view,
                                    small ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                    TINYGLTF_TYPE_SCALAR, pr.index_count);
        prim.material = (int)pr.material;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        mesh.primitives.push_back(prim);
    }
    model.meshes.push_back(mesh);

    tinygltf::Skin skin;
    skin.name = doc.skin.name ? doc.skin.name : "skin";
    for (size_t j = 0; j < doc.skin.joint_count; ++j)
        skin.joints.push_back((int)doc.skin.joints[j]);
    skin.skeleton = doc.skin.skeleton;
    std::vector<float> ibm_f(ibm.begin(), ibm.end());
    skin.inverseBindMatrices = add_accessor(model, add_view(model, ibm_f.data(), ibm_f.size() * sizeof(float), 0),
                                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, doc.skin.joint_count);
    model.skins.push_back(skin);

    for (size_t i = 0; i < doc.material_count; ++i) {
        const kt_gltf_material &mt = doc.materials[i];
        tinygltf::Material mat;
        mat.name = mt.name ? mt.name : "material" + std::to_string(i);
        mat.pbrMetallicRoughness.baseColorFactor = {mt.base_color[0], mt.base_color[1], mt.base_color[2],
                                                    mt.base_color[3]};
        mat.pbrMetallicRoughness.metallicFactor = mt.metallic;
        mat.pbrMetallicRoughness.roughnessFactor = mt.roughness;
        model.materials.push_back(mat);
    }
    kt_gltf_internal::append_animations(model, doc.animations, doc.animation_count);

    std::vector<unsigned char> &buf = model.buffers[0].data;
    while (buf.size() % 4 != 0)
        buf.push_back(0);
}

} // namespace

extern "C" kt_status kt_gltf_node_world(const kt_gltf_node *nodes, size_t node_count, double *world)
{
    try {
        if (!world)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: world is NULL");
        kt_status st = check_nodes(nodes, node_count);
        if (st != KT_OK)
            return st;
        world_transforms(nodes, node_count, world);
        return KT_OK;
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "gltf: unexpected exception in kt_gltf_node_world");
    }
}

extern "C" kt_status kt_gltf_document_check(const kt_gltf_document *doc)
{
    try {
        std::vector<double> world, ibm;
        return check_all(doc, world, ibm);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "gltf: out of memory checking the document");
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "gltf: unexpected exception checking the document");
    }
}

extern "C" kt_status kt_gltf_write(const kt_gltf_document *doc, const char *path, kt_gltf_format format)
{
    try {
        if (!path || !path[0])
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: no output path");
        if (format != KT_GLTF_AUTO && format != KT_GLTF_GLB && format != KT_GLTF_JSON)
            return kt_fail(KT_ERR_INVALID_ARG, "gltf: unknown format %d", (int)format);
        std::vector<double> world, ibm;
        kt_status st = check_all(doc, world, ibm);
        if (st != KT_OK)
            return st;
        tinygltf::Model model;
        build_model(*doc, ibm, model);
        return kt_gltf_internal::write_model(model, format, "the model", path);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "gltf: out of memory writing %s", path ? path : "(null)");
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "gltf: writing %s: %s", path ? path : "(null)", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_INTERNAL, "gltf: unexpected exception writing %s", path ? path : "(null)");
    }
}
