/* tests/cli/test_demo.c: the real kinetag binary: global flags, exit codes, and the demo
 * (the main job: the whole pipeline on the built-in capture) with its outputs. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/pipeline.h"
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

static int exists(const char *dir, const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    struct stat sb;
    return stat(path, &sb) == 0 && sb.st_size > 0;
}

/* The whole pipeline on the built-in capture: every output, the accuracy lines, and a
 * second run that finds every stage up to date. */
KT_TEST(demo_runs_the_pipeline_and_reuses_it)
{
    char dir[512], cmd[700];
    snprintf(dir, sizeof dir, "%s/demo-%ld", KT_TEST_TMP, (long)getpid());
    snprintf(cmd, sizeof cmd, "demo -o '%s'", dir);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 0);
    printf("%s", buf);
    KT_ASSERT(strstr(buf, "tag position error mean") && strstr(buf, "joint angles RMS"));
    KT_ASSERT(strstr(buf, "tall") && strstr(buf, "stocky") && strstr(buf, "foot sliding"));
    KT_ASSERT(strstr(buf, "6 ran, 0 up to date"));
    /* The figures (docs/pipeline.md, "The demo's figures"): measured 90.0 % tracked, tag
     * error 2.5 mm, joint angles 5.83 deg, hands/feet 1.35 cm, 8 contacts on each character
     * (session 4, with the tracker's body region: 89.2 %, 2.5 mm, 5.85 deg, 1.17 cm); the
     * bounds leave ~25 %. Aim: 100 %, a few mm, a few degrees, 1-2 cm. */
    double tracked = 1e9, tag_mm = 1e9, joint_deg = 1e9, eff_cm = 1e9;
    const char *t = strstr(buf, "tracking:");
    KT_ASSERT(t && sscanf(t, "tracking: %lf %% of tag-frames tracked; tag position error mean %lf", &tracked,
                          &tag_mm) == 2);
    const char *j = strstr(buf, "joint angles RMS");
    KT_ASSERT(j && sscanf(j, "joint angles RMS %lf", &joint_deg) == 1);
    const char *e = strstr(buf, "hands/feet");
    KT_ASSERT(e && sscanf(e, "hands/feet %lf", &eff_cm) == 1);
    printf("aim vs measured: tracked 100 / %.1f %%, tag error 3 / %.1f mm, joint angles 3 / %.2f deg, "
           "hands/feet 1.5 / %.2f cm\n", tracked, tag_mm, joint_deg, eff_cm);
    KT_ASSERT(tracked > 85.0);
    KT_ASSERT(tag_mm < 3.8);
    KT_ASSERT(joint_deg < 7.3);
    KT_ASSERT(eff_cm < 1.6);
    /* a contact on every foot plant (the walk has four in 1.6 s on each foot): measured 8 */
    size_t characters = 0;
    for (const char *c = buf; (c = strstr(c, " mm after the contact solve (")) != NULL; ++c, ++characters) {
        const char *line = c;
        while (line > buf && line[-1] != '\n')
            --line;
        char name[64] = "";
        size_t n = 0;
        double before = NAN, after = NAN;
        KT_ASSERT(sscanf(line, " %63s foot sliding %lf mm before, %lf mm after the contact solve (%zu contacts)",
                         name, &before, &after, &n) == 4);
        KT_ASSERT_MSG(n >= 7 && after < 1.0, "%s: %zu contacts, sliding %.2f mm after", name, n, after);
    }
    KT_ASSERT(characters == 2);
    /* The same figures read back from the output folder (cli/pipeline.h), and those the
     * console leaves out: measured 8.87 deg over all joints (worst leftLowerArm 14.2 deg) and
     * 5.64 deg without twist (session 4: 8.90, 14.5 and 5.67). */
    kt_pipeline_accuracy a;
    KT_ASSERT_OK(kt_pipeline_accuracy_measure(dir, &a));
    printf("accuracy: %zu frames; joint angles without twist %.2f deg, all joints %.2f deg, worst %s %.1f deg\n",
           a.frames, a.joint_swing_rms_deg, a.joint_all_rms_deg, a.worst_joint, a.worst_joint_rms_deg);
    KT_ASSERT(a.frames == 49);
    KT_ASSERT_NEAR(a.joint_rms_deg, joint_deg, 0.01);
    KT_ASSERT(a.joint_swing_rms_deg <= a.joint_rms_deg + 1e-9);
    KT_ASSERT(a.joint_all_rms_deg < 11.0);
    static const char *const outputs[] = {"synth/cam0.avi", "synth/cam3.avi", "synth/truth.json", "tracks",
                                          "tracks.trc", "actor.bvh", "actor_markerset.json", "tall.glb",
                                          "stocky.glb", "report.html", "summary.json"};
    for (size_t i = 0; i < sizeof outputs / sizeof outputs[0]; ++i)
        KT_ASSERT_MSG(exists(dir, outputs[i]), "%s/%s missing", dir, outputs[i]);
    /* every section of the report is filled (the page itself is opened headless in test_report.c) */
    char html[700];
    snprintf(html, sizeof html, "%s/report.html", dir);
    FILE *f = fopen(html, "rb");
    KT_ASSERT(f);
    if (f) {
        static char page[1 << 23];
        size_t n = fread(page, 1, sizeof page - 1, f);
        page[n] = '\0';
        fclose(f);
        static const char *const ids[] = {"id=\"summary\"", "id=\"plot-residuals\"", "id=\"plot-visibility\"",
                                          "id=\"plot-angle-hip\"", "id=\"plot-angle-knee\"",
                                          "id=\"plot-angle-shoulder\"", "id=\"plot-angle-elbow\"",
                                          "id=\"plot-contacts\"", "id=\"plot-foot-height\"",
                                          "id=\"plot-foot-slide\"", "id=\"thumbnails\"", "id=\"viewer\"",
                                          "vs truth: joint angles RMS", "foot sliding"};
        for (size_t i = 0; i < sizeof ids / sizeof ids[0]; ++i)
            KT_ASSERT_MSG(strstr(page, ids[i]), "report.html has no %s", ids[i]);
    }
    KT_ASSERT(exists(dir, "thumbnails/cam0_0.png") && exists(dir, "overlay/cam0_overlay.avi"));
    KT_ASSERT(run(cmd, buf, sizeof buf) == 0);
    KT_ASSERT_MSG(strstr(buf, "0 ran, 6 up to date"), "second run: %s", buf);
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
    KT_ASSERT(strstr(buf, "cannot create folder") && strstr(buf, file));
    snprintf(cmd, sizeof cmd, "demo -q -o '%s'", file);
    KT_ASSERT(run(cmd, buf, sizeof buf) == 1);
    f = fopen(file, "r");
    KT_ASSERT(f);
    char line[64] = "";
    KT_ASSERT(fgets(line, sizeof line, f) && strcmp(line, "keep me\n") == 0);
    fclose(f);
}

KT_TEST_MAIN(help_and_version_exit_zero, usage_errors_exit_two, demo_runs_the_pipeline_and_reuses_it,
             demo_output_folder_that_cannot_be_made_fails_cleanly)
