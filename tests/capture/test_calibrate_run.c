/* tests/capture/test_calibrate_run.c: kt_calibrate_run, the calibrate command's back end:
 * board specs with clear errors, and the chessboard path on OpenCV's sample images agreeing
 * with kt_calibrate_chessboard_images, with a per-frame report and view selection under a cap. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "capture/calibrate_run.h"
#include "tests/kt_test.h"

#define CALIB_DIR KT_SHARED_DATA "/calib_opencv/"

static const char *const sample_paths[] = {
    CALIB_DIR "left01.jpg", CALIB_DIR "left02.jpg", CALIB_DIR "left03.jpg",
    CALIB_DIR "left04.jpg", CALIB_DIR "left05.jpg", CALIB_DIR "left06.jpg",
    CALIB_DIR "left07.jpg", CALIB_DIR "left08.jpg", CALIB_DIR "left09.jpg",
    CALIB_DIR "left11.jpg", CALIB_DIR "left12.jpg", CALIB_DIR "left13.jpg",
    CALIB_DIR "left14.jpg",
};
#define SAMPLE_COUNT (sizeof sample_paths / sizeof sample_paths[0])

KT_TEST(board_specs)
{
    kt_calib_board b;
    KT_ASSERT_OK(kt_calib_board_parse("chessboard:9x6:0.025", &b));
    KT_ASSERT(b.kind == KT_BOARD_CHESSBOARD && b.chessboard.cols == 9 && b.chessboard.rows == 6);
    KT_ASSERT_NEAR(b.chessboard.square_size, 0.025, 1e-15);
    KT_ASSERT_OK(kt_calib_board_parse("aprilgrid:6x6:0.04:0.3", &b));
    KT_ASSERT(b.kind == KT_BOARD_APRILGRID && b.aprilgrid.cols == 6 && b.aprilgrid.first_id == 0);
    KT_ASSERT_NEAR(b.aprilgrid.spacing, 0.3, 1e-15);
    KT_ASSERT_OK(kt_calib_board_parse("aprilgrid:4x3:0.05:0.25:100", &b));
    KT_ASSERT(b.aprilgrid.first_id == 100);
    static const char *const bad[] = {
        "checkerboard:9x6:0.025", "chessboard:9:0.025", "chessboard:9x6", "chessboard:9x6:-1",
        "chessboard:1x6:0.02", "aprilgrid:6x6:0.04", "aprilgrid:6x6:0.04:1.5",
        "aprilgrid:6x6:0.04:0.3:580", "aprilgrid:6x6:0.04:0.3x", "aprilgrid:6x6:0:0.3", ""};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_calib_board_parse(bad[i], &b));
        KT_ASSERT(strstr(kt_status_detail(), "expected") != NULL);
        KT_ASSERT(b.aprilgrid.first_id == 100); /* untouched */
    }
}

KT_TEST(chessboard_images_through_the_run_entry_point)
{
    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = "chessboard:9x6:1.0";
    kt_camera cam;
    kt_calibrate_report rep;
    KT_ASSERT_OK(kt_calibrate_run(&o, sample_paths, SAMPLE_COUNT, &cam, &rep));
    printf("run: %zu frames, %zu candidates, %zu used, %zu rejected, coverage %.0f %%, rms %.4f, "
           "fx %.3f fy %.3f cx %.3f cy %.3f\n",
           rep.frame_count, rep.candidates, rep.selected, rep.rejected, 100 * rep.coverage, cam.rms,
           cam.fx, cam.fy, cam.cx, cam.cy);
    KT_ASSERT(rep.frame_count == SAMPLE_COUNT && rep.candidates == SAMPLE_COUNT);
    /* OpenCV's expected values and tolerances (tests/capture/test_calibrate.c) */
    KT_ASSERT_NEAR(cam.rms, 0.196334638, 0.01);
    const double l1 = fabs(cam.fx - 532.80992189) + fabs(cam.fy - 532.93346422) +
                      fabs(cam.cx - 342.4952186) + fabs(cam.cy - 233.8879292);
    KT_ASSERT(l1 < 10.0);
    kt_calibrate_report_free(&rep);

    /* a cap of 6 views: the selection reports why each frame was or was not used */
    o.max_views = 6;
    KT_ASSERT_OK(kt_calibrate_run(&o, sample_paths, SAMPLE_COUNT, &cam, &rep));
    size_t used = 0;
    for (size_t i = 0; i < rep.frame_count; ++i) {
        const kt_calib_frame *f = &rep.frames[i];
        printf("  frame %zu: %zu points, sharpness %.0f, tilt %.1f deg, +%zu cells: %s\n", f->input,
               f->points, f->sharpness, f->tilt * 180.0 / 3.14159265358979, f->new_cells,
               kt_calib_frame_fate_name(f->fate));
        used += f->fate == KT_FRAME_SELECTED;
    }
    KT_ASSERT(used == rep.selected && used + rep.rejected == 6);
    KT_ASSERT_NEAR(cam.fx, 532.8, 0.03);
    kt_calibrate_report_free(&rep);

    o.board = "chessboard:9x6";
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_calibrate_run(&o, sample_paths, SAMPLE_COUNT, &cam, &rep));
    o.board = "chessboard:7x7:1.0"; /* not the board in the images */
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_calibrate_run(&o, sample_paths, 3, &cam, &rep));
}

KT_TEST_MAIN(board_specs, chessboard_images_through_the_run_entry_point)
