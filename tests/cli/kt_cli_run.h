/* tests/cli/kt_cli_run.h: running the real kinetag binary from a test (popen), its output
 * captured for the checks, and a scratch folder per test process. */
#ifndef KT_TESTS_CLI_RUN_H
#define KT_TESTS_CLI_RUN_H

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char kt_run_out[1 << 16];
static char kt_run_dir[512];

/* Runs `kinetag ARGS` with stderr joined to stdout; returns the exit code (-1: no exit). */
static inline int kt_run(const char *args)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "'%s' %s 2>&1", KT_KINETAG_BIN, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t n = fread(kt_run_out, 1, sizeof kt_run_out - 1, p);
    kt_run_out[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* KT_TEST_TMP/<what>-<pid>, created once. */
static inline const char *kt_run_scratch(const char *what)
{
    if (!kt_run_dir[0]) {
        mkdir(KT_TEST_TMP, 0777);
        snprintf(kt_run_dir, sizeof kt_run_dir, "%s/%s-%ld", KT_TEST_TMP, what, (long)getpid());
        mkdir(kt_run_dir, 0777);
    }
    return kt_run_dir;
}

static inline int kt_run_exists(const char *path)
{
    struct stat s;
    return stat(path, &s) == 0;
}

#endif
