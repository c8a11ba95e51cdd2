/* tests/datasets/test_gltf_read.c: the glTF character loader on the Khronos samples, a
 * centimetre rig, and broken files (every one KT_ERR_PARSE or a clear error, never a crash). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/gltf_read.h"
#include "datasets/gltf_write.h"
#include "solver/fk.h"
#include "tests/kt_test.h"

#define GLTF_DIR KT_SHARED_DATA "/gltf/"

KT_TEST(khronos_files_load)
{
    const char *files[] = {"CesiumMan.glb", "RiggedFigure.glb", "RiggedSimple.glb", "SimpleSkin.gltf"};
    const size_t joints[] = {19, 19, 2, 2};
    const double durations[] = {2.0, 1.25, 2.083, 5.5};
    /* The COLLADA-converted samples' node transforms are not their bind pose (measured and
     * printed only); SimpleSkin's are, exactly. */
    const int rest_is_bind[] = {0, 0, 0, 1};
    for (size_t i = 0; i < 4; ++i) {
        char path[512];
        snprintf(path, sizeof path, GLTF_DIR "%s", files[i]);
        kt_gltf_character *c = NULL;
        KT_ASSERT_OK(kt_gltf_read(path, NULL, &c));
        if (!c)
            continue;
        KT_ASSERT(c->joint_count == joints[i]);
        KT_ASSERT(c->skeleton->joints[0].type == KT_JOINT_FREE);
        for (size_t j = 1; j < c->joint_count; ++j)
            KT_ASSERT(c->skeleton->joints[j].type == KT_JOINT_BALL);
        KT_ASSERT(c->animation_count == 1);
        KT_ASSERT_NEAR(c->animations[0].duration, durations[i], 1e-3);
        KT_ASSERT(c->vertex_count > 0 && c->mesh_count == 1);
        /* The rest pose must reproduce the file's bind pose: IBM * world = identity. */
        double params[512];
        kt_xform world[32];
        double worst = 0.0;
        kt_skeleton_rest_pose(c->skeleton, params);
        kt_fk_run(c->skeleton, params, world);
        for (size_t j = 0; j < c->joint_count; ++j) {
            kt_mat4 w = kt_mat4_from_xform(world[j]);
            /* Bake the world scale back in for the identity check. */
            for (int k = 0; k < 12; ++k)
                if (k % 4 != 3)
                    w.m[k] *= c->root_scale;
            kt_mat4 ibm;
            memcpy(ibm.m, c->inverse_bind + j * 16, sizeof ibm.m);
            kt_mat4 p = kt_mat4_mul(&ibm, &w);
            for (int k = 0; k < 16; ++k)
                worst = fmax(worst, fabs(p.m[k] - ((k % 5 == 0) ? 1.0 : 0.0)));
        }
        printf("%s: rest pose vs bind pose: max |IBM * world - I| = %.3g\n", files[i], worst);
        if (rest_is_bind[i])
            KT_ASSERT(worst < 1e-6);
        kt_gltf_character_print(c, stdout);
        kt_gltf_character_destroy(c);
    }
}

