/* tests/cli/test_calibrate_cmd.c: `kinetag calibrate` through the real binary on OpenCV's
 * sample chessboard images (../shared/data/calib_opencv: 13 views of a 9x6-corner board):
 * the written camera.json matches OpenCV's expected calibration within the tolerances of
 * its own test (tests/capture/test_calibrate.c), and a missing image, a file that is not an
 * image, or a board found in no image fail with clear errors, the documented exit codes,
 * and an existing camera.json untouched. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/camera.h"
#include "core/atomic_file.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

#define CALIB_DIR KT_SHARED_DATA "/calib_opencv/"
#define IMAGES                                                                                               \
    "'" CALIB_DIR "left01.jpg' '" CALIB_DIR "left02.jpg' '" CALIB_DIR "left03.jpg' '" CALIB_DIR            \
    "left04.jpg' '" CALIB_DIR "left05.jpg' '" CALIB_DIR "left06.jpg' '" CALIB_DIR "left07.jpg' '" CALIB_DIR \
    "left08.jpg' '" CALIB_DIR "left09.jpg' '" CALIB_DIR "left11.jpg' '" CALIB_DIR "left12.jpg' '" CALIB_DIR \
    "left13.jpg' '" CALIB_DIR "left14.jpg'"

/* OpenCV's expected values (modules/python/test/test_calibration.py, see the data's README). */
static const double expected_rms = 0.196334638;
static const double expected_k[4] = {532.80992189, 532.93346422, 342.4952186, 233.8879292};

KT_TEST(opencv_sample_matches_opencv)
{
    const char *dir = kt_run_scratch("calibrate");
    char args[4096], cam_path[600], rep_path[600];
    snprintf(cam_path, sizeof cam_path, "%s/camera.json", dir);
    snprintf(rep_path, sizeof rep_path, "%s/views.csv", dir);
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 -o '%s' --report '%s' " IMAGES, cam_path,
             rep_path);
    KT_ASSERT_MSG(kt_run(args) == 0, "%s", kt_run_out);
    kt_camera cam;
    KT_ASSERT_OK(kt_camera_read(cam_path, &cam));
    const double k[4] = {cam.fx, cam.fy, cam.cx, cam.cy};
    double l1 = 0.0;
    for (int i = 0; i < 4; ++i)
        l1 += fabs(k[i] - expected_k[i]);
    printf("camera.json: %dx%d rms %.6f (OpenCV %.6f), fx %.4f fy %.4f cx %.4f cy %.4f, sum |K - OpenCV| %.4f\n",
           cam.width, cam.height, cam.rms, expected_rms, cam.fx, cam.fy, cam.cx, cam.cy, l1);
    KT_ASSERT(cam.width == 640 && cam.height == 480);
    KT_ASSERT_NEAR(cam.rms, expected_rms, 0.01);
    KT_ASSERT(l1 < 10.0);
    KT_ASSERT(cam.distortion_count == 5);
    /* The report: a header and one line per image, all 13 selected. */
    char *text = NULL;
    size_t size = 0, lines = 0, selected = 0;
    KT_ASSERT_OK(kt_file_read_all(rep_path, &text, &size));
    KT_ASSERT(strncmp(text, "input,frame,points,", 19) == 0);
    for (const char *p = text; (p = strchr(p, '\n')) != NULL; ++p)
        ++lines;
    for (const char *p = text; (p = strstr(p, ",selected\n")) != NULL; ++p)
        ++selected;
    KT_ASSERT(lines == 14 && selected == 13);
    free(text);

    /* --model 8: the rational model writes 8 coefficients and fits at least as well. */
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 --model 8 -q -o '%s' " IMAGES, cam_path);
    KT_ASSERT(kt_run(args) == 0);
    KT_ASSERT(kt_run_out[0] == '\0'); /* -q: nothing printed */
    kt_camera rat;
    KT_ASSERT_OK(kt_camera_read(cam_path, &rat));
    KT_ASSERT(rat.distortion_count == 8 && rat.rms <= cam.rms + 1e-3);
}

KT_TEST(failures_keep_the_existing_camera)
{
    const char *dir = kt_run_scratch("calibrate");
    char args[4096], cam_path[600], other[600];
    snprintf(cam_path, sizeof cam_path, "%s/keep.json", dir);
    static const char keep[] = "{\"an existing\": \"camera\"}\n";
    KT_ASSERT_OK(kt_file_write_atomic(cam_path, keep, sizeof keep - 1));

    /* A missing image: exit 1 naming it. */
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 -o '%s' " IMAGES " '%s/missing.jpg'",
             cam_path, dir);
    KT_ASSERT(kt_run(args) == 1);
    KT_ASSERT(strstr(kt_run_out, "missing.jpg") != NULL);
    /* A file that is not an image: invalid data, exit 3, naming it. */
    snprintf(other, sizeof other, "%s/notes.jpg", dir);
    KT_ASSERT_OK(kt_file_write_atomic(other, "not a picture\n", 14));
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 -o '%s' '%s' " IMAGES, cam_path, other);
    KT_ASSERT(kt_run(args) == 3);
    KT_ASSERT(strstr(kt_run_out, "notes.jpg") != NULL);
    /* The board is in none of the images (OpenCV's board has 9x6 inner corners, not 7x5):
     * exit 3 saying it was in none of the 13. */
    snprintf(args, sizeof args, "calibrate --board chessboard:7x5:0.025 -o '%s' " IMAGES, cam_path);
    KT_ASSERT(kt_run(args) == 3);
    KT_ASSERT(strstr(kt_run_out, "not found in any of the 13 frames") != NULL);
    /* Usage errors: exit 2. */
    snprintf(args, sizeof args, "calibrate -o '%s' " IMAGES, cam_path);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6 -o '%s' " IMAGES, cam_path);
    KT_ASSERT(kt_run(args) == 2);
    KT_ASSERT(strstr(kt_run_out, "expected") != NULL);
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 --model 6 -o '%s' " IMAGES, cam_path);
    KT_ASSERT(kt_run(args) == 2);
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 -o '%s'", cam_path);
    KT_ASSERT(kt_run(args) == 2);
    KT_ASSERT(kt_run("calibrate --board chessboard:9x6:0.025 -o camera.txt a.jpg") == 2);
    snprintf(args, sizeof args, "calibrate --board chessboard:9x6:0.025 -o '%s' '%s'", cam_path, cam_path);
    KT_ASSERT(kt_run(args) == 2);

    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(cam_path, &text, &size));
    KT_ASSERT(size == sizeof keep - 1 && memcmp(text, keep, size) == 0);
    free(text);
}

KT_TEST_MAIN(opencv_sample_matches_opencv, failures_keep_the_existing_camera)
