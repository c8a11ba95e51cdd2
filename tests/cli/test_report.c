/* tests/cli/test_report.c: the HTML report of a run (cli/report.h), built from data the repo
 * makes: the built-in walk on the template humanoid as the source, the walk generated on the
 * tall character's proportions exported into its own .glb (retarget/export.h) as the target,
 * foot traces from FK of the walk, real photographs as thumbnails, and synthetic residuals
 * and visibility. The page is opened in headless Chromium (SwiftShader WebGL, every host name
 * mapped to nothing so any network request would fail): the viewer must report the clip
 * loaded, its canvas must not be blank in a screenshot, and every plot must be in the DOM.
 * Chromium missing fails the test (scripts/setup.sh installs it). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "capture/image.h"
#include "cli/report.h"
#include "core/atomic_file.h"
#include "datasets/character.h"
#include "datasets/gltf_read.h"
#include "datasets/sample_motion.h"
#include "retarget/export.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "solver/random.h"
#include "tests/kt_test.h"

#define FPS 30.0
#define SECONDS 2.0
#define TAGS 36
#define CAMERAS 4

/* Everything one report borrows. */
typedef struct fixture {
    kt_skeleton *human;
    kt_character *tall;
    kt_motion *walk, *tall_walk;
    size_t frames;
    double *rms, *max;
    uint8_t *vis;
    int tag_ids[TAGS];
    double *height[2][2], *slide[2][2]; /* [foot][before, after] */
    kt_report_interval contacts[2][8];
    kt_report_foot feet[2];
    kt_report_motion target;
    kt_report_thumbnail thumbs[3];
    kt_report_line summary[8];
    char glb[512], summary_text[4][64];
    kt_report r;
} fixture;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Foot traces of the walk: sole height (foot joint height minus its rest height) and
 * horizontal speed per frame; contacts where the foot is low and slow. "Before" adds a
 * slow drift and jitter, standing in for the unsolved actor feet. */
static void make_feet(fixture *fx)
{
    const kt_skeleton *sk = fx->walk->skel;
    kt_xform *world = malloc(sk->joint_count * sizeof *world), *rest = malloc(sk->joint_count * sizeof *rest);
    double *pose = malloc(sk->param_count * sizeof *pose);
    kt_skeleton_rest_pose(sk, pose);
    kt_fk_run(sk, pose, rest);
    const size_t joint[2] = {KT_HUMANOID_LEFT_FOOT, KT_HUMANOID_RIGHT_FOOT};
    kt_rng rng = kt_rng_make(7);
    for (int s = 0; s < 2; ++s) {
        for (int b = 0; b < 2; ++b) {
            fx->height[s][b] = malloc(fx->frames * sizeof(double));
            fx->slide[s][b] = malloc(fx->frames * sizeof(double));
        }
        kt_vec3 prev = {0, 0, 0};
        size_t nc = 0;
        int in = 0;
        for (size_t k = 0; k < fx->frames; ++k) {
            kt_fk_run(sk, kt_motion_pose_const(fx->walk, k), world);
            const kt_vec3 p = world[joint[s]].t;
            const double h = p.y - rest[joint[s]].t.y;
            const double v = k ? hypot(p.x - prev.x, p.z - prev.z) * FPS : 0.0;
            prev = p;
            fx->height[s][1][k] = h;
            fx->slide[s][1][k] = v;
            fx->height[s][0][k] = h + 0.01 + 0.004 * kt_rng_gaussian(&rng);
            fx->slide[s][0][k] = v + 0.05 + 0.02 * fabs(kt_rng_gaussian(&rng));
            const int contact = h < 0.02 && v < 0.3;
            if (contact && !in && nc < 8) {
                fx->contacts[s][nc++] = (kt_report_interval){k, fx->frames};
                in = 1;
            } else if (!contact && in) {
                fx->contacts[s][nc - 1].end = k;
                in = 0;
            }
        }
        fx->feet[s] = (kt_report_foot){s ? "right" : "left", fx->contacts[s], nc, fx->height[s][0], fx->height[s][1],
                                       fx->slide[s][0], fx->slide[s][1]};
    }
    free(world);
    free(rest);
    free(pose);
}

static void fixture_free(fixture *fx)
{
    kt_motion_destroy(fx->walk);
    kt_motion_destroy(fx->tall_walk);
    kt_character_destroy(fx->tall);
    kt_skeleton_destroy(fx->human);
    free(fx->rms);
    free(fx->max);
    free(fx->vis);
    for (int s = 0; s < 2; ++s)
        for (int b = 0; b < 2; ++b) {
            free(fx->height[s][b]);
            free(fx->slide[s][b]);
        }
}

