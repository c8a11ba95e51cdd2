/* capture/tracker_roi.c: one camera's frames placed by time, and tag detection in regions
 * of interest predicted from the previous frames.
 *
 * Prediction: constant velocity on each corner over frame slots, c(k) = c_last + (c_last -
 * c_prev) (k - s_last) / (s_last - s_prev), the simplest motion model of the tracking
 * literature (a Kalman filter's prediction step without the covariance); its error is the
 * tag's acceleration over one frame, which the padding covers.
 *
 * Regions are aligned outwards to KT__ALIGN pixels so the detector's decimation grid and
 * its 4-pixel threshold tiles (on the decimated image, Olson 2011 section 3.2 / apriltag.c
 * threshold) fall on the same pixels as in the full frame: away from a region's edge the
 * crop gives the full frame's binarisation, hence the same quads and corners.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "capture/tracker_internal.h"
#include "core/clock.h"

#define KT__ALIGN 16
/* A region's detection keeps this much from a cut edge of the region: px plus a fraction
 * of the tag's size (about one cell of tag36h11's quiet ring). */
#define KT__EDGE_MARGIN_PX 2.0
#define KT__EDGE_MARGIN_FRACTION 0.15
/* A lost tag's place in the body region grows this much per frame gone, up to the cap
 * (the memory search's figures, tracker_recall.c). */
#define KT__BODY_GROWTH_PX 2.0
#define KT__BODY_GROWTH_MAX_PX 24.0
/* ... for tags last seen at most this many frames ago: those lost in the previous frame.
 * On tests/capture/test_tracker.c's 720p cameras it keeps tags at the edge of a partial
 * view in the box (without it 96.9 % of the full frame's tag-views instead of 98.6 %); on
 * bench_track a window of 3 frames cost 0.3x of the speedup and 10 frames 0.35x, for no
 * tag more. */
#define KT__BODY_LOST_FRAMES 2

void kt_track_clock_init(kt_track_clock *c, double rate)
{
    c->rate = rate;
    c->t_first = 0.0;
    c->last_slot = -1;
}

bool kt_track_clock_place(kt_track_clock *c, double t, int64_t *slot, size_t *dropped)
{
    if (!isfinite(t))
        return false;
    if (c->last_slot < 0) {
        c->t_first = t;
        c->last_slot = 0;
        *slot = 0;
        *dropped = 0;
        return true;
    }
    double s = floor((t - c->t_first) * c->rate + 0.5);
    if (!(s > (double)c->last_slot) || s > 9e15)
        return false;
    int64_t k = (int64_t)s;
    *dropped = (size_t)(k - c->last_slot - 1);
    *slot = k;
    c->last_slot = k;
    return true;
}

int kt__trk_tag_index(const kt_markerset *ms, int id)
{
    for (size_t i = 0; i < ms->tag_count; ++i)
        if (ms->tags[i].id == id)
            return (int)i;
    return -1;
}

static int kt__cmp_det(const void *pa, const void *pb)
{
    const kt_tag_detection *a = pa, *b = pb;
    if (a->id != b->id)
        return (a->id > b->id) - (a->id < b->id);
    const double *x = &a->corners[0][0], *y = &b->corners[0][0];
    for (int i = 0; i < 8; ++i)
        if (x[i] != y[i])
            return (x[i] > y[i]) - (x[i] < y[i]);
    return 0;
}

/* Adds the markerset's detections among d[0..n) (shifted by dx, dy) to c->acc; a second
 * detection of one id keeps the higher decision margin (new_only: the first). */
static void kt__accumulate(kt__trk_cam *c, const kt_tag_detection *d, size_t n, int dx, int dy, int new_only,
                           int count_foreign, size_t *count)
{
    for (size_t i = 0; i < n; ++i) {
        if (kt__trk_tag_index(c->ms, d[i].id) < 0) {
            c->rep.foreign_detections += count_foreign != 0;
            continue;
        }
        if (d[i].decision_margin < c->o->min_decision_margin)
            continue;
        kt_tag_detection e = d[i];
        e.center[0] += dx;
        e.center[1] += dy;
        for (int q = 0; q < 4; ++q) {
            e.corners[q][0] += dx;
            e.corners[q][1] += dy;
        }
        size_t j = 0;
        while (j < *count && c->acc[j].id != e.id)
            ++j;
        if (j < *count) {
            if (!new_only && e.decision_margin > c->acc[j].decision_margin)
                c->acc[j] = e;
        } else if (*count < c->capacity) {
            c->acc[(*count)++] = e;
        }
    }
}

