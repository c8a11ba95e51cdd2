/* tests/datasets/test_render_detect.c: rendered frames of the built-in walk checked with
 * the real AprilTag detector against the renderer's ground truth: >= 95 % of the tags the
 * truth calls visible and >= 30 px across are found, corners within 0.5 px. */
#include <stdio.h>

#include "tests/datasets/test_render_fixture.h"
#include "tests/kt_test.h"

#define MIN_SIZE_PX 30.0
#define CORNER_TOL 0.5
#define RATE_MIN 0.95
#define MAX_ERR 4096

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Renders every `step`-th frame of every camera, detects, matches by id. */
static void check_detection(int *kt__failed, const char *label, const kt_render_options *opt, size_t step)
{
    fixture f;
    KT_ASSERT(fixture_make(&f, 1.0, 3, 2.4, 1280, 720));
    kt_render_scene *scene = NULL;
    KT_ASSERT_OK(kt_render_scene_create(f.motion, f.ms, f.cams, f.cam_count, opt, &scene));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(1280, 720, &img));
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_tag_detector_create(NULL, &det));
    size_t nt = kt_render_scene_tag_count(scene);
    kt_render_tag_truth *truth = calloc(nt, sizeof *truth);
    static double err[MAX_ERR];
    size_t n_err = 0, expected = 0, found = 0, visible_total = 0, frames = 0;
    double t_render = 0.0, c_render = 0.0;
    for (size_t c = 0; c < f.cam_count; ++c)
        for (size_t fr = 0; fr < kt_render_scene_frame_count(scene); fr += step) {
            double t0 = fixture_now(), c0 = fixture_cpu();
            KT_ASSERT_OK(kt_render_scene_frame(scene, c, fr, img, truth));
            t_render += fixture_now() - t0;
            c_render += fixture_cpu() - c0;
            ++frames;
            kt_tag_detection *d = NULL;
            size_t nd = 0;
            KT_ASSERT_OK(kt_tag_detector_detect(det, img, &d, &nd));
            for (size_t t = 0; t < nt; ++t) {
                visible_total += truth[t].visible != 0;
                if (!truth[t].visible || truth[t].size_px < MIN_SIZE_PX)
                    continue;
                ++expected;
                for (size_t k = 0; k < nd; ++k) {
                    if (d[k].id != truth[t].id)
                        continue;
                    ++found;
                    double worst = 0.0;
                    for (int q = 0; q < 4 && n_err < MAX_ERR; ++q) {
                        err[n_err] = hypot(d[k].corners[q][0] - 0.5 - truth[t].corners[q][0],
                                           d[k].corners[q][1] - 0.5 - truth[t].corners[q][1]);
                        worst = fmax(worst, err[n_err++]);
                    }
                    if (worst > CORNER_TOL)
                        printf("  cam %zu frame %zu tag %d: %.2f px off, %.0f px across, unoccluded %.2f, margin %.0f\n",
                               c, fr, truth[t].id, worst, truth[t].size_px, truth[t].unoccluded, d[k].decision_margin);
                    break;
                }
            }
        }
    double rate = expected ? (double)found / (double)expected : 0.0;
    qsort(err, n_err, sizeof err[0], cmp_double);
    double mean = 0.0;
    for (size_t i = 0; i < n_err; ++i)
        mean += err[i] / (double)n_err;
    double p95 = n_err ? err[(size_t)(0.95 * (double)(n_err - 1))] : NAN, mx = n_err ? err[n_err - 1] : NAN;
    printf("%s: %zu frames, %.1f ms/frame wall, %.1f ms CPU (1280x720, one thread); %zu visible tags, %zu of them >= %.0f px; detected %zu "
           "(%.1f %%); corner error mean %.3f px, p95 %.3f, max %.3f\n",
           label, frames, 1e3 * t_render / (double)frames, 1e3 * c_render / (double)frames, visible_total, expected, MIN_SIZE_PX, found,
           100.0 * rate, mean, p95, mx);
    free(truth);
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
    kt_render_scene_destroy(scene);
    fixture_free(&f);
    KT_ASSERT(expected >= 50);
    KT_ASSERT_MSG(rate >= RATE_MIN, "detection rate %.3f < %.2f", rate, RATE_MIN);
    KT_ASSERT_MSG(mx <= CORNER_TOL, "max corner error %.3f px > %.2f", mx, CORNER_TOL);
}

KT_TEST(clean_frames_detect_with_subpixel_corners)
{
    kt_render_options o = {0};
    o.seed = 1;
    check_detection(kt__failed, "clean", &o, 6);
}

KT_TEST(blur_and_noise_still_detect)
{
    kt_render_options o = {0};
    o.seed = 2;
    /* A 1/300 s shutter at 30 fps (exposure 0.1, a usual motion-capture setting): the
     * swinging shank moves about 1 cm in it. At exposure 0.2 (measured) the rate falls to
     * 94.9 % and a calf tag in mid-swing is off by 1.7 px: real blur, not sampling. */
    o.noise_sigma = 2.0;
    o.blur_samples = 4;
    o.exposure = 0.1;
    check_detection(kt__failed, "blur 4 x 0.1 exposure + noise 2", &o, 6);
}

KT_TEST_MAIN(clean_frames_detect_with_subpixel_corners, blur_and_noise_still_detect)
