/* tests/cli/test_retarget_cmd.c: `kinetag retarget` through the real binary: a good run,
 * and bad inputs (no skin, a map naming missing joints, a clip without mappable bones,
 * NaN in a motion, missing files): a message naming the file, the documented exit code,
 * and an existing OUT left byte for byte as it was. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "tests/kt_test.h"

#define TMP KT_TEST_TMP "/retarget_cmd"
#define OUT TMP "/out.glb"
#define CESIUM KT_SHARED_DATA "/gltf/CesiumMan.glb"
#define WALK KT_SHARED_DATA "/bvh/131_01.bvh"

static char captured[16384];

static int run(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "'%s' retarget %s 2>&1", KT_KINETAG_BIN, args);
    FILE *p = popen(cmd, "r");
    size_t n = p ? fread(captured, 1, sizeof captured - 1, p) : 0;
    captured[n] = '\0';
    int rc = p ? pclose(p) : -1;
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    *size = b ? fread(b, 1, (size_t)n, f) : 0;
    fclose(f);
    return b;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* Runs a failing command: exit code, the file named, OUT unchanged. */
static void expect_failure(int *kt__failed, const char *args, int code, const char *names)
{
    size_t n0 = 0, n1 = 0;
    char *before = slurp(OUT, &n0);
    const int rc = run(args);
    char *after = slurp(OUT, &n1);
    printf("kinetag retarget %s -> %d\n%s", args, rc, captured);
    KT_ASSERT_MSG(rc == code, "exit %d, expected %d", rc, code);
    KT_ASSERT_MSG(strstr(captured, names) != NULL, "message does not name %s", names);
    KT_ASSERT(before && after && n0 == n1 && memcmp(before, after, n0) == 0);
    free(before);
    free(after);
}

KT_TEST(good_run_and_help)
{
    KT_ASSERT(system("mkdir -p '" TMP "/bvh'") == 0);
    KT_ASSERT(run("--help") == 0 && strstr(captured, "example") != NULL);
    KT_ASSERT(run("--character " CESIUM " " WALK) == 2); /* no -o */
    KT_ASSERT(run("--reduce 1 --character " CESIUM " -o " OUT " " WALK) == 2);
    KT_ASSERT(run("--max-seconds 2 --reduce 0.5,1 --bvh-dir " TMP "/bvh --character " CESIUM " -o " OUT " " WALK " "
                  WALK) == 0);
    printf("%s", captured);
    KT_ASSERT(strstr(captured, "131_01_2") != NULL);       /* unique names */
    KT_ASSERT(strstr(captured, "detected") != NULL);       /* the scale used is said */
    size_t n = 0;
    char *b = slurp(TMP "/bvh/131_01.bvh", &n);
    KT_ASSERT(b && n > 1000 && strncmp(b, "HIERARCHY", 9) == 0);
    free(b);
}

KT_TEST(bad_inputs)
{
    /* SimpleSkin.gltf without its "skins" (and the mesh node's "skin" reference). */
    size_t n = 0;
    char *g = slurp(KT_SHARED_DATA "/gltf/SimpleSkin.gltf", &n);
    KT_ASSERT(g != NULL);
    if (!g)
        return;
    /* "skins" becomes "extras" (any JSON is allowed there), so the file stays valid glTF. */
    char *skins = strstr(g, "\"skins\"");
    KT_ASSERT(skins != NULL);
    char *fixed = malloc(n + 16);
    if (skins && fixed) {
        const size_t head = (size_t)(skins - g);
        memcpy(fixed, g, head);
        strcpy(fixed + head, "\"extras\"");
        strcat(fixed, skins + 7);
        free(g);
        g = fixed;
    }
    char *sk;
    while ((sk = strstr(g, "\"skin\" : 0,")) != NULL)
        memmove(sk, sk + 11, strlen(sk + 11) + 1);
    write_text(TMP "/noskin.gltf", g);
    free(g);
    expect_failure(kt__failed, "--character " TMP "/noskin.gltf -o " OUT " " WALK, 3, "noskin.gltf");

    write_text(TMP "/badmap.json", "{ \"bones\": { \"hips\": \"no_such_joint\" } }\n");
    expect_failure(kt__failed, "--map " TMP "/badmap.json --character " CESIUM " -o " OUT " " WALK, 3, "badmap.json");

    write_text(TMP "/three.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
                                 "Zrotation Xrotation Yrotation\n JOINT A\n {\n  OFFSET 0 10 0\n  CHANNELS 3 Zrotation "
                                 "Xrotation Yrotation\n  JOINT B\n  {\n   OFFSET 0 10 0\n   CHANNELS 3 Zrotation "
                                 "Xrotation Yrotation\n   End Site\n   {\n    OFFSET 0 5 0\n   }\n  }\n }\n}\nMOTION\n"
                                 "Frames: 2\nFrame Time: 0.0333333\n0 90 0 0 0 0 0 0 0 0 0 0\n0 90 0 0 0 0 0 0 0 0 0 0\n");
    expect_failure(kt__failed, "--character " CESIUM " -o " OUT " " WALK " " TMP "/three.bvh", 3, "three.bvh");

    write_text(TMP "/nan.bvh", "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
                               "Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 10 0\n }\n}\nMOTION\nFrames: 1\n"
                               "Frame Time: 0.0333333\n0 nan 0 0 0 0\n");
    expect_failure(kt__failed, "--character " CESIUM " -o " OUT " " TMP "/nan.bvh", 3, "nan.bvh");

    expect_failure(kt__failed, "--character " CESIUM " -o " OUT " " TMP "/missing.bvh", 1, "missing.bvh");
    expect_failure(kt__failed, "--character " TMP "/missing.glb -o " OUT " " WALK, 1, "missing.glb");
}

KT_TEST_MAIN(good_run_and_help, bad_inputs)