static kt_status kt__detect_full(kt__trk_cam *c, const kt_image *img, size_t *count)
{
    kt_tag_detection *d = NULL;
    size_t n = 0;
    kt_status s = kt_tag_detector_detect(c->det, img, &d, &n);
    if (s != KT_OK)
        return s;
    *count = 0;
    kt__accumulate(c, d, n, 0, 0, 0, 1, count);
    c->rep.full_frame_passes++;
    c->frames_since_full = 0;
    return KT_OK;
}

static int kt__overlap(const kt__trk_box *a, const kt__trk_box *b)
{
    return a->x0 < b->x1 && b->x0 < a->x1 && a->y0 < b->y1 && b->y0 < a->y1;
}

bool kt__trk_box_around(const kt__trk_cam *c, const double p[8], double extra, kt__trk_box *out)
{
    const int W = c->width, H = c->height;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int q = 0; q < 8; ++q) {
        if (!isfinite(p[q]))
            return false;
        lo[q & 1] = fmin(lo[q & 1], p[q]);
        hi[q & 1] = fmax(hi[q & 1], p[q]);
    }
    double size = sqrt(fmax(hi[0] - lo[0], 0.0) * fmax(hi[1] - lo[1], 0.0));
    double pad = fmax(c->o->roi_pad_px, c->o->roi_pad_fraction * size) + extra;
    double x0 = floor((lo[0] - pad) / KT__ALIGN) * KT__ALIGN, y0 = floor((lo[1] - pad) / KT__ALIGN) * KT__ALIGN;
    double x1 = ceil((hi[0] + pad) / KT__ALIGN) * KT__ALIGN, y1 = ceil((hi[1] + pad) / KT__ALIGN) * KT__ALIGN;
    kt__trk_box b;
    b.x0 = (int)fmax(0.0, fmin(x0, W));
    b.y0 = (int)fmax(0.0, fmin(y0, H));
    b.x1 = (int)fmax(0.0, fmin(x1, W));
    b.y1 = (int)fmax(0.0, fmin(y1, H));
    if (b.x1 - b.x0 < 8 || b.y1 - b.y0 < 8)
        return false;
    *out = b;
    return true;
}

static double kt__area(int x0, int y0, int x1, int y1) { return (double)(x1 - x0) * (double)(y1 - y0); }

/* Overlapping regions are merged only when their bounding box is no larger than the two
 * apart: the detector's cost is about its area, and two diagonal neighbours' bounding box
 * can be mostly empty. A tag within the overlap is then found in both (one is kept). */
static int kt__merge_pays(const kt__trk_box *a, const kt__trk_box *b)
{
    int x0 = a->x0 < b->x0 ? a->x0 : b->x0, y0 = a->y0 < b->y0 ? a->y0 : b->y0;
    int x1 = a->x1 > b->x1 ? a->x1 : b->x1, y1 = a->y1 > b->y1 ? a->y1 : b->y1;
    return kt__area(x0, y0, x1, y1) <= kt__area(a->x0, a->y0, a->x1, a->y1) + kt__area(b->x0, b->y0, b->x1, b->y1);
}

