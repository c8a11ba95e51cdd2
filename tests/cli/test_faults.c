/* tests/cli/test_faults.c: the real binary under faults (docs/robustness.md, "Faults").
 *
 * - Killed: each long-ish command is started and SIGKILLed at fixed-seed points spread over
 *   its measured run time; afterwards its output folder may hold only complete outputs
 *   (byte-identical to an uninterrupted run), the atomic writer's hidden temporaries
 *   (".<name>.XXXXXX.tmp", core/atomic_file.h) and the video writer's
 *   (".<stem>.<pid>-<n>.tmp<ext>", capture/video.h); the next run completes and removes those.
 * - Full disk: the same commands under a file size limit (RLIMIT_FSIZE, as `ulimit -f`)
 *   smaller than their output; main ignores SIGXFSZ, so write() fails with EFBIG and the
 *   command must exit 1 naming the file, leaving no partial output and an earlier output
 *   byte-identical.
 * - Stale temporaries: an unlocked one (its writer died) is removed by the next writer of
 *   the same target, one a live process holds locked is left alone; a video temporary of a
 *   process that no longer exists is removed, one of a live process (this test) is kept, and
 *   so is every name that is not exactly the target's temporary pattern.
 * KT_TEST_QUICK (set by the sanitizer stage of scripts/run-tests.sh) runs 4 kill trials per
 * command instead of 10 and leaves out solve (its calibration takes minutes under ASan). */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "tests/cli/kt_cli_files.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

#define SHARED KT_SHARED_DATA
#define GAIT KT_SOURCE_DIR "/data/markersets/opensim_gait.json"
#define CALIB_IMAGES                                                                                                  \
    SHARED "/calib_opencv/left01.jpg " SHARED "/calib_opencv/left02.jpg " SHARED "/calib_opencv/left03.jpg " SHARED \
           "/calib_opencv/left04.jpg " SHARED "/calib_opencv/left05.jpg " SHARED "/calib_opencv/left06.jpg " SHARED \
           "/calib_opencv/left07.jpg " SHARED "/calib_opencv/left08.jpg " SHARED "/calib_opencv/left09.jpg " SHARED \
           "/calib_opencv/left11.jpg " SHARED "/calib_opencv/left12.jpg " SHARED "/calib_opencv/left13.jpg " SHARED \
           "/calib_opencv/left14.jpg"

#define KT__OUTPUTS 8

typedef struct fault_command {
    const char *name;
    const char *args;       /* @O: the output folder */
    const char *outputs[KT__OUTPUTS]; /* the files it writes in @O */
    long fsize_limit; /* bytes allowed under RLIMIT_FSIZE: less than its first output; 0: not in that test */
} fault_command;

static const fault_command kt__commands[] = {
    {"convert", "convert " SHARED "/bvh/01_01.bvh @O/o.trc", {"o.trc"}, 64 * 1024},
    {"calibrate", "calibrate --board chessboard:9x6:0.025 --report @O/r.csv -o @O/cam.json " CALIB_IMAGES,
     {"cam.json", "r.csv"}, 256},
    {"solve",
     "solve " SHARED "/opensim/subject01_walk1.trc --markerset " GAIT
     " --frame opensim --height 1.8 --calibrate 10 --save-markerset @O/m.json --report @O/r.csv -o @O/a.bvh",
     {"a.bvh", "r.csv", "m.json"}, 16 * 1024},
    /* The pipeline's commands write many files, each atomically; retarget is the stage whose
     * one output (the character with its clip) takes longest to make. */
    {"retarget", "retarget " SHARED "/bvh/131_01.bvh --character " SHARED "/gltf/CesiumMan.glb -o @O/r.glb", {"r.glb"},
     4 * 1024},
    {"tags", "tags --ids 0-5 --size 0.05 --dpi 150 -o @O/t.png", {"t.png"}, 1024},
    /* The one command here writing a video (capture/video.h's temporaries, not the atomic
     * writer's); not under the size limit: OpenCV's writer gives no errno to report. */
    {"synth", "synth builtin:walk --seconds 0.5 --size 320x240 --cameras 1 -q -o @O",
     {"cam0.avi", "cam0.json", "rig.json", "markerset.json", "truth.json", "actor.bvh"}, 0},
};
#define KT__COMMAND_COUNT (sizeof kt__commands / sizeof kt__commands[0])

/* Splits `args` (no quoting: the test's paths have no spaces), @O replaced by dir, into
 * argv after the binary. */