/* Builds the whole report (asserting each step; fixture_free frees what was made). */
static void fixture_make(int *kt__failed, fixture *fx, const char *tag)
{
    memset(fx, 0, sizeof *fx);
    KT_ASSERT_OK(kt_humanoid_create(&fx->human));
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, fx->human, FPS, SECONDS, &fx->walk));
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &fx->tall));
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, fx->tall->skeleton, FPS, SECONDS, &fx->tall_walk));
    char src[512];
    snprintf(src, sizeof src, KT_TEST_TMP "/report_%s_tall.glb", tag);
    snprintf(fx->glb, sizeof fx->glb, KT_TEST_TMP "/report_%s_tall_walk.glb", tag);
    KT_ASSERT_OK(kt_character_write_glb(fx->tall, src));
    kt_gltf_character *ch = NULL;
    KT_ASSERT_OK(kt_gltf_read(src, NULL, &ch));
    kt_export_clip clip = {"walk", fx->tall_walk};
    kt_status st = kt_export_gltf(src, ch, &clip, 1, NULL, fx->glb);
    kt_gltf_character_destroy(ch);
    KT_ASSERT_OK(st);

    fx->frames = fx->walk->frame_count;
    fx->rms = malloc(fx->frames * sizeof(double));
    fx->max = malloc(fx->frames * sizeof(double));
    fx->vis = calloc(TAGS * fx->frames, 1);
    KT_ASSERT(fx->rms && fx->max && fx->vis);
    kt_rng rng = kt_rng_make(2024);
    for (size_t k = 0; k < fx->frames; ++k) {
        const double ph = 2.0 * KT_PI * (double)k / (double)fx->frames;
        fx->rms[k] = 1.5 + 0.5 * sin(2.0 * ph) + 0.2 * kt_rng_uniform(&rng);
        fx->max[k] = fx->rms[k] * (2.0 + 0.5 * kt_rng_uniform(&rng));
        if (k >= 20 && k < 24)
            fx->rms[k] = fx->max[k] = NAN; /* frames not solved: a gap */
        for (size_t t = 0; t < TAGS; ++t) {
            /* Tags turn away from the cameras and back as the body turns. */
            const double c = 2.5 + 2.0 * sin(ph + 0.7 * (double)t) + kt_rng_range(&rng, -0.5, 0.5);
            fx->vis[t * fx->frames + k] = (uint8_t)(c < 0 ? 0 : c > CAMERAS ? CAMERAS : c);
        }
    }
    for (int t = 0; t < TAGS; ++t)
        fx->tag_ids[t] = 100 + t;
    make_feet(fx);

    static const char *const photos[] = {"33369213973_9d9bb4cc96_c.jpg", "34085369442_304b6bafd9_c.jpg",
                                         "34139872896_defdb2f8d9_c.jpg"};
    for (int i = 0; i < 3; ++i) {
        static char paths[3][512];
        snprintf(paths[i], sizeof paths[i], KT_SHARED_DATA "/apriltag/%s", photos[i]);
        fx->thumbs[i] = (kt_report_thumbnail){paths[i], i == 0 ? "frame 0 (overlay)" : NULL};
    }
    snprintf(fx->summary_text[0], sizeof fx->summary_text[0], "%zu at %.0f fps", fx->frames, FPS);
    size_t n = 0;
    fx->summary[n++] = (kt_report_line){"Run", NULL};
    fx->summary[n++] = (kt_report_line){"frames", fx->summary_text[0]};
    fx->summary[n++] = (kt_report_line){"cameras", "4 (synthetic visibility)"};
    fx->summary[n++] = (kt_report_line){"Accuracy against ground truth", NULL};
    fx->summary[n++] = (kt_report_line){"joint position RMS", "12.3 mm <synthetic> & \"quoted\""};
    fx->summary[n++] = (kt_report_line){"Outputs", NULL};
    fx->summary[n++] = (kt_report_line){"glb", fx->glb};

    fx->target = (kt_report_motion){"tall", fx->tall_walk, NULL};
    fx->r = (kt_report){
        .title = "kinetag report: walk onto tall",
        .subtitle = "tests/cli/test_report.c",
        .frame_rate = FPS,
        .frame_count = fx->frames,
        .residual_rms_mm = fx->rms,
        .residual_max_mm = fx->max,
        .visibility = fx->vis,
        .tag_count = TAGS,
        .tag_ids = fx->tag_ids,
        .camera_count = CAMERAS,
        .source = {"actor", fx->walk, NULL},
        .targets = &fx->target,
        .target_count = 1,
        .feet = fx->feet,
        .foot_count = 2,
        .thumbnails = fx->thumbs,
        .thumbnail_count = 3,
        .thumbnail_side = 320,
        .summary = fx->summary,
        .summary_count = n,
        .glb_path = fx->glb,
        .clip_name = "walk",
    };
}

