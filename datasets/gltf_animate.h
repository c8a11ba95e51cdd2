/* datasets/gltf_animate.h: adds animation clips to an existing glTF file (the target
 * character's own file: mesh, skin, materials, textures and extensions kept as tinygltf
 * loaded them) and writes the result, .glb or .gltf by the output's extension, through
 * core/atomic_file.h. Images are never decoded or re-encoded: images in bufferViews keep
 * their bytes, images with a data URI keep it, external image and buffer files are
 * embedded for buffers and referenced unchanged for images (so a .gltf written to another
 * folder needs its external images copied alongside; the Khronos samples have none).
 *
 * Clip names must be unique among themselves and, when existing animations are kept,
 * against those too (KT_ERR_INVALID_ARG naming the clash). The clips' data types are
 * gltf_write.h's (kt_gltf_animation), channels naming the file's node indices.
 */
#ifndef KT_DATASETS_GLTF_ANIMATE_H
#define KT_DATASETS_GLTF_ANIMATE_H

#include <stddef.h>

#include "core/status.h"
#include "datasets/gltf_write.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_gltf_animate_options {
    int keep_existing;     /* nonzero: keep the file's animations; 0: drop them */
    kt_gltf_format format; /* KT_GLTF_AUTO: by the output extension */
    const char *generator; /* NULL: keep the file's asset.generator */
} kt_gltf_animate_options;

/* keep_existing 0, KT_GLTF_AUTO, generator NULL. */
kt_gltf_animate_options kt_gltf_animate_options_default(void);

/* Loads `src` (KT_ERR_PARSE as gltf_read.h), checks every clip against its nodes
 * (kt_gltf_animation_check), appends them and writes `dst` atomically (KT_ERR_IO; an
 * existing dst is kept on any failure). src and dst may be the same file. */
kt_status kt_gltf_animate(const char *src, const kt_gltf_animation *anims, size_t anim_count,
                          const kt_gltf_animate_options *opt, const char *dst);

#ifdef __cplusplus
}
#endif

#endif
