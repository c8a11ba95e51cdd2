/* Writing the kinetag tracks sidecar and the TRC next to it (datasets/tracks_file.h). */
#include "datasets/tracks_file.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/trc.h"

/* The shortest of %.15g, %.16g, %.17g that reads back to v (17 always does: IEEE 754
 * doubles need at most 17 significant digits, Goldberg 1991), so common values stay
 * short and every value round-trips. */
static void kt__put_double(FILE *fp, double v)
{
    char buf[40];
    for (int digits = 15; digits <= 17; ++digits) {
        snprintf(buf, sizeof buf, "%.*g", digits, v);
        if (digits == 17 || strtod(buf, NULL) == v)
            break;
    }
    fputc(' ', fp);
    fputs(buf, fp);
}

/* The same for floats: at most 9 digits, checked with strtof so no double rounding. */
static void kt__put_float(FILE *fp, float v)
{
    char buf[32];
    for (int digits = 6; digits <= 9; ++digits) {
        snprintf(buf, sizeof buf, "%.*g", digits, (double)v);
        if (digits == 9 || strtof(buf, NULL) == v)
            break;
    }
    fputc(' ', fp);
    fputs(buf, fp);
}

static kt_status kt__check(const kt_marker_tracks *t)
{
    if (!t)
        return kt_fail(KT_ERR_INVALID_ARG, "tracks file: tracks is NULL");
    if (!isfinite(t->frame_rate) || !(t->frame_rate > 0.0) || !isfinite(t->start_time))
        return kt_fail(KT_ERR_INVALID_ARG, "tracks file: frame rate %g and start time %g, expected finite numbers "
                       "and a positive rate", t->frame_rate, t->start_time);
    if (t->marker_count > KT_TRACKS_MAX_MARKERS || t->frame_count > KT_TRACKS_MAX_FRAMES)
        return kt_fail(KT_ERR_INVALID_ARG, "tracks file: %zu markers x %zu frames, at most %u x %u", t->marker_count,
                       t->frame_count, KT_TRACKS_MAX_MARKERS, KT_TRACKS_MAX_FRAMES);
    for (size_t m = 0; m < t->marker_count; ++m)
        if (strpbrk(t->names[m], "\r\n"))
            return kt_fail(KT_ERR_INVALID_ARG, "tracks file: marker %zu's name holds a line break", m);
    for (size_t f = 0; f < t->frame_count; ++f) {
        for (size_t m = 0; m < t->marker_count; ++m) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, m);
            if (!(s->flags & KT_SAMPLE_VALID))
                continue;
            const kt_vec3 p = s->position;
            const kt_quat q = s->orientation;
            int ok = isfinite(p.x) && isfinite(p.y) && isfinite(p.z) && isfinite(s->confidence) &&
                     isfinite(s->std_dev) && s->confidence >= 0.0f && s->confidence <= 1.0f && s->std_dev >= 0.0f;
            if (ok && (s->flags & KT_SAMPLE_HAS_ORIENTATION)) {
                double n = kt_quat_norm(q);
                ok = isfinite(q.x) && isfinite(q.y) && isfinite(q.z) && isfinite(q.w) && n >= 0.5 && n <= 2.0;
            }
            if (!ok)
                return kt_fail(KT_ERR_INVALID_ARG,
                               "tracks file: frame %zu marker %zu: a valid sample needs finite values, confidence "
                               "in [0, 1], std_dev >= 0 and a unit orientation", f, m);
        }
    }
    return KT_OK;
}

static void kt__write_body(FILE *fp, const kt_marker_tracks *t)
{
    fprintf(fp, "%s %d\n", KT_TRACKS_MAGIC, KT_TRACKS_VERSION);
    fputs("frame_rate", fp);
    kt__put_double(fp, t->frame_rate);
    fputs("\nstart_time", fp);
    kt__put_double(fp, t->start_time);
    fprintf(fp, "\nmarkers %zu\nframes %zu\n", t->marker_count, t->frame_count);
    for (size_t m = 0; m < t->marker_count; ++m)
        fprintf(fp, "marker %zu %d %s\n", m, t->tag_ids[m], t->names[m]);
    fputs("data\n", fp);
    for (size_t f = 0; f < t->frame_count; ++f) {
        fprintf(fp, "%zu", f);
        for (size_t m = 0; m < t->marker_count; ++m) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, m);
            if (!(s->flags & KT_SAMPLE_VALID)) {
                fputs(" 0", fp);
                continue;
            }
            fprintf(fp, " %u", (unsigned)(s->flags & (KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION | KT_SAMPLE_FILLED)));
            kt__put_double(fp, s->position.x);
            kt__put_double(fp, s->position.y);
            kt__put_double(fp, s->position.z);
            if (s->flags & KT_SAMPLE_HAS_ORIENTATION) {
                kt__put_double(fp, s->orientation.x);
                kt__put_double(fp, s->orientation.y);
                kt__put_double(fp, s->orientation.z);
                kt__put_double(fp, s->orientation.w);
            }
            kt__put_float(fp, s->confidence);
            kt__put_float(fp, s->std_dev);
        }
        fputc('\n', fp);
    }
    fputs("end\n", fp);
}

static kt_status kt__sidecar_write_checked(const char *path, const kt_marker_tracks *t)
{
    kt_atomic_file *af = NULL;
    kt_status st = kt_atomic_file_open(path, &af);
    if (st != KT_OK)
        return st;
    kt__write_body(kt_atomic_file_stream(af), t);
    return kt_atomic_file_commit(af); /* checks the stream's error flag */
}

kt_status kt_tracks_sidecar_write(const char *path, const kt_marker_tracks *tracks)
{
    if (!path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tracks_sidecar_write: path is NULL");
    kt_status st = kt__check(tracks);
    if (st != KT_OK)
        return st;
    return kt__sidecar_write_checked(path, tracks);
}

kt_status kt_tracks_write(const kt_marker_tracks *tracks, const char *trc_path, const char *sidecar_path)
{
    if (!trc_path && !sidecar_path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tracks_write: no path given");
    kt_status st = kt__check(tracks);
    if (st != KT_OK)
        return st;
    if (trc_path) {
        for (size_t m = 0; m < tracks->marker_count; ++m)
            if (strchr(tracks->names[m], '\t'))
                return kt_fail(KT_ERR_INVALID_ARG, "tracks file: marker %zu's name holds a tab (TRC fields are tabbed)",
                               m);
        st = kt_trc_write(trc_path, tracks, NULL);
        if (st != KT_OK)
            return st;
    }
    return sidecar_path ? kt__sidecar_write_checked(sidecar_path, tracks) : KT_OK;
}
