/* retarget/bonemap.c: automatic bone maps by naming convention, confirmed by topology and by
 * the rest pose's sides (bonemap.h). */
#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/bonemap_internal.h"
#include "solver/fk.h"

/* Canonical parent of each bone (solver/humanoid.h's tree). */
static const int canon_parent[KT_HUMANOID_BONE_COUNT] = {
    -1, KT_HUMANOID_HIPS, KT_HUMANOID_SPINE, KT_HUMANOID_CHEST, KT_HUMANOID_UPPER_CHEST, KT_HUMANOID_NECK,
    KT_HUMANOID_UPPER_CHEST, KT_HUMANOID_LEFT_SHOULDER, KT_HUMANOID_LEFT_UPPER_ARM, KT_HUMANOID_LEFT_LOWER_ARM,
    KT_HUMANOID_UPPER_CHEST, KT_HUMANOID_RIGHT_SHOULDER, KT_HUMANOID_RIGHT_UPPER_ARM, KT_HUMANOID_RIGHT_LOWER_ARM,
    KT_HUMANOID_HIPS, KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_LEFT_LOWER_LEG, KT_HUMANOID_LEFT_FOOT,
    KT_HUMANOID_HIPS, KT_HUMANOID_RIGHT_UPPER_LEG, KT_HUMANOID_RIGHT_LOWER_LEG, KT_HUMANOID_RIGHT_FOOT,
};

/* Lower case, letters and digits only, after the last namespace separator (':' or '|') and
 * without a leading "mixamorig" (Mixamo exports with the namespace flattened). */
static void normalize(const char *in, char *out, size_t cap)
{
    const char *s = in;
    for (const char *p = in; *p; ++p)
        if (*p == ':' || *p == '|')
            s = p + 1;
    size_t n = 0;
    for (; *s && n + 1 < cap; ++s)
        if (isalnum((unsigned char)*s))
            out[n++] = (char)tolower((unsigned char)*s);
    out[n] = '\0';
    if (strncmp(out, "mixamorig", 9) == 0 && out[9])
        memmove(out, out + 9, n - 9 + 1);
}

/* The pattern with '$' replaced by `side`, normalised. */
static void expand(const char *pattern, const char *side, char *out, size_t cap)
{
    char buf[KT_NAME_MAX * 2];
    size_t n = 0;
    for (const char *p = pattern; *p && n + 8 < sizeof buf; ++p) {
        if (*p == '$') {
            for (const char *q = side; *q; ++q)
                buf[n++] = *q;
        } else {
            buf[n++] = *p;
        }
    }
    buf[n] = '\0';
    normalize(buf, out, cap);
}

static int find_joint(char (*norm)[KT_NAME_MAX], size_t count, const char *key)
{
    for (size_t j = 0; j < count; ++j)
        if (strcmp(norm[j], key) == 0)
            return (int)j;
    return -1;
}

/* Maps bones of one convention; returns the number mapped. */
static size_t apply_convention(const kt__bonemap_convention *cv, char (*norm)[KT_NAME_MAX], size_t count, int *joint)
{
    static const char *const left[] = {"left", "l"}, *const right[] = {"right", "r"};
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        joint[b] = -1;
    for (size_t e = 0; e < cv->entry_count; ++e) {
        const kt__bonemap_entry *en = &cv->entries[e];
        const int mirror = kt_humanoid_bone_mirror((size_t)en->bone);
        for (size_t p = 0; en->patterns[p]; ++p) {
            const char *pat = en->patterns[p];
            char key[KT_NAME_MAX];
            if (strncmp(pat, "R:", 2) == 0) {
                normalize(pat + 2, key, sizeof key);
                const int j = find_joint(norm, count, key);
                if (j >= 0 && joint[mirror] < 0)
                    joint[mirror] = j;
                continue;
            }
            if (!strchr(pat, '$')) {
                normalize(pat, key, sizeof key);
                const int j = find_joint(norm, count, key);
                if (j >= 0 && joint[en->bone] < 0)
                    joint[en->bone] = j;
                continue;
            }
            for (int s = 0; s < 2; ++s) {
                expand(pat, left[s], key, sizeof key);
                int j = find_joint(norm, count, key);
                if (j >= 0 && joint[en->bone] < 0)
                    joint[en->bone] = j;
                expand(pat, right[s], key, sizeof key);
                j = find_joint(norm, count, key);
                if (j >= 0 && joint[mirror] < 0)
                    joint[mirror] = j;
            }
        }
    }
    size_t n = 0;
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        n += joint[b] >= 0;
    return n;
}

static void issue(kt_bonemap_report *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void issue(kt_bonemap_report *r, const char *fmt, ...)
{
    if (r->issue_count >= KT_BONEMAP_ISSUE_MAX)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->issues[r->issue_count++], KT_BONEMAP_ISSUE_LEN, fmt, ap);
    va_end(ap);
}

static int is_ancestor(const kt_skeleton *s, int a, int j)
{
    for (int p = s->joints[j].parent; p >= 0; p = s->joints[p].parent)
        if (p == a)
            return 1;
    return 0;
}

