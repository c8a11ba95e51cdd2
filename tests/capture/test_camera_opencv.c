/* tests/capture/test_camera_opencv.c: OpenCV FileStorage (YAML, XML) and ROS camera_info
 * calibration files read by kt_camera_read_opencv and by kt_camera_read's dispatch on the
 * extension; bad files give errors naming the file and the key. The files are written here
 * in the layouts OpenCV's calibration sample, cv::FileStorage and ROS's camera_info writer
 * produce. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "capture/camera.h"
#include "tests/kt_test.h"

static int write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    const size_t n = strlen(text);
    const int ok = fwrite(text, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

/* As OpenCV's samples/cpp/calibration.cpp saveCameraParams writes it. */
static const char opencv_sample_yaml[] =
    "%YAML:1.0\n"
    "---\n"
    "calibration_time: \"Mon 01 Jan 2024 10:00:00 CET\"\n"
    "nr_of_frames: 13\n"
    "image_width: 640\n"
    "image_height: 480\n"
    "board_width: 9\n"
    "board_height: 6\n"
    "square_size: 1.\n"
    "flags: 0\n"
    "camera_matrix: !!opencv-matrix\n"
    "   rows: 3\n"
    "   cols: 3\n"
    "   dt: d\n"
    "   data: [ 5.3280992189e+02, 0., 3.424952186e+02, 0., 5.3293346422e+02,\n"
    "       2.338879292e+02, 0., 0., 1. ]\n"
    "distortion_coefficients: !!opencv-matrix\n"
    "   rows: 5\n"
    "   cols: 1\n"
    "   dt: d\n"
    "   data: [ -2.8089026e-01, 2.8945568e-02, 1.2174786e-03, -1.3956797e-04,\n"
    "       1.5267547e-01 ]\n"
    "avg_reprojection_error: 1.9633463800000001e-01\n";

KT_TEST(opencv_sample_yaml_file)
{
    const char *path = KT_TEST_TMP "/ocv_calib.yml";
    KT_ASSERT(write_text(path, opencv_sample_yaml));
    kt_camera c;
    KT_ASSERT_OK(kt_camera_read_opencv(path, &c));
    KT_ASSERT(c.width == 640 && c.height == 480 && c.distortion_count == 5);
    KT_ASSERT_NEAR(c.fx, 532.80992189, 1e-12);
    KT_ASSERT_NEAR(c.fy, 532.93346422, 1e-12);
    KT_ASSERT_NEAR(c.cx, 342.4952186, 1e-12);
    KT_ASSERT_NEAR(c.cy, 233.8879292, 1e-12);
    KT_ASSERT_NEAR(c.distortion[0], -2.8089026e-01, 1e-15);
    KT_ASSERT_NEAR(c.distortion[4], 1.5267547e-01, 1e-15);
    KT_ASSERT_NEAR(c.rms, 0.196334638, 1e-12);
    KT_ASSERT_NEAR(c.world_from_camera.q.w, 1.0, 0.0);
    /* the dispatch by extension */
    kt_camera d;
    KT_ASSERT_OK(kt_camera_read(path, &d));
    KT_ASSERT(d.fx == c.fx && d.distortion[3] == c.distortion[3]);
    const char *path2 = KT_TEST_TMP "/ocv_calib.YAML";
    KT_ASSERT(write_text(path2, opencv_sample_yaml));
    KT_ASSERT_OK(kt_camera_read(path2, &d));
    KT_ASSERT(d.cy == c.cy);
    /* camera.json still goes to the JSON reader, and round-trips what was read */
    const char *json = KT_TEST_TMP "/ocv_calib.json";
    KT_ASSERT_OK(kt_camera_write(&c, json));
    KT_ASSERT_OK(kt_camera_read(json, &d));
    KT_ASSERT(d.fx == c.fx && d.cx == c.cx && d.distortion[4] == c.distortion[4] && d.rms == c.rms);
}

