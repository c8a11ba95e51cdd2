/* cli/cli.h: what the kinetag subcommands share: exit codes, the command table, and the
 * common flags every command takes (-q, -v, --help). */
#ifndef KT_CLI_CLI_H
#define KT_CLI_CLI_H

#include "core/status.h"

/* Exit codes (DESIGN.md): 0 success, 2 usage error, 3 invalid input data, 1 other failure. */
enum {
    KT_EXIT_OK = 0,
    KT_EXIT_FAILURE = 1,
    KT_EXIT_USAGE = 2,
    KT_EXIT_DATA = 3
};

/* The exit code for a failed status: invalid data gives 3, everything else 1. */
int kt_cli_exit_for_status(kt_status s);

/* Prints "kinetag: error: <status text>: <detail>" through the log and returns the exit
 * code for the status. */
int kt_cli_report_failure(const char *command, kt_status s);

/* Prints "kinetag <command>: <message>" and a pointer to --help; returns KT_EXIT_USAGE. */
int kt_cli_usage_error(const char *command, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Handles a flag every command takes: -q/--quiet, -v/--verbose (repeatable).
 * Returns 1 when arg was one of them. */
int kt_cli_common_flag(const char *arg);

/* Checks, before any work, that `path` can be created: its folder exists, is a folder and
 * is writable (the write itself stays atomic, core/atomic_file.h; this only fails early
 * instead of after minutes of solving). Returns -1 when it can, else prints
 * "<command>: I/O error: cannot write '<path>': '<folder>' is not a folder" (or "does not
 * exist", "is not writable") and returns KT_EXIT_FAILURE. NULL path: -1. */
int kt_cli_check_output(const char *command, const char *path);

/* The subcommands: each gets argv[0] = its name. */
int kt_cmd_demo(int argc, char **argv);
int kt_cmd_convert(int argc, char **argv);
int kt_cmd_inspect(int argc, char **argv);
int kt_cmd_tags(int argc, char **argv);
int kt_cmd_calibrate(int argc, char **argv);
int kt_cmd_solve(int argc, char **argv);
int kt_cmd_synth(int argc, char **argv);
int kt_cmd_track(int argc, char **argv);
int kt_cmd_run(int argc, char **argv);
int kt_cmd_batch(int argc, char **argv);
int kt_cmd_retarget(int argc, char **argv);

#endif
