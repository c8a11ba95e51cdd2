#include "core/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static _Thread_local char kt__detail[KT_STATUS_DETAIL_MAX];

const char *kt_status_str(kt_status s)
{
    switch (s) {
#define KT__STATUS_STR(name, msg) \
    case KT_##name:               \
        return msg;
        KT_STATUS_MAP(KT__STATUS_STR)
#undef KT__STATUS_STR
    default:
        return "unknown status";
    }
}

const char *kt_status_name(kt_status s)
{
    switch (s) {
#define KT__STATUS_NAME(name, msg) \
    case KT_##name:                \
        return "KT_" #name;
        KT_STATUS_MAP(KT__STATUS_NAME)
#undef KT__STATUS_NAME
    default:
        return "KT_UNKNOWN";
    }
}

kt_status kt_fail(kt_status s, const char *fmt, ...)
{
    /* Through a copy: callers often wrap the previous detail ("%s", kt_status_detail()),
     * and formatting into the buffer being read is undefined (it printed garbage). */
    char buf[KT_STATUS_DETAIL_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    memcpy(kt__detail, buf, sizeof buf);
    return s;
}

const char *kt_status_detail(void) { return kt__detail; }

void kt_status_clear(void) { kt__detail[0] = '\0'; }
