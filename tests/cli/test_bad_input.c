/* tests/cli/test_bad_input.c: bad input through the real binary, every subcommand, from one
 * table (docs/robustness.md lists it). Each row is a command line, the exit code it must
 * give (2 usage, 3 invalid data, 1 other: cli/cli.h) and two substrings its message must
 * hold (the file's name and what was expected). Each row runs twice: with its outputs
 * absent, after which the output folder must still be empty (no partial file, no
 * temporary left), and with each output holding a sentinel, which must stay byte-identical
 * (KT_TEST_QUICK, set by the sanitizer stage: the second run only).
 *
 * The inputs are made here: an empty file, a PNG under other extensions, a BVH, TRC and C3D
 * cut in the middle, a glb whose JSON chunk length runs past the file, an MJPG video cut
 * mid-frame, NaN and 1e308 in a camera and a markerset. "Unwritable" is a path under a
 * regular file (in/file.txt/x): the suite runs as root, where a 0555 folder does not stop
 * a write, but no one can create a file inside a file. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/camera.h"
#include "capture/image.h"
#include "capture/video.h"
#include "tests/cli/kt_cli_files.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

#define SHARED KT_SHARED_DATA
#define GAIT KT_SOURCE_DIR "/data/markersets/opensim_gait.json"
#define BOARD "--board chessboard:9x6:0.025"

typedef struct bad_case {
    const char *args;      /* @D: the scratch folder; inputs are in @D/in, outputs go to @D/out */
    int exit_code;
    const char *expect[2]; /* substrings of the output (@D expanded); NULL: none */
    const char *outputs[3]; /* output names in @D/out, checked absent / unchanged */
} bad_case;