size_t kt__trk_merge_boxes(kt__trk_box *boxes, size_t nb)
{
    for (int merged = 1; merged;) {
        merged = 0;
        for (size_t i = 0; i < nb && !merged; ++i)
            for (size_t j = i + 1; j < nb; ++j)
                if (kt__overlap(&boxes[i], &boxes[j]) && kt__merge_pays(&boxes[i], &boxes[j])) {
                    kt__trk_box *a = &boxes[i];
                    const kt__trk_box *b = &boxes[j];
                    a->x0 = a->x0 < b->x0 ? a->x0 : b->x0;
                    a->y0 = a->y0 < b->y0 ? a->y0 : b->y0;
                    a->x1 = a->x1 > b->x1 ? a->x1 : b->x1;
                    a->y1 = a->y1 > b->y1 ? a->y1 : b->y1;
                    boxes[j] = boxes[--nb];
                    merged = 1;
                    break;
                }
    }
    return nb;
}

/* Boxes around every tracked tag's predicted corners, merged until disjoint. Returns the
 * box count; *area_fraction their summed area over the image's. */
static size_t kt__predict_boxes(kt__trk_cam *c, int64_t k, double *area_fraction)
{
    size_t nb = 0;
    for (size_t t = 0; t < c->ms->tag_count; ++t) {
        const kt__trk_seen *s = &c->seen[t];
        if (!s->tracked)
            continue;
        double steps = (double)(k - s->slot_last), p[8], motion = 0.0;
        for (int q = 0; q < 8; ++q) {
            double v = s->have_prev ? (s->c_last[q] - s->c_prev[q]) / (double)(s->slot_last - s->slot_prev) : 0.0;
            p[q] = s->c_last[q] + v * steps;
            motion = fmax(motion, fabs(v * steps));
        }
        if (kt__trk_box_around(c, p, motion, &c->boxes[nb]))
            ++nb;
    }
    nb = kt__trk_merge_boxes(c->boxes, nb);
    double area = 0.0;
    for (size_t i = 0; i < nb; ++i)
        area += (double)(c->boxes[i].x1 - c->boxes[i].x0) * (double)(c->boxes[i].y1 - c->boxes[i].y0);
    *area_fraction = area / ((double)c->width * (double)c->height);
    return nb;
}

/* The body region: one box around all the tracked tags' regions (c->boxes[0..nb)) and
 * the places of tags lost in the previous frame, padded by body_region_pad times the
 * largest tracked tag's size in pixels, into c->boxes[0].
 * One actor's tags lie on one body, so a tag turning towards the camera or coming out
 * from behind a limb appears inside or next to the box of those already tracked; one
 * detection over it costs about its area, often no more than the separate regions with
 * their recall searches. *area_fraction: its area over the image's. */
static void kt__body_box(kt__trk_cam *c, int64_t k, size_t nb, double *area_fraction)
{
    /* Tags lost in the previous frame: their last place, grown as the memory search's
     * region (tracker_recall.c) grows, so a tag at the body's edge that flickers out (a
     * hand turning, a foot lifting) keeps the box over where it comes back. */
    for (size_t t = 0; t < c->ms->tag_count; ++t) {
        const kt__trk_seen *s = &c->seen[t];
        if (s->tracked || !s->ever || k - s->slot_last > KT__BODY_LOST_FRAMES || nb >= 3 * c->ms->tag_count)
            continue;
        double gone = (double)(k - s->slot_last);
        if (kt__trk_box_around(c, s->c_last, fmin(KT__BODY_GROWTH_PX * gone, KT__BODY_GROWTH_MAX_PX), &c->boxes[nb]))
            ++nb;
    }
    kt__trk_box u = c->boxes[0];
    for (size_t i = 1; i < nb; ++i) {
        const kt__trk_box *b = &c->boxes[i];
        u.x0 = b->x0 < u.x0 ? b->x0 : u.x0;
        u.y0 = b->y0 < u.y0 ? b->y0 : u.y0;
        u.x1 = b->x1 > u.x1 ? b->x1 : u.x1;
        u.y1 = b->y1 > u.y1 ? b->y1 : u.y1;
    }
    double size = 0.0;
    for (size_t t = 0; t < c->ms->tag_count; ++t) {
        const kt__trk_seen *s = &c->seen[t];
        if (!s->tracked)
            continue;
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (int q = 0; q < 8; ++q) {
            lo[q & 1] = fmin(lo[q & 1], s->c_last[q]);
            hi[q & 1] = fmax(hi[q & 1], s->c_last[q]);
        }
        size = fmax(size, fmax(hi[0] - lo[0], hi[1] - lo[1]));
    }
    double pad = c->o->body_region_pad * size;
    double x0 = floor((u.x0 - pad) / KT__ALIGN) * KT__ALIGN, y0 = floor((u.y0 - pad) / KT__ALIGN) * KT__ALIGN;
    double x1 = ceil((u.x1 + pad) / KT__ALIGN) * KT__ALIGN, y1 = ceil((u.y1 + pad) / KT__ALIGN) * KT__ALIGN;
    u.x0 = (int)fmax(0.0, x0);
    u.y0 = (int)fmax(0.0, y0);
    u.x1 = (int)fmin((double)c->width, x1);
    u.y1 = (int)fmin((double)c->height, y1);
    c->boxes[0] = u;
    *area_fraction = kt__area(u.x0, u.y0, u.x1, u.y1) / ((double)c->width * (double)c->height);
}

