/* datasets/render_capture.c: kt_render_capture, the whole synthetic capture into one
 * folder (render.h): videos, cameras, ground truth, the actor's BVH. Every file goes
 * to a temporary first; all are renamed into place only after the last one is
 * complete, so a failure leaves no partial output.
 *
 * Cameras are rendered in parallel: thread i renders cameras i, i + T, ... of every
 * frame with a scratch of its own and writes their videos; all meet at a barrier after
 * each frame, and then the first thread writes that frame's truth while the others go
 * on to the next frame (the truth is kept for two frames, so it is never overwritten
 * while being written). A frame depends on the seed, camera and frame index only, so
 * the files are byte-identical for any thread count. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/video.h"
#include "core/atomic_file.h"
#include "core/progress.h"
#include "datasets/bvh.h"
#include "datasets/render_internal.h"

static void kt__json_truth_header(FILE *f, const kt_render_scene *s)
{
    fprintf(f, "{\n  \"format\": \"kinetag-synth-truth\",\n  \"version\": 1,\n");
    fprintf(f, "  \"frame_rate\": %.17g,\n  \"frame_count\": %zu,\n", s->frame_rate, s->frame_count);
    fprintf(f, "  \"camera_count\": %zu,\n  \"family\": \"%s\",\n", s->camera_count, s->markerset->family);
    fprintf(f, "  \"visible_fraction\": %.17g,\n  \"tags\": [", s->opt.visible_fraction);
    for (size_t t = 0; t < s->tag_count; ++t)
        fprintf(f, "%s{\"id\": %d, \"size\": %.17g}", t ? ", " : "", s->tags[t].id, s->tags[t].size);
    fprintf(f, "],\n  \"frames\": [\n");
}

static void kt__json_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.9g", v);
    else
        fprintf(f, "null");
}

/* One frame: the world poses, then per camera per tag the visibility and corners. */
static void kt__json_truth_frame(FILE *f, const kt_render_scene *s, size_t frame, const kt_render_tag_truth *truth,
                                 int last)
{
    fprintf(f, "    {\"frame\": %zu, \"time\": %.17g,\n     \"world\": [", frame, (double)frame / s->frame_rate);
    for (size_t t = 0; t < s->tag_count; ++t) {
        const kt_xform *w = &truth[t].world;
        fprintf(f, "%s\n       [%.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g]", t ? "," : "", w->t.x, w->t.y, w->t.z,
                w->q.x, w->q.y, w->q.z, w->q.w);
    }
    fprintf(f, "],\n     \"cameras\": [");
    for (size_t c = 0; c < s->camera_count; ++c) {
        const kt_render_tag_truth *tc = truth + c * s->tag_count;
        fprintf(f, "%s\n       [", c ? "," : "");
        for (size_t t = 0; t < s->tag_count; ++t) {
            const kt_render_tag_truth *o = &tc[t];
            fprintf(f, "%s\n        {\"visible\": %s, \"in_front\": %s, \"facing\": %s, \"in_image\": %s, "
                       "\"unoccluded\": %.4g, \"size_px\": %.4f, \"corners\": [",
                    t ? "," : "", o->visible ? "true" : "false", o->in_front ? "true" : "false",
                    o->facing ? "true" : "false", o->in_image ? "true" : "false", o->unoccluded, o->size_px);
            for (int q = 0; q < 4; ++q) {
                fprintf(f, "%s[", q ? ", " : "");
                kt__json_num(f, o->corners[q][0]);
                fprintf(f, ", ");
                kt__json_num(f, o->corners[q][1]);
                fprintf(f, "]");
            }
            fprintf(f, "]}");
        }
        fprintf(f, "]");
    }
    fprintf(f, "]}%s\n", last ? "" : ",");
}

/* What every render thread shares; written by the lead before the threads go. */
typedef struct kt__render_job {
    const kt_render_scene *s;
    kt_video_writer **vw;
    kt_image **img;
    kt_render_tag_truth *truth[2]; /* [camera_count * tag_count] for even and odd frames */
    FILE *truth_file;
    kt_progress *prog;
    size_t threads;
    pthread_barrier_t barrier;
    struct kt__render_worker *workers;
    /* The start gate: threads wait until every one exists and the barrier is set up
     * (go 1) or a thread could not be created (go -1: return at once). */
    pthread_mutex_t gate;
    pthread_cond_t gate_open;
    int go;
} kt__render_job;

