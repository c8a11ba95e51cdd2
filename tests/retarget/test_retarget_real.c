/* tests/retarget/test_retarget_real.c: acceptance of retargeting on real data: CMU clips
 * 131_01 (walk), 131_03 (hop) and 01_01 (forward jumps, cut to its first 10 s to keep the
 * test short) onto Khronos' CesiumMan and RiggedFigure and both built-in characters, one
 * .glb with the three clips per character (retarget/retarget_files.h).
 *
 * Checked per character: the Khronos validator reports no error and no warning or hint
 * code that the character's own file does not already carry (the Khronos samples have
 * a few of their own); per clip: the BVH unit detected is the CMU unit; foot sliding during
 * contacts (cm/s) is below SLIDE_BOUND and below the plain transfer's; no frame leaves a
 * contact unreachable and no foot point ends below its standing height by PEN_BOUND; the
 * mapped limb segments' world directions follow the source within DIR_MEAN_BOUND (mean)
 * and DIR_P95_BOUND (95th percentile), and the mean within DIR_OVER_PLAIN of the same
 * clip transferred without contacts (run here too; its figures are the "plain" columns).
 *
 * Bounds (measured in this test; the printed table has every figure), the same for the
 * built-in characters and the Khronos rigs (CesiumMan, RiggedFigure: COLLADA-converted,
 * their rest pose has the feet pointed down, no joint limits):
 *   SLIDE_BOUND 0.1 cm/s: contacts are hard KKT targets, a planted point moves only by
 *     its blending remainder; measured 0.00 on every clip, against 4.9 .. 18.3 cm/s for
 *     the plain transfers.
 *   PEN_BOUND 1 mm, unreachable frames 0: measured 0 mm and 0 frames on every clip (the
 *     plain transfers sink by up to 25 mm where the source's own feet dip below its
 *     ground, a 5th percentile).
 *   DIR_MEAN_BOUND 3 deg, DIR_P95_BOUND 10 deg, DIR_OVER_PLAIN 2.5 deg: measured means
 *     0.55 .. 2.33 deg and p95 3.3 .. 8.1 deg, against 0.34 .. 0.50 deg (mean) without
 *     contacts; the largest share is the feet (foot -> toes), held at their standing
 *     pitch and the heading of the contact's first frame while the source's feet roll
 *     and pivot a little. (Before the target's leg and foot heights were measured in
 *     its reference pose, the Khronos rigs had 181 .. 711 unreachable frames, 36 .. 44 mm
 *     penetration and direction means up to 8.6 deg, p95 up to 50.8 deg.) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "datasets/character.h"
#include "datasets/bvh.h"
#include "retarget/retarget_files.h"
#include "tests/kt_gltf_validator.h"
#include "tests/kt_test.h"

#define SLIDE_BOUND 0.1    /* cm/s */
#define PEN_BOUND 1.0      /* mm */
#define DIR_MEAN_BOUND 3.0 /* degrees */
#define DIR_P95_BOUND 10.0
#define DIR_OVER_PLAIN 2.5
#define CUT_SECONDS 10.0
#define CLIPS 3

typedef struct issue_set {
    char codes[64][64];
    size_t count;
    int errors;
} issue_set;

/* The validator's warning and hint codes on `path` (deduplicated). */
static void issues_of(const char *path, issue_set *s)
{
    memset(s, 0, sizeof *s);
    s->errors = -1;
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' '%s/validate.mjs' '%s' 2>&1", KT_NODE, KT_GLTF_VALIDATOR_DIR, path);
    FILE *p = popen(cmd, "r");
    char line[2048];
    while (p && fgets(line, sizeof line, p)) {
        const char *e = strstr(line, " errors,");
        if (e) {
            const char *c = e;
            while (c > line && c[-1] >= '0' && c[-1] <= '9')
                --c;
            s->errors = atoi(c);
        }
        char sev[32], code[64];
        if (sscanf(line, " %31s %63s", sev, code) == 2 && (!strcmp(sev, "warning") || !strcmp(sev, "hint"))) {
            size_t i = 0;
            while (i < s->count && strcmp(s->codes[i], code))
                ++i;
            if (i == s->count && s->count < 64)
                snprintf(s->codes[s->count++], sizeof s->codes[0], "%s", code);
        }
    }
    if (p)
        pclose(p);
}