bool kt__trk_away_from_cut(const kt__trk_cam *c, const kt__trk_box *r, const kt_tag_detection *d)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int q = 0; q < 4; ++q)
        for (int a = 0; a < 2; ++a) {
            lo[a] = fmin(lo[a], d->corners[q][a]);
            hi[a] = fmax(hi[a], d->corners[q][a]);
        }
    double m = KT__EDGE_MARGIN_PX + KT__EDGE_MARGIN_FRACTION * sqrt((hi[0] - lo[0]) * (hi[1] - lo[1]));
    const int w = r->x1 - r->x0, h = r->y1 - r->y0;
    return (r->x0 == 0 || lo[0] >= m) && (r->y0 == 0 || lo[1] >= m) && (r->x1 == c->width || hi[0] <= w - m) &&
           (r->y1 == c->height || hi[1] <= h - m);
}

kt_status kt__trk_detect_box(kt__trk_cam *c, const kt_image *img, const kt__trk_box *b, int new_only, size_t *count)
{
    /* A view into the frame: no copy (the detector only reads). */
    kt_image view;
    view.width = b->x1 - b->x0;
    view.height = b->y1 - b->y0;
    view.stride = img->stride;
    view.buf = img->buf + (size_t)b->y0 * img->stride + (size_t)b->x0;
    kt_tag_detection *d = NULL;
    size_t n = 0;
    kt_status s = kt_tag_detector_detect(c->det, &view, &d, &n);
    if (s != KT_OK)
        return s;
    /* A tag near a cut edge of the region is dropped: part of its quiet ring or of the
     * threshold tiles around it is missing, so its quad can differ from the full frame's
     * (the tag is fully inside its own, padded region, and found there). */
    size_t kept = 0;
    for (size_t i = 0; i < n; ++i) {
        int ok = kt__trk_away_from_cut(c, b, &d[i]);
        if (ok) {
            d[kept++] = d[i];
        } else if (c->redo_count < c->capacity && kt__trk_tag_index(c->ms, d[i].id) >= 0) {
            /* Searched again in a region centred on it (kt__redo). */
            double *p = c->redo[c->redo_count].p;
            for (int q = 0; q < 4; ++q) {
                p[2 * q] = d[i].corners[q][0] + b->x0;
                p[2 * q + 1] = d[i].corners[q][1] + b->y0;
            }
            c->redo[c->redo_count++].id = d[i].id;
        }
    }
    kt__accumulate(c, d, kept, b->x0, b->y0, new_only, 0, count);
    return KT_OK;
}

/* Detection in the predicted regions; *need_full when a tracked tag was not found. */
static kt_status kt__detect_roi(kt__trk_cam *c, const kt_image *img, size_t nb, size_t *count, int *need_full)
{
    *count = 0;
    for (size_t i = 0; i < nb; ++i) {
        kt_status s = kt__trk_detect_box(c, img, &c->boxes[i], 0, count);
        if (s != KT_OK)
            return s;
    }
    c->rep.roi_passes++;
    *need_full = 0;
    for (size_t t = 0; t < c->ms->tag_count; ++t) {
        if (!c->seen[t].tracked)
            continue;
        c->rep.roi_predicted++;
        size_t j = 0;
        while (j < *count && c->acc[j].id != c->ms->tags[t].id)
            ++j;
        if (j < *count)
            c->rep.roi_hits++;
        else
            *need_full = 1;
    }
    return KT_OK;
}

