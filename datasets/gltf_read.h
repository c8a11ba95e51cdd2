/* datasets/gltf_read.h: loads a skinned character from glTF 2.0 (.gltf or .glb) through
 * tinygltf (gltf_read.cc is the shim; no exception leaves it).
 *
 * The character is one skin of the file. Its joints become a kt_skeleton (the root joint
 * free, every other joint ball) whose rest pose is the joints' node transforms (TRS, or a
 * matrix decomposed into translation, rotation and positive scale; shear and negative scale
 * are rejected). Joint j's skeleton parent is its nearest ancestor node that is also a joint
 * of the skin; the joints must form one tree.
 *
 * Scale is baked: every node's world matrix is computed down from the scene roots, split
 * into a rigid frame and a scale, and the skeleton is built from the rigid frames, so it is
 * in metres with unit-scale joints whatever the file does (a centimetre rig under a 0.01
 * armature, scaled armature nodes, a Z-up conversion node above the root). What is needed
 * to write node-local animation back (retarget/export.h) is kept per joint: the rigid frame
 * of the node's glTF parent in its skeleton parent's frame (parent_offset; for the root, in
 * the scene), that parent's uniform world scale (parent_scale) and the node's own local
 * scale. The world scale of a joint's glTF parent must be uniform (within 1e-4 relative):
 * a node-local TRS cannot express a rigid motion under non-uniform scale.
 *
 * Errors are KT_ERR_PARSE naming the file and what is wrong (tinygltf's own error text
 * included): missing or unreadable file, bad JSON, a bad GLB chunk, a bufferView outside
 * its buffer or an accessor outside its bufferView, a skin joint that is not a node of the
 * scene, nodes with two parents or cycles, an inverse bind accessor that is not MAT4 float
 * with one matrix per joint. KT_ERR_NOT_FOUND when the file has no skin or the chosen skin
 * does not exist; KT_ERR_INVALID_ARG when the file has several skins and no choice was
 * given (the detail lists them); KT_ERR_UNSUPPORTED for shear, negative or non-uniform
 * parent scale and for joints forming several trees.
 */
#ifndef KT_DATASETS_GLTF_READ_H
#define KT_DATASETS_GLTF_READ_H

#include <stddef.h>
#include <stdio.h>

#include "core/status.h"
#include "solver/math.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_GLTF_NOTE_MAX 256

/* One animation already in the file (for inspect). */
typedef struct kt_gltf_clip_info {
    char name[KT_NAME_MAX]; /* the file's name, or "animation<i>" when it has none */
    double duration;        /* latest key time, seconds */
    size_t channel_count;
} kt_gltf_clip_info;

typedef struct kt_gltf_character {
    kt_skeleton *skeleton;   /* owned; joint j's name is node_name(joint_node[j]), made unique */
    size_t joint_count;      /* = skeleton->joint_count */
    int *joint_node;         /* [joint_count] glTF node of each skeleton joint */
    size_t *joint_skin;      /* [joint_count] index of the joint in the skin's joints array */
    double *inverse_bind;    /* [joint_count * 16] column-major, skeleton order, as in the file
                                (identity when the file has none) */
    kt_xform *parent_offset; /* [joint_count] see the header comment, metres */
    double *parent_scale;    /* [joint_count] uniform world scale of the glTF parent (1 at a scene root) */
    kt_vec3 *node_scale;     /* [joint_count] the node's local scale, kept when animating */
    double root_scale;       /* world scale of the root joint: 0.01 for a centimetre rig */
    size_t skin;             /* the skin used */
    size_t skin_count;
    char skin_name[KT_NAME_MAX];
    size_t node_count, mesh_count, primitive_count, vertex_count;
    kt_gltf_clip_info *animations; /* [animation_count] */
    size_t animation_count;
    /* Scene frame and units: glTF is Y up, metres; says what was baked. */
    char note[KT_GLTF_NOTE_MAX];
} kt_gltf_character;

typedef struct kt_gltf_read_options {
    int skin_index;        /* >= 0: that skin; -1: by name or the only one */
    const char *skin_name; /* used when skin_index < 0 and not NULL */
} kt_gltf_read_options;

/* skin_index -1, skin_name NULL. */
kt_gltf_read_options kt_gltf_read_options_default(void);

/* Loads `path` (.glb by its magic, JSON otherwise). opt may be NULL (defaults). *out
 * untouched on failure. */
kt_status kt_gltf_read(const char *path, const kt_gltf_read_options *opt, kt_gltf_character **out);

/* The same from memory (for fuzzing): `name` labels errors; external URIs resolve
 * relative to base_dir (NULL: none, so external files fail to load). */
kt_status kt_gltf_read_memory(const void *data, size_t size, const char *name, const char *base_dir,
                              const kt_gltf_read_options *opt, kt_gltf_character **out);

/* Frees a character; NULL is fine. */
void kt_gltf_character_destroy(kt_gltf_character *c);

/* Prints joints, skins, animations and counts for `kinetag inspect`. */
void kt_gltf_character_print(const kt_gltf_character *c, FILE *f);

/* A node's local transform. */
typedef struct kt_gltf_trs {
    kt_vec3 t;
    kt_quat q;
    kt_vec3 s;
} kt_gltf_trs;

/* Every node's local TRS of `path` at `time` seconds of the animation called `animation`
 * (or "animation<i>" for an unnamed one): animated paths interpolated as their samplers
 * say (LINEAR: lerp and slerp; STEP), the rest from the node itself; times outside the
 * keys clamp. out[node_count] must match the file's node count. Errors: as kt_gltf_read;
 * KT_ERR_NOT_FOUND for an unknown animation; KT_ERR_UNSUPPORTED for CUBICSPLINE samplers
 * or non-float outputs. For tests and inspect. */
kt_status kt_gltf_sample_nodes(const char *path, const char *animation, double time, kt_gltf_trs *out,
                               size_t node_count);

#ifdef __cplusplus
}
#endif

#endif
