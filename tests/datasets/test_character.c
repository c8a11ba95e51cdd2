/* tests/datasets/test_character.c: the generated characters and their glTF export,
 * checked by the Khronos glTF-Validator (run with node; installed by scripts/setup.sh)
 * and by reading the written GLB back. */
#include <dirent.h>
#include <jansson.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "datasets/character.h"
#include "solver/humanoid.h"
#include "tests/kt_gltf_validator.h"
#include "tests/kt_test.h"

#define TMP KT_TEST_TMP "/character"

static void mk_tmp(void)
{
    mkdir(KT_TEST_TMP, 0777);
    mkdir(TMP, 0777);
}

static int validate_kind(kt_character_kind kind, const char *ext)
{
    kt_character *c = NULL;
    if (kt_character_create(kind, &c) != KT_OK)
        return -2;
    char path[512];
    snprintf(path, sizeof path, TMP "/%s%s", c->name, ext);
    printf("%s: %zu vertices, %zu triangles\n", c->name, c->vertex_count, c->triangle_count);
    kt_status st = kt_character_write(c, path, KT_GLTF_AUTO);
    kt_character_destroy(c);
    if (st != KT_OK) {
        fprintf(stderr, "write %s: %s\n", path, kt_status_detail());
        return -3;
    }
    return kt_test_gltf_validate(path);
}

KT_TEST(validator_accepts_tall_glb)
{
    mk_tmp();
    KT_ASSERT_MSG(validate_kind(KT_CHARACTER_TALL, ".glb") == 0, "the validator is missing or reported errors (see above)");
}

KT_TEST(validator_accepts_stocky_glb)
{
    mk_tmp();
    KT_ASSERT_MSG(validate_kind(KT_CHARACTER_STOCKY, ".glb") == 0, "the validator is missing or reported errors (see above)");
}

KT_TEST(validator_accepts_gltf_json)
{
    mk_tmp();
    KT_ASSERT_MSG(validate_kind(KT_CHARACTER_STOCKY, ".gltf") == 0, "the validator is missing or reported errors (see above)");
}

/* The validator must reject a broken file, or the tests above prove nothing. */
KT_TEST(validator_rejects_broken_file)
{
    mk_tmp();
    const char *json = "{\"asset\":{\"version\":\"2.0\"},\"nodes\":[{\"mesh\":3}]}";
    KT_ASSERT_OK(kt_file_write_atomic(TMP "/broken.gltf", json, strlen(json)));
    KT_ASSERT(kt_test_gltf_validate(TMP "/broken.gltf") == 1);
}

static double dist(const kt_character *c, int a, int b)
{
    return kt_vec3_norm(kt_vec3_sub(c->rest_world[a].t, c->rest_world[b].t));
}
static double leg_length(const kt_character *c)
{
    return dist(c, KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_LEFT_LOWER_LEG) +
           dist(c, KT_HUMANOID_LEFT_LOWER_LEG, KT_HUMANOID_LEFT_FOOT);
}
static double arm_length(const kt_character *c)
{
    return dist(c, KT_HUMANOID_LEFT_UPPER_ARM, KT_HUMANOID_LEFT_LOWER_ARM) +
           dist(c, KT_HUMANOID_LEFT_LOWER_ARM, KT_HUMANOID_LEFT_HAND);
}
static void extent(const kt_character *c, int axis, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t v = 0; v < c->vertex_count; ++v) {
        double p = c->positions[v * 3 + (size_t)axis];
        *lo = p < *lo ? p : *lo;
        *hi = p > *hi ? p : *hi;
    }
}