/* A centimetre rig: an armature node scaled 0.01 over joints in centimetres. */
KT_TEST(centimetre_rig_is_baked_to_metres)
{
    kt_gltf_node nodes[4] = {
        {"Armature", -1, {0, 0, 0}, {0, 0, 0, 1}, {0.01, 0.01, 0.01}},
        {"hips", 0, {0, 100, 0}, {0, 0, 0, 1}, {0, 0, 0}},
        {"spine", 1, {0, 20, 0}, {0, 0.3826834, 0, 0.9238795}, {0, 0, 0}},
        {"head", 2, {0, 50, 0}, {0, 0, 0, 1}, {0, 0, 0}},
    };
    const size_t sj[3] = {1, 2, 3};
    const float pos[9] = {0, 1, 0, 0, 1.2f, 0, 0.1f, 1.5f, 0};
    const float nrm[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
    const uint16_t jt[12] = {0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0};
    const float wt[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    const uint32_t idx[3] = {0, 1, 2};
    kt_gltf_primitive prim = {idx, 3, 0};
    kt_gltf_material mat = {NULL, {1, 1, 1, 1}, 0, 1};
    kt_gltf_document d;
    memset(&d, 0, sizeof d);
    d.nodes = nodes;
    d.node_count = 4;
    d.skin.joints = sj;
    d.skin.joint_count = 3;
    d.skin.skeleton = 1;
    d.mesh.positions = pos;
    d.mesh.normals = nrm;
    d.mesh.joints = jt;
    d.mesh.weights = wt;
    d.mesh.vertex_count = 3;
    d.mesh.primitives = &prim;
    d.mesh.primitive_count = 1;
    d.materials = &mat;
    d.material_count = 1;
    const char *path = KT_TEST_TMP "/cm_rig.gltf";
    KT_ASSERT_OK(kt_gltf_write(&d, path, KT_GLTF_AUTO));
    kt_gltf_character *c = NULL;
    KT_ASSERT_OK(kt_gltf_read(path, NULL, &c));
    if (!c)
        return;
    KT_ASSERT_NEAR(c->root_scale, 0.01, 1e-9);
    KT_ASSERT(strstr(c->note, "centimetre") != NULL);
    KT_ASSERT_VEC3_NEAR(c->skeleton->joints[0].rest.t, kt_vec3_make(0, 1.0, 0), 1e-6);
    KT_ASSERT_VEC3_NEAR(c->skeleton->joints[1].rest.t, kt_vec3_make(0, 0.2, 0), 1e-6);
    KT_ASSERT_VEC3_NEAR(c->skeleton->joints[2].rest.t, kt_vec3_make(0, 0.5, 0), 1e-6);
    KT_ASSERT_QUAT_NEAR(c->skeleton->joints[1].rest.q, kt_quat_make(0, 0.3826834, 0, 0.9238795), 1e-6);
    KT_ASSERT_NEAR(c->parent_scale[0], 0.01, 1e-9);
    KT_ASSERT_NEAR(c->parent_scale[1], 0.01, 1e-9);
    kt_gltf_character_destroy(c);
}

static char *slurp(int *kt__failed, const char *path, size_t *n)
{
    char *d = NULL;
    if (kt_file_read_all(path, &d, n) != KT_OK) {
        ++*kt__failed;
        fprintf(stderr, "cannot read %s: %s\n", path, kt_status_detail());
    }
    return d;
}

/* Replaces the first `from` in text by `to` (same buffer grown as needed). */
static char *replace(const char *text, const char *from, const char *to)
{
    const char *at = strstr(text, from);
    if (!at)
        return NULL;
    const size_t n = strlen(text) - strlen(from) + strlen(to);
    char *out = malloc(n + 1);
    const size_t pre = (size_t)(at - text);
    memcpy(out, text, pre);
    strcpy(out + pre, to);
    strcat(out, at + strlen(from));
    return out;
}

static void expect_error(int *kt__failed, const char *text, const char *from, const char *to, kt_status want,
                         const char *detail_part)
{
    char *t = replace(text, from, to);
    KT_ASSERT_MSG(t != NULL, "pattern '%s' not in the file", from);
    if (!t)
        return;
    kt_gltf_character *c = NULL;
    KT_ASSERT_STATUS(want, kt_gltf_read_memory(t, strlen(t), "SimpleSkin-edited.gltf", NULL, NULL, &c));
    KT_ASSERT(c == NULL);
    KT_ASSERT_MSG(strstr(kt_status_detail(), detail_part) != NULL, "detail '%s' lacks '%s'", kt_status_detail(),
                  detail_part);
    KT_ASSERT(strstr(kt_status_detail(), "SimpleSkin-edited.gltf") != NULL);
    free(t);
}

KT_TEST(broken_files_are_parse_errors)
{
    kt_gltf_character *c = NULL;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_gltf_read(KT_TEST_TMP "/no_such_file.glb", NULL, &c));
    KT_ASSERT(strstr(kt_status_detail(), "no_such_file.glb") != NULL);
    size_t n = 0;
    char *text = slurp(kt__failed, GLTF_DIR "SimpleSkin.gltf", &n);
    if (!text)
        return;
    KT_ASSERT_OK(kt_gltf_read_memory(text, n, "SimpleSkin.gltf", NULL, NULL, &c));
    kt_gltf_character_destroy(c);
    c = NULL;
    expect_error(kt__failed, text, "\"scene\" : 0,", "\"scene\" : 0,,", KT_ERR_PARSE, "tinygltf");
    expect_error(kt__failed, text, "\"count\" : 10,", "\"count\" : 1000000,", KT_ERR_PARSE, "outside");
    expect_error(kt__failed, text, "\"nodes\" : [ 0, 1 ]", "\"nodes\" : [ 0 ]", KT_ERR_PARSE, "not in the scene");
    expect_error(kt__failed, text, "\"joints\" : [ 1, 2 ]", "\"joints\" : [ 1, 7 ]", KT_ERR_PARSE, "node 7");
    expect_error(kt__failed, text, "\"translation\" : [ 0.0, 1.0, 0.0 ]",
                 "\"matrix\" : [ 1, 0, 0, 0, 0.5, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1 ]", KT_ERR_UNSUPPORTED, "shear");
    expect_error(kt__failed, text, "\"translation\" : [ 0.0, 1.0, 0.0 ]", "\"scale\" : [ -1.0, 1.0, 1.0 ]",
                 KT_ERR_UNSUPPORTED, "negative");
    expect_error(kt__failed, text, "\"joints\" : [ 1, 2 ]\n  } ]",
                 "\"joints\" : [ 1, 2 ], \"name\" : \"a\"\n  }, { \"name\" : \"b\", \"joints\" : [ 2 ] } ]",
                 KT_ERR_INVALID_ARG, "'a', 1 'b'");
    /* With a choice, several skins load. */
    char *two = replace(text, "\"joints\" : [ 1, 2 ]\n  } ]",
                        "\"joints\" : [ 1, 2 ], \"name\" : \"a\"\n  }, { \"name\" : \"b\", \"joints\" : [ 2 ] } ]");
    kt_gltf_read_options o = kt_gltf_read_options_default();
    o.skin_name = "b";
    KT_ASSERT_OK(kt_gltf_read_memory(two, strlen(two), "two.gltf", NULL, &o, &c));
    KT_ASSERT(c && c->joint_count == 1 && c->skin == 1);
    kt_gltf_character_destroy(c);
    c = NULL;
    o.skin_name = "zz";
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_gltf_read_memory(two, strlen(two), "two.gltf", NULL, &o, &c));
    free(two);
    free(text);

    /* A GLB whose JSON chunk claims more bytes than the file has, and every truncation. */
    char *glb = slurp(kt__failed, GLTF_DIR "RiggedSimple.glb", &n);
    if (!glb)
        return;
    unsigned char *bad = malloc(n);
    memcpy(bad, glb, n);
    const uint32_t huge = 0x7ffffff0u;
    memcpy(bad + 12, &huge, 4);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_gltf_read_memory(bad, n, "bad-chunk.glb", NULL, NULL, &c));
    KT_ASSERT(strstr(kt_status_detail(), "bad-chunk.glb") != NULL);
    for (size_t cut = 0; cut < n; cut += n / 97 + 1) {
        kt_gltf_character *x = NULL;
        kt_status st = kt_gltf_read_memory(glb, cut, "cut.glb", NULL, NULL, &x);
        KT_ASSERT(st != KT_OK);
        KT_ASSERT(x == NULL);
    }
    free(bad);
    free(glb);
}