/* Runs a shell command, capturing stdout into a malloc'd string; returns the exit code
 * (-1 when it did not exit normally). */
static int run_capture(const char *cmd, char **out)
{
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n - 1, p)) > 0) {
        n += got;
        if (cap - n < 4096) {
            char *b = realloc(buf, cap * 2);
            if (!b)
                break;
            buf = b;
            cap *= 2;
        }
    }
    if (buf)
        buf[n] = '\0';
    *out = buf;
    const int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Headless Chromium as Debian ships it (chromium 156): the new headless mode, software GL
 * through ANGLE's SwiftShader backend (no GPU here), virtual time so the page's
 * requestAnimationFrame loop runs its frames before the DOM is dumped, and every host name
 * resolved to nothing so the page cannot load anything from a network. */
#define CHROMIUM_FLAGS                                                                                       \
    "--headless=new --no-sandbox --disable-gpu --use-angle=swiftshader --enable-unsafe-swiftshader "         \
    "--host-resolver-rules='MAP * ~NOTFOUND' --no-first-run --no-default-browser-check "                     \
    "--disable-background-networking --disable-component-update --window-size=1200,900 "                     \
    "--virtual-time-budget=15000"

static const char *chromium_path(void)
{
    const char *env = getenv("KT_CHROMIUM");
    if (env && *env)
        return env;
    return access("/usr/bin/chromium", X_OK) == 0 ? "/usr/bin/chromium" : "chromium";
}

static int chromium_present(void)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "command -v '%s' >/dev/null 2>&1", chromium_path());
    return system(cmd) == 0;
}

KT_TEST(report_rejects_bad_input)
{
    kt_report r = {0};
    const char *path = KT_TEST_TMP "/report_bad.html";
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(NULL, path));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(&r, path)); /* no title */
    r.title = "t";
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(&r, NULL));
    double rms[3] = {1, 2, 3};
    r.residual_rms_mm = rms; /* per-frame data without frame_count */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(&r, path));
    r.frame_count = 3;
    uint8_t vis[3] = {1, 0, 1};
    r.visibility = vis; /* no tags */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(&r, path));
    r.visibility = NULL;
    r.summary_count = 2; /* no array */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_report_write(&r, path));
    r.summary_count = 0;

    /* A good page first; then failures must leave it as it was. */
    KT_ASSERT_OK(kt_report_write(&r, path));
    char *before = NULL, *after = NULL;
    size_t nb = 0, na = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &before, &nb));
    kt_report_thumbnail missing = {KT_TEST_TMP "/no-such-frame.png", NULL};
    r.thumbnails = &missing;
    r.thumbnail_count = 1;
    KT_ASSERT_STATUS(KT_ERR_IO, kt_report_write(&r, path));
    KT_ASSERT(strstr(kt_status_detail(), "no-such-frame.png"));
    r.thumbnail_count = 0;
    r.glb_path = KT_TEST_TMP "/no-such-character.glb";
    KT_ASSERT_STATUS(KT_ERR_IO, kt_report_write(&r, path));
    KT_ASSERT(strstr(kt_status_detail(), "no-such-character.glb"));

    /* three.js missing: the error names the folder and how to install it. */
    setenv("KINETAG_ASSETS", KT_TEST_TMP "/no-assets-here", 1);
    KT_ASSERT(strcmp(kt_report_assets_dir(), KT_TEST_TMP "/no-assets-here") == 0);
    const kt_status st = kt_report_write(&r, path);
    unsetenv("KINETAG_ASSETS");
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, st);
    KT_ASSERT(strstr(kt_status_detail(), "no-assets-here") && strstr(kt_status_detail(), "scripts/setup.sh"));
    KT_ASSERT_OK(kt_file_read_all(path, &after, &na));
    KT_ASSERT(na == nb && memcmp(before, after, nb) == 0);
    free(before);
    free(after);
}

