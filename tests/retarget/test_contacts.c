/* tests/retarget/test_contacts.c: foot contacts detected on the source and held on the
 * target as hard KKT targets (retarget/contacts.h, retarget/retarget.h): the built-in
 * walk onto both characters, and a CMU BVH clip onto the tall one. */
#include "datasets/bvh.h"
#include "datasets/character.h"
#include "datasets/sample_motion.h"
#include "retarget/retarget.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "tests/kt_test.h"
#include "tests/retarget/retarget_test_util.h"

static void print_metrics(const char *what, const kt_retarget_report *r)
{
    printf("%s: %zu contacts; sliding max %.3f mm (mean %.3f) before, %.6f mm (mean %.6f) after; penetration "
           "%.3f mm before, %.6f mm after; hard residual max %.3g m, %zu unreachable frames, at most %d iterations\n",
           what, r->contact_count, 1e3 * r->before.sliding_max, 1e3 * r->before.sliding_mean,
           1e3 * r->after.sliding_max, 1e3 * r->after.sliding_mean, 1e3 * r->before.penetration,
           1e3 * r->after.penetration, r->hard_residual_max, r->unreachable_frames, r->iterations_max);
}

/* Largest per-frame displacement of any joint (the smoothness of a clip). */
static double max_joint_step(const kt_motion *m)
{
    size_t n = m->skel->joint_count;
    kt_xform *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
    double worst = 0.0;
    kt_fk_run(m->skel, kt_motion_pose_const(m, 0), a);
    for (size_t f = 1; f < m->frame_count; ++f) {
        kt_fk_run(m->skel, kt_motion_pose_const(m, f), b);
        for (size_t j = 0; j < n; ++j)
            worst = fmax(worst, kt_vec3_norm(kt_vec3_sub(a[j].t, b[j].t)));
        kt_xform *t = a;
        a = b;
        b = t;
    }
    free(a);
    free(b);
    return worst;
}

/* Detection on the source: the walk at 60 fps over 4 s has alternating plants on both
 * feet, each at least the minimum duration, and the source's own feet do not slide. */
KT_TEST(detect_walk)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, h, 60.0, 4.0, &src));
    kt_bonemap map = rt_map_by_name(h);
    double ground = 0.0;
    KT_ASSERT_OK(kt_transfer_ground(src, &map, NULL, &ground));
    kt_contact *c = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_contacts_detect(src, &map, NULL, ground, NULL, &c, &n));
    size_t per[KT_HUMANOID_BONE_COUNT] = {0};
    for (size_t i = 0; i < n; ++i) {
        ++per[c[i].bone];
        KT_ASSERT(c[i].end - c[i].start + 1 >= 6);
    }
    printf("walk: ground %.4f m, %zu contacts (left foot %zu, left toes %zu, right foot %zu, right toes %zu)\n",
           ground, n, per[KT_HUMANOID_LEFT_FOOT], per[KT_HUMANOID_LEFT_TOES], per[KT_HUMANOID_RIGHT_FOOT],
           per[KT_HUMANOID_RIGHT_TOES]);
    KT_ASSERT(per[KT_HUMANOID_LEFT_TOES] >= 3 && per[KT_HUMANOID_RIGHT_TOES] >= 3);
    KT_ASSERT(per[KT_HUMANOID_LEFT_FOOT] >= 3 && per[KT_HUMANOID_RIGHT_FOOT] >= 3);
    KT_ASSERT_OK(kt_contacts_plant(src, &map, ground, NULL, c, n));
    kt_contact_metrics m;
    KT_ASSERT_OK(kt_contacts_measure(src, &map, ground, NULL, c, n, &m));
    printf("walk on its own skeleton: sliding max %.3f mm, penetration %.3f mm\n", 1e3 * m.sliding_max,
           1e3 * m.penetration);
    KT_ASSERT(m.penetration < 1e-3);
    kt_contact_options bad = {0};
    bad.height_enter = 0.1;
    bad.height_exit = 0.05;
    kt_contact *c2 = NULL;
    size_t n2 = 0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_contacts_detect(src, &map, NULL, ground, &bad, &c2, &n2));
    free(c);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

static void walk_onto(int *kt__failed, kt_character_kind kind)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, h, 60.0, 4.0, &src));
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(kind, &c));
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(c->skeleton);
    kt_retarget_options opt = {0};
    opt.contacts = 1;
    kt_motion *out = NULL;
    kt_retarget_report rep;
    KT_ASSERT_OK(kt_retarget_run(src, &sm, c->skeleton, &tm, &opt, &out, &rep));
    KT_ASSERT_OK(kt_motion_validate(out));
    char what[64];
    snprintf(what, sizeof what, "walk -> %s", c->name);
    print_metrics(what, &rep);
    double step_plain, step_out;
    {
        kt_motion *plain = NULL;
        KT_ASSERT_OK(kt_transfer_run(src, &sm, c->skeleton, &tm, NULL, &plain, NULL));
        step_plain = max_joint_step(plain);
        kt_motion_destroy(plain);
    }
    step_out = max_joint_step(out);
    printf("%s: largest joint step per frame %.2f mm (plain transfer %.2f mm)\n", what, 1e3 * step_out,
           1e3 * step_plain);
    KT_ASSERT(rep.contact_count >= 12);
    KT_ASSERT(rep.after.sliding_max < 1e-3);
    KT_ASSERT(rep.after.penetration < 1e-3);
    KT_ASSERT(rep.after.sliding_max < rep.before.sliding_max);
    KT_ASSERT(rep.after.penetration <= rep.before.penetration);
    KT_ASSERT(rep.unreachable_frames == 0);
    KT_ASSERT(step_out < 2.0 * step_plain); /* measured: 1.5x (tall), 1.7x (stocky); see the report */
    kt_retarget_report_free(&rep);
    kt_motion_destroy(out);
    kt_character_destroy(c);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

