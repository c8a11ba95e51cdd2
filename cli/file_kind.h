/* cli/file_kind.h: what kind of file a path names, from its extension (case-insensitive), so
 * convert, inspect and the other commands agree on it. */
#ifndef KT_CLI_FILE_KIND_H
#define KT_CLI_FILE_KIND_H

typedef enum kt_file_kind {
    KT_FILE_UNKNOWN = 0,
    KT_FILE_BVH,
    KT_FILE_ASF,
    KT_FILE_AMC,
    KT_FILE_TRC,
    KT_FILE_C3D,
    KT_FILE_JSON,
    KT_FILE_OPENCV_YAML, /* .yml .yaml .xml: OpenCV FileStorage (cameras) */
    KT_FILE_GLTF, /* .gltf or .glb */
    KT_FILE_VIDEO /* .avi .mp4 .mkv .mov .webm */
} kt_file_kind;

kt_file_kind kt_file_kind_of(const char *path);

/* "BVH", "ASF", ...; "unknown". */
const char *kt_file_kind_name(kt_file_kind kind);

#endif
