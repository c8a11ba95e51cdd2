/* capture/tracker.c: the tracker's driver: inputs checked, one worker thread per group
 * of cameras decoding and detecting (tracker_roi.c) into bounded queues, the caller's
 * thread merging the cameras' frames in capture-frame order into per-frame poses
 * (tracker_pose.c), then the track filters and the report. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "capture/tracker_internal.h"
#include "core/clock.h"

void kt_track_report_free(kt_track_report *r)
{
    if (!r)
        return;
    free(r->tags);
    r->tags = NULL;
    r->tag_count = 0;
}

kt_status kt_tracker_options_validate(const kt_tracker_options *o)
{
    if (!o)
        return KT_OK;
    kt_status s = kt_tag_detector_options_validate(&o->detector);
    if (s != KT_OK)
        return s;
    if (o->full_frame_interval < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: full_frame_interval %d, expected >= 0", o->full_frame_interval);
    if (o->body_full_frame_interval < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: body_full_frame_interval %d, expected >= 0",
                       o->body_full_frame_interval);
    if (!(o->body_region_pad >= 0.0 && o->body_region_pad <= 100.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: body_region_pad %g, expected 0..100", o->body_region_pad);
    if (!(o->roi_pad_px >= 0.0 && o->roi_pad_px <= 4096.0) || !(o->roi_pad_fraction >= 0.0 && o->roi_pad_fraction <= 100.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: roi_pad_px %g / roi_pad_fraction %g out of range", o->roi_pad_px,
                       o->roi_pad_fraction);
    if (!(o->roi_max_area >= 0.0 && o->roi_max_area <= 1.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: roi_max_area %g, expected 0..1", o->roi_max_area);
    if (!(o->coarse_decimate <= KT_TAG_QUAD_DECIMATE_MAX) || (o->coarse_decimate > 0.0 && o->coarse_decimate < 1.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: coarse_decimate %g, expected <= 0 (default / off) or 1..%g",
                       o->coarse_decimate, KT_TAG_QUAD_DECIMATE_MAX);
    if (o->threads < 0 || o->threads > KT_TRACKER_MAX_CAMERAS)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: threads %d, expected 0..%d", o->threads, KT_TRACKER_MAX_CAMERAS);
    if (o->continuity_frames < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: continuity_frames %d, expected >= 0", o->continuity_frames);
    if (!(o->view_agreement >= 0.0 && o->view_agreement <= 4.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: view_agreement %g rad, expected 0..4", o->view_agreement);
    if (!(o->min_decision_margin >= 0.0 && o->min_decision_margin < 1e6))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: min_decision_margin %g, expected >= 0", o->min_decision_margin);
    if (!(o->frame_rate >= 0.0 && o->frame_rate < 1e6))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: frame_rate %g, expected >= 0", o->frame_rate);
    if (!(o->force_frame_rate >= 0.0 && o->force_frame_rate <= 1000.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: force_frame_rate %g, expected 0 (off) or up to 1000",
                       o->force_frame_rate);
    if (!(o->pose.pixel_sigma >= 0.0) || o->pose.max_iterations < 0 || !(o->pose.continuity_ratio >= 0.0) ||
        !(o->pose.noise_floor >= 0.0))
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: pose options out of range");
    return KT_OK;
}

kt_tracker_options kt__trk_resolve(const kt_tracker_options *in)
{
    kt_tracker_options o = {0};
    if (in)
        o = *in;
    if (o.full_frame_interval == 0)
        o.full_frame_interval = KT_TRACKER_FULL_FRAME_INTERVAL_DEFAULT;
    if (o.roi_pad_px == 0.0)
        o.roi_pad_px = KT_TRACKER_ROI_PAD_PX_DEFAULT;
    if (o.roi_pad_fraction == 0.0)
        o.roi_pad_fraction = KT_TRACKER_ROI_PAD_FRACTION_DEFAULT;
    if (o.roi_max_area == 0.0)
        o.roi_max_area = KT_TRACKER_ROI_MAX_AREA_DEFAULT;
    if (o.threads == 0)
        o.threads = 2;
    if (o.continuity_frames == 0)
        o.continuity_frames = KT_TRACKER_CONTINUITY_FRAMES_DEFAULT;
    if (o.view_agreement == 0.0)
        o.view_agreement = KT_TRACKER_VIEW_AGREEMENT_DEFAULT;
    if (o.pose.pixel_sigma == 0.0)
        o.pose.pixel_sigma = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT;
    if (o.frame_rate == 0.0)
        o.frame_rate = 30.0;
    if (o.recall_frames == 0)
        o.recall_frames = KT_TRACKER_RECALL_FRAMES_DEFAULT;
    if (o.coarse_decimate == 0.0)
        o.coarse_decimate = KT_TRACKER_COARSE_DECIMATE_DEFAULT;
    if (o.body_full_frame_interval == 0)
        o.body_full_frame_interval = KT_TRACKER_BODY_FULL_FRAME_INTERVAL_DEFAULT;
    o.detector.nthreads = 1;
    return o;
}

typedef struct kt__trk {
    kt__trk_cam *cams;
    size_t n;
    int threads;
    pthread_mutex_t mu;
    pthread_cond_t data, space;
    int abort;
} kt__trk;

typedef struct kt__worker {
    kt__trk *trk;
    size_t w;
} kt__worker;

static void kt__record(kt__trk_slot *slot, kt_status s)
{
    slot->kind = KT__SLOT_ERROR;
    slot->status = s;
    snprintf(slot->detail, sizeof slot->detail, "%s", kt_status_detail());
}

/* Worker w runs cameras w, w + threads, ...: whichever of them has queue space, so one
 * camera far ahead of another on the same worker can never block the merge. */
