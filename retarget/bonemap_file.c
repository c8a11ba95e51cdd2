/* retarget/bonemap_file.c: the bone map override file (format in bonemap.h), read through
 * core/config.h for file:line:column errors and written atomically. */
#include <jansson.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "core/config.h"
#include "retarget/bonemap.h"

static kt_status parse(const kt_config *cfg, const kt_skeleton *skel, int on_top, kt_bonemap *map)
{
    const json_t *root = kt_config_root(cfg);
    if (!json_is_object(root))
        return kt_config_fail_value(cfg, root, KT_ERR_PARSE, "expected an object with \"bones\"");
    static const char *const keys[] = {"convention", "bones"};
    kt_status st = kt_config_check_keys(cfg, root, keys, 2);
    if (st != KT_OK)
        return st;
    const char *conv = NULL;
    if ((st = kt_config_get_string_or(cfg, root, "convention", NULL, &conv)) != KT_OK)
        return st;
    const json_t *bones = NULL;
    if ((st = kt_config_get_object(cfg, root, "bones", &bones)) != KT_OK)
        return st;
    kt_bonemap m;
    if (on_top)
        m = *map;
    else
        kt_bonemap_clear(&m);
    char valid[KT_HUMANOID_BONE_COUNT * 20] = "";
    for (size_t b = 0; b < KT_HUMANOID_BONE_COUNT; ++b) {
        strcat(valid, b ? ", " : "");
        strcat(valid, kt_humanoid_bone_name(b));
    }
    const char *key;
    json_t *value;
    json_object_foreach((json_t *)bones, key, value)
    {
        const int b = kt_humanoid_bone_find(key);
        if (b < 0)
            return kt_config_fail_key(cfg, bones, key, KT_ERR_PARSE, "unknown canonical bone (valid: %s)", valid);
        if (json_is_null(value)) {
            m.joint[b] = -1;
            continue;
        }
        if (!json_is_string(value))
            return kt_config_fail_key(cfg, bones, key, KT_ERR_PARSE, "expected a joint name or null, got %s",
                                      kt_config_type_name(value));
        const int j = kt_skeleton_find(skel, json_string_value(value));
        if (j < 0)
            return kt_config_fail_key(cfg, bones, key, KT_ERR_PARSE, "the skeleton has no joint '%s'",
                                      json_string_value(value));
        m.joint[b] = j;
    }
    json_object_foreach((json_t *)bones, key, value)
    {
        const int b = kt_humanoid_bone_find(key);
        for (int o = 0; o < KT_HUMANOID_BONE_COUNT; ++o)
            if (o != b && m.joint[b] >= 0 && m.joint[o] == m.joint[b])
                return kt_config_fail_key(cfg, bones, key, KT_ERR_PARSE, "joint '%s' already plays %s",
                                          skel->joints[m.joint[b]].name, kt_humanoid_bone_name((size_t)o));
    }
    if (m.joint[KT_HUMANOID_HIPS] < 0)
        return kt_config_fail_key(cfg, bones, "hips", KT_ERR_PARSE, "hips must be mapped");
    snprintf(m.convention, sizeof m.convention, "%s", conv ? conv : "custom");
    *map = m;
    return KT_OK;
}

kt_status kt_bonemap_read_string(const char *text, const char *name, const kt_skeleton *skel, int on_top,
                                 kt_bonemap *map)
{
    if (!text || !skel || !map)
        return kt_fail(KT_ERR_INVALID_ARG, "bonemap: NULL text, skeleton or map");
    kt_config *cfg = NULL;
    kt_status st = kt_config_load_string(text, name, &cfg);
    if (st != KT_OK)
        return st;
    st = parse(cfg, skel, on_top, map);
    kt_config_destroy(cfg);
    return st;
}

kt_status kt_bonemap_read(const char *path, const kt_skeleton *skel, int on_top, kt_bonemap *map)
{
    if (!path || !skel || !map)
        return kt_fail(KT_ERR_INVALID_ARG, "bonemap: NULL path, skeleton or map");
    kt_config *cfg = NULL;
    kt_status st = kt_config_load(path, &cfg);
    if (st != KT_OK)
        return st;
    st = parse(cfg, skel, on_top, map);
    kt_config_destroy(cfg);
    return st;
}

kt_status kt_bonemap_write(const char *path, const kt_skeleton *skel, const kt_bonemap *map)
{
    if (!path || !skel || !map)
        return kt_fail(KT_ERR_INVALID_ARG, "bonemap: NULL path, skeleton or map");
    json_t *root = json_object(), *bones = json_object();
    if (!root || !bones) {
        json_decref(root);
        json_decref(bones);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "bonemap: out of memory writing %s", path);
    }
    json_object_set_new(root, "convention", json_string(map->convention[0] ? map->convention : "custom"));
    for (size_t b = 0; b < KT_HUMANOID_BONE_COUNT; ++b) {
        const int j = map->joint[b];
        if (j >= (int)skel->joint_count) {
            json_decref(root);
            json_decref(bones);
            return kt_fail(KT_ERR_INVALID_ARG, "bonemap: %s is joint %d, the skeleton has %zu",
                           kt_humanoid_bone_name(b), j, skel->joint_count);
        }
        json_object_set_new(bones, kt_humanoid_bone_name(b), j >= 0 ? json_string(skel->joints[j].name) : json_null());
    }
    json_object_set_new(root, "bones", bones);
    char *text = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
    json_decref(root);
    if (!text)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "bonemap: out of memory writing %s", path);
    const size_t n = strlen(text);
    char *withnl = malloc(n + 2);
    if (!withnl) {
        free(text);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "bonemap: out of memory writing %s", path);
    }
    memcpy(withnl, text, n);
    withnl[n] = '\n';
    free(text);
    kt_status st = kt_file_write_atomic(path, withnl, n + 1);
    free(withnl);
    return st;
}
