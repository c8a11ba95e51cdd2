/* datasets/gltf_write.h: writes one skinned character as glTF 2.0 (.glb or .gltf with
 * the buffer embedded as a data URI) from plain C arrays, through tinygltf
 * (gltf_write.cc is the only C++ here; DESIGN.md, "C++ exists only in the shim files").
 *
 * What is written: one scene whose roots are the parentless nodes; one skin over the
 * joint nodes with inverse bind matrices (a MAT4 float accessor); one mesh with one
 * or more triangle primitives that share the vertex attributes POSITION (with the
 * min/max the spec requires), NORMAL, JOINTS_0 (unsigned short) and WEIGHTS_0 (float),
 * each primitive with its own indices and PBR metallic-roughness material. Every
 * bufferView is 4-byte aligned and carries its target (ARRAY_BUFFER for attributes,
 * ELEMENT_ARRAY_BUFFER for indices, none for the inverse bind matrices), so the files
 * pass the Khronos glTF-Validator with no errors (tests/datasets/test_character.c).
 *
 * The writer checks the rules the validator checks and refuses data that breaks
 * them (KT_ERR_INVALID_ARG naming the item) rather than writing a file a game engine
 * would reject: finite values, unit-length normals and rotations (within 1e-3; they
 * are renormalised in float), weights >= 0 summing to 1 (within 1e-3; renormalised
 * in float), joint indices inside the skin, parents before children, in-range indices,
 * inverse bind matrices consistent with the joints' rest world transforms
 * (IBM * world = identity within 1e-4), and animations as kt_gltf_animation_check. The file is built in memory and written with
 * core/atomic_file.h, so it appears complete or not at all.
 */
#ifndef KT_DATASETS_GLTF_WRITE_H
#define KT_DATASETS_GLTF_WRITE_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One node of the hierarchy, in its parent's frame (glTF TRS: T * R * S). */
typedef struct kt_gltf_node {
    const char *name; /* required, copied */
    int parent;       /* index of the parent node (< own index), -1 for a scene root */
    kt_vec3 translation;
    kt_quat rotation; /* unit length (x, y, z, w) */
    kt_vec3 scale;    /* all zero means (1, 1, 1) */
} kt_gltf_node;

/* The one skin. */
typedef struct kt_gltf_skin {
    const char *name;          /* NULL: "skin" */
    const size_t *joints;      /* [joint_count] node indices; JOINTS_0 indexes this array */
    size_t joint_count;        /* 1 .. 65535 */
    /* [joint_count * 16] column-major inverse bind matrices, or NULL to compute them as
     * the inverses of the joints' rest world transforms (the usual case). When given,
     * each must satisfy IBM * world = identity within 1e-4. */
    const double *inverse_bind;
    int skeleton;              /* the skeleton root node, or -1 to leave it out */
} kt_gltf_skin;

/* One triangle list over the mesh's shared vertices. */
typedef struct kt_gltf_primitive {
    const uint32_t *indices; /* [index_count], a multiple of 3, each < vertex_count */
    size_t index_count;
    size_t material;         /* index into kt_gltf_document.materials */
} kt_gltf_primitive;

/* The skinned mesh: per-vertex arrays of vertex_count entries. Four influences per
 * vertex; unused slots have weight 0 (their joint index is written as 0). */
typedef struct kt_gltf_mesh {
    const char *name;        /* NULL: "mesh" */
    const float *positions;  /* [vertex_count * 3], in the bind pose, scene frame */
    const float *normals;    /* [vertex_count * 3], unit length */
    const uint16_t *joints;  /* [vertex_count * 4], indices into kt_gltf_skin.joints */
    const float *weights;    /* [vertex_count * 4], >= 0, summing to 1 */
    size_t vertex_count;     /* 1 .. 2^32 - 1 */
    const kt_gltf_primitive *primitives;
    size_t primitive_count;  /* >= 1 */
} kt_gltf_mesh;

/* A PBR metallic-roughness material with a constant base colour. */
typedef struct kt_gltf_material {
    const char *name;      /* NULL: "material<i>" */
    float base_color[4];   /* linear RGBA in [0, 1] */
    float metallic;        /* [0, 1] */
    float roughness;       /* [0, 1] */
} kt_gltf_material;

/* Animation clips: one glTF animation each, LINEAR samplers, all channels of a clip
 * sharing its key times (one input accessor, with the min/max the spec requires). */
typedef enum kt_gltf_path {
    KT_GLTF_TRANSLATION = 0, /* values: 3 floats per key */
    KT_GLTF_ROTATION,        /* values: 4 floats per key (x y z w), unit length */
    KT_GLTF_SCALE            /* values: 3 floats per key */
} kt_gltf_path;

typedef struct kt_gltf_channel {
    size_t node;         /* target node index */
    kt_gltf_path path;
    const float *values; /* [key_count * 3 or 4] */
    /* Optional own key times (a key-reduced channel): NULL uses the animation's times and
     * key_count; else [key_count] seconds, strictly increasing, within the animation's
     * first and last time, and values holds key_count keys. */
    const float *times;
    size_t key_count;
} kt_gltf_channel;

typedef struct kt_gltf_animation {
    const char *name;   /* required; names must be unique in the file */
    const float *times; /* [key_count] seconds, the first 0, strictly increasing */
    size_t key_count;   /* >= 1 */
    const kt_gltf_channel *channels;
    size_t channel_count; /* >= 1; at most one channel per (node, path) */
} kt_gltf_animation;

/* Checks one clip against `node_count` nodes: the rules above, finite values, unit
 * rotations (within 1e-3; written renormalised) and, so that LINEAR slerp takes the short
 * way, consecutive rotation keys on one hemisphere (dot >= 0). KT_ERR_INVALID_ARG naming
 * the clip, channel and key. */
kt_status kt_gltf_animation_check(const kt_gltf_animation *anim, size_t node_count);

/* Everything one file holds. All arrays are borrowed for the call. */
typedef struct kt_gltf_document {
    const kt_gltf_node *nodes;
    size_t node_count;
    kt_gltf_skin skin;
    kt_gltf_mesh mesh;
    const kt_gltf_material *materials;
    size_t material_count;
    const kt_gltf_animation *animations; /* [animation_count] clips on these nodes */
    size_t animation_count;
    const char *generator;               /* asset.generator; NULL: "kinetag" */
} kt_gltf_document;

typedef enum kt_gltf_format {
    KT_GLTF_AUTO = 0, /* by the path's extension: ".gltf" JSON, anything else GLB */
    KT_GLTF_GLB,      /* binary glTF, the buffer in the BIN chunk */
    KT_GLTF_JSON      /* .gltf, the buffer embedded as a base64 data URI */
} kt_gltf_format;

/* Column-major 4x4 world transforms of the nodes at rest (parents first), the matrices
 * the inverse bind matrices invert. world[node_count * 16]. KT_ERR_INVALID_ARG for bad
 * parents or NULL pointers. */
kt_status kt_gltf_node_world(const kt_gltf_node *nodes, size_t node_count, double *world);

/* Checks `doc` against the rules listed at the top without writing anything. */
kt_status kt_gltf_document_check(const kt_gltf_document *doc);

/* Checks and writes `doc` to `path` atomically. Errors: KT_ERR_INVALID_ARG (bad data,
 * naming the item), KT_ERR_IO (the folder is missing
 * or not writable; no file is left behind and an existing file is kept),
 * KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY (tinygltf failed to serialise). */
kt_status kt_gltf_write(const kt_gltf_document *doc, const char *path, kt_gltf_format format);

#ifdef __cplusplus
}
#endif

#endif