static double image_mean(const kt_image *img)
{
    double s = 0;
    for (int y = 0; y < img->height; ++y)
        for (int x = 0; x < img->width; ++x)
            s += img->buf[(size_t)y * img->stride + (size_t)x];
    return s / ((double)img->width * (double)img->height);
}

/* capture/image.h's thumbnail: shrunk with the aspect kept, never enlarged, the same picture. */
KT_TEST(thumbnail_png_shrinks_keeping_aspect)
{
    const char *photo = KT_SHARED_DATA "/apriltag/33369213973_9d9bb4cc96_c.jpg"; /* 799 x 533 */
    const char *out = KT_TEST_TMP "/report_thumb.png";
    uint8_t *png = NULL;
    size_t size = 0;
    int w = 0, h = 0;
    KT_ASSERT_OK(kt_image_thumbnail_png(photo, 320, &png, &size, &w, &h));
    KT_ASSERT(w == 320 && h == 213);
    KT_ASSERT(size > 8 && memcmp(png, "\x89PNG\r\n\x1a\n", 8) == 0);
    KT_ASSERT_OK(kt_file_write_atomic(out, png, size));
    free(png);
    kt_image *small = NULL, *full = NULL;
    KT_ASSERT_OK(kt_image_read_gray(out, &small));
    KT_ASSERT_OK(kt_image_read_gray(photo, &full));
    KT_ASSERT(small->width == 320 && small->height == 213);
    /* Area resampling keeps the mean brightness. */
    KT_ASSERT_NEAR(image_mean(small), image_mean(full), 1.0);
    kt_image_destroy(small);
    kt_image_destroy(full);
    KT_ASSERT_OK(kt_image_thumbnail_png(photo, 4000, &png, &size, &w, &h));
    KT_ASSERT(w == 799 && h == 533);
    free(png);
    png = NULL;
    KT_ASSERT_STATUS(KT_ERR_IO, kt_image_thumbnail_png(KT_TEST_TMP "/no-such.png", 320, &png, &size, &w, &h));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_image_thumbnail_png(KT_SHARED_DATA "/apriltag/README.md", 320, &png, &size, &w, &h));
    KT_ASSERT(png == NULL);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_image_thumbnail_png(photo, 320, NULL, &size, &w, &h));
}

/* Only a title and a summary: no viewer, so no assets are needed at all. */
KT_TEST(report_with_only_a_summary)
{
    const kt_report_line lines[] = {{"Run", NULL}, {"frames", "0"}, {"note", "a < b & c"}};
    kt_report r = {.title = "summary only", .summary = lines, .summary_count = 3};
    const char *path = KT_TEST_TMP "/report_summary.html";
    setenv("KINETAG_ASSETS", KT_TEST_TMP "/no-assets-here", 1);
    const kt_status st = kt_report_write(&r, path);
    unsetenv("KINETAG_ASSETS");
    KT_ASSERT_OK(st);
    char *html = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &html, &n));
    KT_ASSERT(strstr(html, "id=\"summary\"") && strstr(html, "a &lt; b &amp; c"));
    KT_ASSERT(!strstr(html, "id=\"viewer\"") && !strstr(html, "<svg"));
    free(html);
}

/* The pixel standard deviation of the image over [x0, x1) x [y0, y1), clipped. */
static double region_stddev(const kt_image *img, int x0, int y0, int x1, int y1)
{
    x0 = x0 < 0 ? 0 : x0;
    y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > img->width ? img->width : x1;
    y1 = y1 > img->height ? img->height : y1;
    double s = 0, s2 = 0;
    size_t n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const double v = img->buf[(size_t)y * img->stride + (size_t)x];
            s += v;
            s2 += v * v;
            ++n;
        }
    if (n == 0)
        return 0.0;
    const double m = s / (double)n;
    return sqrt(fmax(0.0, s2 / (double)n - m * m));
}