typedef struct kt__render_worker {
    kt__render_job *job;
    size_t index;
    kt__render_scratch scratch;
    /* Whether this thread failed on an even / odd frame: each thread writes only its own,
     * and the others read it after the frame's barrier, before it can be written again. */
    int failed[2];
    kt_status status; /* the first failure, with its detail */
    char detail[KT_STATUS_DETAIL_MAX];
} kt__render_worker;

static void kt__render_thread_frames(kt__render_worker *me)
{
    kt__render_job *job = me->job;
    const kt_render_scene *s = job->s;
    size_t nc = s->camera_count, nt = s->tag_count;
    for (size_t fr = 0; fr < s->frame_count; ++fr) {
        int b = (int)(fr & 1u);
        for (size_t c = me->index; c < nc && me->status == KT_OK; c += job->threads) {
            kt__render_frame(s, &me->scratch, c, fr, job->img[c], job->truth[b] + c * nt);
            kt_status st = kt_video_writer_write_gray(job->vw[c], job->img[c]);
            if (st != KT_OK) {
                me->status = st;
                snprintf(me->detail, sizeof me->detail, "%s", kt_status_detail());
            }
        }
        me->failed[b] = me->status != KT_OK;
        if (job->threads > 1)
            pthread_barrier_wait(&job->barrier);
        int stop = 0;
        for (size_t i = 0; i < job->threads; ++i)
            stop |= job->workers[i].failed[b];
        if (stop)
            return;
        if (me->index == 0) {
            kt__json_truth_frame(job->truth_file, s, fr, job->truth[b], fr + 1 == s->frame_count);
            kt_progress_add(job->prog, nc);
        }
    }
}

static void *kt__render_thread_main(void *arg)
{
    kt__render_worker *me = arg;
    kt__render_job *job = me->job;
    pthread_mutex_lock(&job->gate);
    while (job->go == 0)
        pthread_cond_wait(&job->gate_open, &job->gate);
    int go = job->go;
    pthread_mutex_unlock(&job->gate);
    if (go > 0)
        kt__render_thread_frames(me);
    return NULL;
}

static void kt__render_gate_open(kt__render_job *job, int go)
{
    pthread_mutex_lock(&job->gate);
    job->go = go;
    pthread_cond_broadcast(&job->gate_open);
    pthread_mutex_unlock(&job->gate);
}

/* Threads for `nc` cameras: the option, else one per camera up to the processors online. */
static size_t kt__render_threads(int option, size_t nc)
{
    long n = option > 0 ? option : sysconf(_SC_NPROCESSORS_ONLN);
    size_t t = n > 0 ? (size_t)n : 1;
    return t < nc ? t : nc;
}

/* Renders every frame of every camera into the open writers and the truth frames into
 * truth_file; `truth` holds two frames. The lead (this thread) is thread 0. */
static kt_status kt__render_all(const kt_render_scene *s, kt_video_writer **vw, kt_image **img,
                                kt_render_tag_truth *truth, FILE *truth_file)
{
    kt__render_job job;
    memset(&job, 0, sizeof job);
    job.s = s;
    job.vw = vw;
    job.img = img;
    job.truth[0] = truth;
    job.truth[1] = truth + s->camera_count * s->tag_count;
    job.truth_file = truth_file;
    job.threads = kt__render_threads(s->opt.threads, s->camera_count);
    kt__render_worker *wk = calloc(job.threads, sizeof *wk);
    pthread_t *tid = calloc(job.threads, sizeof *tid);
    kt_status st = wk && tid ? KT_OK : kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for threads");
    job.workers = wk;
    for (size_t i = 0; st == KT_OK && i < job.threads; ++i) {
        wk[i].job = &job;
        wk[i].index = i;
        st = kt__render_scratch_init(s, &wk[i].scratch);
    }
    int sync = 0, barrier = 0;
    if (st == KT_OK && job.threads > 1) {
        sync = pthread_mutex_init(&job.gate, NULL) == 0;
        if (sync && pthread_cond_init(&job.gate_open, NULL) != 0) {
            pthread_mutex_destroy(&job.gate);
            sync = 0;
        }
        int e = sync ? pthread_barrier_init(&job.barrier, NULL, (unsigned)job.threads) : EAGAIN;
        barrier = e == 0;
        if (e != 0)
            st = kt_fail(KT_ERR_DEPENDENCY, "render: thread set-up: %s", strerror(e));
    }
    size_t started = 1;
    for (; st == KT_OK && started < job.threads; ++started) {
        int e = pthread_create(&tid[started], NULL, kt__render_thread_main, &wk[started]);
        if (e != 0)
            st = kt_fail(KT_ERR_DEPENDENCY, "render: pthread_create: %s", strerror(e));
        if (e != 0)
            break;
    }
    if (sync)
        kt__render_gate_open(&job, st == KT_OK ? 1 : -1);
    if (st == KT_OK) {
        kt_progress prog;
        job.prog = &prog;
        kt_progress_begin(&prog, "render", s->frame_count * s->camera_count);
        kt__render_thread_frames(&wk[0]);
        kt_progress_end(&prog);
    }
    for (size_t i = 1; i < started; ++i)
        pthread_join(tid[i], NULL);
    for (size_t i = 0; st == KT_OK && i < job.threads; ++i)
        if (wk[i].status != KT_OK)
            st = kt_fail(wk[i].status, "%s", wk[i].detail);
    if (barrier)
        pthread_barrier_destroy(&job.barrier);
    if (sync) {
        pthread_cond_destroy(&job.gate_open);
        pthread_mutex_destroy(&job.gate);
    }
    for (size_t i = 0; wk && i < job.threads; ++i)
        kt__render_scratch_free(&wk[i].scratch);
    free(wk);
    free(tid);
    return st;
}

