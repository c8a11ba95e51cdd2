/* cli/args.c: the shared option parser (cli/args.h). */
#include "cli/args.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"

static const kt_arg_option *kt__find_long(const kt_arg_spec *spec, const char *name, size_t len)
{
    for (size_t i = 0; i < spec->option_count; ++i) {
        const char *l = spec->options[i].long_name;
        if (l && strlen(l) == len && strncmp(l, name, len) == 0)
            return &spec->options[i];
    }
    return NULL;
}

static const kt_arg_option *kt__find_short(const kt_arg_spec *spec, char c)
{
    for (size_t i = 0; i < spec->option_count; ++i)
        if (spec->options[i].short_name == c)
            return &spec->options[i];
    return NULL;
}

/* Stores `value` for option `o` (spelled `spelled` in messages). */
static int kt__store(const kt_arg_spec *spec, const kt_arg_option *o, const char *spelled, const char *value)
{
    char *end = NULL;
    switch (o->kind) {
    case KT_ARG_FLAG:
        *(int *)o->target = 1;
        return -1;
    case KT_ARG_STRING:
        *(const char **)o->target = value;
        return -1;
    case KT_ARG_DOUBLE: {
        errno = 0;
        double v = strtod(value, &end);
        if (end == value || *end || errno == ERANGE || !isfinite(v))
            return kt_cli_usage_error(spec->command, "%s expects a number, got '%s'", spelled, value);
        *(double *)o->target = v;
        return -1;
    }
    case KT_ARG_INT: {
        errno = 0;
        long v = strtol(value, &end, 10);
        if (end == value || *end || errno == ERANGE)
            return kt_cli_usage_error(spec->command, "%s expects a whole number, got '%s'", spelled, value);
        *(long *)o->target = v;
        return -1;
    }
    case KT_ARG_LIST: {
        kt_arg_list *list = o->target;
        if (list->count >= KT_ARG_LIST_MAX)
            return kt_cli_usage_error(spec->command, "%s given more than %d times", spelled, KT_ARG_LIST_MAX);
        list->items[list->count++] = value;
        return -1;
    }
    }
    return -1;
}

/* The parse itself, into positional[argc]. */
static int kt__args_parse(const kt_arg_spec *spec, int argc, char **argv, const char **positional,
                          size_t *positional_count)
{
    size_t npos = 0;
    int only_positional = 0;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (only_positional || a[0] != '-' || a[1] == '\0') { /* "-" alone is a positional (stdin/stdout) */
            positional[npos++] = a;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_positional = 1;
            continue;
        }
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            spec->help(stdout);
            return KT_EXIT_OK;
        }
        if (kt_cli_common_flag(a))
            continue;
        const kt_arg_option *o = NULL;
        const char *inline_value = NULL;
        if (a[1] == '-') {
            const char *name = a + 2, *eq = strchr(name, '=');
            o = kt__find_long(spec, name, eq ? (size_t)(eq - name) : strlen(name));
            inline_value = eq ? eq + 1 : NULL;
        } else if (a[2] == '\0') {
            o = kt__find_short(spec, a[1]);
        }
        if (!o)
            return kt_cli_usage_error(spec->command, "unknown argument '%s'", a);
        if (o->kind == KT_ARG_FLAG) {
            if (inline_value)
                return kt_cli_usage_error(spec->command, "%.*s takes no value", (int)(strchr(a, '=') - a), a);
            kt__store(spec, o, a, NULL);
            continue;
        }
        const char *value = inline_value;
        if (!value) {
            if (i + 1 >= argc)
                return kt_cli_usage_error(spec->command, "%s needs a value", a);
            value = argv[++i];
        }
        int rc = kt__store(spec, o, a, value);
        if (rc >= 0)
            return rc;
    }
    if (npos < spec->min_positional)
        return kt_cli_usage_error(spec->command, "expected %s%zu argument%s, got %zu",
                                  spec->max_positional > spec->min_positional ? "at least " : "",
                                  spec->min_positional, spec->min_positional == 1 ? "" : "s", npos);
    if (npos > spec->max_positional)
        return kt_cli_usage_error(spec->command, "expected %s%zu argument%s, got %zu ('%s' is one too many)",
                                  spec->max_positional > spec->min_positional ? "at most " : "",
                                  spec->max_positional, spec->max_positional == 1 ? "" : "s", npos,
                                  positional[spec->max_positional]);
    *positional_count = npos;
    return -1;
}

int kt_args_parse(const kt_arg_spec *spec, int argc, char **argv, const char ***positional,
                  size_t *positional_count)
{
    *positional = NULL;
    *positional_count = 0;
    const char **pos = calloc((size_t)(argc > 0 ? argc : 0) + 1, sizeof *pos);
    if (!pos) {
        fprintf(stderr, "kinetag %s: out of memory\n", spec->command);
        return KT_EXIT_FAILURE;
    }
    int rc = kt__args_parse(spec, argc, argv, pos, positional_count);
    if (rc >= 0) {
        free(pos);
        *positional_count = 0;
        return rc;
    }
    *positional = pos;
    return rc;
}
