/* tests/cli/test_determinism.c: the same inputs and options give byte-identical outputs.
 * Each command runs twice into two folders, the second time pinned to one CPU
 * (taskset -c 0), which is how a thread count changes inside OpenCV and Ceres (they size
 * their pools from the CPUs the process may use); then every file of the first folder must
 * equal its namesake in the second, byte for byte, and both hold the same names. No
 * command here has a --threads option yet. KT_TEST_QUICK (the sanitizer stage) skips the
 * heavy cases; the release stage runs every one. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "tests/cli/kt_cli_files.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

#define SHARED KT_SHARED_DATA
#define GAIT KT_SOURCE_DIR "/data/markersets/opensim_gait.json"
#define CALIB                                                                                                     \
    SHARED "/calib_opencv/left01.jpg " SHARED "/calib_opencv/left02.jpg " SHARED "/calib_opencv/left03.jpg "     \
    SHARED "/calib_opencv/left04.jpg " SHARED "/calib_opencv/left05.jpg " SHARED "/calib_opencv/left06.jpg "     \
    SHARED "/calib_opencv/left07.jpg " SHARED "/calib_opencv/left08.jpg " SHARED "/calib_opencv/left09.jpg "     \
    SHARED "/calib_opencv/left11.jpg " SHARED "/calib_opencv/left12.jpg " SHARED "/calib_opencv/left13.jpg "     \
    SHARED "/calib_opencv/left14.jpg"

typedef struct det_case {
    const char *name;
    const char *args; /* @O: the output folder */
    int heavy;        /* skipped under KT_TEST_QUICK (the sanitizer stage; the release stage runs all) */
} det_case;

static const det_case kt__cases[] = {
    {"convert-bvh-trc", "convert " SHARED "/bvh/01_01.bvh @O/joints.trc", 1},
    {"convert-bvh-c3d", "convert " SHARED "/bvh/131_03.bvh @O/joints.c3d", 0},
    {"convert-amc-bvh", "convert " SHARED "/bvh/01.asf " SHARED "/bvh/01_01.amc @O/01_01.bvh", 1},
    {"convert-c3d-trc", "convert " SHARED "/opensim/walking2.c3d @O/walking2.trc", 1},
    {"convert-trc-c3d", "convert " SHARED "/opensim/subject01_walk1.trc @O/walk.c3d", 0},
    {"tags-svg", "tags --ids 0-30 --size 0.04 -o @O/sheet.svg", 0},
    {"tags-png", "tags --board aprilgrid:4x3:0.03:0.3 --dpi 100 -o @O/board.png", 0},
    {"calibrate", "calibrate --board chessboard:9x6:0.025 --report @O/report.csv -o @O/cam.json " CALIB, 1},
    {"solve", "solve " SHARED "/opensim/subject01_walk1.trc --markerset " GAIT
              " --frame opensim --height 1.8 --report @O/report.csv -o @O/walk.bvh", 0},
    {"solve-calibrated", "solve " SHARED "/opensim/subject01_walk1.trc --markerset " GAIT
                         " --frame opensim --height 1.8 --calibrate 20 --save-markerset @O/m.json --report "
                         "@O/report.csv -o @O/walk.bvh", 1},
    {"synth", "synth builtin:walk --cameras 1 --size 320x240 --seconds 0.5 --noise 2 -o @O", 0},
    {"retarget", "retarget " SHARED "/bvh/131_01.bvh --character " SHARED "/gltf/CesiumMan.glb -o @O/r.glb", 0},
    /* Not here yet: `kinetag demo` / `run`. Their actor stage (calibration + solve) gave a
     * different actor.bvh in one of two back-to-back runs of the same take, so the pipeline
     * is not byte-deterministic yet (docs/robustness.md, "Determinism"). */
};
#define KT__CASE_COUNT (sizeof kt__cases / sizeof kt__cases[0])