KT_TEST(report_opens_in_headless_chromium)
{
    KT_ASSERT_MSG(chromium_present(),
                  "chromium not found (%s): install it with scripts/setup.sh (Debian package chromium), or set "
                  "KT_CHROMIUM to its path",
                  chromium_path());
    fixture fx;
    fixture_make(kt__failed, &fx, "full");
    if (*kt__failed) {
        fixture_free(&fx);
        return;
    }
    const char *html_path = KT_TEST_TMP "/report_full.html";
    const double t0 = now();
    const kt_status st = kt_report_write(&fx.r, html_path);
    const double dt = now() - t0;
    if (st != KT_OK)
        fprintf(stderr, "kt_report_write: %s\n", kt_status_detail());
    fixture_free(&fx);
    KT_ASSERT_OK(st);
    char *html = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(html_path, &html, &size));
    printf("report: %.2f MB written in %.0f ms (%s)\n", (double)size / 1e6, dt * 1e3, html_path);
    /* No address to fetch anything from: three.js and the glb are inside as base64. */
    KT_ASSERT_MSG(!strstr(html, "http://") && !strstr(html, "https://"), "the page names a network address");
    KT_ASSERT(strstr(html, "<script type=\"importmap\">"));
    /* Thumbnails are shrunk to the requested side. */
    KT_ASSERT(strstr(html, "<img width=\"320\""));
    free(html);

    char cmd[2048], *dom = NULL;
    snprintf(cmd, sizeof cmd, "timeout 90 '%s' " CHROMIUM_FLAGS " --dump-dom 'file://%s' 2>/dev/null", chromium_path(),
             html_path);
    const double c0 = now();
    const int rc = run_capture(cmd, &dom);
    printf("chromium --dump-dom: exit %d after %.1f s\n", rc, now() - c0);
    KT_ASSERT(dom);
    KT_ASSERT_MSG(rc == 0, "chromium exited with %d", rc);
    const char *title = strstr(dom, "<title>");
    const char *end = title ? strstr(title, "</title>") : NULL;
    KT_ASSERT(title && end);
    printf("page title: %.*s\n", (int)(end - title - 7), title + 7);
    KT_ASSERT_MSG(strstr(title, "kinetag-report: viewer ready: walk, 61 frames") == title + 7,
                  "the viewer did not report the clip loaded: %.*s", (int)(end - title - 7), title + 7);
    /* The status element says the same, with no error. */
    const char *status = strstr(dom, "id=\"viewer-status\"");
    KT_ASSERT(status && (status = strchr(status, '>')) != NULL);
    KT_ASSERT_MSG(strncmp(status + 1, "kinetag-report: viewer ready: walk, 61 frames</p>", 49) == 0, "status: %.120s",
                  status + 1);
    static const char *const ids[] = {"plot-residuals",      "plot-visibility", "plot-angle-hip",
                                      "plot-angle-knee",     "plot-angle-shoulder", "plot-angle-elbow",
                                      "plot-contacts",       "plot-foot-height", "plot-foot-slide",
                                      "summary",             "thumbnails",      "viewer"};
    for (size_t i = 0; i < sizeof ids / sizeof ids[0]; ++i) {
        char want[64];
        snprintf(want, sizeof want, "id=\"%s\"", ids[i]);
        KT_ASSERT_MSG(strstr(dom, want), "%s missing from the DOM", want);
    }
    KT_ASSERT(strstr(dom, "<canvas"));
    /* The canvas rectangle the page measured, to look at in the screenshot. */
    int cx = 0, cy = 0, cw = 0, ch = 0;
    const char *rect = strstr(dom, "data-canvas=\"");
    KT_ASSERT(rect && sscanf(rect + 13, "%d,%d,%d,%d", &cx, &cy, &cw, &ch) == 4);
    printf("canvas at %d,%d size %dx%d\n", cx, cy, cw, ch);
    KT_ASSERT(cw > 100 && ch > 100);
    free(dom);

    const char *png = KT_TEST_TMP "/report_full.png";
    unlink(png);
    char *log = NULL;
    snprintf(cmd, sizeof cmd, "timeout 90 '%s' " CHROMIUM_FLAGS " --screenshot='%s' 'file://%s' 2>&1",
             chromium_path(), png, html_path);
    const int rs = run_capture(cmd, &log);
    free(log);
    KT_ASSERT_MSG(rs == 0, "chromium --screenshot exited with %d", rs);
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_read_gray(png, &img));
    KT_ASSERT(cy < img->height);
    /* Inside the canvas (a margin off its edges) versus a flat background. */
    const double sd = region_stddev(img, cx + 8, cy + 8, cx + cw - 8, cy + ch - 8);
    printf("screenshot %dx%d: canvas gray-level stddev %.1f (%s)\n", img->width, img->height, sd, png);
    KT_ASSERT_MSG(sd > 8.0, "the viewer's canvas looks blank (stddev %.2f)", sd);
    kt_image_destroy(img);
}

KT_TEST_MAIN(thumbnail_png_shrinks_keeping_aspect, report_rejects_bad_input, report_with_only_a_summary, report_opens_in_headless_chromium)