KT_TEST(proportions_differ)
{
    kt_character *t = NULL, *s = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &t));
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_STOCKY, &s));
    const double rt = leg_length(t) / arm_length(t), rs = leg_length(s) / arm_length(s);
    double tlo, thi, slo, shi;
    extent(t, 1, &tlo, &thi);
    extent(s, 1, &slo, &shi);
    /* hip width relative to height, from the skeleton */
    const double thip = dist(t, KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_RIGHT_UPPER_LEG) / (thi - tlo);
    const double ship = dist(s, KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_RIGHT_UPPER_LEG) / (shi - slo);
    printf("tall: height %.3f m, leg %.3f, arm %.3f, leg/arm %.3f, hip width/height %.3f\n", thi - tlo, leg_length(t),
           arm_length(t), rt, thip);
    printf("stocky: height %.3f m, leg %.3f, arm %.3f, leg/arm %.3f, hip width/height %.3f\n", shi - slo,
           leg_length(s), arm_length(s), rs, ship);
    KT_ASSERT(rt > 1.9);
    KT_ASSERT(rs < 1.5);
    KT_ASSERT(rt > 1.3 * rs);
    KT_ASSERT(leg_length(t) / (thi - tlo) > 1.25 * leg_length(s) / (shi - slo));
    KT_ASSERT(thi - tlo > shi - slo + 0.4);
    KT_ASSERT(ship > 1.3 * thip);
    /* the mesh stands on the floor and reaches above the head joint */
    KT_ASSERT(fabs(tlo) < 0.02 && fabs(slo) < 0.02);
    KT_ASSERT(thi > t->rest_world[KT_HUMANOID_HEAD].t.y + 0.08);
    kt_character_destroy(t);
    kt_character_destroy(s);
}

KT_TEST(skin_weights_valid_and_smooth)
{
    for (int k = 0; k < KT_CHARACTER_KIND_COUNT; ++k) {
        kt_character *c = NULL;
        KT_ASSERT_OK(kt_character_create((kt_character_kind)k, &c));
        KT_ASSERT(c->vertex_count > 1000 && c->triangle_count > 1000);
        size_t blended = 0;
        int used[KT_HUMANOID_BONE_COUNT] = {0};
        for (size_t v = 0; v < c->vertex_count; ++v) {
            double sum = 0.0;
            for (int i = 0; i < 4; ++i) {
                const float w = c->weights[v * 4 + (size_t)i];
                KT_ASSERT(w >= 0.0f && w <= 1.0f);
                KT_ASSERT(c->joints[v * 4 + (size_t)i] < c->skeleton->joint_count);
                if (w > 0.0f)
                    used[c->joints[v * 4 + (size_t)i]] = 1;
                sum += w;
            }
            KT_ASSERT_NEAR(sum, 1.0, 1e-6);
            if (c->weights[v * 4 + 1] > 0.05f)
                blended++;
            const float *n = c->normals + v * 3;
            KT_ASSERT_NEAR(sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-5);
        }
        for (size_t j = 0; j < KT_HUMANOID_BONE_COUNT; ++j)
            KT_ASSERT_MSG(used[j], "%s: joint %s carries no vertex", c->name, c->skeleton->joints[j].name);
        /* smooth skinning: a good share of the vertices blend two bones */
        KT_ASSERT(blended > c->vertex_count / 5);
        for (size_t t = 0; t < c->triangle_count * 3; ++t)
            KT_ASSERT(c->indices[t] < c->vertex_count);
        kt_character_destroy(c);
    }
}

/* Multiplies column-major 4x4 a * b. */
static void mul4(const double *a, const double *b, double *o)
{
    for (int col = 0; col < 4; ++col)
        for (int r = 0; r < 4; ++r) {
            double s = 0.0;
            for (int k = 0; k < 4; ++k)
                s += a[k * 4 + r] * b[col * 4 + k];
            o[col * 4 + r] = s;
        }
}

KT_TEST(inverse_bind_times_world_is_identity)
{
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_STOCKY, &c));
    const size_t nj = c->skeleton->joint_count;
    double *world = malloc(nj * 16 * sizeof *world);
    KT_ASSERT(world);
    KT_ASSERT_OK(kt_gltf_node_world(c->nodes, nj, world));
    for (size_t j = 0; j < nj; ++j) {
        double p[16];
        mul4(c->inverse_bind + j * 16, world + j * 16, p);
        for (int k = 0; k < 16; ++k)
            KT_ASSERT_NEAR(p[k], k % 5 == 0 ? 1.0 : 0.0, 1e-12);
        /* the node hierarchy's world transform is the skeleton's FK at rest */
        KT_ASSERT_VEC3_NEAR(kt_vec3_make(world[j * 16 + 12], world[j * 16 + 13], world[j * 16 + 14]),
                            c->rest_world[j].t, 1e-12);
    }
    free(world);
    kt_character_destroy(c);
}

/* Reads the written GLB back: header, JSON chunk, and the inverse bind matrices in the
 * BIN chunk, which must invert the nodes' world transforms as stored in the file. */
