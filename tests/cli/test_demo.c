/* tests/cli/test_demo.c: the real kinetag binary: global flags, exit codes, and the demo
 * (the main job) with its output file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/kt_test.h"

/* Runs `kinetag ARGS` with stdout and stderr captured into out (NUL-terminated);
 * returns the exit code, or -1 when it did not exit normally. */
static int run(const char *args, char *out, size_t cap)
{
    char cmd[1024];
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

KT_TEST(help_and_version_exit_zero)
{
    KT_ASSERT(run("--help", buf, sizeof buf) == 0);
    KT_ASSERT(strstr(buf, "usage: kinetag") && strstr(buf, "demo"));
    KT_ASSERT(run("--version", buf, sizeof buf) == 0);
    KT_ASSERT(strncmp(buf, "kinetag ", 8) == 0);
    KT_ASSERT(run("demo --help", buf, sizeof buf) == 0);
    KT_ASSERT(strstr(buf, "usage: kinetag demo") && strstr(buf, "example:"));
}

KT_TEST(usage_errors_exit_two)
{
    KT_ASSERT(run("", buf, sizeof buf) == 2);
    KT_ASSERT(run("no-such-command", buf, sizeof buf) == 2);
    KT_ASSERT(strstr(buf, "'no-such-command' is not a kinetag command"));
    KT_ASSERT(run("demo --bogus", buf, sizeof buf) == 2);
    KT_ASSERT(strstr(buf, "unknown argument '--bogus'"));
    KT_ASSERT(run("demo -o", buf, sizeof buf) == 2);
}

KT_TEST(demo_solves_and_writes_its_frames)
{
    char dir[512], cmd[700], path[600];
    snprintf(dir, sizeof dir, "%s/demo-%ld", KT_TEST_TMP, (long)getpid());
    snprintf(cmd, sizeof cmd, "demo -o '%s'", dir);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 0);
    KT_ASSERT(strstr(buf, "22 joints and 57 DoF"));
    KT_ASSERT(strstr(buf, "1 of 7 keys out of reach"));
    snprintf(path, sizeof path, "%s/demo_frames.csv", dir);
    FILE *f = fopen(path, "r");
    KT_ASSERT(f);
    char line[512];
    size_t rows = 0;
    double worst_feet = 0.0;
    KT_ASSERT(fgets(line, sizeof line, f) && strncmp(line, "frame,key,", 10) == 0);
    while (fgets(line, sizeof line, f)) {
        double v[9];
        KT_ASSERT(sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5],
                         &v[6], &v[7], &v[8]) == 9);
        KT_ASSERT(v[0] == (double)rows);
        /* 30 frames a key; the paths to and from key 5 (2 m to the side) leave the
         * reach, the end of the path back (frame 209) is inside it again */
        if (v[1] < 5.0 || rows == 209)
            KT_ASSERT_MSG(v[5] < 1e-3, "frame %zu: hand misses by %g m", rows, v[5]);
        else if (rows == 5 * 30 + 29)
            KT_ASSERT(v[5] > 0.5);
        if (v[6] > worst_feet)
            worst_feet = v[6];
        ++rows;
    }
    fclose(f);
    KT_ASSERT(rows == 210);
    KT_ASSERT_MSG(worst_feet < 1e-9, "planted feet moved by %g m", worst_feet);
    /* nothing but the output itself is left in the folder (no temporaries) */
    snprintf(cmd, sizeof cmd, "ls -A '%s' | wc -l", dir);
    FILE *p = popen(cmd, "r");
    KT_ASSERT(p);
    int count = -1;
    KT_ASSERT(fscanf(p, "%d", &count) == 1);
    pclose(p);
    KT_ASSERT(count == 1);
}

KT_TEST(demo_output_folder_that_cannot_be_made_fails_cleanly)
{
    char file[512], cmd[700];
    snprintf(file, sizeof file, "%s/not-a-folder-%ld", KT_TEST_TMP, (long)getpid());
    FILE *f = fopen(file, "w");
    KT_ASSERT(f);
    fputs("keep me\n", f);
    fclose(f);
    snprintf(cmd, sizeof cmd, "demo -q -o '%s/sub'", file);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 1);
    KT_ASSERT(strstr(buf, "cannot create output folder") && strstr(buf, file));
    snprintf(cmd, sizeof cmd, "demo -q -o '%s'", file);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 1);
    f = fopen(file, "r");
    KT_ASSERT(f);
    char line[64] = "";
    KT_ASSERT(fgets(line, sizeof line, f) && strcmp(line, "keep me\n") == 0);
    fclose(f);
}

KT_TEST_MAIN(help_and_version_exit_zero, usage_errors_exit_two, demo_solves_and_writes_its_frames,
             demo_output_folder_that_cannot_be_made_fails_cleanly)
