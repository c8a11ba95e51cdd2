/* tests/cli/test_batch.c: `kinetag batch -j 2` on two small synthetic takes and one broken
 * take: the good ones finish, the broken one is reported, the exit code is 1; --list. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/kt_test.h"

static int run(const char *args, char *out, size_t cap)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' %s 2>&1", KT_KINETAG_BIN, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t n = fread(out, 1, cap - 1, p);
    out[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char buf[1 << 16];

static size_t count(const char *hay, const char *needle)
{
    size_t n = 0;
    for (const char *p = strstr(hay, needle); p; p = strstr(p + 1, needle))
        ++n;
    return n;
}

KT_TEST(two_good_takes_and_a_broken_one)
{
    char dir[512], manifest[700], cmd[1600];
    snprintf(dir, sizeof dir, "%s/batch-%ld", KT_TEST_TMP, (long)getpid());
    mkdir(dir, 0777);
    snprintf(manifest, sizeof manifest, "%s/takes.json", dir);
    FILE *f = fopen(manifest, "w");
    KT_ASSERT(f);
    /* small takes: 1 s, one 640x360 camera, no calibration, so the test stays short */
    const char *take = "{\"synth\": {\"seconds\": 1, \"cameras\": 1, \"width\": 640, \"height\": 360, \"seed\": %d},"
                       " \"actor\": {\"calibrate\": false}, \"characters\": [\"builtin:stocky\"], \"report\": false}";
    fprintf(f, "{\"takes\": [{\"name\": \"a\", \"project\": ");
    fprintf(f, take, 1);
    fprintf(f, "}, {\"name\": \"b\", \"project\": ");
    fprintf(f, take, 2);
    fprintf(f, "}, \"missing.json\"]}\n");
    fclose(f);
    snprintf(cmd, sizeof cmd, "batch '%s' -j 2 -o '%s/out'", manifest, dir);
    int rc = run(cmd, buf, sizeof buf);
    printf("%s", buf);
    KT_ASSERT(rc == 1);
    KT_ASSERT(count(buf, " ok ") == 2);
    KT_ASSERT(count(buf, "FAILED") == 1 && strstr(buf, "missing"));
    KT_ASSERT(strstr(buf, "3 takes, 1 failed"));
    char path[1200];
    struct stat sb;
    snprintf(path, sizeof path, "%s/out/a/stocky.glb", dir);
    KT_ASSERT(stat(path, &sb) == 0);
    snprintf(path, sizeof path, "%s/out/b/summary.json", dir);
    KT_ASSERT(stat(path, &sb) == 0);
    /* --list: one run line per take; --take 3 runs only the broken take */
    snprintf(cmd, sizeof cmd, "batch '%s' -o '%s/out' --list", manifest, dir);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 0);
    KT_ASSERT(count(buf, "kinetag run ") == 3 && count(buf, "--base") == 2);
    snprintf(cmd, sizeof cmd, "batch '%s' -o '%s/out' --take 1", manifest, dir);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 0);
    KT_ASSERT(strstr(buf, "1 take, 0 failed"));
    snprintf(cmd, sizeof cmd, "batch '%s' -o '%s/out' --take 4", manifest, dir);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 2);
}

KT_TEST(usage_errors) { KT_ASSERT(run("batch", buf, sizeof buf) == 2); }

KT_TEST_MAIN(two_good_takes_and_a_broken_one, usage_errors)