static void *kt__worker_main(void *arg)
{
    kt__worker *wk = arg;
    kt__trk *trk = wk->trk;
    for (;;) {
        pthread_mutex_lock(&trk->mu);
        kt__trk_cam *pick = NULL;
        int live = 0;
        while (!trk->abort) {
            live = 0;
            for (size_t c = wk->w; c < trk->n; c += (size_t)trk->threads) {
                kt__trk_cam *cam = &trk->cams[c];
                if (cam->worker_done)
                    continue;
                live = 1;
                if (cam->q_count < KT__TRK_QUEUE && (!pick || cam->q_count < pick->q_count))
                    pick = cam;
            }
            if (pick || !live)
                break;
            pthread_cond_wait(&trk->space, &trk->mu);
        }
        if (trk->abort || !pick) {
            pthread_mutex_unlock(&trk->mu);
            return NULL;
        }
        kt__trk_slot *slot = &pick->slots[(pick->q_head + pick->q_count) % KT__TRK_QUEUE];
        pthread_mutex_unlock(&trk->mu);
        kt_status s = kt__trk_cam_step(pick, slot);
        if (s != KT_OK)
            kt__record(slot, s);
        pthread_mutex_lock(&trk->mu);
        pick->q_count++;
        if (slot->kind != KT__SLOT_FRAME)
            pick->worker_done = 1;
        pthread_cond_broadcast(&trk->data);
        pthread_mutex_unlock(&trk->mu);
    }
}

/* The head slot of camera c (waiting for it when threaded); NULL after an abort. */
static kt__trk_slot *kt__head(kt__trk *trk, size_t c)
{
    kt__trk_cam *cam = &trk->cams[c];
    if (trk->threads <= 1) {
        if (cam->q_count == 0) {
            kt_status s = kt__trk_cam_step(cam, &cam->slots[cam->q_head]);
            if (s != KT_OK)
                kt__record(&cam->slots[cam->q_head], s);
            cam->q_count = 1;
        }
        return &cam->slots[cam->q_head];
    }
    pthread_mutex_lock(&trk->mu);
    while (cam->q_count == 0 && !trk->abort)
        pthread_cond_wait(&trk->data, &trk->mu);
    kt__trk_slot *slot = cam->q_count ? &cam->slots[cam->q_head] : NULL;
    pthread_mutex_unlock(&trk->mu);
    return slot;
}

static void kt__pop(kt__trk *trk, size_t c)
{
    kt__trk_cam *cam = &trk->cams[c];
    if (trk->threads > 1)
        pthread_mutex_lock(&trk->mu);
    cam->q_head = (cam->q_head + 1) % KT__TRK_QUEUE;
    cam->q_count--;
    if (trk->threads > 1) {
        pthread_cond_broadcast(&trk->space);
        pthread_mutex_unlock(&trk->mu);
    }
}

