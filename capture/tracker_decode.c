/* capture/tracker_decode.c: decoding a camera's video on a thread of its own, ahead of
 * its detection (a bounded ring of decoded frames), when the tracker has threads to
 * spare (threads >= 2 x cameras, e.g. one camera and two threads). The frames and their
 * order are those of a direct read, so results do not change. */
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "capture/tracker_internal.h"
#include "core/clock.h"

static void *kt__decode_main(void *arg)
{
    kt__trk_decoder *d = arg;
    for (;;) {
        pthread_mutex_lock(&d->mu);
        while (d->count == KT__DEC_RING && !d->stop)
            pthread_cond_wait(&d->cv, &d->mu);
        if (d->stop) {
            pthread_mutex_unlock(&d->mu);
            return NULL;
        }
        size_t at = (d->head + d->count) % KT__DEC_RING;
        pthread_mutex_unlock(&d->mu);
        double t0 = kt_clock_seconds(), ts = 0.0;
        int end = 0;
        kt_status s = kt_video_read_gray(d->reader, d->img[at], &ts, &end);
        double dt = kt_clock_seconds() - t0;
        pthread_mutex_lock(&d->mu);
        d->seconds += dt;
        d->time[at] = ts;
        if (s != KT_OK) {
            d->status = s;
            snprintf(d->detail, sizeof d->detail, "%s", kt_status_detail());
        }
        d->end[at] = end || s != KT_OK;
        d->count++;
        int last = d->end[at];
        pthread_cond_broadcast(&d->cv);
        pthread_mutex_unlock(&d->mu);
        if (last)
            return NULL;
    }
}

kt_status kt__trk_decoder_start(kt__trk_decoder *d, kt_video_reader *reader, int width, int height)
{
    memset(d, 0, sizeof *d);
    d->reader = reader;
    for (size_t i = 0; i < KT__DEC_RING; ++i) {
        kt_status s = kt_image_create(width, height, &d->img[i]);
        if (s != KT_OK)
            return s;
    }
    if (pthread_mutex_init(&d->mu, NULL) != 0)
        return kt_fail(KT_ERR_DEPENDENCY, "tracker: pthread_mutex_init failed");
    d->sync_ok = 1;
    if (pthread_cond_init(&d->cv, NULL) != 0) {
        pthread_mutex_destroy(&d->mu);
        d->sync_ok = 0;
        return kt_fail(KT_ERR_DEPENDENCY, "tracker: pthread_cond_init failed");
    }
    if (pthread_create(&d->tid, NULL, kt__decode_main, d) != 0)
        return kt_fail(KT_ERR_DEPENDENCY, "tracker: cannot start a decoding thread");
    d->started = 1;
    return KT_OK;
}

kt_status kt__trk_decoder_next(kt__trk_decoder *d, kt_image **frame, double *time_s, int *end)
{
    pthread_mutex_lock(&d->mu);
    while (d->count == 0)
        pthread_cond_wait(&d->cv, &d->mu);
    size_t at = d->head;
    int e = d->end[at];
    kt_status s = d->status;
    char detail[KT_STATUS_DETAIL_MAX];
    snprintf(detail, sizeof detail, "%s", d->detail);
    if (!e) {
        /* Swap buffers: the caller's old frame becomes the ring's next decode target. */
        kt_image *tmp = d->img[at];
        d->img[at] = *frame;
        *frame = tmp;
        *time_s = d->time[at];
        d->head = (d->head + 1) % KT__DEC_RING;
        d->count--;
        pthread_cond_broadcast(&d->cv);
    }
    pthread_mutex_unlock(&d->mu);
    *end = e;
    if (e && s != KT_OK)
        return kt_fail(s, "%s", detail);
    return KT_OK;
}

void kt__trk_decoder_stop(kt__trk_decoder *d)
{
    if (d->started) {
        pthread_mutex_lock(&d->mu);
        d->stop = 1;
        pthread_cond_broadcast(&d->cv);
        pthread_mutex_unlock(&d->mu);
        pthread_join(d->tid, NULL);
        d->started = 0;
    }
    if (d->sync_ok) {
        pthread_cond_destroy(&d->cv);
        pthread_mutex_destroy(&d->mu);
        d->sync_ok = 0;
    }
    for (size_t i = 0; i < KT__DEC_RING; ++i) {
        kt_image_destroy(d->img[i]);
        d->img[i] = NULL;
    }
}
