/* bench/load_batch.c: `kinetag batch` under load (bench/load_batch.h). */
#include "bench/load_batch.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/config.h"
#include "datasets/bvh.h"
#include "datasets/gltf_read.h"
#include "datasets/trc.h"
#include "solver/motion.h"

#define KT__MAX_PROCS 8192

static double kt__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The manifest: N inline takes, walk and wave alternating, seed k, so no two takes are the
 * same work and none shares a file with another. 960x720 with large tags and full-resolution
 * quads is the smallest capture whose actor solve is meaningful (about 50 % of tag-frames
 * tracked, marker RMS under 20 mm; measured while choosing); one tracker thread per take, so
 * -j is the only parallelism. */
static int kt__write_manifest(const char *path, size_t takes, double seconds)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return 0;
    const int frames = (int)floor(seconds * 30.0) + 1, window = frames < 20 ? frames : 20;
    fprintf(f, "{\"takes\": [\n");
    for (size_t k = 1; k <= takes; ++k)
        fprintf(f,
                "  {\"name\": \"take%zu\", \"project\": {\"name\": \"take%zu\", \"synth\": {\"motion\": \"builtin:%s\", "
                "\"seconds\": %.3f, \"fps\": 30, \"cameras\": 2, \"width\": 960, \"height\": 720, \"seed\": %zu, "
                "\"large_tags\": true}, \"track\": {\"threads\": 1, \"quad_decimate\": 1}, \"actor\": "
                "{\"window_frames\": %d}, \"characters\": [\"builtin:tall\"], \"report\": false}}%s\n",
                k, k, k % 2 ? "walk" : "wave", seconds, k, window, k < takes ? "," : "");
    fprintf(f, "]}\n");
    return fclose(f) == 0;
}

typedef struct kt__proc {
    int pid, ppid;
} kt__proc;

/* Proportional set size of one process, KiB (0 when unreadable: it ended, or no smaps_rollup).
 * PSS splits shared pages between their users, so the tree's sum is its real footprint; the
 * sum of RSS would count the shared libraries once per process. */
static double kt__pss_kib(int pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/smaps_rollup", pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return 0.0;
    double kib = 0.0;
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "Pss:", 4)) {
            kib = atof(line + 4);
            break;
        }
    fclose(f);
    return kib;
}

/* The summed PSS of every descendant of `root` (not root itself), MiB. */
static double kt__tree_pss_mib(int root, kt__proc *procs)
{
    DIR *d = opendir("/proc");
    if (!d)
        return 0.0;
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < KT__MAX_PROCS) {
        if (e->d_name[0] < '1' || e->d_name[0] > '9')
            continue;
        char path[300], buf[512];
        snprintf(path, sizeof path, "/proc/%s/stat", e->d_name);
        FILE *f = fopen(path, "r");
        if (!f)
            continue;
        size_t got = fread(buf, 1, sizeof buf - 1, f);
        fclose(f);
        buf[got] = '\0';
        /* "pid (comm) state ppid ...": comm may hold spaces and parentheses, so the fields
         * after it are found from its last ')'. */
        const char *close = strrchr(buf, ')');
        char state;
        int ppid;
        if (close && sscanf(close + 1, " %c %d", &state, &ppid) == 2) {
            procs[n].pid = atoi(e->d_name);
            procs[n].ppid = ppid;
            ++n;
        }
    }
    closedir(d);
    double kib = 0.0;
    for (size_t i = 0; i < n; ++i) {
        int p = procs[i].ppid, depth = 0;
        while (p > 1 && p != root && depth++ < 32) {
            size_t j = 0;
            while (j < n && procs[j].pid != p)
                ++j;
            p = j < n ? procs[j].ppid : 0;
        }
        if (p == root)
            kib += kt__pss_kib(procs[i].pid);
    }
    return kib / 1024.0;
}

/* Each take's own wall time, from the "run takeK: ... up to date, X s; outputs in ..." line
 * of its log. */
static double kt__take_seconds(const char *log, const char *name)
{
    FILE *f = fopen(log, "r");
    if (!f)
        return -1.0;
    char line[2048], want[96];
    snprintf(want, sizeof want, "run %s: ", name);
    double s = -1.0;
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, want, strlen(want)) != 0)
            continue;
        char *end = strstr(line, " s; outputs");
        if (!end)
            continue;
        *end = '\0';
        const char *num = strrchr(line, ' ');
        s = num ? atof(num + 1) : -1.0;
    }
    fclose(f);
    return s;
}