/* Nearest mapped canonical ancestor of bone b, or -1. */
static int mapped_ancestor(const int *joint, int b)
{
    for (int a = canon_parent[b]; a >= 0; a = canon_parent[a])
        if (joint[a] >= 0)
            return a;
    return -1;
}

static void check_topology(const kt_skeleton *s, int *joint, kt_bonemap_report *r)
{
    const char *const *names = kt_humanoid_bone_names();
    for (int b = 1; b < KT_HUMANOID_BONE_COUNT; ++b) {
        if (joint[b] < 0)
            continue;
        const int a = mapped_ancestor(joint, b);
        if (a >= 0 && !is_ancestor(s, joint[a], joint[b])) {
            issue(r, "topology: %s ('%s') is not below %s ('%s'); unmapped", names[b], s->joints[joint[b]].name,
                  names[a], s->joints[joint[a]].name);
            joint[b] = -1;
        }
    }
}

/* Left/right against the rest pose (bonemap.h). */
static void check_sides(const kt_skeleton *s, const int *joint, kt_bonemap_report *r)
{
    double *params = malloc(s->param_count * sizeof *params);
    kt_xform *w = malloc(s->joint_count * sizeof *w);
    if (!params || !w) {
        free(params);
        free(w);
        issue(r, "sides: not checked (out of memory)");
        return;
    }
    kt_skeleton_rest_pose(s, params);
    kt_fk_run(s, params, w);
    kt_vec3 up = kt_vec3_make(0, 1, 0);
    const int top = joint[KT_HUMANOID_HEAD] >= 0 ? joint[KT_HUMANOID_HEAD] : joint[KT_HUMANOID_NECK];
    if (top >= 0 && joint[KT_HUMANOID_HIPS] >= 0) {
        const kt_vec3 d = kt_vec3_sub(w[top].t, w[joint[KT_HUMANOID_HIPS]].t);
        if (kt_vec3_norm(d) > 1e-9)
            up = kt_vec3_normalize(d);
    }
    kt_vec3 fwd = kt_vec3_zero();
    const int feet[2][2] = {{KT_HUMANOID_LEFT_FOOT, KT_HUMANOID_LEFT_TOES}, {KT_HUMANOID_RIGHT_FOOT, KT_HUMANOID_RIGHT_TOES}};
    for (int k = 0; k < 2; ++k)
        if (joint[feet[k][0]] >= 0 && joint[feet[k][1]] >= 0)
            fwd = kt_vec3_add(fwd, kt_vec3_sub(w[joint[feet[k][1]]].t, w[joint[feet[k][0]]].t));
    fwd = kt_vec3_sub(fwd, kt_vec3_scale(up, kt_vec3_dot(fwd, up)));
    if (kt_vec3_norm(fwd) < 1e-6)
        fwd = kt_vec3_make(0, 0, 1);
    const kt_vec3 lateral = kt_vec3_normalize(kt_vec3_cross(up, kt_vec3_normalize(fwd)));
    const char *const *names = kt_humanoid_bone_names();
    int votes_ok = 0, votes_bad = 0;
    char bad[KT_BONEMAP_ISSUE_LEN] = "";
    for (int b = KT_HUMANOID_LEFT_SHOULDER; b < KT_HUMANOID_BONE_COUNT; ++b) {
        const int m = kt_humanoid_bone_mirror((size_t)b);
        if (strncmp(names[b], "left", 4) != 0 || joint[b] < 0 || joint[m] < 0)
            continue;
        const double side = kt_vec3_dot(kt_vec3_sub(w[joint[b]].t, w[joint[m]].t), lateral);
        if (side > 1e-6)
            ++votes_ok;
        else if (side < -1e-6) {
            ++votes_bad;
            if (!bad[0])
                snprintf(bad, sizeof bad, "%s ('%s') lies %.3g m to the right of %s ('%s')", names[b],
                         s->joints[joint[b]].name, -side, names[m], s->joints[joint[m]].name);
        }
    }
    if (votes_bad > 0) {
        r->sides_contradict = 1;
        issue(r, "sides: left/right names contradict the rest pose in %d of %d pairs: %s (left is up x forward, "
                 "+X for a character facing +Z)",
              votes_bad, votes_ok + votes_bad, bad);
    }
    free(params);
    free(w);
}

void kt_bonemap_clear(kt_bonemap *map)
{
    if (!map)
        return;
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        map->joint[b] = -1;
    map->convention[0] = '\0';
}

void kt_bonemap_report_fill(const kt_skeleton *skel, const kt_bonemap *map, kt_bonemap_report *r)
{
    if (!skel || !map || !r)
        return;
    snprintf(r->convention, sizeof r->convention, "%s", map->convention);
    r->mapped_count = r->unmapped_bone_count = r->unmapped_joint_count = 0;
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b) {
        if (map->joint[b] >= 0)
            ++r->mapped_count;
        else
            r->unmapped_bones[r->unmapped_bone_count++] = b;
    }
    for (size_t j = 0; j < skel->joint_count; ++j) {
        int used = 0;
        for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
            used |= map->joint[b] == (int)j;
        if (!used) {
            if (r->unmapped_joint_count < KT_BONEMAP_JOINTS_LISTED)
                r->unmapped_joints[r->unmapped_joint_count] = j;
            ++r->unmapped_joint_count;
        }
    }
}

