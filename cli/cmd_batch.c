/* cli/cmd_batch.c: `kinetag batch`, many takes as parallel `kinetag run` processes
 * (fork + exec of this very binary, /proc/self/exe), one summary table at the end
 * (docs/batch.md). A failed take does not stop the others; the exit code is 1 when any
 * failed. --list prints the `kinetag run` line of every take, for GNU parallel or a Slurm
 * job array; --take K runs take K only. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "cli/args.h"
#include "cli/cli.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/config.h"
#include "core/log.h"
#include "core/progress.h"

#define KT__BATCH_MAX 4096
#define KT__P 4096

static void kt__batch_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag batch MANIFEST.json [-j N] [-o DIR] [--list | --take K]\n"
            "\n"
            "Runs every take of MANIFEST (docs/batch.md) as its own `kinetag run` process, N at a\n"
            "time, each into DIR/<take>/ with its log in DIR/<take>.log, and prints one table:\n"
            "take, status, time, frames, marker RMS and foot sliding per character. Failed takes\n"
            "do not stop the others; the exit code is 1 when any take failed.\n"
            "\n"
            "MANIFEST: {\"takes\": [\"take1.json\", {\"name\": \"walk2\", \"project\": {...inline project...}}]}\n"
            "(paths relative to the manifest's folder; inline projects are written to\n"
            "DIR/<take>.project.json).\n"
            "\n"
            "options:\n"
            "  -j, --jobs N   takes at a time (default 1)\n"
            "  -o, --output DIR  output folder (default: <manifest folder>/batch.out)\n"
            "  --list         print one `kinetag run` command line per take and exit\n"
            "  --take K       run take K only (1-based, e.g. $SLURM_ARRAY_TASK_ID)\n"
            "  --force        passed on to every run\n"
            "  -q, --quiet / -v, --verbose / -h, --help\n"
            "\n"
            "examples:\n"
            "  kinetag batch takes.json -j 2 -o out\n"
            "  kinetag batch takes.json -o out --list | parallel -j 4\n");
}

typedef struct kt__take {
    char name[KT_PROJECT_NAME_MAX];
    char project[KT__P]; /* file to run */
    int inline_project;
    char out[KT__P], log[KT__P];
    pid_t pid;
    int status; /* -1: not run, 0 ok, else the exit code */
    double t0, seconds;
} kt__take;

static kt_status kt__load(const char *manifest, const char *out, kt__take *takes, size_t *count, char *base)
{
    kt_config *cfg = NULL;
    kt_status s = kt_config_load(manifest, &cfg);
    if (s != KT_OK)
        return s;
    const json_t *root = kt_config_root(cfg), *arr = NULL;
    static const char *const keys[] = {"takes"};
    if (!json_is_object(root))
        s = kt_config_fail_value(cfg, root, KT_ERR_PARSE, "expected an object with \"takes\"");
    if (s == KT_OK)
        s = kt_config_check_keys(cfg, root, keys, 1);
    if (s == KT_OK)
        s = kt_config_get_array(cfg, root, "takes", &arr);
    size_t n = s == KT_OK ? json_array_size(arr) : 0;
    if (s == KT_OK && (n == 0 || n > KT__BATCH_MAX))
        s = kt_config_fail_key(cfg, root, "takes", KT_ERR_PARSE, "expected 1 to %d takes, got %zu", KT__BATCH_MAX, n);
    for (size_t i = 0; s == KT_OK && i < n; ++i) {
        kt__take *t = &takes[i];
        memset(t, 0, sizeof *t);
        t->status = -1;
        const json_t *e = json_array_get(arr, i);
        const char *path = NULL, *name = NULL;
        const json_t *inl = NULL;
        if (json_is_string(e)) {
            path = json_string_value(e);
        } else if (json_is_object(e)) {
            static const char *const tk[] = {"name", "project"};
            s = kt_config_check_keys(cfg, e, tk, 2);
            if (s == KT_OK)
                s = kt_config_get_string_or(cfg, e, "name", NULL, &name);
            const json_t *pv = json_object_get(e, "project");
            if (s == KT_OK && json_is_string(pv))
                path = json_string_value(pv);
            else if (s == KT_OK && json_is_object(pv))
                inl = pv;
            else if (s == KT_OK)
                s = kt_config_fail_element(cfg, arr, i, KT_ERR_PARSE,
                                           "expected \"project\": a project file or an inline project object");
        } else {
            s = kt_config_fail_element(cfg, arr, i, KT_ERR_PARSE, "expected a project file or {\"project\": ...}");
        }
        if (s != KT_OK)
            break;
        if (!name && path) { /* the file's stem */
            const char *b = strrchr(path, '/');
            b = b ? b + 1 : path;
            const char *dot = strrchr(b, '.');
            snprintf(t->name, sizeof t->name, "%.*s", (int)(dot ? (size_t)(dot - b) : strlen(b)) % KT_PROJECT_NAME_MAX,
                     b);
        } else if (name) {
            snprintf(t->name, sizeof t->name, "%s", name);
        }
        if (!t->name[0] || strchr(t->name, '/'))
            snprintf(t->name, sizeof t->name, "take%zu", i + 1);
        for (size_t j = 0; j < i; ++j)
            if (strcmp(takes[j].name, t->name) == 0)
                snprintf(t->name, sizeof t->name, "take%zu", i + 1);
        snprintf(t->out, sizeof t->out, "%.3900s/%s", out, t->name);
        snprintf(t->log, sizeof t->log, "%.3900s/%s.log", out, t->name);
        if (path) {
            if (path[0] == '/')
                snprintf(t->project, sizeof t->project, "%s", path);
            else
                snprintf(t->project, sizeof t->project, "%.2000s/%.2000s", base, path);
        } else {
            if (snprintf(t->project, sizeof t->project, "%.3900s/%s.project.json", out, t->name) >= KT__P)
                s = kt_fail(KT_ERR_INVALID_ARG, "batch: output folder path too long");
            t->inline_project = 1;
            char *text = json_dumps(inl, JSON_INDENT(1));
            if (!text)
                s = kt_fail(KT_ERR_OUT_OF_MEMORY, "batch: out of memory");
            else
                s = kt_file_write_atomic(t->project, text, strlen(text));
            free(text);
        }
    }
    kt_config_destroy(cfg);
    if (s == KT_OK)
        *count = n;
    return s;
}

