// datasets/gltf_encode.cc: what both glTF writers (gltf_write.cc builds a file, gltf_animate.cc
// adds clips to one) put into a tinygltf::Model the same way: bufferViews and accessors in
// buffers[0], animation clips, and the serialisation to a file. Callers catch exceptions.
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "core/atomic_file.h"
#include "datasets/gltf_internal.hh"

namespace {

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

int add_view(tinygltf::Model &model, const void *data, size_t bytes, int target)
{
    std::vector<unsigned char> &buf = model.buffers[0].data;
    while (buf.size() % 4 != 0)
        buf.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    view.target = target;
    const unsigned char *p = static_cast<const unsigned char *>(data);
    buf.insert(buf.end(), p, p + bytes);
    model.bufferViews.push_back(view);
    return (int)model.bufferViews.size() - 1;
}

int add_accessor(tinygltf::Model &model, int view, int component, int type, size_t count, std::vector<double> minv,
                 std::vector<double> maxv)
{
    tinygltf::Accessor acc;
    acc.bufferView = view;
    acc.byteOffset = 0;
    acc.componentType = component;
    acc.type = type;
    acc.count = count;
    acc.minValues = std::move(minv);
    acc.maxValues = std::move(maxv);
    model.accessors.push_back(acc);
    return (int)model.accessors.size() - 1;
}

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
            const int w = channel_width(ch.path);
            const size_t nk = ch.times ? ch.key_count : an.key_count;
            if (!ch.times && input < 0)
                input = add_accessor(model, add_view(model, an.times, an.key_count * sizeof(float), 0),
                                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, an.key_count,
                                     {(double)an.times[0]}, {(double)an.times[an.key_count - 1]});
            int in = input;
            if (ch.times)
                in = add_accessor(model, add_view(model, ch.times, nk * sizeof(float), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                  TINYGLTF_TYPE_SCALAR, nk, {(double)ch.times[0]}, {(double)ch.times[nk - 1]});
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
            s.output = add_accessor(model, add_view(model, v.data(), v.size() * sizeof(float), 0),
                                    TINYGLTF_COMPONENT_TYPE_FLOAT, w == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, nk);
            s.interpolation = "LINEAR";
            out.samplers.push_back(s);
            tinygltf::AnimationChannel tc;
            tc.sampler = (int)out.samplers.size() - 1;
            tc.target_node = (int)ch.node;
            tc.target_path = channel_path_name(ch.path);
            out.channels.push_back(tc);
        }
        model.animations.push_back(out);
    }
    std::vector<unsigned char> &buf = model.buffers[0].data;
    while (buf.size() % 4 != 0)
        buf.push_back(0);
}

kt_status write_model(tinygltf::Model &model, kt_gltf_format format, const char *what, const char *path)
{
    const bool binary = format == KT_GLTF_GLB || (format == KT_GLTF_AUTO && !ends_with_gltf(path));
    tinygltf::TinyGLTF gltf;
    gltf.SetImageWriter(keep_image_uri, nullptr);
    std::ostringstream out;
    if (!gltf.WriteGltfSceneToStream(&model, out, !binary, binary) || !out)
        return kt_fail(KT_ERR_DEPENDENCY, "gltf: tinygltf could not serialise %s for %s", what, path);
    const std::string bytes = out.str();
    return kt_file_write_atomic(path, bytes.data(), bytes.size());
}

} // namespace kt_gltf_internal