KT_TEST(glb_read_back_ibm_matches_nodes)
{
    mk_tmp();
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    KT_ASSERT_OK(kt_character_write_glb(c, TMP "/readback.glb"));
    char *data = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(TMP "/readback.glb", &data, &size));
    uint32_t hdr[5];
    KT_ASSERT(size > 28);
    memcpy(hdr, data, sizeof hdr);
    KT_ASSERT(hdr[0] == 0x46546C67u && hdr[1] == 2 && hdr[2] == size && hdr[4] == 0x4E4F534Au);
    const size_t json_len = hdr[3];
    json_error_t err;
    json_t *root = json_loadb(data + 20, json_len, 0, &err);
    KT_ASSERT_MSG(root, "%s", err.text);
    const unsigned char *bin = (const unsigned char *)data + 20 + json_len + 8;
    json_t *nodes = json_object_get(root, "nodes");
    json_t *skin = json_array_get(json_object_get(root, "skins"), 0);
    json_t *joints = json_object_get(skin, "joints");
    KT_ASSERT(json_array_size(joints) == c->skeleton->joint_count);
    KT_ASSERT(json_array_size(nodes) == c->skeleton->joint_count + 1); /* + the mesh node */
    json_t *acc = json_array_get(json_object_get(root, "accessors"),
                                 (size_t)json_integer_value(json_object_get(skin, "inverseBindMatrices")));
    json_t *view = json_array_get(json_object_get(root, "bufferViews"),
                                  (size_t)json_integer_value(json_object_get(acc, "bufferView")));
    KT_ASSERT(strcmp(json_string_value(json_object_get(acc, "type")), "MAT4") == 0);
    KT_ASSERT(json_integer_value(json_object_get(acc, "componentType")) == 5126);
    const size_t off = (size_t)json_integer_value(json_object_get(view, "byteOffset"));
    KT_ASSERT(off % 4 == 0);
    /* world transforms of the stored nodes, from their TRS as written */
    const size_t nj = c->skeleton->joint_count;
    kt_gltf_node *rn = calloc(nj, sizeof *rn);
    double *world = malloc(nj * 16 * sizeof *world);
    KT_ASSERT(rn && world);
    for (size_t i = 0; i < nj; ++i) {
        json_t *n = json_array_get(nodes, i), *t = json_object_get(n, "translation"), *r = json_object_get(n, "rotation");
        rn[i].name = json_string_value(json_object_get(n, "name"));
        rn[i].parent = -1;
        rn[i].translation = kt_vec3_make(json_number_value(json_array_get(t, 0)), json_number_value(json_array_get(t, 1)),
                                         json_number_value(json_array_get(t, 2)));
        rn[i].rotation = kt_quat_make(json_number_value(json_array_get(r, 0)), json_number_value(json_array_get(r, 1)),
                                      json_number_value(json_array_get(r, 2)), json_number_value(json_array_get(r, 3)));
    }
    for (size_t i = 0; i < nj; ++i) {
        json_t *ch = json_object_get(json_array_get(nodes, i), "children");
        for (size_t k = 0; k < json_array_size(ch); ++k)
            rn[json_integer_value(json_array_get(ch, k))].parent = (int)i;
    }
    KT_ASSERT_OK(kt_gltf_node_world(rn, nj, world));
    for (size_t j = 0; j < nj; ++j) {
        const size_t node = (size_t)json_integer_value(json_array_get(joints, j));
        float f[16];
        double m[16], p[16];
        memcpy(f, bin + off + j * 64, sizeof f);
        for (int k = 0; k < 16; ++k)
            m[k] = f[k];
        mul4(m, world + node * 16, p);
        for (int k = 0; k < 16; ++k)
            KT_ASSERT_NEAR(p[k], k % 5 == 0 ? 1.0 : 0.0, 1e-5);
    }
    free(rn);
    free(world);
    json_decref(root);
    free(data);
    kt_character_destroy(c);
}

static size_t count_temporaries(const char *dir)
{
    size_t n = 0;
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp"))
            n++;
    closedir(d);
    return n;
}

KT_TEST(write_into_missing_folder_is_io_error)
{
    mk_tmp();
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    const char *path = TMP "/no_such_folder/out.glb";
    KT_ASSERT_STATUS(KT_ERR_IO, kt_character_write_glb(c, path));
    struct stat sb;
    KT_ASSERT(stat(path, &sb) != 0);
    KT_ASSERT(stat(TMP "/no_such_folder", &sb) != 0);
    kt_character_destroy(c);
}