static void check_validator(int *kt__failed, const char *source, const char *out)
{
    issue_set a, b;
    issues_of(source, &a);
    issues_of(out, &b);
    KT_ASSERT(kt_test_gltf_validate(out) == 0 || b.errors == 0);
    KT_ASSERT_MSG(b.errors == 0, "%s: %d validator errors", out, b.errors);
    for (size_t i = 0; i < b.count; ++i) {
        int known = 0;
        for (size_t j = 0; j < a.count; ++j)
            known |= !strcmp(a.codes[j], b.codes[i]);
        KT_ASSERT_MSG(known, "%s: validator %s not in %s's own report", out, b.codes[i], source);
    }
}

static void print_row(const char *character, const kt_retarget_clip_report *r, const kt_retarget_clip_report *plain)
{
    printf("%-12s %-7s %5zu %5zu %4zu %6.2f %6.2f %7.1f %7.1f %5.1f %5.1f %5.2f %5.1f %5.1f %5.2f %5.1f %5zu %6.2f\n",
           character, r->name, r->frames, r->bones_mapped, r->contacts, r->sliding_speed_before,
           r->sliding_speed_after, r->sliding_before_mm, r->sliding_after_mm, r->penetration_before_mm,
           r->penetration_after_mm, r->direction_mean_deg, r->direction_p95_deg, r->direction_max_deg,
           plain ? plain->direction_mean_deg : NAN, plain ? plain->direction_p95_deg : NAN, r->unreachable_frames,
           r->seconds);
}

static void one_character(int *kt__failed, const char *name, const char *path)
{
    const kt_retarget_source clips[CLIPS] = {
        {KT_SHARED_DATA "/bvh/131_01.bvh", NULL, NULL},
        {KT_SHARED_DATA "/bvh/131_03.bvh", NULL, NULL},
        {KT_SHARED_DATA "/bvh/01_01.bvh", NULL, NULL},
    };
    char out[512];
    snprintf(out, sizeof out, KT_TEST_TMP "/real_%s.glb", name);
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    o.max_seconds = CUT_SECONDS;
    kt_retarget_clip_report r[CLIPS];
    KT_ASSERT_OK(kt_retarget_files(clips, CLIPS, path, &o, out, r));
    if (*kt__failed)
        return;
    /* the same clips without contacts: the plain transfer's directions */
    kt_retarget_clip_report plain[CLIPS];
    char out_plain[512];
    snprintf(out_plain, sizeof out_plain, KT_TEST_TMP "/real_%s_plain.glb", name);
    o.no_contacts = 1;
    KT_ASSERT_OK(kt_retarget_files(clips, CLIPS, path, &o, out_plain, plain));
    if (*kt__failed)
        return;
    for (size_t i = 0; i < CLIPS; ++i)
        print_row(name, &r[i], &plain[i]);
    check_validator(kt__failed, path, out);
    for (size_t i = 0; i < CLIPS; ++i) {
        KT_ASSERT(r[i].scale_detected && fabs(r[i].bvh_scale - KT_BVH_SCALE_CMU) < 1e-12);
        KT_ASSERT_MSG(r[i].source_height > 1.2 && r[i].source_height < 2.2, "source extent %.3f m",
                      r[i].source_height);
        KT_ASSERT(r[i].bones_mapped >= 14);
        KT_ASSERT(r[i].contacts > 0);
        KT_ASSERT_MSG(r[i].sliding_speed_after < SLIDE_BOUND, "%s %s: sliding %.2f cm/s", name, r[i].name,
                      r[i].sliding_speed_after);
        KT_ASSERT(r[i].sliding_speed_after < r[i].sliding_speed_before);
        KT_ASSERT_MSG(r[i].direction_mean_deg < DIR_MEAN_BOUND && r[i].direction_p95_deg < DIR_P95_BOUND,
                      "%s %s: directions %.2f / %.2f deg", name, r[i].name, r[i].direction_mean_deg,
                      r[i].direction_p95_deg);
        KT_ASSERT_MSG(r[i].direction_mean_deg < plain[i].direction_mean_deg + DIR_OVER_PLAIN,
                      "%s %s: direction mean %.2f deg, plain %.2f", name, r[i].name, r[i].direction_mean_deg,
                      plain[i].direction_mean_deg);
        KT_ASSERT_MSG(r[i].unreachable_frames == 0 && r[i].penetration_after_mm < PEN_BOUND,
                      "%s %s: %zu unreachable frames, penetration %.2f mm", name, r[i].name,
                      r[i].unreachable_frames, r[i].penetration_after_mm);
        KT_ASSERT(plain[i].unreachable_frames == 0 && plain[i].contacts == r[i].contacts);
    }
    KT_ASSERT(!strcmp(r[0].name, "131_01") && !strcmp(r[1].name, "131_03") && !strcmp(r[2].name, "01_01"));
    KT_ASSERT(r[2].frames == (size_t)(CUT_SECONDS * 120.0 + 1.5) || fabs(r[2].frame_rate - 120.0) > 1e-3);
}