KT_TEST(xml_and_variant_keys)
{
    /* cv::FileStorage XML with the cameraMatrix / distCoeffs names (stereo and aruco samples) */
    const char *xml = KT_TEST_TMP "/ocv_calib.xml";
    KT_ASSERT(write_text(xml,
                         "<?xml version=\"1.0\"?>\n"
                         "<opencv_storage>\n"
                         "<image_width>1280</image_width>\n"
                         "<image_height>720</image_height>\n"
                         "<cameraMatrix type_id=\"opencv-matrix\">\n"
                         "  <rows>3</rows>\n  <cols>3</cols>\n  <dt>d</dt>\n"
                         "  <data>\n    9.05e+02 0. 6.464e+02 0. 9.025e+02 3.552e+02 0. 0. 1.</data></cameraMatrix>\n"
                         "<distCoeffs type_id=\"opencv-matrix\">\n"
                         "  <rows>1</rows>\n  <cols>4</cols>\n  <dt>f</dt>\n"
                         "  <data>\n    -0.25 0.0625 0.001 -0.0005</data></distCoeffs>\n"
                         "</opencv_storage>\n"));
    kt_camera c;
    KT_ASSERT_OK(kt_camera_read(xml, &c));
    KT_ASSERT(c.width == 1280 && c.height == 720 && c.distortion_count == 4);
    KT_ASSERT_NEAR(c.fx, 905.0, 1e-12);
    KT_ASSERT_NEAR(c.cy, 355.2, 1e-12);
    KT_ASSERT_NEAR(c.distortion[1], 0.0625, 0.0);
    KT_ASSERT_NEAR(c.distortion[2], 0.001, 1e-9); /* stored as float (dt f) */

    /* K / D as plain lists, image_size as cv::Size is written, no %YAML directive */
    const char *kd = KT_TEST_TMP "/kd.yaml";
    KT_ASSERT(write_text(kd, "image_size: [ 800, 600 ]\n"
                             "K: [ 700., 0., 400.5, 0., 701., 299.5, 0., 0., 1. ]\n"
                             "D: [ -0.1, 0.02, 0., 0., 0.003, 0.01, 0.002, 0.0005 ]\n"));
    KT_ASSERT_OK(kt_camera_read(kd, &c));
    KT_ASSERT(c.width == 800 && c.height == 600 && c.distortion_count == 8);
    KT_ASSERT_NEAR(c.cx, 400.5, 1e-12);
    KT_ASSERT_NEAR(c.distortion[7], 0.0005, 1e-15);

    /* ROS camera_info YAML (camera_calibration_parsers) */
    const char *ros = KT_TEST_TMP "/ros_camera_info.yaml";
    KT_ASSERT(write_text(ros, "image_width: 640\n"
                              "image_height: 480\n"
                              "camera_name: narrow_stereo\n"
                              "camera_matrix:\n"
                              "  rows: 3\n  cols: 3\n"
                              "  data: [414.2, 0, 327.5, 0, 414.7, 241.9, 0, 0, 1]\n"
                              "distortion_model: plumb_bob\n"
                              "distortion_coefficients:\n"
                              "  rows: 1\n  cols: 5\n"
                              "  data: [-0.2771, 0.0733, 0.0006, -0.0004, 0]\n"
                              "rectification_matrix:\n"
                              "  rows: 3\n  cols: 3\n"
                              "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
                              "projection_matrix:\n"
                              "  rows: 3\n  cols: 4\n"
                              "  data: [414.2, 0, 327.5, 0, 0, 414.7, 241.9, 0, 0, 0, 1, 0]\n"));
    KT_ASSERT_OK(kt_camera_read(ros, &c));
    KT_ASSERT(c.width == 640 && c.height == 480 && c.distortion_count == 5);
    KT_ASSERT_NEAR(c.fy, 414.7, 1e-12);
    KT_ASSERT_NEAR(c.distortion[0], -0.2771, 1e-15);
}