/* 1 when the batch's table has the row "takeK ... ok". */
static int kt__row_ok(const char *table, const char *name)
{
    FILE *f = fopen(table, "r");
    if (!f)
        return 0;
    char line[2048], first[96], status[32];
    int ok = 0;
    while (!ok && fgets(line, sizeof line, f))
        ok = sscanf(line, "%95s %31s", first, status) == 2 && !strcmp(first, name) && !strcmp(status, "ok");
    fclose(f);
    return ok;
}

/* Reads one take's outputs back: summary.json (frames, every stage ran), the actor BVH, the
 * tracks TRC and the animated character, whose frame counts and clip length must agree. */
static int kt__take_valid(const char *take_dir, const char *name)
{
    char path[1200];
    kt_config *cfg = NULL;
    snprintf(path, sizeof path, "%s/summary.json", take_dir);
    if (kt_config_load(path, &cfg) != KT_OK) {
        printf("  %s: %s\n", name, kt_status_detail());
        return 0;
    }
    const json_t *root = kt_config_root(cfg);
    int64_t frames = 0;
    double rate = 0.0;
    int ok = kt_config_get_int(cfg, root, "frames", 2, 1000000, &frames) == KT_OK &&
             kt_config_get_number(cfg, root, "frame_rate", &rate) == KT_OK && rate > 0.0;
    const json_t *stages = json_object_get(root, "stages");
    size_t ran = 0;
    for (size_t i = 0; ok && json_is_array(stages) && i < json_array_size(stages); ++i) {
        const char *state = json_string_value(json_object_get(json_array_get(stages, i), "state"));
        ran += state && !strcmp(state, "ran");
    }
    if (!ok || ran != 4) {
        printf("  %s: %s: frames %lld, frame rate %g, %zu of 4 stages ran\n", name, path, (long long)frames, rate, ran);
        kt_config_destroy(cfg);
        return 0;
    }
    kt_config_destroy(cfg);

    kt_motion *actor = NULL;
    snprintf(path, sizeof path, "%s/actor.bvh", take_dir);
    if (kt_bvh_read(path, NULL, &actor) != KT_OK) {
        printf("  %s: %s\n", name, kt_status_detail());
        return 0;
    }
    int finite = 1;
    for (size_t i = 0; i < actor->frame_count * actor->skel->param_count; ++i)
        finite &= isfinite(actor->poses[i]) != 0;
    const size_t actor_frames = actor->frame_count;
    kt_motion_destroy(actor);
    if (actor_frames != (size_t)frames || !finite) {
        printf("  %s: %s: %zu frames (summary: %lld), %s\n", name, path, actor_frames, (long long)frames,
               finite ? "finite" : "not finite");
        return 0;
    }

    kt_marker_tracks *tracks = NULL;
    snprintf(path, sizeof path, "%s/tracks.trc", take_dir);
    if (kt_trc_read(path, &tracks, NULL) != KT_OK) {
        printf("  %s: %s\n", name, kt_status_detail());
        return 0;
    }
    const size_t track_frames = tracks->frame_count, markers = tracks->marker_count;
    kt_marker_tracks_destroy(tracks);
    if (track_frames != (size_t)frames || markers == 0) {
        printf("  %s: %s: %zu frames x %zu markers (summary: %lld frames)\n", name, path, track_frames, markers,
               (long long)frames);
        return 0;
    }

    kt_gltf_character *ch = NULL;
    snprintf(path, sizeof path, "%s/tall.glb", take_dir);
    if (kt_gltf_read(path, NULL, &ch) != KT_OK) {
        printf("  %s: %s\n", name, kt_status_detail());
        return 0;
    }
    const double want = (double)(frames - 1) / rate;
    const int clip_ok = ch->animation_count == 1 && ch->joint_count > 0 && fabs(ch->animations[0].duration - want) < 1e-3;
    if (!clip_ok)
        printf("  %s: %s: %zu animations, %zu joints, clip %.4f s (expected %.4f s)\n", name, path, ch->animation_count,
               ch->joint_count, ch->animation_count ? ch->animations[0].duration : 0.0, want);
    kt_gltf_character_destroy(ch);
    return clip_ok;
}

/* What the intermediate process reports back through the pipe. */
typedef struct kt__child_report {
    int status;      /* waitpid status of `kinetag batch` */
    long maxrss_kib; /* RUSAGE_CHILDREN of the intermediate: the batch and all it waited for */
} kt__child_report;

