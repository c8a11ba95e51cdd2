/* cli/args.h: the option parser every subcommand uses, so all of them accept the same forms
 * (-o DIR, --output DIR, --output=DIR, -q, -v, --help, "--" ending options) and fail alike:
 * an unknown option, a missing or malformed value, or a wrong number of arguments is a usage
 * error (exit 2) naming the argument and pointing at --help. */
#ifndef KT_CLI_ARGS_H
#define KT_CLI_ARGS_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kt_arg_kind {
    KT_ARG_FLAG = 0, /* target int*: set to 1 */
    KT_ARG_STRING,   /* target const char **: the value (borrowed from argv) */
    KT_ARG_DOUBLE,   /* target double*: a finite number */
    KT_ARG_INT,      /* target long*: a whole number */
    KT_ARG_LIST      /* target kt_arg_list*: every occurrence appended */
} kt_arg_kind;

/* Values of an option that may be given several times (--camera A --camera B). */
#define KT_ARG_LIST_MAX 64
typedef struct kt_arg_list {
    const char *items[KT_ARG_LIST_MAX];
    size_t count;
} kt_arg_list;

typedef struct kt_arg_option {
    char short_name;       /* 'o' for -o; 0 for none */
    const char *long_name; /* "output" for --output; NULL for none */
    kt_arg_kind kind;
    void *target;
} kt_arg_option;

/* What a command declares: its options, how many positional arguments it takes, and its
 * help text printer. */
typedef struct kt_arg_spec {
    const char *command; /* "convert" */
    const kt_arg_option *options;
    size_t option_count;
    size_t min_positional, max_positional;
    void (*help)(FILE *out);
} kt_arg_spec;

/* Parses argv[1..argc) (argv[0] is the command's name). -h/--help prints the help to stdout;
 * -q/--quiet and -v/--verbose set the log level (cli/cli.h). Returns -1 when the command
 * should go on: then *positional is a malloc'd array of the positional arguments (borrowed
 * from argv; *positional_count of them, NULL-terminated) that the caller frees. Else it
 * returns the exit code to return now, *positional NULL: KT_EXIT_OK after --help,
 * KT_EXIT_USAGE after a usage error (already printed), KT_EXIT_FAILURE out of memory. */
int kt_args_parse(const kt_arg_spec *spec, int argc, char **argv, const char ***positional,
                  size_t *positional_count);

#ifdef __cplusplus
}
#endif

#endif