/* Shell-quotes s for --list ('...' with embedded quotes closed and escaped). */
static void kt__quote(const char *s, FILE *f)
{
    fputc('\'', f);
    for (; *s; ++s) {
        if (*s == '\'')
            fputs("'\\''", f);
        else
            fputc(*s, f);
    }
    fputc('\'', f);
}

static void kt__print_run(const kt__take *t, const char *base, int force)
{
    fputs("kinetag run ", stdout);
    kt__quote(t->project, stdout);
    fputs(" -o ", stdout);
    kt__quote(t->out, stdout);
    if (t->inline_project) {
        fputs(" --base ", stdout);
        kt__quote(base, stdout);
    }
    fputs(force ? " --force -q\n" : " -q\n", stdout);
}

static pid_t kt__spawn(kt__take *t, const char *base, int force)
{
    fflush(NULL);
    pid_t pid = fork();
    if (pid != 0)
        return pid;
    int fd = open(t->log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
    }
    char *args[10];
    int n = 0;
    args[n++] = (char *)"kinetag";
    args[n++] = (char *)"run";
    args[n++] = t->project;
    args[n++] = (char *)"-o";
    args[n++] = t->out;
    if (t->inline_project) {
        args[n++] = (char *)"--base";
        args[n++] = (char *)base;
    }
    if (force)
        args[n++] = (char *)"--force";
    args[n] = NULL;
    execv("/proc/self/exe", args);
    fprintf(stderr, "kinetag batch: cannot exec /proc/self/exe: %s\n", strerror(errno));
    _exit(KT_EXIT_FAILURE);
}

static void kt__row(const kt__take *t)
{
    char path[KT__P + 16];
    snprintf(path, sizeof path, "%s/summary.json", t->out);
    json_t *sj = t->status == 0 ? json_load_file(path, 0, NULL) : NULL;
    const char *status = t->status == 0 ? "ok" : t->status < 0 ? "not run" : "FAILED";
    printf("%-20s %-8s %7.1f", t->name, status, t->seconds);
    if (sj) {
        printf(" %6lld %8.1f", (long long)json_integer_value(json_object_get(sj, "frames")),
               json_number_value(json_object_get(sj, "marker_rms_mm")));
        const json_t *ch = json_object_get(sj, "characters");
        for (size_t k = 0; k < json_array_size(ch); ++k) {
            const json_t *c = json_array_get(ch, k);
            printf("  %s %.1f->%.1f", json_string_value(json_object_get(c, "name")),
                   json_number_value(json_object_get(c, "sliding_before_mm")),
                   json_number_value(json_object_get(c, "sliding_after_mm")));
        }
    } else if (t->status > 0) {
        printf("  exit %d, see %s", t->status, t->log);
    }
    printf("\n");
    json_decref(sj);
}