static char **kt__argv(const char *args, const char *dir, char *store, size_t cap)
{
    size_t n = 0, len = 0;
    for (const char *p = args; *p && len + 1 < cap; ++p) {
        if (p[0] == '@' && p[1] == 'O') {
            len += (size_t)snprintf(store + len, cap - len, "%s", dir);
            ++p;
        } else {
            store[len++] = *p;
        }
    }
    store[len] = '\0';
    static char *argv[128];
    argv[n++] = (char *)KT_KINETAG_BIN;
    for (char *tok = strtok(store, " "); tok && n + 2 < 128; tok = strtok(NULL, " "))
        argv[n++] = tok;
    argv[n] = NULL;
    return argv;
}

static double kt__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Starts the binary with stdout and stderr into `log` (NULL: /dev/null; "|": a pipe whose
 * read end goes to *pipe_fd, as a file would be cut by the size limit too) and, when
 * fsize_limit > 0, that file size limit. Returns the pid, -1 on failure. */
static pid_t kt__spawn_piped(char **argv, const char *log, long fsize_limit, int *pipe_fd)
{
    int p[2] = {-1, -1};
    if (pipe_fd && pipe(p) != 0)
        return -1;
    pid_t pid = fork();
    if (pid != 0) {
        if (pipe_fd) {
            close(p[1]);
            *pipe_fd = p[0];
        }
        return pid;
    }
    int fd = pipe_fd ? p[1] : open(log ? log : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
    }
    if (pipe_fd)
        close(p[0]);
    if (fsize_limit > 0) {
        struct rlimit rl = {(rlim_t)fsize_limit, (rlim_t)fsize_limit};
        setrlimit(RLIMIT_FSIZE, &rl);
    }
    execv(argv[0], argv);
    _exit(127);
}

static pid_t kt__spawn(char **argv, const char *log, long fsize_limit)
{
    return kt__spawn_piped(argv, log, fsize_limit, NULL);
}