int kt_load_batch(const char *kinetag, const char *dir, size_t takes, double take_seconds, int jobs,
                  kt_load_batch_run *out)
{
    memset(out, 0, sizeof *out);
    out->jobs = jobs;
    out->exit_code = -1;
    char manifest[1024], outdir[1024], table[1100], jobs_text[16];
    snprintf(manifest, sizeof manifest, "%s/batch.json", dir);
    snprintf(outdir, sizeof outdir, "%s/batch-j%d", dir, jobs);
    snprintf(table, sizeof table, "%s.txt", outdir);
    snprintf(jobs_text, sizeof jobs_text, "%d", jobs);
    if (takes < 1 || takes > 64 || !(take_seconds > 0.0) || !kt__write_manifest(manifest, takes, take_seconds)) {
        printf("load: cannot write the batch manifest %s (%zu takes of %.2f s)\n", manifest, takes, take_seconds);
        return 0;
    }
    kt__proc *procs = malloc(KT__MAX_PROCS * sizeof *procs);
    int fds[2];
    if (!procs || pipe(fds) != 0) {
        free(procs);
        printf("load: cannot start the batch: %s\n", strerror(errno));
        return 0;
    }
    /* An intermediate process runs the batch, so its RUSAGE_CHILDREN covers this batch
     * tree only (not the convert jobs or the other -j run, whose maxima would mix in). Only
     * async-signal-safe calls after fork: the bench may have threads left by OpenCV. */
    const double t0 = kt__now();
    const pid_t mid = fork();
    if (mid == 0) {
        close(fds[0]);
        kt__child_report r = {-1, 0};
        pid_t b = fork();
        if (b == 0) {
            int fd = open(table, O_WRONLY | O_CREAT | O_TRUNC, 0666);
            if (fd >= 0) {
                dup2(fd, 1);
                dup2(fd, 2);
                close(fd);
            }
            execl(kinetag, kinetag, "batch", manifest, "-j", jobs_text, "-o", outdir, "--force", (char *)NULL);
            _exit(127);
        }
        if (b > 0)
            while (waitpid(b, &r.status, 0) < 0 && errno == EINTR)
                ;
        struct rusage ru;
        if (getrusage(RUSAGE_CHILDREN, &ru) == 0)
            r.maxrss_kib = ru.ru_maxrss; /* Linux: kilobytes */
        ssize_t w = write(fds[1], &r, sizeof r);
        _exit(w == (ssize_t)sizeof r ? 0 : 1);
    }
    close(fds[1]);
    if (mid < 0) {
        close(fds[0]);
        free(procs);
        printf("load: cannot fork: %s\n", strerror(errno));
        return 0;
    }
    int st = 0;
    for (;;) {
        const double pss = kt__tree_pss_mib((int)mid, procs);
        if (pss > out->tree_pss_mib)
            out->tree_pss_mib = pss;
        pid_t w = waitpid(mid, &st, WNOHANG);
        if (w == mid || (w < 0 && errno != EINTR))
            break;
        struct timespec ts = {0, 50 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    out->wall = kt__now() - t0;
    free(procs);
    kt__child_report r = {-1, 0};
    const int got = read(fds[0], &r, sizeof r) == (ssize_t)sizeof r;
    close(fds[0]);
    if (got && WIFEXITED(r.status))
        out->exit_code = WEXITSTATUS(r.status);
    out->maxrss_mib = (double)r.maxrss_kib / 1024.0;

    size_t timed = 0;
    out->take_min = INFINITY;
    for (size_t k = 1; k <= takes; ++k) {
        char name[32], take_dir[1100], log[1100];
        snprintf(name, sizeof name, "take%zu", k);
        snprintf(take_dir, sizeof take_dir, "%s/%s", outdir, name);
        snprintf(log, sizeof log, "%s/%s.log", outdir, name);
        const int row = kt__row_ok(table, name);
        if (!row)
            printf("  %s: no 'ok' row in %s (log %s)\n", name, table, log);
        if (row && kt__take_valid(take_dir, name))
            ++out->completed;
        const double s = kt__take_seconds(log, name);
        if (s >= 0.0) {
            out->take_min = s < out->take_min ? s : out->take_min;
            out->take_max = s > out->take_max ? s : out->take_max;
            out->take_mean += s;
            ++timed;
        }
    }
    out->take_mean = timed ? out->take_mean / (double)timed : 0.0;
    if (!timed)
        out->take_min = 0.0;
    printf("batch -j %d: %zu takes of %.2f s video, exit %d, %zu of %zu completed with valid outputs in %.1f s "
           "(%.2f takes/min); each take %.1f/%.1f/%.1f s (min/mean/max); memory: largest process %.1f MiB "
           "(RUSAGE_CHILDREN), whole tree %.1f MiB (PSS, sampled)\n",
           jobs, takes, take_seconds, out->exit_code, out->completed, takes, out->wall,
           60.0 * (double)takes / out->wall, out->take_min, out->take_mean, out->take_max, out->maxrss_mib,
           out->tree_pss_mib);
    fflush(stdout);
    return 1;
}