int kt_cmd_batch(int argc, char **argv)
{
    const char *out = NULL;
    long jobs = 1, take = 0;
    int list = 0, force = 0;
    const kt_arg_option options[] = {
        {'j', "jobs", KT_ARG_INT, &jobs}, {'o', "output", KT_ARG_STRING, &out}, {0, "list", KT_ARG_FLAG, &list},
        {0, "take", KT_ARG_INT, &take},   {0, "force", KT_ARG_FLAG, &force},
    };
    const kt_arg_spec spec = {"batch", options, sizeof options / sizeof options[0], 1, 1, kt__batch_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    const char *manifest = pos ? pos[0] : NULL;
    free(pos);
    if (rc >= 0)
        return rc;
    if (jobs < 1 || jobs > 256)
        return kt_cli_usage_error("batch", "-j %ld: expected 1..256", jobs);
    if (list && take)
        return kt_cli_usage_error("batch", "give --list or --take, not both");
    char base[KT__P], def[KT__P + 16];
    const char *slash = strrchr(manifest, '/');
    snprintf(base, sizeof base, "%.*s", slash ? (int)(slash - manifest) : 1, slash ? manifest : ".");
    if (!out) {
        snprintf(def, sizeof def, "%s/batch.out", base);
        out = def;
    }
    kt__take *takes = calloc(KT__BATCH_MAX, sizeof *takes);
    if (!takes)
        return KT_EXIT_FAILURE;
    size_t n = 0;
    kt_status s = kt_pipeline_mkdirs(out);
    if (s == KT_OK)
        s = kt__load(manifest, out, takes, &n, base);
    if (s != KT_OK) {
        free(takes);
        return kt_cli_report_failure("batch", s);
    }
    if (take < 0 || (size_t)take > n) {
        free(takes);
        return kt_cli_usage_error("batch", "--take %ld: the manifest has takes 1..%zu", take, n);
    }
    if (list) {
        for (size_t i = 0; i < n; ++i)
            kt__print_run(&takes[i], base, force);
        free(takes);
        return KT_EXIT_OK;
    }
    size_t first = take ? (size_t)take - 1 : 0, last = take ? (size_t)take : n;
    size_t next = first, running = 0, done = 0, failed = 0;
    double t0 = kt_clock_seconds();
    kt_progress bar;
    kt_progress_begin(&bar, "takes", last - first);
    while (done < last - first) {
        while (running < (size_t)jobs && next < last) {
            kt__take *t = &takes[next++];
            t->t0 = kt_clock_seconds();
            t->pid = kt__spawn(t, base, force);
            if (t->pid < 0) {
                t->status = KT_EXIT_FAILURE;
                ++done;
                ++failed;
                KT_LOG_ERROR("batch: %s: cannot fork: %s", t->name, strerror(errno));
                continue;
            }
            KT_LOG_DEBUG("batch: started %s (pid %ld)", t->name, (long)t->pid);
            ++running;
        }
        if (running == 0)
            break;
        int ws = 0;
        pid_t pid = waitpid(-1, &ws, 0);
        if (pid < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        for (size_t i = first; i < last; ++i) {
            kt__take *t = &takes[i];
            if (t->pid != pid || t->status >= 0)
                continue;
            t->seconds = kt_clock_seconds() - t->t0;
            t->status = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + (WIFSIGNALED(ws) ? WTERMSIG(ws) : 0);
            --running;
            ++done;
            if (t->status != 0) {
                ++failed;
                KT_LOG_WARN("batch: %s failed (exit %d), log in %s", t->name, t->status, t->log);
            }
            kt_progress_update(&bar, done);
        }
    }
    kt_progress_end(&bar);
    printf("%-20s %-8s %7s %6s %8s  %s\n", "take", "status", "time s", "frames", "RMS mm",
           "foot sliding before->after mm per character");
    for (size_t i = first; i < last; ++i)
        kt__row(&takes[i]);
    printf("%zu take%s, %zu failed, %.1f s with -j %ld; outputs in %s\n", last - first, last - first == 1 ? "" : "s",
           failed, kt_clock_seconds() - t0, jobs, out);
    free(takes);
    return failed ? KT_EXIT_FAILURE : KT_EXIT_OK;
}