/* waitpid's status as "exit N" / "signal N". */
static int kt__wait(pid_t pid, int *signaled)
{
    int st = 0;
    while (waitpid(pid, &st, 0) < 0)
        ;
    *signaled = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Digits from `p`, at least one; returns the end, NULL when there are none. */
static const char *kt__digits(const char *p)
{
    const char *q = p;
    while (*q >= '0' && *q <= '9')
        ++q;
    return q > p ? q : NULL;
}

/* 1 when `name` is a temporary of one of the outputs: the atomic writer's
 * ".<output>.XXXXXX.tmp" (returns 1) or the video writer's ".<stem>.<pid>-<n>.tmp<ext>"
 * (returns 2). */
static int kt__is_temp_of(const char *name, const char *const *outputs)
{
    for (size_t i = 0; i < KT__OUTPUTS && outputs[i]; ++i) {
        size_t n = strlen(outputs[i]);
        if (strlen(name) == n + 12 && name[0] == '.' && strncmp(name + 1, outputs[i], n) == 0 && name[n + 1] == '.' &&
            strcmp(name + n + 8, ".tmp") == 0)
            return 1;
        const char *ext = strrchr(outputs[i], '.');
        const size_t stem = ext ? (size_t)(ext - outputs[i]) : n;
        if (!ext || name[0] != '.' || strncmp(name + 1, outputs[i], stem) != 0 || name[stem + 1] != '.')
            continue;
        const char *p = kt__digits(name + stem + 2);
        if (p && *p == '-' && (p = kt__digits(p + 1)) && !strncmp(p, ".tmp", 4) && !strcmp(p + 4, ext))
            return 2;
    }
    return 0;
}

/* Checks `dir` holds only complete outputs (equal to ref/) and temporaries; counts them. */
static int kt__check_folder(const char *dir, const char *ref, const fault_command *c, size_t *complete, size_t *temps,
                            size_t *video_temps, char *why, size_t why_size)
{
    DIR *d = opendir(dir);
    if (!d)
        return snprintf(why, why_size, "%s: cannot list", dir), 0;
    struct dirent *e;
    int ok = 1;
    while (ok && (e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        const int temp = kt__is_temp_of(e->d_name, c->outputs);
        if (temp) {
            ++*temps;
            *video_temps += temp == 2;
            continue;
        }
        int known = 0;
        for (size_t i = 0; i < KT__OUTPUTS && c->outputs[i]; ++i)
            known |= !strcmp(e->d_name, c->outputs[i]);
        char a[1200], b[1200];
        snprintf(a, sizeof a, "%s/%s", dir, e->d_name);
        snprintf(b, sizeof b, "%s/%s", ref, e->d_name);
        if (!known) {
            snprintf(why, why_size, "unexpected file %s", e->d_name);
            ok = 0;
        } else if (!kt_files_same(a, b)) {
            snprintf(why, why_size, "%s is not the complete output (%zu bytes, complete: %zu)", e->d_name,
                     kt_files_size(a), kt_files_size(b));
            ok = 0;
        } else {
            ++*complete;
        }
    }
    closedir(d);
    return ok;
}

static int kt__quick(void)
{
    const char *q = getenv("KT_TEST_QUICK");
    return q && q[0] && strcmp(q, "0") != 0;
}

static uint64_t kt__rng = 0x2545F4914F6CDD1Dull;
static double kt__uniform(void)
{
    kt__rng ^= kt__rng << 13;
    kt__rng ^= kt__rng >> 7;
    kt__rng ^= kt__rng << 17;
    return (double)(kt__rng >> 11) / 9007199254740992.0;
}

KT_TEST(sigkill_leaves_complete_outputs_or_none)
{
    const char *base = kt_run_scratch("faults");
    const int quick = getenv("KT_TEST_QUICK") && getenv("KT_TEST_QUICK")[0] && strcmp(getenv("KT_TEST_QUICK"), "0");
    const int trials = quick ? 4 : 10;
    char store[8192], ref[600], out[600], log[700], why[1400];
    for (size_t ci = 0; ci < KT__COMMAND_COUNT; ++ci) {
        const fault_command *c = &kt__commands[ci];
        if (kt__quick() && !strcmp(c->name, "solve"))
            continue;
        snprintf(ref, sizeof ref, "%s/%s-ref", base, c->name);
        snprintf(out, sizeof out, "%s/%s-kill", base, c->name);
        snprintf(log, sizeof log, "%s/%s.log", base, c->name);
        mkdir(ref, 0777);
        mkdir(out, 0777);
        kt_files_clear(ref);
        kt_files_clear(out);
        int sig = 0;
        double t0 = kt__now();
        int rc = kt__wait(kt__spawn(kt__argv(c->args, ref, store, sizeof store), log, 0), &sig);
        double full = kt__now() - t0;
        KT_ASSERT_MSG(rc == 0, "%s: the uninterrupted run exited %d (signal %d), see %s", c->name, rc, sig, log);
        /* A second, warm run times the kills: the first one can take twice as long (cold file
         * cache, first loads of OpenCV's libraries), and kill points spread over it then fall
         * after the end of most runs (seen: synth 1.12 s cold, 4 of 10 kills in time). */
        t0 = kt__now();
        rc = kt__wait(kt__spawn(kt__argv(c->args, out, store, sizeof store), NULL, 0), &sig);
        full = fmin(full, kt__now() - t0);
        KT_ASSERT_MSG(rc == 0, "%s: the second uninterrupted run exited %d (signal %d)", c->name, rc, sig);
        kt_files_clear(out);
        size_t killed = 0, complete = 0, temps = 0, video_temps = 0;
        /* Run times vary several-fold on a shared machine (seen: synth timed at 1.02 s, then
         * finishing before 0.4 s in 6 of 10 trials), so a kill that comes after the end does
         * not count as a trial: the run length is taken as 0.7 of the estimate and the trial
         * is tried again, up to 4 x trials runs. */
        int tries = 0;
        for (int k = 0; k < trials && tries < 4 * trials; ++tries) {
            /* Spread over the run: trial k in [k, k+1) / trials of its length. */
            const double delay = full * ((double)k + kt__uniform()) / (double)trials;
            pid_t pid = kt__spawn(kt__argv(c->args, out, store, sizeof store), NULL, 0);
            KT_ASSERT(pid > 0);
            struct timespec ts = {(time_t)delay, (long)((delay - (double)(time_t)delay) * 1e9)};
            nanosleep(&ts, NULL);
            kill(pid, SIGKILL);
            kt__wait(pid, &sig);
            if (sig == SIGKILL)
                ++killed, ++k;
            else
                full *= 0.7;
            size_t comp = 0, tmp = 0;
            KT_ASSERT_MSG(kt__check_folder(out, ref, c, &comp, &tmp, &video_temps, why, sizeof why),
                          "%s, kill at %.3f s: %s", c->name, delay, why);
            complete += comp;
            temps += tmp;
        }
        /* The next run completes, writes the same bytes and removes the stale temporaries. */
        rc = kt__wait(kt__spawn(kt__argv(c->args, out, store, sizeof store), log, 0), &sig);
        KT_ASSERT_MSG(rc == 0, "%s: the run after the kills exited %d, see %s", c->name, rc, log);
        size_t comp = 0, tmp = 0, video_left = 0;
        KT_ASSERT_MSG(kt__check_folder(out, ref, c, &comp, &tmp, &video_left, why, sizeof why),
                      "%s after the kills: %s", c->name, why);
        size_t n_out = 0;
        while (n_out < KT__OUTPUTS && c->outputs[n_out])
            ++n_out;
        printf("%-9s run %.2f s; %d kills (%zu before it ended): %zu complete outputs and %zu temporaries (%zu video) "
               "seen after them; next run: exit 0, %zu of %zu outputs, %zu temporaries left\n",
               c->name, full, tries, killed, complete, temps, video_temps, comp, n_out, tmp);
        KT_ASSERT(comp == n_out && tmp == 0);
        KT_ASSERT(killed >= (size_t)trials / 2); /* the points fall inside the run, not after it */
    }
}

KT_TEST(file_size_limit_is_a_reported_write_failure)
{
    const char *base = kt_run_scratch("faults");
    char store[8192], out[600], path[800], listing[1024];
    static const char sentinel[] = "sentinel: an earlier good output\n";
    for (size_t ci = 0; ci < KT__COMMAND_COUNT; ++ci) {
        const fault_command *c = &kt__commands[ci];
        if ((kt__quick() && !strcmp(c->name, "solve")) || c->fsize_limit == 0)
            continue;
        snprintf(out, sizeof out, "%s/%s-full", base, c->name);
        mkdir(out, 0777);
        for (int pass = 0; pass < 2; ++pass) {
            kt_files_clear(out);
            size_t sentinels = 0;
            for (size_t i = 0; pass == 1 && i < KT__OUTPUTS && c->outputs[i]; ++i, ++sentinels) {
                snprintf(path, sizeof path, "%s/%s", out, c->outputs[i]);
                KT_ASSERT(kt_files_write(path, sentinel, sizeof sentinel - 1));
            }
            int sig = 0, fd = -1;
            pid_t pid = kt__spawn_piped(kt__argv(c->args, out, store, sizeof store), NULL, c->fsize_limit, &fd);
            KT_ASSERT(pid > 0 && fd >= 0);
            size_t size = 0;
            ssize_t got;
            while (size + 1 < sizeof kt_run_out && (got = read(fd, kt_run_out + size, sizeof kt_run_out - 1 - size)) > 0)
                size += (size_t)got;
            close(fd);
            kt_run_out[size] = '\0';
            char *text = kt_run_out;
            int rc = kt__wait(pid, &sig);
            char *last = text;
            for (char *p = text; *p; ++p)
                if (p[0] == '\n' && p[1])
                    last = p + 1;
            if (pass == 0)
                printf("%-9s limit %ld bytes: exit %d%s: %s", c->name, c->fsize_limit, rc, sig ? " (signal)" : "", last);
            const int names_file = strstr(text, c->outputs[0]) != NULL, says_why = strstr(text, "File too large") != NULL;
            KT_ASSERT_MSG(sig == 0, "%s: killed by signal %d (SIGXFSZ not ignored?)", c->name, sig);
            KT_ASSERT_MSG(rc == 1, "%s: exit %d, expected 1", c->name, rc);
            KT_ASSERT_MSG(names_file && says_why, "%s: the message names the file: %d, says why: %d", c->name,
                          names_file, says_why);
            size_t n = kt_files_list(out, listing, sizeof listing);
            KT_ASSERT_MSG(n == sentinels, "%s: the output folder holds '%s'", c->name, listing);
            for (size_t i = 0; pass == 1 && i < KT__OUTPUTS && c->outputs[i]; ++i) {
                snprintf(path, sizeof path, "%s/%s", out, c->outputs[i]);
                KT_ASSERT_MSG(kt_files_holds(path, sentinel), "%s: the earlier %s changed", c->name, c->outputs[i]);
            }
        }
    }
}

/* A temporary no process holds is a dead writer's and goes; one a live process holds
 * locked stays (that writer may still commit). */
KT_TEST(stale_temporaries_are_removed_live_ones_kept)
{
    const char *base = kt_run_scratch("faults");
    char out[600], dead[700], live[700], other[700], args[2048];
    snprintf(out, sizeof out, "%s/stale", base);
    mkdir(out, 0777);
    kt_files_clear(out);
    snprintf(dead, sizeof dead, "%s/.o.trc.dead01.tmp", out);
    snprintf(live, sizeof live, "%s/.o.trc.live01.tmp", out);
    snprintf(other, sizeof other, "%s/.p.trc.dead01.tmp", out); /* another target's: not ours to judge */
    KT_ASSERT(kt_files_write(dead, "partial", 7) && kt_files_write(other, "partial", 7));
    int fd = open(live, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    KT_ASSERT(fd >= 0);
    struct flock l;
    memset(&l, 0, sizeof l);
    l.l_type = F_WRLCK;
    l.l_whence = SEEK_SET;
    KT_ASSERT(fcntl(fd, F_SETLK, &l) == 0);
    snprintf(args, sizeof args, "convert -q %s/opensim/subject01_walk1.trc %s/o.trc", SHARED, out);
    int rc = kt_run(args);
    close(fd);
    KT_ASSERT_MSG(rc == 0, "%s", kt_run_out);
    printf("after the run: dead temporary %s, live one %s, another target's %s\n",
           kt_run_exists(dead) ? "kept" : "removed", kt_run_exists(live) ? "kept" : "removed",
           kt_run_exists(other) ? "kept" : "removed");
    KT_ASSERT(!kt_run_exists(dead));
    KT_ASSERT(kt_run_exists(live));
    KT_ASSERT(kt_run_exists(other));
    char o[800];
    snprintf(o, sizeof o, "%s/o.trc", out);
    KT_ASSERT(kt_files_size(o) > 0);
}

/* Video temporaries carry their writer's process id: one whose process no longer exists is
 * removed by the next writer of the same video; one of a live process (this test's own id),
 * another target's, another extension's and names that only resemble the pattern stay. */
KT_TEST(stale_video_temporaries_of_dead_processes_are_removed)
{
    const char *base = kt_run_scratch("faults");
    char out[600], args[1024];
    snprintf(out, sizeof out, "%.500s/stale-video", base);
    mkdir(out, 0777);
    kt_files_clear(out);
    /* A process id that existed and is gone: a child that exited and was reaped. */
    pid_t dead = fork();
    if (dead == 0)
        _exit(0);
    KT_ASSERT(dead > 0);
    int sig = 0;
    kt__wait(dead, &sig);
    KT_ASSERT(kill(dead, 0) == -1 && errno == ESRCH);
    const long me = (long)getpid();
    char names[8][96];
    snprintf(names[0], sizeof names[0], ".cam0.%ld-0.tmp.avi", (long)dead);  /* dead writer: removed */
    snprintf(names[1], sizeof names[1], ".cam0.%ld-17.tmp.avi", (long)dead); /* its second video: removed */
    snprintf(names[2], sizeof names[2], ".cam0.%ld-0.tmp.avi", me);          /* live writer: kept */
    snprintf(names[3], sizeof names[3], ".cam9.%ld-0.tmp.avi", (long)dead);  /* another target: kept */
    snprintf(names[4], sizeof names[4], ".cam0.%ld-0.tmp.mp4", (long)dead);  /* another extension: kept */
    snprintf(names[5], sizeof names[5], ".cam0.%ld-0.tmp.avi.bak", (long)dead); /* longer name: kept */
    snprintf(names[6], sizeof names[6], ".cam0.0%ld-0.tmp.avi", (long)dead); /* not as %%ld writes it: kept */
    snprintf(names[7], sizeof names[7], "cam0.%ld-0.tmp.avi", (long)dead);   /* not hidden: kept */
    const int removed[8] = {1, 1, 0, 0, 0, 0, 0, 0};
    char path[8][720];
    for (int i = 0; i < 8; ++i) {
        snprintf(path[i], sizeof path[i], "%.600s/%.96s", out, names[i]);
        KT_ASSERT(kt_files_write(path[i], "partial", 7));
    }
    snprintf(args, sizeof args, "synth builtin:walk --seconds 0.2 --size 160x120 --cameras 1 -q -o %s", out);
    int rc = kt_run(args);
    KT_ASSERT_MSG(rc == 0, "%s", kt_run_out);
    for (int i = 0; i < 8; ++i) {
        const int gone = !kt_run_exists(path[i]);
        printf("%-28s %s\n", names[i], gone ? "removed" : "kept");
        KT_ASSERT_MSG(gone == removed[i], "%s: %s, expected %s", names[i], gone ? "removed" : "kept",
                      removed[i] ? "removed" : "kept");
    }
    char video[700];
    snprintf(video, sizeof video, "%s/cam0.avi", out);
    KT_ASSERT(kt_files_size(video) > 0);
}

KT_TEST_MAIN(sigkill_leaves_complete_outputs_or_none, file_size_limit_is_a_reported_write_failure,
             stale_temporaries_are_removed_live_ones_kept, stale_video_temporaries_of_dead_processes_are_removed)