static void kt__expand(const char *in, const char *dir, char *out, size_t size)
{
    size_t n = 0;
    for (const char *p = in; *p && n + 1 < size; ++p) {
        if (p[0] == '@' && p[1] == 'O') {
            n += (size_t)snprintf(out + n, size - n, "%s", dir);
            ++p;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
}

/* Runs `pre kinetag args` (pre: "" or a wrapper command), stderr joined. */
static int kt__run_with(const char *pre, const char *args)
{
    char cmd[8192 + 1024];
    snprintf(cmd, sizeof cmd, "%s '%s' %s -q 2>&1", pre, KT_KINETAG_BIN, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t n = fread(kt_run_out, 1, sizeof kt_run_out - 1, p);
    kt_run_out[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

KT_TEST(same_inputs_same_bytes_on_any_cpu_count)
{
    const char *base = kt_run_scratch("determinism");
    char a[600], b[600], args[8192], la[2048], lb[2048];
    size_t differ = 0, files = 0;
    const char *quick = getenv("KT_TEST_QUICK");
    const int light = quick && quick[0] && strcmp(quick, "0");
    for (size_t i = 0; i < KT__CASE_COUNT; ++i) {
        const det_case *c = &kt__cases[i];
        if (light && c->heavy)
            continue;
        snprintf(a, sizeof a, "%s/%s-a", base, c->name);
        snprintf(b, sizeof b, "%s/%s-b", base, c->name);
        mkdir(a, 0777);
        mkdir(b, 0777);
        kt_files_clear(a);
        kt_files_clear(b);
        kt__expand(c->args, a, args, sizeof args);
        int rc = kt__run_with("", args);
        KT_ASSERT_MSG(rc == 0, "%s: %s", c->name, kt_run_out);
        kt__expand(c->args, b, args, sizeof args);
        rc = kt__run_with("taskset -c 0", args);
        KT_ASSERT_MSG(rc == 0, "%s (one CPU): %s", c->name, kt_run_out);
        size_t na = kt_files_list(a, la, sizeof la), nb = kt_files_list(b, lb, sizeof lb);
        KT_ASSERT_MSG(na == nb && na > 0, "%s: '%s' vs '%s'", c->name, la, lb);
        char *save = NULL;
        for (char *name = strtok_r(la, " ", &save); name; name = strtok_r(NULL, " ", &save)) {
            char pa[1200], pb[1200];
            snprintf(pa, sizeof pa, "%s/%s", a, name);
            snprintf(pb, sizeof pb, "%s/%s", b, name);
            const int same = kt_files_same(pa, pb);
            printf("%-17s %-16s %9zu bytes  %s\n", c->name, name, kt_files_size(pa), same ? "identical" : "DIFFER");
            differ += !same;
            ++files;
        }
    }
    printf("%zu of %zu files identical across the two runs\n", files - differ, files);
    KT_ASSERT(differ == 0);
}

/* The byte comparison above can only fail when something changes: two different inputs
 * must give different outputs (guards against comparing a file with itself). */
KT_TEST(different_inputs_differ)
{
    const char *base = kt_run_scratch("determinism");
    char a[700], b[700], args[4096];
    snprintf(a, sizeof a, "%s/diff-a.trc", base);
    snprintf(b, sizeof b, "%s/diff-b.trc", base);
    snprintf(args, sizeof args, "convert %s/bvh/131_01.bvh %s", SHARED, a);
    KT_ASSERT_MSG(kt__run_with("", args) == 0, "%s", kt_run_out);
    snprintf(args, sizeof args, "convert %s/bvh/131_03.bvh %s", SHARED, b);
    KT_ASSERT_MSG(kt__run_with("", args) == 0, "%s", kt_run_out);
    KT_ASSERT(!kt_files_same(a, b));
}

KT_TEST_MAIN(same_inputs_same_bytes_on_any_cpu_count, different_inputs_differ)