static void kt__update_seen(kt__trk_cam *c, int64_t k, size_t count)
{
    for (size_t t = 0; t < c->ms->tag_count; ++t) {
        kt__trk_seen *s = &c->seen[t];
        size_t j = 0;
        while (j < count && c->acc[j].id != c->ms->tags[t].id)
            ++j;
        if (j == count) {
            /* Lost: its last place and velocity stay for the recall search. */
            s->tracked = 0;
            s->have_prev = 0;
            continue;
        }
        if (s->tracked) {
            memcpy(s->c_prev, s->c_last, sizeof s->c_prev);
            s->slot_prev = s->slot_last;
            s->have_prev = 1;
        }
        memcpy(s->c_last, &c->acc[j].corners[0][0], sizeof s->c_last);
        s->slot_last = k;
        s->tracked = 1;
        s->ever = 1;
        s->have_vel = s->have_prev;
        for (int q = 0; q < 8; ++q)
            s->vel[q] = s->have_prev ? (s->c_last[q] - s->c_prev[q]) / (double)(s->slot_last - s->slot_prev) : 0.0;
    }
}

/* Tags dropped near a cut region edge and not found elsewhere: once more, in a region
 * centred on where they were seen. */
static kt_status kt__redo(kt__trk_cam *c, const kt_image *img, size_t *count)
{
    const size_t n = c->redo_count;
    for (size_t i = 0; i < n; ++i) {
        size_t j = 0;
        while (j < *count && c->acc[j].id != c->redo[i].id)
            ++j;
        kt__trk_box b;
        if (j < *count || !kt__trk_box_around(c, c->redo[i].p, 0.0, &b))
            continue;
        kt_status s = kt__trk_detect_box(c, img, &b, 1, count);
        if (s != KT_OK)
            return s;
    }
    return KT_OK;
}

kt_status kt__trk_cam_detect(kt__trk_cam *c, const kt_image *img, int64_t k, size_t *count_out)
{
    c->redo_count = 0;
    double t0 = kt_clock_seconds();
    size_t count = 0;
    double area = 1.0;
    size_t nb = 0;
    /* While the body region runs, tags coming into view near the body are found on the
     * frame they appear, so the periodic pass (for tags far from it) can be rarer. */
    const int interval = c->body_last ? c->o->body_full_frame_interval : c->o->full_frame_interval;
    int full = c->o->full_frame_only || c->frames_since_full + 1 >= interval;
    if (!full) {
        nb = kt__predict_boxes(c, k, &area);
        /* With nothing tracked the recall searches (memory, coarse pass) look for tags
         * coming back and the periodic pass finds the rest: a full pass on every empty
         * frame would cost most when there is least to find. */
        full = (nb == 0 && (c->o->no_recall || c->rep.full_frame_passes == 0)) || area > c->o->roi_max_area;
    }
    kt_status s = KT_OK;
    int body = 0;
    if (!full && nb > 0 && !c->o->no_recall && !c->o->no_body_region) {
        kt__body_box(c, k, nb, &area);
        body = 1;
        full = area > c->o->roi_max_area;
    }
    c->body_last = body && !full;
    if (!full) {
        int need_full = 0;
        s = kt__detect_roi(c, img, body ? 1 : nb, &count, &need_full);
        /* With the recall searches a lost tag is looked for around its last place and
         * by the coarse pass; without them only a full-frame pass finds it again. */
        if (s == KT_OK && need_full && !c->o->no_full_frame_on_loss && c->o->no_recall)
            full = 1;
        else
            c->frames_since_full++;
        /* The body region stands for the per-camera recall searches (tracker.h). */
        if (s == KT_OK && !full && !c->o->no_recall && !body)
            s = kt__trk_recall(c, img, k, &count);
        if (s == KT_OK && !full)
            s = kt__redo(c, img, &count);
    }
    if (s == KT_OK && full)
        s = kt__detect_full(c, img, &count);
    if (s != KT_OK)
        return s;
    qsort(c->acc, count, sizeof c->acc[0], kt__cmp_det);
    kt__update_seen(c, k, count);
    c->rep.detections += count;
    c->rep.seconds_detect += kt_clock_seconds() - t0;
    *count_out = count;
    return KT_OK;
}

