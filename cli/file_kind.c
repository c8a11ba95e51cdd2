/* cli/file_kind.c: file kinds by extension (cli/file_kind.h). */
#include "cli/file_kind.h"

#include <ctype.h>
#include <string.h>

static int kt__ext_is(const char *ext, const char *want)
{
    for (; *ext && *want; ++ext, ++want)
        if (tolower((unsigned char)*ext) != *want)
            return 0;
    return *ext == '\0' && *want == '\0';
}

kt_file_kind kt_file_kind_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(slash ? slash : path, '.');
    if (!dot)
        return KT_FILE_UNKNOWN;
    const char *e = dot + 1;
    static const struct {
        const char *ext;
        kt_file_kind kind;
    } table[] = {
        {"bvh", KT_FILE_BVH},   {"asf", KT_FILE_ASF},   {"amc", KT_FILE_AMC},   {"trc", KT_FILE_TRC},
        {"c3d", KT_FILE_C3D},   {"json", KT_FILE_JSON}, {"gltf", KT_FILE_GLTF}, {"glb", KT_FILE_GLTF},
        {"avi", KT_FILE_VIDEO}, {"mp4", KT_FILE_VIDEO}, {"mkv", KT_FILE_VIDEO}, {"mov", KT_FILE_VIDEO},
        {"webm", KT_FILE_VIDEO}, {"yml", KT_FILE_OPENCV_YAML}, {"yaml", KT_FILE_OPENCV_YAML},
        {"xml", KT_FILE_OPENCV_YAML},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i)
        if (kt__ext_is(e, table[i].ext))
            return table[i].kind;
    return KT_FILE_UNKNOWN;
}

const char *kt_file_kind_name(kt_file_kind kind)
{
    switch (kind) {
    case KT_FILE_BVH: return "BVH";
    case KT_FILE_ASF: return "ASF";
    case KT_FILE_AMC: return "AMC";
    case KT_FILE_TRC: return "TRC";
    case KT_FILE_C3D: return "C3D";
    case KT_FILE_JSON: return "JSON";
    case KT_FILE_GLTF: return "glTF";
    case KT_FILE_VIDEO: return "video";
    case KT_FILE_OPENCV_YAML: return "OpenCV FileStorage";
    default: return "unknown";
    }
}
