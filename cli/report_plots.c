/* cli/report_plots.c: the plot sections of the HTML report, from the data of a run: marker
 * residuals, tag visibility, joint angles of the source and target motions (angle of each key
 * joint's rotation from rest, cli/report.h), foot contacts and foot height / sliding before and
 * after the contact solve. */
#include <math.h>
#include <stdlib.h>

#include "cli/report_internal.h"
#include "solver/fk.h"
#include "solver/humanoid.h"

/* Line colours: the source first, then the targets (Tableau 10, distinguishable in print). */
static const char *const kt__palette[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
#define KT__PALETTE_COUNT (sizeof kt__palette / sizeof kt__palette[0])

double kt__report_fps(const kt_report *r)
{
    if (r->frame_rate > 0 && isfinite(r->frame_rate))
        return r->frame_rate;
    if (r->source.motion)
        return r->source.motion->frame_rate;
    return 0.0;
}

static void kt__section_open(FILE *f, const char *heading, const char *note)
{
    fputs("<section class=\"card\"><h2>", f);
    kt__html_write(f, heading);
    fputs("</h2>\n", f);
    if (note) {
        fputs("<p class=\"note\">", f);
        kt__html_write(f, note);
        fputs("</p>\n", f);
    }
}

static void kt__residuals(FILE *f, const kt_report *r, double fps)
{
    kt__series s[2];
    size_t n = 0;
    if (r->residual_rms_mm)
        s[n++] = (kt__series){"RMS", r->residual_rms_mm, r->frame_count, 1.0, "#1f77b4", 0};
    if (r->residual_max_mm)
        s[n++] = (kt__series){"max", r->residual_max_mm, r->frame_count, 1.0, "#d62728", 0};
    if (n == 0)
        return;
    kt__section_open(f, "Marker residuals of the actor solve",
                     "Distance between each observed tag corner and the solved actor's, per frame.");
    const kt__chart c = {"plot-residuals", "Residual per frame", "residual (mm)", fps, 1};
    kt__svg_line_chart(f, &c, s, n);
    fputs("</section>\n", f);
}

static void kt__visibility(FILE *f, const kt_report *r, double fps)
{
    if (!r->visibility || r->tag_count == 0)
        return;
    unsigned full = (unsigned)r->camera_count;
    if (full == 0)
        for (size_t i = 0; i < r->tag_count * r->frame_count; ++i)
            if (r->visibility[i] > full)
                full = r->visibility[i];
    kt__section_open(f, "Tag visibility", "One row per tag, shaded by the number of cameras that saw it.");
    const kt__chart c = {"plot-visibility", "Cameras seeing each tag", "tag", fps, 0};
    kt__svg_raster(f, &c, r->visibility, r->tag_count, r->frame_count, r->tag_ids, full ? full : 1);
    fputs("</section>\n", f);
}

/* The key joints of the angle plots, left then right (solver/humanoid.h names). */
static const struct {
    const char *name, *id;
    kt_humanoid_bone left, right;
} kt__key_joints[] = {
    {"Hip", "plot-angle-hip", KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_RIGHT_UPPER_LEG},
    {"Knee", "plot-angle-knee", KT_HUMANOID_LEFT_LOWER_LEG, KT_HUMANOID_RIGHT_LOWER_LEG},
    {"Shoulder", "plot-angle-shoulder", KT_HUMANOID_LEFT_UPPER_ARM, KT_HUMANOID_RIGHT_UPPER_ARM},
    {"Elbow", "plot-angle-elbow", KT_HUMANOID_LEFT_LOWER_ARM, KT_HUMANOID_RIGHT_LOWER_ARM},
};
#define KT__KEY_JOINT_COUNT (sizeof kt__key_joints / sizeof kt__key_joints[0])

static int kt__joint_of(const kt_report_motion *m, kt_humanoid_bone bone)
{
    if (m->map)
        return m->map->joint[bone];
    return kt_skeleton_find(m->motion->skel, kt_humanoid_bone_name((size_t)bone));
}

/* Per-joint angle traces of one motion, sampled at the report's frame times (the motion's own
 * when fps is 0): out[(joint * 2 + side) * n + k] in degrees, NaN when the joint is missing. */
static kt_status kt__angles(const kt_report_motion *m, double fps, size_t n, double *out)
{
    const kt_skeleton *sk = m->motion->skel;
    double *pose = malloc(sk->param_count * sizeof *pose);
    if (!pose)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "report: %zu pose values", sk->param_count);
    int joint[KT__KEY_JOINT_COUNT * 2];
    for (size_t j = 0; j < KT__KEY_JOINT_COUNT; ++j) {
        joint[2 * j] = kt__joint_of(m, kt__key_joints[j].left);
        joint[2 * j + 1] = kt__joint_of(m, kt__key_joints[j].right);
    }
    for (size_t k = 0; k < n; ++k) {
        if (fps > 0)
            kt_motion_sample(m->motion, (double)k / fps, pose);
        else
            for (size_t p = 0; p < sk->param_count; ++p)
                pose[p] = kt_motion_pose_const(m->motion, k < m->motion->frame_count ? k : m->motion->frame_count - 1)[p];
        for (size_t i = 0; i < KT__KEY_JOINT_COUNT * 2; ++i) {
            double a = NAN;
            if (joint[i] >= 0 && (size_t)joint[i] < sk->joint_count) {
                const kt_xform local = kt_fk_local(sk, (size_t)joint[i], pose);
                const kt_quat q = kt_quat_mul(kt_quat_inverse(sk->joints[joint[i]].rest.q), local.q);
                a = 2.0 * acos(fmin(1.0, fabs(q.w) / kt_quat_norm(q))) * (180.0 / KT_PI);
            }
            out[i * n + k] = a;
        }
    }
    free(pose);
    return KT_OK;
}

