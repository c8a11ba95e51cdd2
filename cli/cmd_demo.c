/* cli/cmd_demo.c: `kinetag demo`, the main job end to end on built-in data: renders the
 * built-in walk wearing the built-in markerset (large tags) in four cameras, runs the
 * whole pipeline onto both built-in characters and prints the accuracy against the ground
 * truth the renderer knows exactly. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/pipeline.h"
#include "core/clock.h"
#include "core/log.h"

#define KT__DEMO_DIR "kinetag-demo"
/* The demo's capture (docs/pipeline.md, "The demo's capture"): four cameras on the
 * diagonals of a 3.2 m circle at 1280x960 (4:3: a 38 deg vertical field holds the standing
 * body, and the narrower horizontal one gives tags more pixels than 16:9 would), the built-in
 * markerset with its large tags, and a take short enough (1.6 s, about two metres of walk)
 * to stay in every camera's view. */
#define KT__DEMO_SECONDS 1.6
#define KT__DEMO_CAMERAS 4
#define KT__DEMO_WIDTH 1280
#define KT__DEMO_HEIGHT 960

static void kt__demo_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag demo [-o DIR] [--force] [-q] [-v]\n"
            "\n"
            "Renders the built-in walk (1.6 s at 30 fps) wearing the built-in 36-tag markerset with\n"
            "large tags (5-10 cm), seen by 4 cameras (1280x960, 49 deg) on the diagonals of a 3.2 m\n"
            "circle, then runs the whole pipeline: tracking, actor calibration and solve,\n"
            "retargeting onto the built-in 'tall' and 'stocky' characters (glTF) and the HTML\n"
            "report. Prints the accuracy against the ground truth: tag position error (mm),\n"
            "joint-angle RMS (degrees) and hand/foot error (cm) of the solved actor, and foot\n"
            "sliding before/after the contact solve on each character. Takes about 45 s of CPU\n"
            "(one to two minutes on 2 busy cores); a second run reuses what is up to date.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR  output folder (default: ./" KT__DEMO_DIR ")\n"
            "  --force           run every stage again\n"
            "  -q, --quiet       print errors only\n"
            "  -v, --verbose     print more\n"
            "  -h, --help        show this help\n"
            "\n"
            "example:\n"
            "  kinetag demo -o demo-out\n");
}

/* The demo's take (also what tests/cli/test_demo.c checks). */
static kt_status kt__demo_project(kt_project *p)
{
    kt_project_defaults(p);
    snprintf(p->name, sizeof p->name, "demo_walk");
    p->has_synth = 1;
    p->synth_motion = strdup("builtin:walk");
    p->synth_seconds = KT__DEMO_SECONDS;
    p->synth_cameras = KT__DEMO_CAMERAS;
    p->synth_width = KT__DEMO_WIDTH;
    p->synth_height = KT__DEMO_HEIGHT;
    p->synth_large_tags = 1;
    p->synth_noise = 2.0;
    p->synth_seed = 7;
    /* Quads on the full-resolution image: the hands' and feet's tags are 15-25 px, which
     * the default half-resolution quad search misses (docs/pipeline.md). */
    p->quad_decimate = 1.0;
    p->overlay = 1; /* the report's thumbnails come from the overlay videos */
    p->character_count = 2;
    p->characters[0] = strdup("builtin:tall");
    p->characters[1] = strdup("builtin:stocky");
    if (!p->synth_motion || !p->characters[0] || !p->characters[1])
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "demo: out of memory");
    return KT_OK;
}

int kt_cmd_demo(int argc, char **argv)
{
    const char *out = NULL;
    int force = 0;
    const kt_arg_option options[] = {
        {'o', "output", KT_ARG_STRING, &out},
        {0, "force", KT_ARG_FLAG, &force},
    };
    const kt_arg_spec spec = {"demo", options, sizeof options / sizeof options[0], 0, 0, kt__demo_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    if (rc >= 0)
        return rc;
    free(pos); /* the demo takes no positional argument */
    if (!out) {
        out = KT__DEMO_DIR;
        KT_LOG_INFO("demo: writing into ./%s (choose another folder with -o DIR)", out);
    }
    double t0 = kt_clock_seconds();
    kt_project p;
    kt_status s = kt__demo_project(&p);
    kt_pipeline_options o = {force, 0};
    kt_pipeline_result res;
    if (s == KT_OK)
        s = kt_pipeline_run(&p, out, &o, &res);
    kt_pipeline_accuracy acc;
    if (s == KT_OK)
        s = kt_pipeline_accuracy_measure(out, &acc);
    if (s == KT_OK) {
        const kt_pipeline_figures *f = &res.figures;
        /* The results are the demo's output: printed on stdout, not through the log. */
        printf("kinetag demo: built-in walk, %zu frames at %g Hz, %d cameras %dx%d, 36 large tags\n", f->frames,
               f->frame_rate, KT__DEMO_CAMERAS, KT__DEMO_WIDTH, KT__DEMO_HEIGHT);
        printf("  stages: %zu ran, %zu up to date; wall time %.1f s\n", res.ran, res.skipped, kt_clock_seconds() - t0);
        printf("  tracking:   %.1f %% of tag-frames tracked; tag position error mean %.1f mm, p95 %.1f mm\n",
               100.0 * f->tracked_fraction, acc.tag_error_mm, acc.tag_error_p95_mm);
        printf("  actor:      marker RMS %.1f mm (calibration %.1f mm); vs truth: joint angles RMS %.2f deg over the "
               "tagged bones (%.2f deg without twist, %.2f deg over all joints; worst %s %.1f deg), hands/feet "
               "%.2f cm mean, %.2f cm max\n",
               f->marker_rms_mm, f->calibration_rms_mm, acc.joint_rms_deg, acc.joint_swing_rms_deg,
               acc.joint_all_rms_deg, acc.worst_joint, acc.worst_joint_rms_deg, acc.effector_mean_cm,
               acc.effector_max_cm);
        for (size_t k = 0; k < f->character_count; ++k)
            printf("  %-10s  foot sliding %.1f mm before, %.2f mm after the contact solve (%zu contacts) -> "
                   "%s/%s.glb\n",
                   f->character_names[k], f->sliding_before_mm[k], f->sliding_after_mm[k], f->contacts[k], out,
                   f->character_names[k]);
        printf("  outputs:    %s/ (synth/ videos and truth, tracks, overlay/, actor.bvh, *.glb, bvh/, report.html, "
               "summary.json)\n",
               out);
    }
    kt_project_release(&p);
    return s == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("demo", s);
}
