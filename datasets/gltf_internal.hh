// datasets/gltf_internal.hh: helpers shared by the tinygltf shims (gltf_read.cc,
// gltf_sample.cc, gltf_write.cc, gltf_animate.cc); C++ only, never included from C.
// Where each lives: gltf_load.cc (file, GLB chunks, buffer and accessor bounds),
// gltf_nodes.cc (node transforms), gltf_encode.cc (what the writers add to a model).
#ifndef KT_DATASETS_GLTF_INTERNAL_HH
#define KT_DATASETS_GLTF_INTERNAL_HH

#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "core/status.h"
#include "datasets/gltf_write.h"
#include "solver/math.h"

namespace kt_gltf_internal {

// --- gltf_nodes.cc ---------------------------------------------------------------------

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
// True when the three scale factors agree within the relative tolerance decompose_matrix
// allows for orthogonal axes.
bool uniform(kt_vec3 s);
// The node's name, or "node<i>" for an unnamed one.
std::string node_label(const tinygltf::Model &m, size_t i);

// --- gltf_load.cc ----------------------------------------------------------------------

// Parses glTF or GLB bytes (by the magic) without decoding images (their bytes stay in
// the model as they were); KT_ERR_PARSE with tinygltf's error text.
kt_status parse(const char *name, const unsigned char *data, size_t size, const std::string &base_dir,
                tinygltf::Model *model);
// Reads and parses a file; KT_ERR_PARSE naming it when it cannot be read.
kt_status load_file(const char *path, tinygltf::Model *model);
// Every bufferView inside its buffer and every accessor inside its bufferView, so reading
// one cannot run past the data; KT_ERR_PARSE naming `name` and the first one outside.
kt_status check_buffers(const char *name, const tinygltf::Model &m);
// Reads float element `k` (ncomp floats) of an accessor that passed check_buffers.
void read_floats(const tinygltf::Model &m, const tinygltf::Accessor &a, size_t k, float *out, int ncomp);

// --- gltf_encode.cc --------------------------------------------------------------------

// Floats per key of an animated path.
inline int channel_width(kt_gltf_path p) { return p == KT_GLTF_ROTATION ? 4 : 3; }
// The glTF name of an animated path.
inline const char *channel_path_name(kt_gltf_path p)
{
    return p == KT_GLTF_TRANSLATION ? "translation" : p == KT_GLTF_ROTATION ? "rotation" : "scale";
}

// Appends raw bytes as a new bufferView of buffers[0] (4-byte aligned, as every component
// type written needs at most 4; target 0: none) and returns its index.
int add_view(tinygltf::Model &model, const void *data, size_t bytes, int target);
// Appends an accessor over a whole bufferView and returns its index.
int add_accessor(tinygltf::Model &model, int view, int component, int type, size_t count,
                 std::vector<double> minv = {}, std::vector<double> maxv = {});

// Appends the clips to `model` (already checked with kt_gltf_animation_check): key times
// and values as new bufferViews without target in buffers[0] (4-byte aligned), one input
// accessor per clip with min/max, rotations renormalised in float.
void append_animations(tinygltf::Model &model, const kt_gltf_animation *anims, size_t count);

// Serialises `model` (GLB, or pretty-printed glTF JSON for KT_GLTF_JSON and, with
// KT_GLTF_AUTO, for a path ending in .gltf), images kept as they are, and writes it to
// `path` atomically; KT_ERR_DEPENDENCY naming `what` when tinygltf cannot serialise it.
kt_status write_model(tinygltf::Model &model, kt_gltf_format format, const char *what, const char *path);

} // namespace kt_gltf_internal

#endif