static kt_status kt__joint_angles(FILE *f, const kt_report *r, double fps)
{
    const kt_report_motion *list[1 + KT__PALETTE_COUNT];
    const char *names[1 + KT__PALETTE_COUNT];
    char fallback[KT__PALETTE_COUNT][32];
    size_t count = 0;
    if (r->source.motion) {
        names[count] = r->source.name ? r->source.name : "source";
        list[count++] = &r->source;
    }
    for (size_t t = 0; t < r->target_count && count < KT__PALETTE_COUNT; ++t)
        if (r->targets[t].motion) {
            snprintf(fallback[count], sizeof fallback[count], "target%zu", t);
            names[count] = r->targets[t].name ? r->targets[t].name : fallback[count];
            list[count++] = &r->targets[t];
        }
    if (count == 0)
        return KT_OK;
    size_t n[1 + KT__PALETTE_COUNT];
    double *angles[1 + KT__PALETTE_COUNT] = {0};
    kt_status st = KT_OK;
    for (size_t i = 0; i < count && st == KT_OK; ++i) {
        const kt_motion *m = list[i]->motion;
        n[i] = fps > 0 ? (size_t)floor(kt_motion_duration(m) * fps + 1e-6) + 1 : m->frame_count;
        angles[i] = malloc(KT__KEY_JOINT_COUNT * 2 * n[i] * sizeof(double));
        st = angles[i] ? kt__angles(list[i], fps, n[i], angles[i])
                       : kt_fail(KT_ERR_OUT_OF_MEMORY, "report: angles of %zu frames", n[i]);
    }
    if (st == KT_OK) {
        kt__section_open(f, "Joint angles",
                         "Angle of each joint's rotation from its rest pose (2 acos |w| of rest^-1 * local), "
                         "degrees; solid left, dashed right. Hip = upper leg, shoulder = upper arm.");
        for (size_t j = 0; j < KT__KEY_JOINT_COUNT; ++j) {
            kt__series s[2 * (1 + KT__PALETTE_COUNT)];
            char labels[2 * (1 + KT__PALETTE_COUNT)][80];
            size_t ns = 0;
            for (size_t i = 0; i < count; ++i)
                for (int side = 0; side < 2; ++side) {
                    const double *y = angles[i] + (2 * j + (size_t)side) * n[i];
                    if (!isfinite(y[0]))
                        continue; /* the joint is not in this rig */
                    snprintf(labels[ns], sizeof labels[ns], "%s %s", names[i], side ? "right" : "left");
                    s[ns] = (kt__series){labels[ns], y, n[i], 1.0, kt__palette[i], side};
                    ++ns;
                }
            char title[64];
            snprintf(title, sizeof title, "%s: angle from rest", kt__key_joints[j].name);
            const kt__chart c = {kt__key_joints[j].id, title, "angle (deg)", fps, 1};
            kt__svg_line_chart(f, &c, s, ns);
        }
        fputs("</section>\n", f);
    }
    for (size_t i = 0; i < count; ++i)
        free(angles[i]);
    return st;
}