kt_status kt_bonemap_auto(const kt_skeleton *skel, kt_bonemap *map, kt_bonemap_report *report)
{
    kt_bonemap_report local;
    kt_bonemap_report *r = report ? report : &local;
    memset(r, 0, sizeof *r);
    if (!skel || !map)
        return kt_fail(KT_ERR_INVALID_ARG, "bonemap: NULL skeleton or map");
    char (*norm)[KT_NAME_MAX] = malloc(skel->joint_count * sizeof *norm);
    if (!norm)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "bonemap: out of memory");
    for (size_t j = 0; j < skel->joint_count; ++j)
        normalize(skel->joints[j].name, norm[j], KT_NAME_MAX);
    size_t ncv = 0;
    const kt__bonemap_convention *cv = kt__bonemap_conventions(&ncv);
    int best[KT_HUMANOID_BONE_COUNT], cur[KT_HUMANOID_BONE_COUNT];
    size_t best_n = 0, best_i = 0, tie = 0;
    for (size_t c = 0; c < ncv; ++c) {
        size_t n = apply_convention(&cv[c], norm, skel->joint_count, cur);
        if (cur[KT_HUMANOID_HIPS] < 0)
            n = 0;
        if (n > best_n) {
            best_n = n;
            best_i = c;
            tie = 0;
            memcpy(best, cur, sizeof best);
        } else if (n == best_n && n > 0) {
            tie = c + 1;
        }
    }
    free(norm);
    if (best_n == 0) {
        char seen[256] = "";
        size_t len = 0;
        for (size_t j = 0; j < skel->joint_count && j < 8 && len + KT_NAME_MAX + 4 < sizeof seen; ++j)
            len += (size_t)snprintf(seen + len, sizeof seen - len, "%s'%s'", j ? ", " : "", skel->joints[j].name);
        return kt_fail(KT_ERR_NOT_FOUND,
                       "bonemap: no known naming convention maps the hips (joints %s%s); write a bone map file",
                       seen, skel->joint_count > 8 ? ", ..." : "");
    }
    if (tie) {
        r->ambiguous = 1;
        issue(r, "ambiguous: conventions '%s' and '%s' both map %zu bones; using '%s'", cv[best_i].name,
              cv[tie - 1].name, best_n, cv[best_i].name);
    }
    /* One joint playing two bones is a naming clash (e.g. "Leg" matching both sides). */
    for (int a = 0; a < KT_HUMANOID_BONE_COUNT; ++a)
        for (int b = a + 1; b < KT_HUMANOID_BONE_COUNT; ++b)
            if (best[a] >= 0 && best[a] == best[b]) {
                r->ambiguous = 1;
                issue(r, "ambiguous: joint '%s' matches %s and %s; %s unmapped", skel->joints[best[a]].name,
                      kt_humanoid_bone_name((size_t)a), kt_humanoid_bone_name((size_t)b),
                      kt_humanoid_bone_name((size_t)b));
                best[b] = -1;
            }
    check_topology(skel, best, r);
    check_sides(skel, best, r);
    memcpy(map->joint, best, sizeof best);
    /* kinetag's own humanoid uses the VRM names on exactly its 22 joints. */
    const char *name = cv[best_i].name;
    if (strcmp(name, "vrm") == 0 && skel->joint_count == KT_HUMANOID_BONE_COUNT && best_n == KT_HUMANOID_BONE_COUNT)
        name = "kinetag";
    snprintf(map->convention, sizeof map->convention, "%s", name);
    kt_bonemap_report_fill(skel, map, r);
    return KT_OK;
}

void kt_bonemap_report_print(const kt_skeleton *skel, const kt_bonemap *map, const kt_bonemap_report *r, FILE *f)
{
    if (!skel || !map || !r || !f)
        return;
    fprintf(f, "bone map: convention '%s', %zu of %d bones mapped\n", r->convention[0] ? r->convention : "none",
            r->mapped_count, KT_HUMANOID_BONE_COUNT);
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        if (map->joint[b] >= 0)
            fprintf(f, "  %-16s <- %s\n", kt_humanoid_bone_name((size_t)b), skel->joints[map->joint[b]].name);
    if (r->unmapped_bone_count) {
        fprintf(f, "  unmapped bones:");
        for (size_t i = 0; i < r->unmapped_bone_count; ++i)
            fprintf(f, " %s", kt_humanoid_bone_name((size_t)r->unmapped_bones[i]));
        fprintf(f, "\n");
    }
    if (r->unmapped_joint_count) {
        fprintf(f, "  joints playing no bone (%zu):", r->unmapped_joint_count);
        for (size_t i = 0; i < r->unmapped_joint_count && i < KT_BONEMAP_JOINTS_LISTED; ++i)
            fprintf(f, " %s", skel->joints[r->unmapped_joints[i]].name);
        fprintf(f, "\n");
    }
    for (size_t i = 0; i < r->issue_count; ++i)
        fprintf(f, "  issue: %s\n", r->issues[i]);
}