static void header(void)
{
    printf("%-12s %-7s %5s %5s %4s %13s %15s %11s %17s %11s %5s %6s\n", "character", "clip", "frame", "bones", "cont",
           "cm/s bef aft", "slide mm b  a", "pen mm b a", "dir deg mean p95 max", "plain m p95", "unrch", "s");
}

KT_TEST(onto_cesium_man)
{
    header();
    one_character(kt__failed, "CesiumMan", KT_SHARED_DATA "/gltf/CesiumMan.glb");
}

KT_TEST(onto_rigged_figure)
{
    header();
    one_character(kt__failed, "RiggedFigure", KT_SHARED_DATA "/gltf/RiggedFigure.glb");
}

KT_TEST(onto_builtin_characters)
{
    header();
    for (int k = 0; k < KT_CHARACTER_KIND_COUNT; ++k) {
        kt_character *c = NULL;
        KT_ASSERT_OK(kt_character_create((kt_character_kind)k, &c));
        if (!c)
            return;
        char path[512];
        snprintf(path, sizeof path, KT_TEST_TMP "/real_src_%s.glb", c->name);
        KT_ASSERT_OK(kt_character_write_glb(c, path));
        one_character(kt__failed, c->name, path);
        kt_character_destroy(c);
    }
}

/* Without contacts the output is the plain transfer (nothing lifts its feet): its sliding
 * and penetration equal the "before" figures of the constrained run, and the constrained
 * run's sliding is lower. */
KT_TEST(contacts_lower_sliding_than_without)
{
    const kt_retarget_source walk = {KT_SHARED_DATA "/bvh/131_01.bvh", NULL, NULL};
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    kt_retarget_clip_report with, without;
    KT_ASSERT_OK(kt_retarget_files(&walk, 1, KT_SHARED_DATA "/gltf/CesiumMan.glb", &o,
                                   KT_TEST_TMP "/real_walk_contacts.glb", &with));
    o.no_contacts = 1;
    KT_ASSERT_OK(kt_retarget_files(&walk, 1, KT_SHARED_DATA "/gltf/CesiumMan.glb", &o,
                                   KT_TEST_TMP "/real_walk_plain.glb", &without));
    header();
    print_row("Cesium+cont", &with, NULL);
    print_row("Cesium-cont", &without, NULL);
    KT_ASSERT(with.contacts == without.contacts);
    /* the same contacts measured by two routines (contacts.h's paths and the speed's) */
    KT_ASSERT_NEAR(without.sliding_speed_after, with.sliding_speed_before, 1e-2);
    KT_ASSERT_NEAR(without.penetration_after_mm, with.penetration_before_mm, 1e-9);
    KT_ASSERT_NEAR(without.penetration_before_mm, with.penetration_before_mm, 1e-9);
    KT_ASSERT(with.sliding_speed_after < 0.2 * without.sliding_speed_after);
}

KT_TEST_MAIN(onto_cesium_man, onto_rigged_figure, onto_builtin_characters, contacts_lower_sliding_than_without)
