/* cli/cmd_run.c: `kinetag run`, one take through the whole pipeline (cli/pipeline.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/log.h"

static void kt__run_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag run PROJECT.json [-o DIR] [--force] [--no-report]\n"
            "\n"
            "Runs one take (docs/formats.md, \"Project\"): renders it first when the project has a\n"
            "synth section, tracks the tags, calibrates and solves the actor (BVH), retargets onto\n"
            "every character (.glb) and writes the HTML report. Every intermediate file stays in\n"
            "DIR (docs/pipeline.md gives the layout). A second run skips every stage whose inputs\n"
            "and options are unchanged (stamps in DIR/stamps/), so after editing one input only the\n"
            "stages downstream of it run again.\n"
            "\n"
            "options:\n"
            "  -o, --output DIR   output folder (default: <project folder>/<project name>.out)\n"
            "  --force            run every stage even when up to date\n"
            "  --no-report        leave out the HTML report\n"
            "  --base DIR         resolve the project's relative paths against DIR instead of its folder\n"
            "  -q, --quiet / -v, --verbose / -h, --help\n"
            "\n"
            "example:\n"
            "  kinetag run take1.json -o take1.out\n");
}

int kt_cmd_run(int argc, char **argv)
{
    const char *out = NULL, *base = NULL;
    int force = 0, no_report = 0;
    const kt_arg_option options[] = {
        {'o', "output", KT_ARG_STRING, &out},
        {0, "force", KT_ARG_FLAG, &force},
        {0, "no-report", KT_ARG_FLAG, &no_report},
        {0, "base", KT_ARG_STRING, &base},
    };
    const kt_arg_spec spec = {"run", options, sizeof options / sizeof options[0], 1, 1, kt__run_help};
    const char *pos[2] = {NULL, NULL};
    const char **posv = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &posv, &npos);
    pos[0] = posv ? posv[0] : NULL;
    free(posv);
    if (rc >= 0)
        return rc;
    kt_project p;
    kt_status s;
    if (base) {
        char *text = NULL;
        size_t n = 0;
        s = kt_file_read_all(pos[0], &text, &n);
        if (s == KT_OK)
            s = kt_project_read_string(text, pos[0], base, &p);
        free(text);
    } else {
        s = kt_project_read(pos[0], &p);
    }
    if (s != KT_OK)
        return kt_cli_report_failure("run", s);
    char def[4096];
    if (!out) {
        const char *slash = strrchr(pos[0], '/');
        snprintf(def, sizeof def, "%.*s%s%s.out", slash ? (int)(slash - pos[0]) : 0, pos[0], slash ? "/" : "",
                 p.name);
        out = def;
    }
    kt_pipeline_options o = {force, no_report};
    kt_pipeline_result res;
    s = kt_pipeline_run(&p, out, &o, &res);
    if (s == KT_OK) {
        KT_LOG_INFO("run %s: %zu stage%s ran, %zu up to date, %.1f s; outputs in %s", p.name, res.ran,
                    res.ran == 1 ? "" : "s", res.skipped, res.seconds, out);
        for (size_t k = 0; k < res.figures.character_count; ++k)
            KT_LOG_INFO("  %s/%s.glb  (foot sliding %.1f -> %.1f mm)", out, res.figures.character_names[k],
                        res.figures.sliding_before_mm[k], res.figures.sliding_after_mm[k]);
        /* A rendered take knows its ground truth: say how close the run came to it. */
        kt_pipeline_accuracy acc;
        if (p.has_synth && kt_pipeline_accuracy_measure(out, &acc) == KT_OK)
            KT_LOG_INFO("  vs truth: tag error mean %.1f mm p95 %.1f mm; joint angles RMS %.2f deg (swing %.2f deg, "
                        "all joints %.2f deg); hands/feet %.2f cm mean %.2f cm max",
                        acc.tag_error_mm, acc.tag_error_p95_mm, acc.joint_rms_deg, acc.joint_swing_rms_deg,
                        acc.joint_all_rms_deg, acc.effector_mean_cm, acc.effector_max_cm);
    }
    kt_project_release(&p);
    return s == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("run", s);
}