KT_TEST(walk_onto_tall) { walk_onto(kt__failed, KT_CHARACTER_TALL); }
KT_TEST(walk_onto_stocky) { walk_onto(kt__failed, KT_CHARACTER_STOCKY); }

/* A CMU clip (its own skeleton and rest pose, unmapped hip and neck joints) onto the
 * tall character with contacts. */
KT_TEST(cmu_onto_tall)
{
    kt_bvh_options bo = {0};
    bo.scale = KT_BVH_SCALE_CMU;
    kt_motion *full = NULL, *src = NULL;
    KT_ASSERT_OK(kt_bvh_read(KT_SHARED_DATA "/bvh/01_01.bvh", &bo, &full));
    KT_ASSERT_OK(kt_motion_resample(full, 30.0, &src));
    kt_motion_destroy(full);
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    kt_bonemap sm = rt_map_cmu(src->skel), tm = rt_map_by_name(c->skeleton);
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        KT_ASSERT(sm.joint[b] >= 0);
    kt_retarget_options opt = {0};
    opt.contacts = 1;
    kt_motion *out = NULL;
    kt_retarget_report rep;
    KT_ASSERT_OK(kt_retarget_run(src, &sm, c->skeleton, &tm, &opt, &out, &rep));
    KT_ASSERT_OK(kt_motion_validate(out));
    printf("01_01: %zu frames at 30 fps, source rest %s (arms %.1f deg), leg ratio %.3f, ground %.3f m\n",
           src->frame_count, kt_rest_pose_kind_name(rep.transfer.source_kind),
           rep.transfer.source_arm_angle * 180.0 / KT_PI, rep.transfer.scale, rep.transfer.ground);
    print_metrics("01_01 -> tall", &rep);
    KT_ASSERT(rep.contact_count > 0);
    KT_ASSERT(rep.after.sliding_max <= rep.before.sliding_max);
    KT_ASSERT(rep.after.sliding_max < 1e-3 || rep.unreachable_frames > 0);
    kt_retarget_report_free(&rep);
    kt_motion_destroy(out);
    kt_character_destroy(c);
    kt_motion_destroy(src);
}

/* A copy of skel with both feet's rest rotated toes-down by `angle` radians about the
 * left-right axis, as the COLLADA-converted Khronos rigs stand in their node pose. */
static kt_skeleton *pointed_feet_copy(const kt_skeleton *skel, double angle)
{
    /* the limits were set about the old rest (glTF rigs have none) */
    const kt_quat down = kt_quat_from_axis_angle(kt_vec3_make(1, 0, 0), angle);
    return rt_rest_turned_copy(skel, "leftFoot", down, "rightFoot", down, 1);
}

/* The walk onto its own skeleton whose rest pose has the feet pointed down 60 degrees:
 * the rest pose does not stand like the source, so the leg ratio and the feet's
 * standing heights come from the target's reference pose (the source's rest
 * transferred), where the rig is the source's own: ratio 1, the source's clearances, and
 * every contact is reached on the ground. (Measured in the rest pose, the leg ratio
 * was 1.10 and the planted ankles 145 mm above the toes, out of the legs' reach.) */
KT_TEST(rest_pose_feet_pointed)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, h, 60.0, 4.0, &src));
    kt_skeleton *t = pointed_feet_copy(h, 60.0 * KT_PI / 180.0);
    KT_ASSERT(t != NULL);
    if (!t || !src)
        return;
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(t);
    double rest_clear[KT_HUMANOID_BONE_COUNT], src_clear[KT_HUMANOID_BONE_COUNT], rest_leg = 0.0, src_leg = 0.0;
    kt_transfer_clearance(t, &tm, NULL, rest_clear, &rest_leg);
    kt_transfer_clearance(h, &sm, NULL, src_clear, &src_leg);
    kt_retarget_options opt = {0};
    opt.contacts = 1;
    kt_motion *out = NULL;
    kt_retarget_report rep;
    KT_ASSERT_OK(kt_retarget_run(src, &sm, t, &tm, &opt, &out, &rep));
    printf("pointed feet: rest leg %.4f m, ankle %.1f mm over the toes (source %.4f m, %.1f mm); leg ratio %.6f\n",
           rest_leg, 1e3 * rest_clear[KT_HUMANOID_LEFT_FOOT], src_leg, 1e3 * src_clear[KT_HUMANOID_LEFT_FOOT],
           rep.transfer.scale);
    print_metrics("walk -> pointed feet", &rep);
    KT_ASSERT(rest_clear[KT_HUMANOID_LEFT_FOOT] > src_clear[KT_HUMANOID_LEFT_FOOT] + 0.02);
    KT_ASSERT_NEAR(rep.transfer.scale, 1.0, 1e-9);
    for (int i = 0; i < KT_HUMANOID_BONE_COUNT; ++i)
        KT_ASSERT_NEAR(rep.transfer.target_clearance[i], src_clear[i], 1e-9);
    KT_ASSERT(rep.contact_count >= 12);
    KT_ASSERT(rep.unreachable_frames == 0);
    KT_ASSERT(rep.after.sliding_max < 1e-3);
    KT_ASSERT(rep.after.penetration < 1e-3);
    kt_retarget_report_free(&rep);
    kt_motion_destroy(out);
    kt_skeleton_destroy(t);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

KT_TEST_MAIN(detect_walk, walk_onto_tall, walk_onto_stocky, cmu_onto_tall, rest_pose_feet_pointed)