/* Mean of y over the contact frames (NaN skipped); NaN when there is none. */
static double kt__contact_mean(const kt_report_foot *ft, const double *y, size_t frames)
{
    double sum = 0.0;
    size_t n = 0;
    for (size_t i = 0; i < ft->contact_count; ++i)
        for (size_t k = ft->contacts[i].begin; k < ft->contacts[i].end && k < frames; ++k)
            if (isfinite(y[k])) {
                sum += y[k];
                ++n;
            }
    return n ? sum / (double)n : NAN;
}

static void kt__feet(FILE *f, const kt_report *r, double fps)
{
    if (r->foot_count == 0)
        return;
    static const char *const foot_colour[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
    kt__section_open(f, "Foot contacts", "Contact intervals per foot, and the feet before (dashed) and after "
                                         "(solid) the contact solve.");
    kt__interval_row rows[4];
    size_t nr = 0;
    for (size_t i = 0; i < r->foot_count && nr < 4; ++i)
        rows[nr++] = (kt__interval_row){r->feet[i].name, r->feet[i].contacts, r->feet[i].contact_count, foot_colour[i]};
    const kt__chart ci = {"plot-contacts", "Contacts", "", fps, 0};
    kt__svg_intervals(f, &ci, rows, nr, r->frame_count);

    for (int which = 0; which < 2; ++which) {
        kt__series s[8];
        char labels[8][80];
        size_t ns = 0;
        for (size_t i = 0; i < r->foot_count && i < 4; ++i) {
            const kt_report_foot *ft = &r->feet[i];
            const double *before = which ? ft->slide_before : ft->height_before;
            const double *after = which ? ft->slide_after : ft->height_after;
            if (before) {
                snprintf(labels[ns], sizeof labels[ns], "%s before", ft->name ? ft->name : "foot");
                s[ns] = (kt__series){labels[ns], before, r->frame_count, 100.0, foot_colour[i], 1};
                ++ns;
            }
            if (after) {
                snprintf(labels[ns], sizeof labels[ns], "%s after", ft->name ? ft->name : "foot");
                s[ns] = (kt__series){labels[ns], after, r->frame_count, 100.0, foot_colour[i], 0};
                ++ns;
            }
        }
        if (ns == 0)
            continue;
        const kt__chart c = which ? (kt__chart){"plot-foot-slide", "Foot sliding (horizontal speed)", "speed (cm/s)", fps, 1}
                                  : (kt__chart){"plot-foot-height", "Foot height above the floor", "height (cm)", fps, 1};
        kt__svg_line_chart(f, &c, s, ns);
    }

    /* The figures the plots are for: how much a planted foot still moves. */
    fputs("<table class=\"kv\" id=\"foot-summary\"><tr><th>foot</th><th>contacts</th>"
          "<th>mean height in contact (cm), before / after</th>"
          "<th>mean sliding in contact (cm/s), before / after</th></tr>\n", f);
    for (size_t i = 0; i < r->foot_count; ++i) {
        const kt_report_foot *ft = &r->feet[i];
        fputs("<tr><td>", f);
        kt__html_write(f, ft->name ? ft->name : "foot");
        fprintf(f, "</td><td>%zu</td>", ft->contact_count);
        const double *pairs[2][2] = {{ft->height_before, ft->height_after}, {ft->slide_before, ft->slide_after}};
        for (int w = 0; w < 2; ++w) {
            fputs("<td>", f);
            for (int b = 0; b < 2; ++b) {
                const double v = pairs[w][b] ? kt__contact_mean(ft, pairs[w][b], r->frame_count) : NAN;
                if (isfinite(v))
                    fprintf(f, "%.2f", 100.0 * v);
                else
                    fputs("&ndash;", f);
                if (b == 0)
                    fputs(" / ", f);
            }
            fputs("</td>", f);
        }
        fputs("</tr>\n", f);
    }
    fputs("</table>\n</section>\n", f);
}

kt_status kt__report_plots(FILE *f, const kt_report *r)
{
    const double fps = kt__report_fps(r);
    kt__residuals(f, r, fps);
    kt__visibility(f, r, fps);
    kt_status st = kt__joint_angles(f, r, fps);
    if (st != KT_OK)
        return st;
    kt__feet(f, r, fps);
    return KT_OK;
}