static const char *kt__cam_name(const kt_track_camera *c, size_t i, char *buf, size_t cap)
{
    if (c->name)
        return c->name;
    snprintf(buf, cap, "camera %zu", i);
    return buf;
}

static kt_status kt__check_input(const kt_track_input *in)
{
    if (!in || !in->cameras || !in->markerset)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: NULL input, cameras or markerset");
    if (in->camera_count == 0 || in->camera_count > KT_TRACKER_MAX_CAMERAS)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: %zu cameras, expected 1..%d", in->camera_count,
                       KT_TRACKER_MAX_CAMERAS);
    if (in->markerset->tag_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: the markerset has no tags: nothing to track");
    kt_status s = kt_markerset_validate(in->markerset, NULL);
    if (s != KT_OK)
        return s;
    for (size_t c = 0; c < in->camera_count; ++c) {
        char nb[32];
        const kt_track_camera *tc = &in->cameras[c];
        if (!tc->video_path)
            return kt_fail(KT_ERR_INVALID_ARG, "tracker: %s has no video path", kt__cam_name(tc, c, nb, sizeof nb));
        if (kt_camera_validate(&tc->camera) != KT_OK) {
            char detail[KT_STATUS_DETAIL_MAX];
            snprintf(detail, sizeof detail, "%s", kt_status_detail());
            return kt_fail(KT_ERR_INVALID_ARG, "tracker: %s: %s", kt__cam_name(tc, c, nb, sizeof nb), detail);
        }
    }
    return KT_OK;
}

static void kt__free_cams(kt__trk_cam *cams, size_t n)
{
    for (size_t c = 0; c < n; ++c)
        kt__trk_cam_free(&cams[c]);
    free(cams);
}

static kt_status kt__open_cams(const kt_track_input *in, const kt_tracker_options *o, kt__trk_cam *cams,
                               double *rate)
{
    for (size_t c = 0; c < in->camera_count; ++c) {
        kt__trk_cam *cam = &cams[c];
        const kt_track_camera *tc = &in->cameras[c];
        char nb[32];
        cam->index = c;
        cam->src = tc;
        cam->ms = in->markerset;
        cam->o = o;
        cam->camera = &tc->camera;
        kt_status s = kt_video_open(tc->video_path, &cam->reader);
        if (s != KT_OK)
            return s;
        kt_video_info info = kt_video_reader_info(cam->reader);
        if (info.width != tc->camera.width || info.height != tc->camera.height)
            return kt_fail(KT_ERR_INVALID_ARG, "tracker: video '%s' is %dx%d but its camera (%s) is %dx%d",
                           tc->video_path, info.width, info.height, kt__cam_name(tc, c, nb, sizeof nb),
                           tc->camera.width, tc->camera.height);
        if (c == 0)
            *rate = o->force_frame_rate > 0.0 ? o->force_frame_rate
                                              : (info.frame_rate > 0.0 ? info.frame_rate : o->frame_rate);
        kt_track_clock_init(&cam->clock, *rate);
        if ((s = kt_image_create(info.width, info.height, &cam->frame)) != KT_OK)
            return s;
        if ((s = kt__trk_cam_init(cam, info.width, info.height)) != KT_OK)
            return s;
        for (size_t q = 0; q < KT__TRK_QUEUE; ++q) {
            if (!(cam->slots[q].d = calloc(cam->capacity, sizeof *cam->slots[q].d)))
                return kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: detection queue");
            if ((s = kt_image_create(info.width, info.height, &cam->slots[q].img)) != KT_OK)
                return s;
        }
        if (o->overlay_dir) {
            char path[4096];
            snprintf(path, sizeof path, "%s/cam%zu_overlay.avi", o->overlay_dir, c);
            kt_video_writer_options wo = {0};
            wo.width = info.width;
            wo.height = info.height;
            wo.frame_rate = *rate;
            if ((s = kt_video_writer_open(path, &wo, &cam->overlay)) != KT_OK)
                return s;
        }
    }
    return KT_OK;
}

