// datasets/gltf_nodes.cc: node transforms for the tinygltf shims (gltf_internal.hh): a
// node's local matrix from its matrix or TRS, products, and the split of a world matrix into
// a rigid frame and a positive scale (shear and mirroring refused).
#include <cmath>
#include <string>

#include <tiny_gltf.h>

#include "datasets/gltf_internal.hh"

namespace {

// Relative tolerance on "uniform" scale and on orthogonality of a matrix's columns; the
// Khronos samples carry float noise of about 1e-7 in both.
constexpr double kScaleTol = 1e-4;

} // namespace

namespace kt_gltf_internal {

kt_status decompose_matrix(const char *name, size_t node, const std::string &nname, const Mat4 &w, kt_xform *rigid,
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

} // namespace kt_gltf_internal