/* A fixed-seed mutation pass (random byte overwrites) over a JSON and a binary sample:
 * every result is success or an error, never a crash (run under ASan in CI). */
KT_TEST(mutated_files_never_crash)
{
    const char *files[] = {GLTF_DIR "SimpleSkin.gltf", GLTF_DIR "RiggedSimple.glb"};
    uint32_t x = 12345u;
    size_t ok = 0, failed = 0;
    for (int f = 0; f < 2; ++f) {
        size_t n = 0;
        char *orig = slurp(kt__failed, files[f], &n);
        if (!orig)
            return;
        char *buf = malloc(n);
        for (int it = 0; it < 300; ++it) {
            memcpy(buf, orig, n);
            for (int k = 0; k < 1 + it % 4; ++k) {
                x = x * 1664525u + 1013904223u;
                const size_t at = (x >> 8) % n;
                x = x * 1664525u + 1013904223u;
                buf[at] = (char)(x >> 24);
            }
            kt_gltf_character *c = NULL;
            if (kt_gltf_read_memory(buf, n, "mutated", NULL, NULL, &c) == KT_OK) {
                KT_ASSERT(c != NULL && c->joint_count >= 1);
                kt_gltf_character_destroy(c);
                ++ok;
            } else {
                KT_ASSERT(c == NULL);
                ++failed;
            }
        }
        free(buf);
        free(orig);
    }
    printf("mutations: %zu loaded, %zu rejected\n", ok, failed);
    KT_ASSERT(failed > 0);
}

KT_TEST_MAIN(khronos_files_load, centimetre_rig_is_baked_to_metres, broken_files_are_parse_errors,
             mutated_files_never_crash)