/* Growable per-frame rows (frames x tags samples): the tracks themselves. */
typedef struct kt__rows {
    kt_marker_sample *s;
    size_t frames, cap;
} kt__rows;

static kt_status kt__rows_reach(kt__rows *r, size_t frames, size_t tags)
{
    if (frames <= r->frames)
        return KT_OK;
    if (frames > r->cap) {
        size_t cap = r->cap ? r->cap : 256;
        while (cap < frames)
            cap *= 2;
        kt_marker_sample *p = realloc(r->s, cap * tags * sizeof *p);
        if (!p)
            return kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: tracks of %zu frames", frames);
        r->s = p;
        r->cap = cap;
    }
    for (size_t i = r->frames * tags; i < frames * tags; ++i) {
        memset(&r->s[i], 0, sizeof r->s[i]);
        r->s[i].orientation = kt_quat_identity();
    }
    r->frames = frames;
    return KT_OK;
}

static kt_status kt__finish_report(const kt_track_input *in, const kt__trk_cam *cams, const kt__trk_pose_state *ps,
                                   const kt_marker_tracks *t, const kt_track_outlier_counts *oc, const size_t *filled,
                                   kt_track_report *r)
{
    r->camera_count = in->camera_count;
    for (size_t c = 0; c < in->camera_count; ++c) {
        r->cameras[c] = cams[c].rep;
        r->cameras[c].roi_hit_rate =
            cams[c].rep.roi_predicted ? (double)cams[c].rep.roi_hits / (double)cams[c].rep.roi_predicted : 0.0;
    }
    if (!t)
        return KT_OK;
    const size_t nt = in->markerset->tag_count;
    r->tags = calloc(nt, sizeof *r->tags);
    if (!r->tags)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: report");
    r->tag_count = nt;
    r->frame_count = t->frame_count;
    r->frame_rate = t->frame_rate;
    r->pose_failures = ps->pose_failures;
    for (size_t k = 0; k < nt; ++k) {
        kt_track_tag_report *tr = &r->tags[k];
        tr->id = in->markerset->tags[k].id;
        double conf = 0.0;
        for (size_t f = 0; f < t->frame_count; ++f) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, k);
            if (!(s->flags & KT_SAMPLE_VALID) || (s->flags & KT_SAMPLE_FILLED))
                continue;
            tr->frames_tracked++;
            conf += s->confidence;
        }
        tr->frames_multiview = ps->multiview[k];
        tr->frames_filled = filled ? filled[k] : 0;
        tr->fraction_tracked = t->frame_count ? (double)tr->frames_tracked / (double)t->frame_count : 0.0;
        tr->mean_confidence = tr->frames_tracked ? conf / (double)tr->frames_tracked : 0.0;
        tr->mean_reprojection_px = ps->measured[k] ? ps->sum_rms[k] / (double)ps->measured[k] : 0.0;
        if (oc)
            tr->outliers = oc[k];
    }
    return KT_OK;
}

