/* bench/load_batch.h: the batch part of bench_load (bench/load.c, docs/robustness.md "Load").
 *
 * N takes of real work through `kinetag batch`: each an inline project that renders the
 * built-in walk or wave (its own seed) with 2 cameras at 960x720 and large tags, tracks,
 * calibrates and solves the actor and retargets it onto builtin:tall. The same N takes run
 * with -j N and then with -j 1 (the peer, same run, fresh output folders, --force), and
 * every take's outputs are read back with the library readers. */
#ifndef KT_BENCH_LOAD_BATCH_H
#define KT_BENCH_LOAD_BATCH_H

#include <stddef.h>

typedef struct kt_load_batch_run {
    int jobs;             /* the -j given */
    int exit_code;        /* of `kinetag batch` (-1: did not exit) */
    size_t completed;     /* takes whose row says ok and whose outputs read back valid */
    double wall;          /* s */
    double take_min, take_mean, take_max; /* each take's own wall time from its log, s */
    double maxrss_mib;    /* getrusage(RUSAGE_CHILDREN).ru_maxrss of the batch tree: its largest process */
    double tree_pss_mib;  /* peak of the tree's summed PSS, sampled every 50 ms (0: unavailable) */
} kt_load_batch_run;

/* Runs the N takes (1..64) of `take_seconds` each with -j jobs into dir/batch-j<jobs>/.
 * Prints one line per problem found (naming the take and the file) and a summary line.
 * Returns 0 when the batch could not be started (the reason printed), else 1. */
int kt_load_batch(const char *kinetag, const char *dir, size_t takes, double take_seconds, int jobs,
                  kt_load_batch_run *out);

#endif
