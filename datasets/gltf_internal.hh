// datasets/gltf_internal.hh: helpers shared by the tinygltf shims (gltf_read.cc,
// gltf_animate.cc); C++ only, never included from C.
#ifndef KT_DATASETS_GLTF_INTERNAL_HH
#define KT_DATASETS_GLTF_INTERNAL_HH

#include <string>

#include <tiny_gltf.h>

#include "core/status.h"
#include "datasets/gltf_write.h"
#include "solver/math.h"

namespace kt_gltf_internal {

// Column-major 4x4, m[c * 4 + r].
struct Mat4 {
    double m[16];
};

// A node's local matrix from its matrix or TRS; KT_ERR_PARSE / KT_ERR_UNSUPPORTED (with a
// detail not naming the node; the caller adds it) for malformed or mirroring transforms.
kt_status node_local(const tinygltf::Node &n, Mat4 *out);
Mat4 mul(const Mat4 &a, const Mat4 &b);
// Splits an affine matrix into a rigid frame and a positive per-axis scale; KT_ERR_UNSUPPORTED
// naming `name` and the node for shear, negative scale or a projective last row.
kt_status decompose_matrix(const char *name, size_t node, const std::string &node_name, const Mat4 &m,
                           kt_xform *rigid, kt_vec3 *scale);

// Parses glTF or GLB bytes (by the magic) without decoding images (their bytes stay in
// the model as they were); KT_ERR_PARSE with tinygltf's error text.
kt_status parse(const char *name, const unsigned char *data, size_t size, const std::string &base_dir,
                tinygltf::Model *model);
// Reads and parses a file; KT_ERR_PARSE naming it when it cannot be read.
kt_status load_file(const char *path, tinygltf::Model *model);

// Appends the clips to `model` (already checked with kt_gltf_animation_check): key times
// and values as new bufferViews without target in buffers[0] (4-byte aligned), one input
// accessor per clip with min/max, rotations renormalised in float.
void append_animations(tinygltf::Model &model, const kt_gltf_animation *anims, size_t count);

} // namespace kt_gltf_internal

#endif