/* The merge: capture frame after capture frame, the cameras whose next frame it is. */
static kt_status kt__merge(kt__trk *trk, const kt_track_input *in, const kt_tracker_options *o, kt_progress *progress,
                           kt__trk_pose_state *ps, kt__rows *rows, kt__trk_view *views, size_t *view_count,
                           kt__trk_cross *cross, double *seconds_pose)
{
    kt__trk_slot *heads[KT_TRACKER_MAX_CAMERAS];
    const size_t nc = in->camera_count, nt = in->markerset->tag_count;
    for (;;) {
        int64_t f = INT64_MAX;
        for (size_t c = 0; c < nc; ++c) {
            kt__trk_slot *h = kt__head(trk, c);
            if (!h)
                return kt_fail(KT_ERR_INTERNAL, "tracker: worker stopped");
            if (h->kind == KT__SLOT_ERROR)
                return kt_fail(h->status, "%s", h->detail);
            if (h->kind == KT__SLOT_FRAME && h->capture_frame < f)
                f = h->capture_frame;
        }
        if (f == INT64_MAX)
            return KT_OK;
        for (size_t c = 0; c < nc; ++c) {
            kt__trk_slot *h = &trk->cams[c].slots[trk->cams[c].q_head];
            heads[c] = h->kind == KT__SLOT_FRAME && h->capture_frame == f ? h : NULL;
        }
        if (!o->no_recall) {
            double t0 = kt_clock_seconds();
            kt_status s = kt__trk_cross_recall(cross, trk->cams, nc, heads, rows->s, rows->frames, f);
            cross->seconds += kt_clock_seconds() - t0;
            if (s != KT_OK)
                return s;
        }
        memset(view_count, 0, nt * sizeof *view_count);
        for (size_t c = 0; c < nc; ++c) {
            kt__trk_slot *h = heads[c];
            if (!h)
                continue;
            if (o->on_detections)
                o->on_detections(o->on_detections_user, c, f, h->d, h->count);
            for (size_t k = 0; k < h->count; ++k) {
                int t = kt__trk_tag_index(in->markerset, h->d[k].id);
                if (t < 0)
                    continue;
                kt__trk_view *v = &views[(size_t)t * nc + view_count[t]++];
                v->camera = c;
                v->det = &h->d[k];
            }
        }
        kt_status s = kt__rows_reach(rows, (size_t)f + 1, nt);
        if (s != KT_OK)
            return s;
        double t0 = kt_clock_seconds();
        kt__trk_pose_frame(ps, f, views, view_count, &rows->s[(size_t)f * nt]);
        *seconds_pose += kt_clock_seconds() - t0;
        for (size_t c = 0; c < nc; ++c) {
            kt__trk_slot *h = heads[c];
            if (!h)
                continue;
            if (trk->cams[c].overlay) {
                double t1 = kt_clock_seconds();
                kt__trk_draw_detections(h->img, h->d, h->count);
                s = kt_video_writer_write_gray(trk->cams[c].overlay, h->img);
                trk->cams[c].rep.seconds_overlay += kt_clock_seconds() - t1;
                if (s != KT_OK)
                    return s;
            }
            kt__pop(trk, c);
        }
        if (progress)
            kt_progress_update(progress, (size_t)f + 1);
    }
}

