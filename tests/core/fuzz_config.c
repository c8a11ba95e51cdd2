/* tests/core/fuzz_config.c: libFuzzer harness for the configuration loader (jansson parse +
 * position index + getters over whatever tree comes out); tests/CMakeLists.txt builds it
 * with -fsanitize=fuzzer under clang, and with tests/fuzz_replay.c everywhere. Seeds: the
 * JSON files in tests/fuzz_seeds/json.
 * KT_FUZZ_SEED_DIRS: json
 * KT_FUZZ_MAX_LEN: 4096
 */
#include "core/config.h"
#include "tests/kt_fuzz.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Visits every member and element through the public getters and locators. */
static void walk(const kt_config *cfg, const json_t *v, int depth)
{
    kt_config_location loc;
    if (depth > 64)
        return;
    if (json_is_object(v)) {
        const char *key;
        json_t *child;
        double d;
        int64_t i;
        bool b;
        const char *s;
        const json_t *o;
        static const char *const allowed[] = {"a", "b", "id"};
        kt_config_check_keys(cfg, v, allowed, 3);
        kt_config_locate_value(cfg, v, &loc);
        json_object_foreach((json_t *)v, key, child) {
            if (kt_config_locate_key(cfg, v, key, &loc) != KT_OK)
                abort(); /* every member of a loaded file must be indexed */
            kt_config_get_number(cfg, v, key, &d);
            kt_config_get_int(cfg, v, key, -10, 10, &i);
            kt_config_get_bool_or(cfg, v, key, false, &b);
            kt_config_get_string(cfg, v, key, &s);
            kt_config_get_object(cfg, v, key, &o);
            walk(cfg, child, depth + 1);
        }
        kt_config_get_int(cfg, v, "missing", 0, 1, &i);
    } else if (json_is_array(v)) {
        for (size_t k = 0; k < json_array_size(v); ++k) {
            const json_t *o;
            if (kt_config_locate_element(cfg, v, k, &loc) != KT_OK)
                abort();
            kt_config_get_element_object(cfg, v, k, &o);
            walk(cfg, json_array_get(v, k), depth + 1);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = kt_fuzz_text(data, size);
    if (!text)
        return 0;
    kt_config *cfg = NULL;
    if (kt_config_load_string(text, "fuzz.json", &cfg) == KT_OK) {
        walk(cfg, kt_config_root(cfg), 0);
        kt_config_destroy(cfg);
    }
    free(text);
    return 0;
}
