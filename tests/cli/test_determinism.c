/* tests/cli/test_determinism.c: the same inputs and options give byte-identical outputs.
 * Each command runs twice into the same folder (the report names its output paths), which
 * is moved aside after each run, the second time pinned to one CPU (taskset -c 0), which is
 * how a thread count changes inside OpenCV and Ceres (they size their pools from the CPUs
 * the process may use); then every file of the first tree must equal its namesake in the
 * second, byte for byte, and both trees hold the same files. No command here has a
 * --threads option yet. KT_TEST_QUICK (the sanitizer stage) skips the heavy cases; the
 * release stage runs every one. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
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

/* A small take for `kinetag run` (docs/formats.md, "Project"): 1 s, two 960x720 cameras,
 * large tags on full-resolution quads (about half the tag-frames tracked), the actor
 * calibrated, one character, the report; about 6 s of CPU. */
#define KT__TAKE                                                                                                  \
    "{\"name\": \"det\", \"synth\": {\"seconds\": 1, \"cameras\": 2, \"width\": 960, \"height\": 720, "          \
    "\"seed\": 3, \"large_tags\": true}, \"track\": {\"quad_decimate\": 1}, \"actor\": {\"calibrate\": true}, "    \
    "\"characters\": [\"builtin:stocky\"], \"report\": true}\n"

typedef struct det_case {
    const char *name;
    const char *args; /* @O: the output folder; @B: the scratch folder (holds take.json) */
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
    /* The whole pipeline: render, track (threads), actor calibration (Ceres) and solve,
     * retarget, report. The demo (the same stages on its built-in take, 45 s of CPU a run)
     * gave a different actor.bvh in one of two runs until the calibration's parameter blocks
     * had a fixed address order; that cause is guarded by retarget/actor_calibrate's
     * any-heap test, and the demo's own bytes were compared by hand (docs/robustness.md). */
    {"run", "run @B/take.json -o @O", 0},
};
#define KT__CASE_COUNT (sizeof kt__cases / sizeof kt__cases[0])

static void kt__expand(const char *in, const char *dir, const char *base, char *out, size_t size)
{
    size_t n = 0;
    for (const char *p = in; *p && n + 1 < size; ++p) {
        if (p[0] == '@' && (p[1] == 'O' || p[1] == 'B')) {
            n += (size_t)snprintf(out + n, size - n, "%s", p[1] == 'O' ? dir : base);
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

typedef struct kt__tally {
    size_t files, differ;
    const char *name;
} kt__tally;

/* Compares every file under a/rel with its namesake under b/rel (recursively), printing
 * one line each into t; returns the number of files under a/rel. With b NULL it only counts. */
static size_t kt__compare_tree(const char *a, const char *b, const char *rel, kt__tally *t)
{
    char pa[1400], pb[1400];
    snprintf(pa, sizeof pa, "%s%s%s", a, rel[0] ? "/" : "", rel);
    DIR *d = opendir(pa);
    if (!d)
        return 0;
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        char sub[700];
        snprintf(sub, sizeof sub, "%s%s%s", rel, rel[0] ? "/" : "", e->d_name);
        snprintf(pa, sizeof pa, "%s/%s", a, sub);
        struct stat st;
        if (stat(pa, &st) == 0 && S_ISDIR(st.st_mode)) {
            n += kt__compare_tree(a, b, sub, t);
            continue;
        }
        ++n;
        if (!b)
            continue;
        snprintf(pb, sizeof pb, "%s/%s", b, sub);
        const int same = kt_files_same(pa, pb);
        printf("%-17s %-32s %9zu bytes  %s\n", t->name, sub, kt_files_size(pa), same ? "identical" : "DIFFER");
        t->differ += !same;
        ++t->files;
    }
    closedir(d);
    return n;
}

/* An empty folder at path (made, or emptied). */
static void kt__fresh_dir(const char *path)
{
    mkdir(path, 0777);
    kt_files_clear(path);
}

KT_TEST(same_inputs_same_bytes_on_any_cpu_count)
{
    const char *base = kt_run_scratch("determinism");
    char o[600], a[640], b[640], args[8192], take[700];
    kt__tally t = {0, 0, ""};
    const char *quick = getenv("KT_TEST_QUICK");
    const int light = quick && quick[0] && strcmp(quick, "0");
    snprintf(take, sizeof take, "%s/take.json", base);
    KT_ASSERT(kt_files_write(take, KT__TAKE, strlen(KT__TAKE)));
    for (size_t i = 0; i < KT__CASE_COUNT; ++i) {
        const det_case *c = &kt__cases[i];
        if (light && c->heavy)
            continue;
        snprintf(o, sizeof o, "%s/%s", base, c->name);
        snprintf(a, sizeof a, "%s-a", o);
        snprintf(b, sizeof b, "%s-b", o);
        kt__fresh_dir(a);
        kt__fresh_dir(b);
        rmdir(a);
        rmdir(b);
        kt__expand(c->args, o, base, args, sizeof args);
        kt__fresh_dir(o);
        int rc = kt__run_with("", args);
        KT_ASSERT_MSG(rc == 0, "%s: %s", c->name, kt_run_out);
        KT_ASSERT_MSG(rename(o, a) == 0, "%s: cannot move %s aside", c->name, o);
        kt__fresh_dir(o);
        rc = kt__run_with("taskset -c 0", args);
        KT_ASSERT_MSG(rc == 0, "%s (one CPU): %s", c->name, kt_run_out);
        KT_ASSERT_MSG(rename(o, b) == 0, "%s: cannot move %s aside", c->name, o);
        t.name = c->name;
        const size_t na = kt__compare_tree(a, b, "", &t), nb = kt__compare_tree(b, NULL, "", NULL);
        KT_ASSERT_MSG(na == nb && na > 0, "%s: %zu files vs %zu", c->name, na, nb);
    }
    printf("%zu of %zu files identical across the two runs\n", t.files - t.differ, t.files);
    KT_ASSERT(t.differ == 0);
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