kt_status kt_track_videos(const kt_track_input *in, const kt_tracker_options *opts, kt_progress *progress,
                          kt_marker_tracks **out, kt_track_report *report)
{
    double t_start = kt_clock_seconds();
    if (report)
        memset(report, 0, sizeof *report);
    if (!out)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: NULL output");
    kt_status s = kt__check_input(in);
    if (s == KT_OK)
        s = kt_tracker_options_validate(opts);
    if (s != KT_OK)
        return s;
    const size_t nc = in->camera_count, nt = in->markerset->tag_count;
    kt_tracker_options o = kt__trk_resolve(opts);
    if (o.filter.cutoff_hz < 0.0)
        return kt_fail(KT_ERR_INVALID_ARG, "tracker: filter cutoff_hz %g, expected >= 0", o.filter.cutoff_hz);

    kt__trk trk;
    memset(&trk, 0, sizeof trk);
    trk.n = nc;
    /* Detection workers: up to one per camera; with threads to spare (>= 2 per camera)
     * each camera also decodes on a thread of its own. */
    trk.threads = (size_t)o.threads > nc ? (int)nc : o.threads;
    const int decoders = (size_t)o.threads >= 2 * nc;
    trk.cams = calloc(nc, sizeof *trk.cams);
    kt__trk_pose_state ps;
    memset(&ps, 0, sizeof ps);
    ps.ms = in->markerset;
    ps.o = &o;
    ps.cams = in->cameras;
    ps.camera_count = nc;
    ps.prev_q = calloc(nt, sizeof *ps.prev_q);
    ps.prev_frame = calloc(nt, sizeof *ps.prev_frame);
    ps.sum_rms = calloc(nt, sizeof *ps.sum_rms);
    ps.multiview = calloc(nt, sizeof *ps.multiview);
    ps.measured = calloc(nt, sizeof *ps.measured);
    kt__trk_view *views = calloc(nt * nc, sizeof *views);
    size_t *view_count = calloc(nt, sizeof *view_count);
    kt__rows rows = {0};
    kt__trk_cross cross;
    memset(&cross, 0, sizeof cross);
    kt_marker_tracks *tracks = NULL;
    kt_track_outlier_counts *oc = calloc(nt, sizeof *oc);
    size_t *filled = calloc(nt, sizeof *filled);
    pthread_t tid[KT_TRACKER_MAX_CAMERAS];
    kt__worker wk[KT_TRACKER_MAX_CAMERAS];
    int started = 0, sync_ok = 0;
    double rate = 0.0, seconds_pose = 0.0, seconds_filter = 0.0;
    if (!trk.cams || !ps.prev_q || !ps.prev_frame || !ps.sum_rms || !ps.multiview || !ps.measured || !views ||
        !view_count || !oc || !filled) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: state for %zu cameras x %zu tags", nc, nt);
        goto done;
    }
    for (size_t t = 0; t < nt; ++t)
        ps.prev_frame[t] = INT64_MIN;
    if ((s = kt__open_cams(in, &o, trk.cams, &rate)) != KT_OK)
        goto done;
    for (size_t c = 0; c < nc && decoders; ++c) {
        kt__trk_cam *cam = &trk.cams[c];
        cam->decoder = &cam->decoder_store;
        if ((s = kt__trk_decoder_start(cam->decoder, cam->reader, cam->width, cam->height)) != KT_OK)
            goto done;
    }
    if (progress) {
        kt_video_info info = kt_video_reader_info(trk.cams[0].reader);
        kt_progress_begin(progress, "track", info.frame_count);
    }
    if (trk.threads > 1) {
        if (pthread_mutex_init(&trk.mu, NULL) != 0 || pthread_cond_init(&trk.data, NULL) != 0 ||
            pthread_cond_init(&trk.space, NULL) != 0) {
            s = kt_fail(KT_ERR_DEPENDENCY, "tracker: pthread init failed");
            goto done;
        }
        sync_ok = 1;
        for (int w = 0; w < trk.threads; ++w) {
            wk[w].trk = &trk;
            wk[w].w = (size_t)w;
            int e = pthread_create(&tid[w], NULL, kt__worker_main, &wk[w]);
            if (e != 0) {
                s = kt_fail(KT_ERR_DEPENDENCY, "tracker: pthread_create: %s", strerror(e));
                goto done;
            }
            ++started;
        }
    }
    if (!o.no_recall) {
        kt_tag_detector_options dopt = o.detector;
        dopt.family = in->markerset->family;
        cross.box_capacity = 2 * nt;
        if (!(cross.boxes = calloc(cross.box_capacity, sizeof *cross.boxes))) {
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "tracker: recall regions");
            goto done;
        }
        if ((s = kt_tag_detector_create(&dopt, &cross.det)) != KT_OK)
            goto done;
    }
    s = kt__merge(&trk, in, &o, progress, &ps, &rows, views, view_count, &cross, &seconds_pose);
    if (s != KT_OK)
        goto done;
    if ((s = kt_marker_tracks_create(nt, rows.frames, rate, &tracks)) != KT_OK)
        goto done;
    for (size_t t = 0; t < nt; ++t) {
        tracks->tag_ids[t] = in->markerset->tags[t].id;
        char name[KT_MARKER_NAME_MAX];
        snprintf(name, sizeof name, "tag%d", in->markerset->tags[t].id);
        if ((s = kt_marker_tracks_set_name(tracks, t, name)) != KT_OK)
            goto done;
    }
    if (rows.frames)
        memcpy(tracks->samples, rows.s, rows.frames * nt * sizeof *rows.s);
    if (!o.no_filter && rows.frames > 0) {
        double t0 = kt_clock_seconds();
        if ((s = kt_track_filter_options_validate(&o.filter, rate)) != KT_OK ||
            (s = kt_track_filter_run(tracks, &o.filter, oc, filled)) != KT_OK)
            goto done;
        seconds_filter = kt_clock_seconds() - t0;
    }
    for (size_t c = 0; c < nc; ++c)
        if (trk.cams[c].overlay) {
            kt_video_writer *w = trk.cams[c].overlay;
            trk.cams[c].overlay = NULL;
            if (kt_video_writer_frame_count(w) > 0) {
                if ((s = kt_video_writer_commit(w)) != KT_OK)
                    goto done;
            } else {
                kt_video_writer_abort(w);
            }
        }
