/* tests/kt_fuzz.h: what the libFuzzer harnesses (tests/<module>/fuzz_*.c) share. */
#ifndef KT_TESTS_FUZZ_H
#define KT_TESTS_FUZZ_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The harness entry point libFuzzer (or tests/fuzz_replay.c) calls. */
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The input as a NUL-terminated string for readers that take text (malloc'd, free() it;
 * NULL when out of memory). Embedded NULs stay, so a reader sees a shorter string. */
static inline char *kt_fuzz_text(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (text) {
        memcpy(text, data, size);
        text[size] = '\0';
    }
    return text;
}

#endif
