/* cli/main.c: the kinetag command: global flags and dispatch to one file per subcommand. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"

typedef struct kt_cli_command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv);
} kt_cli_command;

static const kt_cli_command kt__commands[] = {
    {"demo", "the whole pipeline on a built-in synthetic capture, with its accuracy", kt_cmd_demo},
    {"convert", "convert between motion and marker formats (.bvh .asf+.amc .trc .c3d)", kt_cmd_convert},
    {"inspect", "summarise any file kinetag reads", kt_cmd_inspect},
    {"tags", "write printable AprilTag sheets or an AprilGrid board (.svg .png)", kt_cmd_tags},
    {"calibrate", "calibrate a camera from images or a video of a chessboard or AprilGrid", kt_cmd_calibrate},
    {"solve", "solve the actor's motion from marker tracks (.trc .c3d or tracks) and a markerset", kt_cmd_solve},
    {"synth", "render a synthetic tagged capture with ground truth", kt_cmd_synth},
    {"track", "tagged videos of calibrated cameras -> marker tracks", kt_cmd_track},
    {"run", "one take through the whole pipeline (project.json)", kt_cmd_run},
    {"batch", "many takes in parallel processes, one summary table", kt_cmd_batch},
    {"retarget", "retarget BVH clips onto a glTF character (one animation per clip)", kt_cmd_retarget},
};

static void kt__print_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag [--version] [--help] COMMAND [ARGS...]\n"
            "\n"
            "kinetag turns video of a person wearing AprilTag markers into animation clips\n"
            "for a character of other proportions (glTF 2.0).\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; i < sizeof kt__commands / sizeof kt__commands[0]; ++i)
        fprintf(out, "  %-10s %s\n", kt__commands[i].name, kt__commands[i].summary);
    fprintf(out,
            "\n"
            "Every command takes --help, -q (quiet) and -v (verbose).\n"
            "Exit codes: 0 success, 1 failure, 2 usage error, 3 invalid input data.\n"
            "\n"
            "example:\n"
            "  kinetag demo -o demo-out\n");
}

int main(int argc, char **argv)
{
    /* Past a file size limit (ulimit -f) the default action of SIGXFSZ kills the process
     * mid-write with no message; ignored, write() fails with EFBIG and the atomic writer
     * reports it, naming the file, and leaves no truncated output. */
    signal(SIGXFSZ, SIG_IGN);
    if (argc < 2) {
        kt__print_help(stderr);
        return KT_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        kt__print_help(stdout);
        return KT_EXIT_OK;
    }
    if (strcmp(name, "--version") == 0) {
        printf("kinetag %s\n", KT_VERSION);
        return KT_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof kt__commands / sizeof kt__commands[0]; ++i)
        if (strcmp(name, kt__commands[i].name) == 0)
            return kt__commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "kinetag: '%s' is not a kinetag command. See 'kinetag --help'.\n", name);
    return KT_EXIT_USAGE;
}