kt_status kt_render_capture(const kt_motion *motion, const kt_markerset *markerset, const kt_camera *cameras,
                            size_t camera_count, const kt_render_options *options, const char *out_dir)
{
    if (!out_dir || !out_dir[0])
        return kt_fail(KT_ERR_INVALID_ARG, "kt_render_capture: an output folder is required");
    struct stat st;
    if (stat(out_dir, &st) != 0 || !S_ISDIR(st.st_mode))
        return kt_fail(KT_ERR_IO, "%s: not an existing folder", out_dir);
    kt_render_scene *s = NULL;
    kt_status rc = kt_render_scene_create(motion, markerset, cameras, camera_count, options, &s);
    if (rc != KT_OK)
        return rc;
    const char *fcc = s->opt.fourcc;
    const char *ext = fcc && strcmp(fcc, "mp4v") == 0 ? "mp4" : "avi";
    size_t nc = camera_count, nt = s->tag_count;
    kt_video_writer **vw = calloc(nc, sizeof *vw);
    kt_image **img = calloc(nc, sizeof *img);
    kt_render_tag_truth *truth = calloc(2 * nc * (nt ? nt : 1), sizeof *truth);
    kt_atomic_file *tf = NULL;
    char path[4096];
    if (!vw || !img || !truth)
        rc = kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory");
    for (size_t c = 0; rc == KT_OK && c < nc; ++c) {
        kt_video_writer_options vo = {0};
        vo.width = cameras[c].width;
        vo.height = cameras[c].height;
        vo.frame_rate = s->frame_rate;
        vo.fourcc = fcc;
        vo.quality = s->opt.quality;
        snprintf(path, sizeof path, "%s/cam%zu.%s", out_dir, c, ext);
        rc = kt_video_writer_open(path, &vo, &vw[c]);
        if (rc == KT_OK)
            rc = kt_image_create(cameras[c].width, cameras[c].height, &img[c]);
    }
    if (rc == KT_OK) {
        snprintf(path, sizeof path, "%s/truth.json", out_dir);
        rc = kt_atomic_file_open(path, &tf);
    }
    if (rc == KT_OK)
        kt__json_truth_header(kt_atomic_file_stream(tf), s);
    if (rc == KT_OK)
        rc = kt__render_all(s, vw, img, truth, kt_atomic_file_stream(tf));
    if (rc == KT_OK)
        fprintf(kt_atomic_file_stream(tf), "  ]\n}\n");
    /* Everything rendered: the small files, then the truth, then the videos. A camera
     * or BVH write is itself atomic; the videos are committed last. */
    for (size_t c = 0; rc == KT_OK && c < nc; ++c) {
        snprintf(path, sizeof path, "%s/cam%zu.json", out_dir, c);
        rc = kt_camera_write(&cameras[c], path);
    }
    if (rc == KT_OK) {
        snprintf(path, sizeof path, "%s/actor.bvh", out_dir);
        rc = kt_bvh_write(path, motion, NULL);
    }
    if (rc == KT_OK) {
        rc = kt_atomic_file_commit(tf);
        tf = NULL;
    }
    for (size_t c = 0; c < nc && vw; ++c) {
        if (!vw[c])
            continue;
        if (rc == KT_OK)
            rc = kt_video_writer_commit(vw[c]);
        else
            kt_video_writer_abort(vw[c]);
        vw[c] = NULL;
    }
    kt_atomic_file_abort(tf);
    for (size_t c = 0; c < nc && img; ++c)
        kt_image_destroy(img[c]);
    free(img);
    free(vw);
    free(truth);
    kt_render_scene_destroy(s);
    return rc;
}