done:
    if (started > 0) {
        pthread_mutex_lock(&trk.mu);
        trk.abort = 1;
        pthread_cond_broadcast(&trk.space);
        pthread_cond_broadcast(&trk.data);
        pthread_mutex_unlock(&trk.mu);
        for (int w = 0; w < started; ++w)
            pthread_join(tid[w], NULL);
    }
    if (sync_ok) {
        pthread_mutex_destroy(&trk.mu);
        pthread_cond_destroy(&trk.data);
        pthread_cond_destroy(&trk.space);
    }
    if (progress && trk.cams && s == KT_OK)
        kt_progress_end(progress);
    for (size_t c = 0; c < nc && trk.cams; ++c)
        if (trk.cams[c].decoder) {
            kt__trk_decoder_stop(trk.cams[c].decoder);
            trk.cams[c].rep.seconds_decode = trk.cams[c].decoder->seconds;
            trk.cams[c].decoder = NULL;
        }
    if (report && trk.cams) {
        char detail[KT_STATUS_DETAIL_MAX];
        snprintf(detail, sizeof detail, "%s", kt_status_detail());
        kt_status rs = kt__finish_report(in, trk.cams, &ps, s == KT_OK ? tracks : NULL, oc, o.no_filter ? NULL : filled,
                                         report);
        if (s == KT_OK)
            s = rs;
        else
            kt_fail(s, "%s", detail);
        for (size_t c = 0; c < nc; ++c) {
            report->cameras[c].recall_regions += cross.regions[c];
            report->cameras[c].recall_hits += cross.hits[c];
            report->cameras[c].detections += cross.hits[c];
        }
        report->seconds_cross_recall = cross.seconds;
        report->seconds_pose = seconds_pose;
        report->seconds_filter = seconds_filter;
        report->seconds_total = kt_clock_seconds() - t_start;
        report->threads = o.threads;
    }
    if (trk.cams)
        kt__free_cams(trk.cams, nc);
    kt_tag_detector_destroy(cross.det);
    free(cross.boxes);
    free(ps.prev_q);
    free(ps.prev_frame);
    free(ps.sum_rms);
    free(ps.multiview);
    free(ps.measured);
    free(views);
    free(view_count);
    free(rows.s);
    free(oc);
    free(filled);
    if (s != KT_OK) {
        kt_marker_tracks_destroy(tracks);
        return s;
    }
    *out = tracks;
    return KT_OK;
}

void kt_track_report_print(const kt_track_report *r, FILE *f)
{
    if (!r || !f)
        return;
    fprintf(f,
            "tracker: %zu frames at %.3f fps, %d thread(s), %.2f s (cross-camera recall %.2f s, pose %.2f s, filter "
            "%.3f s), %zu failed fits\n",
            r->frame_count, r->frame_rate, r->threads, r->seconds_total, r->seconds_cross_recall, r->seconds_pose,
            r->seconds_filter, r->pose_failures);
    for (size_t c = 0; c < r->camera_count; ++c) {
        const kt_track_camera_report *k = &r->cameras[c];
        fprintf(f,
                "  camera %zu: %zu read, %zu dropped, %zu duplicated, %zu outside; %zu detections; %zu full-frame, "
                "%zu ROI passes, ROI hit rate %.3f; %zu recall regions, %zu recall hits; %zu detections of ids "
                "outside the markerset (ignored); decode %.2f s, detect %.2f s\n",
                c, k->frames_read, k->frames_dropped, k->frames_duplicated, k->frames_outside, k->detections,
                k->full_frame_passes, k->roi_passes, k->roi_hit_rate, k->recall_regions, k->recall_hits,
                k->foreign_detections, k->seconds_decode, k->seconds_detect);
    }
    for (size_t t = 0; t < r->tag_count; ++t) {
        const kt_track_tag_report *k = &r->tags[t];
        fprintf(f, "  tag %3d: tracked %5.1f %% (%zu multi-view, %zu filled), reprojection %.3f px, confidence %.3f\n",
                k->id, 100.0 * k->fraction_tracked, k->frames_multiview, k->frames_filled, k->mean_reprojection_px,
                k->mean_confidence);
    }
}