kt_status kt__trk_cam_step(kt__trk_cam *c, kt__trk_slot *slot)
{
    int64_t k = 0;
    for (;;) {
        double t0 = kt_clock_seconds(), ts = 0.0;
        int end = 0;
        kt_status s = c->decoder ? kt__trk_decoder_next(c->decoder, &c->frame, &ts, &end)
                                 : kt_video_read_gray(c->reader, c->frame, &ts, &end);
        if (!c->decoder)
            c->rep.seconds_decode += kt_clock_seconds() - t0;
        if (s != KT_OK)
            return s;
        if (end) {
            slot->kind = KT__SLOT_END;
            slot->count = 0;
            c->ended = 1;
            return KT_OK;
        }
        c->rep.frames_read++;
        size_t dropped = 0;
        if (!kt_track_clock_place(&c->clock, ts, &k, &dropped)) {
            c->rep.frames_duplicated++;
            continue;
        }
        c->rep.frames_dropped += dropped;
        if (k + c->src->camera.frame_offset < 0) {
            c->rep.frames_outside++;
            continue;
        }
        break;
    }
    size_t count = 0;
    kt_status s = kt__trk_cam_detect(c, c->frame, k, &count);
    if (s != KT_OK)
        return s;
    memcpy(slot->d, c->acc, count * sizeof *slot->d);
    slot->count = count;
    slot->kind = KT__SLOT_FRAME;
    slot->capture_frame = k + c->src->camera.frame_offset;
    /* The frame goes with its detections (the merge's recall and overlay read it); the
     * slot's old buffer, free since the slot was, takes the next decode. */
    kt_image *tmp = slot->img;
    slot->img = c->frame;
    c->frame = tmp;
    return KT_OK;
}

kt_status kt__trk_cam_init(kt__trk_cam *c, int width, int height)
{
    const size_t nt = c->ms->tag_count;
    c->width = width;
    c->height = height;
    kt_tag_detector_options dopt = c->o->detector;
    dopt.family = c->ms->family;
    kt_status s = kt_tag_detector_create(&dopt, &c->det);
    if (s != KT_OK)
        return s;
    if (!c->o->no_recall && c->o->coarse_decimate > 0.0) {
        dopt.quad_decimate = c->o->coarse_decimate;
        if ((s = kt_tag_detector_create(&dopt, &c->coarse)) != KT_OK)
            return s;
    }
    /* Room for every tag plus a few repeated ids: one detection per id is kept. */
    c->capacity = nt + 1;
    c->seen = calloc(nt, sizeof *c->seen);
    c->boxes = calloc(3 * nt, sizeof *c->boxes);
    c->acc = calloc(c->capacity, sizeof *c->acc);
    c->redo = calloc(c->capacity, sizeof *c->redo);
    if (!c->seen || !c->boxes || !c->acc || !c->redo)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: camera state");
    return KT_OK;
}

void kt__trk_cam_free(kt__trk_cam *c)
{
    if (c->decoder)
        kt__trk_decoder_stop(c->decoder);
    kt_video_close(c->reader);
    kt_image_destroy(c->frame);
    kt_tag_detector_destroy(c->det);
    kt_tag_detector_destroy(c->coarse);
    kt_video_writer_abort(c->overlay);
    free(c->seen);
    free(c->boxes);
    free(c->acc);
    free(c->redo);
    for (size_t q = 0; q < KT__TRK_QUEUE; ++q) {
        free(c->slots[q].d);
        kt_image_destroy(c->slots[q].img);
    }
    memset(c, 0, sizeof *c);
}