/* Writes `text` to `name`, reads it, expects `status` with `p1` and `p2` in the detail. */
static void expect_error(int *kt__failed, const char *name, const char *text, kt_status status,
                         const char *p1, const char *p2)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", KT_TEST_TMP, name);
    if (text)
        KT_ASSERT(write_text(path, text));
    kt_camera c = kt_camera_make(9, 9, 1.0, 1.0, 0.0, 0.0);
    KT_ASSERT_STATUS(status, kt_camera_read(path, &c));
    printf("%s: %s\n", name, kt_status_detail());
    KT_ASSERT_MSG(strstr(kt_status_detail(), name) != NULL, "detail names the file");
    KT_ASSERT_MSG(strstr(kt_status_detail(), p1) != NULL, "detail has \"%s\"", p1);
    KT_ASSERT_MSG(!p2 || strstr(kt_status_detail(), p2) != NULL, "detail has \"%s\"", p2);
    KT_ASSERT(c.width == 9 && c.fx == 1.0); /* untouched */
}

KT_TEST(bad_files_name_the_key)
{
    expect_error(kt__failed, "no_k.yml", "image_width: 640\nimage_height: 480\nD: [0, 0, 0, 0]\n",
                 KT_ERR_PARSE, "camera_matrix", "cameraMatrix");
    expect_error(kt__failed, "no_d.yml",
                 "image_width: 640\nimage_height: 480\nK: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n",
                 KT_ERR_PARSE, "distortion_coefficients", "distCoeffs");
    expect_error(kt__failed, "no_h.yml",
                 "image_width: 640\nK: [500, 0, 320, 0, 500, 240, 0, 0, 1]\nD: [0, 0, 0, 0]\n",
                 KT_ERR_PARSE, "image_height", NULL);
    expect_error(kt__failed, "k_size.yml",
                 "image_width: 640\nimage_height: 480\nK: [500, 0, 320, 0, 500, 240]\nD: [0, 0, 0, 0]\n",
                 KT_ERR_PARSE, "\"K\"", "3x3");
    expect_error(kt__failed, "d_count.xml",
                 "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</image_width>"
                 "<image_height>480</image_height>\n<camera_matrix type_id=\"opencv-matrix\"><rows>3</rows>"
                 "<cols>3</cols><dt>d</dt><data>500 0 320 0 500 240 0 0 1</data></camera_matrix>\n"
                 "<distortion_coefficients type_id=\"opencv-matrix\"><rows>6</rows><cols>1</cols><dt>d</dt>"
                 "<data>0.1 0.01 0 0 0 0.2</data></distortion_coefficients>\n</opencv_storage>\n",
                 KT_ERR_PARSE, "distortion_coefficients", "got 6");
    expect_error(kt__failed, "fisheye.yaml",
                 "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                 "  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_model: equidistant\n"
                 "distortion_coefficients:\n  rows: 1\n  cols: 4\n  data: [0.1, 0.01, 0, 0]\n",
                 KT_ERR_PARSE, "distortion_model", "equidistant");
    expect_error(kt__failed, "ros_rows.yaml",
                 "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                 "  data: [500, 0, 320, 0, 500, 240, 0, 0]\ndistortion_coefficients: [0, 0, 0, 0]\n",
                 KT_ERR_PARSE, "camera_matrix", "rows x cols");
    expect_error(kt__failed, "fx_text.yml",
                 "image_width: 640\nimage_height: 480\nK: [a, 0, 320, 0, 500, 240, 0, 0, 1]\nD: [0, 0, 0, 0]\n",
                 KT_ERR_PARSE, "\"K\"", "numbers");
    expect_error(kt__failed, "syntax.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<image_width>640</im",
                 KT_ERR_PARSE, "XML", NULL);
    expect_error(kt__failed, "empty.yml", "", KT_ERR_PARSE, "empty", NULL);
    expect_error(kt__failed, "missing_file.yml", NULL, KT_ERR_IO, "cannot open", NULL);
}

KT_TEST_MAIN(opencv_sample_yaml_file, xml_and_variant_keys, bad_files_name_the_key)
