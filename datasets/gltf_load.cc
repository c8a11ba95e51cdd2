// datasets/gltf_load.cc: reading glTF for the tinygltf shims (gltf_internal.hh): the file,
// the GLB container's header and chunks, tinygltf's parse with images left undecoded, and the
// bounds of every bufferView and accessor, checked before a single byte is read, so a
// hostile file ends in KT_ERR_PARSE, never a crash.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <tiny_gltf.h>

#include "core/atomic_file.h"
#include "datasets/gltf_internal.hh"

namespace {

// Image bytes are kept in the file, never decoded: the loader only needs geometry.
bool keep_image(tinygltf::Image *, const int, std::string *, std::string *, int, int, const unsigned char *, int,
                void *)
{
    return true;
}

bool is_glb(const unsigned char *d, size_t n) { return n >= 4 && std::memcmp(d, "glTF", 4) == 0; }

} // namespace

namespace kt_gltf_internal {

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