KT_TEST(writing_twice_replaces_atomically)
{
    mkdir(KT_TEST_TMP, 0777);
    const char *dir = KT_TEST_TMP "/character_twice";
    mkdir(dir, 0777);
    const char *path = KT_TEST_TMP "/character_twice/model.glb";
    kt_character *t = NULL, *s = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &t));
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_STOCKY, &s));
    KT_ASSERT_OK(kt_character_write_glb(t, path));
    char *a = NULL, *b = NULL;
    size_t na = 0, nb = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &a, &na));
    KT_ASSERT(strstr(a + 20, "\"tall\"") != NULL);
    KT_ASSERT_OK(kt_character_write_glb(s, path));
    KT_ASSERT_OK(kt_file_read_all(path, &b, &nb));
    KT_ASSERT(strstr(b + 20, "\"stocky\"") != NULL && strstr(b + 20, "\"tall\"") == NULL);
    uint32_t len;
    memcpy(&len, b + 8, 4);
    KT_ASSERT(len == nb);
    KT_ASSERT(count_temporaries(dir) == 0);
    /* a failing write (bad data) keeps the previous file intact */
    kt_gltf_document d;
    KT_ASSERT_OK(kt_character_document(s, &d));
    d.animation_count = 1; /* and no clip array: bad data */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_write(&d, path, KT_GLTF_GLB));
    char *c2 = NULL;
    size_t nc = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &c2, &nc));
    KT_ASSERT(nc == nb && memcmp(b, c2, nb) == 0);
    KT_ASSERT(count_temporaries(dir) == 0);
    free(a);
    free(b);
    free(c2);
    kt_character_destroy(t);
    kt_character_destroy(s);
}

KT_TEST(writer_rejects_invalid_data)
{
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    kt_gltf_document d;
    KT_ASSERT_OK(kt_character_document(c, &d));
    KT_ASSERT_OK(kt_gltf_document_check(&d));
    const size_t nv = c->vertex_count;
    /* weights not summing to 1 */
    float *w = malloc(nv * 4 * sizeof *w);
    KT_ASSERT(w);
    memcpy(w, c->weights, nv * 4 * sizeof *w);
    w[4 * 7] += 0.25f;
    d.mesh.weights = w;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_document_check(&d));
    d.mesh.weights = c->weights;
    /* inverse bind matrices inconsistent with the joints */
    double *ibm = malloc(c->skeleton->joint_count * 16 * sizeof *ibm);
    KT_ASSERT(ibm);
    memcpy(ibm, c->inverse_bind, c->skeleton->joint_count * 16 * sizeof *ibm);
    ibm[5 * 16 + 13] += 0.01;
    d.skin.inverse_bind = ibm;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_document_check(&d));
    d.skin.inverse_bind = c->inverse_bind;
    /* a non-unit normal */
    float *n = malloc(nv * 3 * sizeof *n);
    KT_ASSERT(n);
    memcpy(n, c->normals, nv * 3 * sizeof *n);
    n[3 * 11] *= 2.0f;
    d.mesh.normals = n;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_document_check(&d));
    d.mesh.normals = c->normals;
    /* an index past the vertices */
    uint32_t *idx = malloc(c->primitives[0].index_count * sizeof *idx);
    KT_ASSERT(idx);
    memcpy(idx, c->primitives[0].indices, c->primitives[0].index_count * sizeof *idx);
    idx[2] = (uint32_t)nv;
    kt_gltf_primitive prims[KT_CHARACTER_MATERIAL_COUNT];
    memcpy(prims, c->primitives, sizeof prims);
    prims[0].indices = idx;
    d.mesh.primitives = prims;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_document_check(&d));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_write(&d, TMP "/never.glb", KT_GLTF_GLB));
    struct stat sb;
    KT_ASSERT(stat(TMP "/never.glb", &sb) != 0);
    kt_character *bad = NULL;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_character_create(KT_CHARACTER_KIND_COUNT, &bad));
    KT_ASSERT(bad == NULL);
    free(w);
    free(ibm);
    free(n);
    free(idx);
    kt_character_destroy(c);
}

KT_TEST_MAIN(validator_accepts_tall_glb, validator_accepts_stocky_glb, validator_accepts_gltf_json,
             validator_rejects_broken_file, proportions_differ, skin_weights_valid_and_smooth,
             inverse_bind_times_world_is_identity, glb_read_back_ibm_matches_nodes,
             write_into_missing_folder_is_io_error, writing_twice_replaces_atomically, writer_rejects_invalid_data)
