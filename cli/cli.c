#include "cli/cli.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/log.h"

int kt_cli_exit_for_status(kt_status s)
{
    switch (s) {
    case KT_OK:
        return KT_EXIT_OK;
    case KT_ERR_INVALID_ARG:
    case KT_ERR_PARSE:
    case KT_ERR_DEGENERATE:
        return KT_EXIT_DATA;
    default:
        return KT_EXIT_FAILURE;
    }
}

int kt_cli_report_failure(const char *command, kt_status s)
{
    const char *detail = kt_status_detail();
    if (detail[0])
        KT_LOG_ERROR("%s: %s: %s", command, kt_status_str(s), detail);
    else
        KT_LOG_ERROR("%s: %s", command, kt_status_str(s));
    return kt_cli_exit_for_status(s);
}

int kt_cli_usage_error(const char *command, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "kinetag %s: %s\nTry 'kinetag %s --help'.\n", command, msg, command);
    return KT_EXIT_USAGE;
}

int kt_cli_common_flag(const char *arg)
{
    if (strcmp(arg, "-q") == 0 || strcmp(arg, "--quiet") == 0) {
        kt_log_set_level(KT_LOG_ERROR);
        return 1;
    }
    if (strcmp(arg, "-v") == 0 || strcmp(arg, "--verbose") == 0) {
        kt_log_level level = kt_log_get_level();
        if (level < KT_LOG_TRACE)
            kt_log_set_level((kt_log_level)(level + 1));
        return 1;
    }
    return 0;
}

int kt_cli_check_output(const char *command, const char *path)
{
    if (!path)
        return -1;
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else if (slash == path)
        snprintf(dir, sizeof dir, "/");
    else
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
    struct stat sb;
    const char *why = NULL;
    if (stat(dir, &sb) != 0)
        why = errno == ENOTDIR ? "is not a folder (a part of it is a file)" : "does not exist";
    else if (!S_ISDIR(sb.st_mode))
        why = "is not a folder";
    else if (access(dir, W_OK | X_OK) != 0)
        why = "is not writable";
    else if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
        return kt_cli_report_failure(command, kt_fail(KT_ERR_IO, "cannot write '%s': it is a folder, expected a file",
                                                      path));
    if (!why)
        return -1;
    return kt_cli_report_failure(command, kt_fail(KT_ERR_IO, "cannot write '%s': '%s' %s", path, dir, why));
}