static const bad_case kt__cases[] = {
    /* convert */
    {"convert @D/in/missing.bvh @D/out/o.trc", 1, {"missing.bvh", "No such file"}, {"o.trc"}},
    {"convert @D/in/empty.bvh @D/out/o.trc", 3, {"empty.bvh", "HIERARCHY"}, {"o.trc"}},
    {"convert @D/in/png.bvh @D/out/o.trc", 3, {"png.bvh", "HIERARCHY"}, {"o.trc"}},
    {"convert @D/in/cut.bvh @D/out/o.bvh", 3, {"cut.bvh", "expected"}, {"o.bvh"}},
    {"convert @D/in/cut.trc @D/out/o.c3d", 3, {"cut.trc", "expected"}, {"o.c3d"}},
    {"convert @D/in/png.trc @D/out/o.c3d", 3, {"png.trc", "expected"}, {"o.c3d"}},
    {"convert @D/in/cut.c3d @D/out/o.trc", 3, {"cut.c3d", "expected"}, {"o.trc"}},
    {"convert @D/in/empty.c3d @D/out/o.trc", 3, {"empty.c3d", "expected"}, {"o.trc"}},
    {"convert @D/in/png.c3d @D/out/o.trc", 3, {"png.c3d", "expected"}, {"o.trc"}},
    {"convert " SHARED "/opensim/subject01_walk1.trc @D/out/o.bvh", 2, {"o.bvh", "kinetag solve"}, {"o.bvh"}},
    {"convert --units furlong " SHARED "/bvh/01_01.bvh @D/out/o.trc", 2, {"furlong", "expected m, cm or mm"}, {"o.trc"}},
    {"convert --scale nan " SHARED "/bvh/01_01.bvh @D/out/o.trc", 2, {"--scale", "expects a number"}, {"o.trc"}},
    {"convert --scale 1e308 " SHARED "/bvh/01_01.bvh @D/out/o.trc", 2, {"--scale 1e+308", "expected metres per file unit"}, {"o.trc"}},
    {"convert " SHARED "/bvh/01_01.bvh @D/out/o.obj", 2, {"o.obj", "expected .bvh, .trc or .c3d"}, {"o.obj"}},
    {"convert " SHARED "/bvh/01_01.bvh @D/in/file.txt/o.trc", 1, {"file.txt/o.trc", "not a folder"}, {NULL}},
    {"convert " SHARED "/bvh/01_01.bvh @D/in/nodir/o.trc", 1, {"nodir/o.trc", "does not exist"}, {NULL}},
    {"convert @D/in/walk.trc @D/in/walk.trc", 2, {"walk.trc", "overwrite an input"}, {NULL}},
    /* inspect */
    {"inspect @D/in/missing.c3d", 1, {"missing.c3d", "No such file"}, {NULL}},
    {"inspect @D/in/empty.json", 3, {"empty.json", "JSON"}, {NULL}},
    {"inspect @D/in/png.json", 3, {"png.json", "JSON"}, {NULL}},
    {"inspect @D/in/nan_camera.json", 3, {"nan_camera.json", "invalid token"}, {NULL}},
    {"inspect @D/in/huge_camera.json", 3, {"huge_camera.json", "fx"}, {NULL}},
    {"inspect @D/in/nan_markerset.json", 3, {"nan_markerset.json", "invalid token"}, {NULL}},
    {"inspect @D/in/huge_markerset.json", 3, {"huge_markerset.json", "tag_size"}, {NULL}},
    {"inspect @D/in/bad_chunk.glb", 3, {"bad_chunk.glb", "chunk 0 states"}, {NULL}},
    {"inspect @D/in/cut.glb", 3, {"cut.glb", "expected"}, {NULL}},
    {"inspect @D/in/png.glb", 3, {"png.glb", "expected the glb magic"}, {NULL}},
    {"inspect @D/in/cut.c3d", 3, {"cut.c3d", "expected"}, {NULL}},
    {"inspect @D/in/cut.avi", 3, {"cut.avi", "frame"}, {NULL}},
    {"inspect @D/in/walk.xyz", 2, {"walk.xyz", "expected .bvh"}, {NULL}},
    /* tags */
    {"tags --ids 0-3 --size 0.06 -o @D/in/file.txt/t.svg", 1, {"file.txt/t.svg", "not a folder"}, {NULL}},
    {"tags --ids 5-2 --size 0.06 -o @D/out/t.svg", 2, {"5-2", "FIRST <= LAST"}, {"t.svg"}},
    {"tags --ids 0-3 --size 1e308 -o @D/out/t.svg", 2, {"--size", "in (0, 10]"}, {"t.svg"}},
    {"tags --ids 0-3 --size nan -o @D/out/t.svg", 2, {"--size", "expects a number"}, {"t.svg"}},
    {"tags --ids 0-3 --size 0.06 --dpi 1e308 -o @D/out/t.png", 2, {"--dpi", "(0, 10000]"}, {"t.png"}},
    {"tags --board aprilgrid:6x6:0.04:0.3 --ids 0-3 -o @D/out/t.svg", 2, {"--board", "drop --family"}, {"t.svg"}},
    {"tags --ids 0-3 --size 0.06 -o @D/out/t.pdf", 2, {"t.pdf", "expected .svg or .png"}, {"t.pdf"}},
    {"tags --ids 0-3 --size 0.5 --page 100x100mm -o @D/out/t.svg", 3, {"page", "tag"}, {"t.svg"}},
    /* calibrate */
    {"calibrate " BOARD " -o @D/out/cam.json @D/in/missing.jpg", 1, {"missing.jpg", "No such file"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/out/cam.json @D/in/empty.jpg", 3, {"empty.jpg", "image"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/out/cam.json " SHARED "/bvh/01_01.bvh", 3, {"01_01.bvh", "image"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/out/cam.json @D/in/cut.avi", 3, {"cut.avi", "frame"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/out/cam.json @D/in/png.bvh", 3, {"not found in any of the 1 frames", "board spec"}, {"cam.json"}},
    {"calibrate --board chessboard:9x6:1e308 -o @D/out/cam.json @D/in/empty.jpg", 2, {"--board", "square size"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/out/cam.json --report @D/out/cam.json @D/in/empty.jpg", 2,
     {"--report", "overwrite"}, {"cam.json"}},
    {"calibrate " BOARD " -o @D/in/file.txt/cam.json " SHARED "/calib_opencv/left01.jpg", 1,
     {"file.txt/cam.json", "not a folder"}, {NULL}},
    {"calibrate " BOARD " -o @D/out/cam.json --report @D/in/nodir/r.csv " SHARED "/calib_opencv/left01.jpg", 1,
     {"nodir/r.csv", "does not exist"}, {"cam.json"}},
    /* solve */
    {"solve @D/in/missing.trc --markerset " GAIT " -o @D/out/a.bvh", 1, {"missing.trc", "No such file"}, {"a.bvh"}},
    {"solve @D/in/empty.trc --markerset " GAIT " -o @D/out/a.bvh", 3, {"empty.trc", "expected"}, {"a.bvh"}},
    {"solve @D/in/png.trc --markerset " GAIT " -o @D/out/a.bvh", 3, {"png.trc", "expected"}, {"a.bvh"}},
    {"solve @D/in/cut.trc --markerset " GAIT " -o @D/out/a.bvh", 3, {"cut.trc", "expected"}, {"a.bvh"}},
    {"solve @D/in/cut.c3d --markerset " GAIT " -o @D/out/a.bvh", 3, {"cut.c3d", "expected"}, {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset @D/in/nan_markerset.json -o @D/out/a.bvh", 3, {"nan_markerset.json", "invalid token"},
     {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset @D/in/huge_markerset.json -o @D/out/a.bvh", 3,
     {"huge_markerset.json", "tag_size"}, {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset @D/in/missing.json -o @D/out/a.bvh", 1, {"missing.json", "No such file"},
     {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset " GAIT " --save-markerset @D/out/m.json -o @D/out/a.bvh", 2,
     {"--save-markerset", "needs --calibrate"}, {"a.bvh", "m.json"}},
    {"solve @D/in/walk.trc --markerset " GAIT " --height 1e308 -o @D/out/a.bvh", 2, {"--height", "0.5..3"}, {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset " GAIT " --calibrate 9:3 -o @D/out/a.bvh", 2, {"--calibrate 9:3", "A:B"},
     {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset " GAIT " --sigma 1e308 -o @D/out/a.bvh", 2, {"--sigma 1e+308", "expected a marker noise"}, {"a.bvh"}},
    {"solve @D/in/walk.trc --markerset " GAIT " -o @D/in/file.txt/a.bvh", 1, {"file.txt/a.bvh", "not a folder"},
     {NULL}},
    {"solve @D/in/walk.trc --markerset " GAIT " --report @D/in/file.txt/r.csv -o @D/out/a.bvh", 1,
     {"file.txt/r.csv", "not a folder"}, {"a.bvh"}},
    /* demo */
    {"demo -o @D/in/file.txt/demo", 1, {"file.txt/demo", "Not a directory"}, {NULL}},
    {"demo -o @D/in/file.txt", 1, {"file.txt", "not a folder"}, {NULL}},
    {"demo --frames 3", 2, {"--frames", "unknown argument"}, {NULL}},
    {"demo -o", 2, {"-o", "needs"}, {NULL}},
    /* the command itself */
    /* synth */
    {"synth @D/in/missing.bvh -o @D/out/s", 1, {"missing.bvh", "No such file"}, {"s"}},
    {"synth @D/in/cut.bvh -o @D/out/s", 3, {"cut.bvh", "expected"}, {"s"}},
    {"synth builtin:walk --markerset @D/in/nan_markerset.json -o @D/out/s", 3, {"nan_markerset.json", "invalid token"},
     {"s"}},
    {"synth builtin:walk --rig @D/in/empty.json -o @D/out/s", 3, {"empty.json", "expected"}, {"s"}},
    {"synth builtin:walk --cameras 99 -o @D/out/s", 2, {"--cameras 99", "1..8"}, {"s"}},
    {"synth builtin:walk --threads 65 -o @D/out/s", 2, {"--threads in 0..64"}, {"s"}},
    {"synth builtin:walk -o @D/in/file.txt/s", 1, {"file.txt/s", "Not a directory"}, {NULL}},
    /* track */
    {"track --camera @D/in/huge_camera.json @D/in/cut.avi --markerset " GAIT " -o @D/out/t", 3,
     {"huge_camera.json", "focal length"}, {"t", "t.trc"}},
    {"track --camera @D/in/nan_camera.json @D/in/cut.avi --markerset " GAIT " -o @D/out/t", 3,
     {"nan_camera.json", "invalid token"}, {"t", "t.trc"}},
    {"track --markerset " GAIT " -o @D/out/t", 2, {"--camera", "track"}, {"t", "t.trc"}},
    {"track --camera @D/in/nan_camera.json @D/in/cut.avi --markerset " GAIT " --fps 0.5 -o @D/out/t", 2,
     {"--fps 0.5", "1..1000"}, {"t", "t.trc"}},
    /* run */
    {"run @D/in/missing.json", 1, {"missing.json", "No such file"}, {NULL}},
    {"run @D/in/empty.json", 3, {"empty.json", "expected"}, {NULL}},
    {"run @D/in/nan_camera.json", 3, {"nan_camera.json", "invalid token"}, {NULL}},
    /* batch */
    {"batch @D/in/missing.json -j 2", 1, {"missing.json", "No such file"}, {NULL}},
    {"batch @D/in/empty.json -j 2", 3, {"empty.json", "expected"}, {NULL}},
    {"batch @D/in/empty.json -j 0", 2, {"-j 0", "1..256"}, {NULL}},
    /* retarget */
    {"retarget @D/in/missing.bvh --character " SHARED "/gltf/CesiumMan.glb -o @D/out/r.glb", 1,
     {"missing.bvh", "No such file"}, {"r.glb"}},
    {"retarget @D/in/cut.bvh --character " SHARED "/gltf/CesiumMan.glb -o @D/out/r.glb", 3, {"cut.bvh", "expected"},
     {"r.glb"}},
    {"retarget " SHARED "/bvh/131_01.bvh --character @D/in/bad_chunk.glb -o @D/out/r.glb", 3,
     {"bad_chunk.glb", "chunk 0 states"}, {"r.glb"}},
    {"retarget " SHARED "/bvh/131_01.bvh --character @D/in/png.glb -o @D/out/r.glb", 3,
     {"png.glb", "glb magic"}, {"r.glb"}},
    {"retarget " SHARED "/bvh/131_01.bvh -o @D/out/r.glb", 2, {"--character", "required"}, {"r.glb"}},
    {"frobnicate @D/in/walk.trc", 2, {"frobnicate", "kinetag --help"}, {NULL}},
};
#define KT__CASE_COUNT (sizeof kt__cases / sizeof kt__cases[0])

/* Replaces every "@D" in `in` by `dir`. */
static void kt__expand(const char *in, const char *dir, char *out, size_t size)
{
    size_t n = 0;
    for (const char *p = in; *p && n + 1 < size; ++p) {
        if (p[0] == '@' && p[1] == 'D') {
            n += (size_t)snprintf(out + n, size - n, "%s", dir);
            ++p;
        } else {
            out[n++] = *p;
        }
    }
    out[n < size ? n : size - 1] = '\0';
}

/* Replaces the number after "key": in `text` by `value`. Returns 0 when the key is absent. */
static int kt__replace_number(char *text, size_t cap, const char *key, const char *value)
{
    char quoted[64];
    snprintf(quoted, sizeof quoted, "\"%s\"", key);
    char *k = strstr(text, quoted);
    if (!k)
        return 0;
    char *v = strchr(k + strlen(quoted), ':');
    if (!v)
        return 0;
    ++v;
    while (*v == ' ')
        ++v;
    char *end = v;
    while (*end && strchr("0123456789+-.eE", *end))
        ++end;
    size_t tail = strlen(end), vlen = strlen(value);
    if ((size_t)(v - text) + vlen + tail + 1 > cap)
        return 0;
    memmove(v + vlen, end, tail + 1);
    memcpy(v, value, vlen);
    return 1;
}

static int kt__json_variant(const char *src, const char *dst, const char *key, const char *value)
{
    char *text = NULL;
    size_t size = 0;
    if (kt_file_read_all(src, &text, &size) != KT_OK)
        return 0;
    size_t cap = size + 64;
    char *buf = malloc(cap);
    if (!buf) {
        free(text);
        return 0;
    }
    memcpy(buf, text, size + 1);
    free(text);
    int ok = kt__replace_number(buf, cap, key, value) && kt_files_write(dst, buf, strlen(buf));
    free(buf);
    return ok;
}

/* An MJPG video of 12 frames of moving stripes, 320x240. */
static int kt__write_video(const char *path)
{
    kt_video_writer_options o;
    memset(&o, 0, sizeof o);
    o.width = 320;
    o.height = 240;
    o.frame_rate = 30.0;
    kt_video_writer *w = NULL;
    kt_image *img = NULL;
    if (kt_video_writer_open(path, &o, &w) != KT_OK || kt_image_create(320, 240, &img) != KT_OK) {
        kt_video_writer_abort(w);
        return 0;
    }
    int ok = 1;
    for (int f = 0; f < 12 && ok; ++f) {
        for (int y = 0; y < 240; ++y)
            for (int x = 0; x < 320; ++x)
                img->buf[(size_t)y * img->stride + (size_t)x] = (uint8_t)((((x + 7 * f) / 16) + y / 16) % 2 ? 230 : 20);
        ok = kt_video_writer_write_gray(w, img) == KT_OK;
    }
    kt_image_destroy(img);
    if (!ok) {
        kt_video_writer_abort(w);
        return 0;
    }
    return kt_video_writer_commit(w) == KT_OK;
}

/* Makes every input of the table in dir/in. */
static void kt__make_inputs(int *kt__failed, const char *dir)
{
    char in[600], p[700], q[700];
    snprintf(in, sizeof in, "%s/in", dir);
    mkdir(in, 0777);
    static const char *const empties[] = {"empty.bvh", "empty.c3d", "empty.json", "empty.jpg", "empty.trc"};
    for (size_t i = 0; i < sizeof empties / sizeof empties[0]; ++i) {
        snprintf(p, sizeof p, "%s/%s", in, empties[i]);
        KT_ASSERT(kt_files_write(p, "", 0));
    }
    snprintf(p, sizeof p, "%s/file.txt", in);
    KT_ASSERT(kt_files_write(p, "a regular file\n", 15));

    /* A real PNG, written by the binary itself, under the wrong extensions. */
    char args[1024];
    snprintf(args, sizeof args, "tags --ids 0 --size 0.02 --page single --dpi 100 -o '%s/tag.png'", in);
    KT_ASSERT_MSG(kt_run(args) == 0, "%s", kt_run_out);
    static const char *const pngs[] = {"png.bvh", "png.trc", "png.c3d", "png.json", "png.glb"};
    for (size_t i = 0; i < sizeof pngs / sizeof pngs[0]; ++i) {
        snprintf(p, sizeof p, "%s/tag.png", in);
        snprintf(q, sizeof q, "%s/%s", in, pngs[i]);
        KT_ASSERT(kt_files_copy(p, q, SIZE_MAX, 0, NULL, 0));
    }

    /* Cut in the middle: BVH in its motion section, TRC mid-row, C3D mid-data. */
    snprintf(q, sizeof q, "%s/cut.bvh", in);
    KT_ASSERT(kt_files_copy(SHARED "/bvh/01_01.bvh", q, kt_files_size(SHARED "/bvh/01_01.bvh") / 2 + 7, 0, NULL, 0));
    snprintf(q, sizeof q, "%s/walk.trc", in);
    KT_ASSERT(kt_files_copy(SHARED "/opensim/subject01_walk1.trc", q, SIZE_MAX, 0, NULL, 0));
    snprintf(q, sizeof q, "%s/cut.trc", in);
    KT_ASSERT(kt_files_copy(SHARED "/opensim/subject01_walk1.trc", q,
                            kt_files_size(SHARED "/opensim/subject01_walk1.trc") / 2 + 11, 0, NULL, 0));
    snprintf(q, sizeof q, "%s/cut.c3d", in);
    KT_ASSERT(kt_files_copy(SHARED "/opensim/walking2.c3d", q, kt_files_size(SHARED "/opensim/walking2.c3d") / 2 + 3,
                            0, NULL, 0));

    /* glb: the JSON chunk's length (bytes 12..15) made to run past the file; and a glb cut
     * inside its binary chunk. */
    const unsigned char bad_len[4] = {0x00, 0xff, 0xff, 0x7f};
    snprintf(q, sizeof q, "%s/bad_chunk.glb", in);
    KT_ASSERT(kt_files_copy(SHARED "/gltf/RiggedSimple.glb", q, SIZE_MAX, 12, bad_len, 4));
    snprintf(q, sizeof q, "%s/cut.glb", in);
    KT_ASSERT(kt_files_copy(SHARED "/gltf/RiggedSimple.glb", q, kt_files_size(SHARED "/gltf/RiggedSimple.glb") - 100,
                            0, NULL, 0));

    /* A video cut mid-frame (60 % of its bytes: inside frame 7 of 12, the index lost). */
    snprintf(p, sizeof p, "%s/stripes.avi", in);
    KT_ASSERT(kt__write_video(p));
    snprintf(q, sizeof q, "%s/cut.avi", in);
    KT_ASSERT(kt_files_copy(p, q, kt_files_size(p) * 6 / 10, 0, NULL, 0));

    /* NaN (not JSON: the parser must say where) and 1e308 (JSON, but no focal length or tag). */
    kt_camera cam = kt_camera_make(640, 480, 500.0, 500.0, 320.0, 240.0);
    snprintf(p, sizeof p, "%s/camera.json", in);
    KT_ASSERT_OK(kt_camera_write(&cam, p));
    snprintf(q, sizeof q, "%s/nan_camera.json", in);
    KT_ASSERT(kt__json_variant(p, q, "fx", "NaN"));
    snprintf(q, sizeof q, "%s/huge_camera.json", in);
    KT_ASSERT(kt__json_variant(p, q, "fx", "1e308"));
    snprintf(q, sizeof q, "%s/nan_markerset.json", in);
    KT_ASSERT(kt__json_variant(GAIT, q, "tag_size", "NaN"));
    snprintf(q, sizeof q, "%s/huge_markerset.json", in);
    KT_ASSERT(kt__json_variant(GAIT, q, "tag_size", "1e308"));
}

static const char kt__sentinel[] = "sentinel: an earlier good output\n";

/* Runs one row twice (outputs absent, then present) and checks it. Returns 1 when it passed. */
static int kt__run_case(const bad_case *c, const char *dir, char *why, size_t why_size)
{
    char args[4096], expect[1024], out_dir[600], path[800], listing[1024];
    kt__expand(c->args, dir, args, sizeof args);
    snprintf(out_dir, sizeof out_dir, "%s/out", dir);
    /* KT_TEST_QUICK (the sanitizer stage): the second pass only, which checks both that
     * nothing new appears and that the earlier outputs stay. */
    const char *quick = getenv("KT_TEST_QUICK");
    for (int pass = quick && quick[0] && strcmp(quick, "0") ? 1 : 0; pass < 2; ++pass) {
        kt_files_clear(out_dir);
        size_t sentinels = 0;
        for (size_t i = 0; pass == 1 && i < 3 && c->outputs[i]; ++i) {
            snprintf(path, sizeof path, "%s/%s", out_dir, c->outputs[i]);
            if (!kt_files_write(path, kt__sentinel, sizeof kt__sentinel - 1))
                return snprintf(why, why_size, "cannot write the sentinel %s", path), 0;
            ++sentinels;
        }
        int rc = kt_run(args);
        if (rc != c->exit_code)
            return snprintf(why, why_size, "exit %d, expected %d", rc, c->exit_code), 0;
        for (size_t i = 0; i < 2 && c->expect[i]; ++i) {
            kt__expand(c->expect[i], dir, expect, sizeof expect);
            if (!strstr(kt_run_out, expect))
                return snprintf(why, why_size, "the message lacks '%s'", expect), 0;
        }
        size_t n = kt_files_list(out_dir, listing, sizeof listing);
        if (n != sentinels)
            return snprintf(why, why_size, "%s run: the output folder holds '%s'", pass ? "second" : "first",
                            listing), 0;
        for (size_t i = 0; pass == 1 && i < 3 && c->outputs[i]; ++i) {
            snprintf(path, sizeof path, "%s/%s", out_dir, c->outputs[i]);
            if (!kt_files_holds(path, kt__sentinel))
                return snprintf(why, why_size, "the earlier %s changed", c->outputs[i]), 0;
        }
    }
    return 1;
}

KT_TEST(every_bad_input_is_refused_cleanly)
{
    const char *dir = kt_run_scratch("bad_input");
    char out_dir[600];
    snprintf(out_dir, sizeof out_dir, "%s/out", dir);
    mkdir(out_dir, 0777);
    kt__make_inputs(kt__failed, dir);
    if (*kt__failed)
        return;
    size_t failed = 0;
    for (size_t i = 0; i < KT__CASE_COUNT; ++i) {
        char why[1400];
        int ok = kt__run_case(&kt__cases[i], dir, why, sizeof why);
        /* The last line of the message: what a user sees. */
        char *msg = kt_run_out;
        size_t len = strlen(msg);
        while (len && msg[len - 1] == '\n')
            msg[--len] = '\0';
        char *last = strrchr(msg, '\n');
        printf("%s  exit %d  %s\n      %s\n", ok ? "ok  " : "FAIL", kt__cases[i].exit_code, kt__cases[i].args,
               last ? last + 1 : msg);
        if (!ok) {
            printf("      -> %s\n", why);
            ++failed;
        }
    }
    printf("%zu of %zu rows refused cleanly\n", KT__CASE_COUNT - failed, KT__CASE_COUNT);
    KT_ASSERT(failed == 0);
}

/* Every command `kinetag --help` lists has rows: a new command fails here until it has. */
KT_TEST(the_table_covers_every_command)
{
    KT_ASSERT(kt_run("--help") == 0);
    char help[sizeof kt_run_out];
    memcpy(help, kt_run_out, sizeof help);
    const char *p = strstr(help, "commands:\n");
    KT_ASSERT(p);
    size_t commands = 0;
    for (p = strchr(p, '\n') + 1; p[0] == ' ' && p[1] == ' '; p = strchr(p, '\n') + 1) {
        char name[32];
        KT_ASSERT(sscanf(p, " %31s", name) == 1);
        size_t rows = 0;
        for (size_t i = 0; i < KT__CASE_COUNT; ++i)
            rows += strncmp(kt__cases[i].args, name, strlen(name)) == 0 && kt__cases[i].args[strlen(name)] == ' ';
        printf("%-10s %zu rows\n", name, rows);
        KT_ASSERT_MSG(rows >= 3, "kinetag %s has %zu rows in the table", name, rows);
        ++commands;
    }
    KT_ASSERT(commands >= 6);
}

KT_TEST_MAIN(every_bad_input_is_refused_cleanly, the_table_covers_every_command)
