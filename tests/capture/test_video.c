/* tests/capture/test_video.c: kt_video_* on real OpenCV video files: a known pattern
 * written and read back (size, count, rate, pixels within Motion-JPEG's loss), errors for
 * missing and garbage files, atomic commit and abort. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/image.h"
#include "capture/video.h"
#include "core/atomic_file.h"
#include "tests/kt_test.h"

#define W 160
#define H 120
#define FRAMES 7
#define RATE 25.0

/* A smooth gradient moving with the frame index plus a flat block whose level encodes
 * the index, so a dropped or repeated frame shows. */
static uint8_t pattern(int frame, int x, int y)
{
    if (x >= 40 && x < 72 && y >= 40 && y < 72)
        return (uint8_t)(30 + 30 * frame);
    return (uint8_t)((x + 2 * y + 5 * frame) & 0xff) / 2 + 40;
}

static void fill(kt_image *img, int frame)
{
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            img->buf[(size_t)y * img->stride + (size_t)x] = pattern(frame, x, y);
}

static void tmp_path(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "%s/video_%s", KT_TEST_TMP, name);
}

static int file_exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

/* Counts files in KT_TEST_TMP whose names start with `prefix` (leftover temporaries). */
static int count_prefixed(const char *prefix)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -c '^%s' || true", KT_TEST_TMP, prefix);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    int n = -1;
    if (fscanf(p, "%d", &n) != 1)
        n = -1;
    pclose(p);
    return n;
}

static kt_status write_video(const char *path, int frames, int quality)
{
    kt_video_writer_options o = {0};
    o.width = W;
    o.height = H;
    o.frame_rate = RATE;
    o.quality = quality;
    kt_video_writer *w = NULL;
    kt_status s = kt_video_writer_open(path, &o, &w);
    if (s != KT_OK)
        return s;
    kt_image *img = NULL;
    if ((s = kt_image_create(W, H, &img)) != KT_OK) {
        kt_video_writer_abort(w);
        return s;
    }
    for (int f = 0; f < frames && s == KT_OK; ++f) {
        fill(img, f);
        s = kt_video_writer_write_gray(w, img);
    }
    kt_image_destroy(img);
    if (s != KT_OK) {
        kt_video_writer_abort(w);
        return s;
    }
    return kt_video_writer_commit(w);
}

/* Differences from the pattern over a whole read: frame times must be k / RATE. */
typedef struct read_errors {
    int frames;
    double mean;       /* over every pixel */
    double worst;      /* anywhere */
    double flat_worst; /* inside the flat block, away from its edges */
} read_errors;

/* On a failed assertion *e keeps frames 0 and mean INFINITY. */
static void read_to_end(int *kt__failed, kt_video_reader *r, read_errors *e)
{
    *e = (read_errors){0, INFINITY, 0.0, 0.0};
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    int end = 0, frames = 0;
    double sum = 0.0;
    for (;;) {
        double t = -1.0;
        kt_status st = kt_video_read_gray(r, img, &t, &end);
        if (st != KT_OK || end) {
            kt_image_destroy(img);
            KT_ASSERT_OK(st);
            break;
        }
        KT_ASSERT_NEAR(t, frames / RATE, 1e-6);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                double d = fabs((double)img->buf[(size_t)y * img->stride + (size_t)x] - pattern(frames, x, y));
                e->worst = fmax(e->worst, d);
                if (x >= 44 && x < 68 && y >= 44 && y < 68)
                    e->flat_worst = fmax(e->flat_worst, d);
                sum += d;
            }
        ++frames;
    }
    e->frames = frames;
    e->mean = frames ? sum / ((double)frames * W * H) : INFINITY;
}

/* Writes the pattern video <tmp>/video_<name> with the default codec for its extension,
 * which must leave no temporary, and opens it: size, count, rate and fourcc as written. */
static void write_and_open(int *kt__failed, const char *name, const char *fourcc, char *path, size_t cap,
                           kt_video_reader **r)
{
    tmp_path(path, cap, name);
    remove(path);
    KT_ASSERT_OK(write_video(path, FRAMES, 0));
    KT_ASSERT(count_prefixed(".video_roundtrip") == 0);
    KT_ASSERT_OK(kt_video_open(path, r));
    kt_video_info in = kt_video_reader_info(*r);
    KT_ASSERT(in.width == W && in.height == H);
    KT_ASSERT(in.frame_count == FRAMES);
    KT_ASSERT_NEAR(in.frame_rate, RATE, 1e-6);
    KT_ASSERT_MSG(strcmp(in.fourcc, fourcc) == 0, "fourcc '%s', expected %s", in.fourcc, fourcc);
}

KT_TEST(mjpg_round_trip_keeps_size_count_rate_and_pixels)
{
    char path[512];
    kt_video_reader *r = NULL;
    write_and_open(kt__failed, "roundtrip.avi", "MJPG", path, sizeof path, &r);
    if (*kt__failed)
        return;
    /* JPEG rings at the pattern's steps (the block edge, the gradient's wrap), so the
     * maximum is bounded inside the flat block and the mean over the whole frame. */
    read_errors e;
    read_to_end(kt__failed, r, &e);
    printf("MJPG q95 round trip: mean |error| %.3f, max %.0f at steps, %.0f in the flat block (gray levels)\n",
           e.mean, e.worst, e.flat_worst);
    KT_ASSERT(e.frames == FRAMES);
    KT_ASSERT(e.mean < 1.0);
    KT_ASSERT(e.flat_worst <= 3.0);
    KT_ASSERT(e.worst <= 40.0);
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    int end = 0;
    /* Seek back to frame 3: the block encodes the index. */
    KT_ASSERT_OK(kt_video_seek(r, 3));
    KT_ASSERT(kt_video_reader_position(r) == 3);
    KT_ASSERT_OK(kt_video_read_gray(r, img, NULL, &end));
    KT_ASSERT(!end);
    KT_ASSERT_NEAR(img->buf[(size_t)56 * img->stride + 56], pattern(3, 56, 56), 3.0);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_seek(r, FRAMES));
    /* A caller image of the wrong size is an error. */
    kt_image *small = NULL;
    KT_ASSERT_OK(kt_image_create(W / 2, H, &small));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_read_gray(r, small, NULL, &end));
    kt_image_destroy(small);
    kt_image_destroy(img);
    kt_video_close(r);
}

/* The other default container: "mp4v" (MPEG-4 part 2) in .mp4 through OpenCV's FFmpeg
 * backend. Inter-frame coding at the backend's default quality is lossier than MJPG, so
 * the checks are what a reader of a user's .mp4 relies on: size, count, rate, the fourcc,
 * every frame in order (the flat block's level names the frame), and pixels near the
 * pattern. A half-written .mp4 (no moov box yet) must fail, never read as fewer frames. */
KT_TEST(mp4v_round_trip_keeps_size_count_rate_and_order)
{
    char path[512];
    kt_video_reader *r = NULL;
    write_and_open(kt__failed, "roundtrip.mp4", "mp4v", path, sizeof path, &r);
    if (*kt__failed)
        return;
    read_errors e;
    read_to_end(kt__failed, r, &e);
    printf("mp4v round trip: mean |error| %.3f, %.0f in the flat block (gray levels; frames are 30 apart)\n", e.mean,
           e.flat_worst);
    KT_ASSERT(e.frames == FRAMES);
    /* The block levels of neighbouring frames are 30 apart: within 10 names the frame. */
    KT_ASSERT(e.flat_worst <= 10.0);
    KT_ASSERT(e.mean < 4.0);
    kt_video_close(r);
    kt_image *img = NULL;
    int end = 0;

    /* The first half of the file: the index (moov) is written last, so nothing is readable. */
    char *data = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &data, &size));
    char cut[512];
    tmp_path(cut, sizeof cut, "half.mp4");
    FILE *f = fopen(cut, "wb");
    KT_ASSERT(f != NULL);
    KT_ASSERT(fwrite(data, 1, size / 2, f) == size / 2);
    fclose(f);
    free(data);
    r = NULL;
    kt_status st = kt_video_open(cut, &r);
    if (st == KT_OK) {
        /* A backend that opens it anyway must not read it as a shorter complete video. */
        int frames = 0;
        KT_ASSERT_OK(kt_image_create(W, H, &img));
        for (;;) {
            st = kt_video_read_gray(r, img, NULL, &end);
            if (st != KT_OK || end)
                break;
            ++frames;
        }
        kt_image_destroy(img);
        kt_video_close(r);
        KT_ASSERT_MSG(st != KT_OK, "half an mp4 read as %d complete frames", frames);
    } else {
        printf("half an mp4: %s\n", kt_status_detail());
        KT_ASSERT(r == NULL);
    }
}

KT_TEST(identical_frames_give_identical_files)
{
    char a[512], b[512];
    tmp_path(a, sizeof a, "same_a.avi");
    tmp_path(b, sizeof b, "same_b.avi");
    KT_ASSERT_OK(write_video(a, 3, 90));
    KT_ASSERT_OK(write_video(b, 3, 90));
    char *da = NULL, *db = NULL;
    size_t na = 0, nb = 0;
    KT_ASSERT_OK(kt_file_read_all(a, &da, &na));
    KT_ASSERT_OK(kt_file_read_all(b, &db, &nb));
    int same = na == nb && memcmp(da, db, na) == 0;
    free(da);
    free(db);
    KT_ASSERT(same);
}

KT_TEST(missing_and_garbage_files_are_errors)
{
    kt_video_reader *r = NULL;
    char path[512];
    tmp_path(path, sizeof path, "does_not_exist.avi");
    remove(path);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_video_open(path, &r));
    KT_ASSERT(strstr(kt_status_detail(), "does_not_exist.avi") != NULL);
    KT_ASSERT(r == NULL);
    tmp_path(path, sizeof path, "garbage.avi");
    static const char junk[] = "this is not a video file, just some text pretending to be one\n";
    KT_ASSERT_OK(kt_file_write_atomic(path, junk, sizeof junk));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_video_open(path, &r));
    KT_ASSERT(strstr(kt_status_detail(), "garbage.avi") != NULL);
    KT_ASSERT(r == NULL);
}

KT_TEST(truncated_file_fails_naming_the_frame)
{
    char path[512], cut[512];
    tmp_path(path, sizeof path, "full.avi");
    tmp_path(cut, sizeof cut, "cut.avi");
    KT_ASSERT_OK(write_video(path, 20, 0));
    char *d = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &d, &n));
    /* Keep the header (with its frame count) and about half the frames. */
    kt_status ws = kt_file_write_atomic(cut, d, n / 2);
    free(d);
    KT_ASSERT_OK(ws);
    kt_video_reader *r = NULL;
    kt_status s = kt_video_open(cut, &r);
    if (s != KT_OK) {
        /* A backend that rejects the cut file at open must say so as bad data. */
        KT_ASSERT_STATUS(KT_ERR_PARSE, s);
        return;
    }
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    int end = 0, frames = 0;
    while ((s = kt_video_read_gray(r, img, NULL, &end)) == KT_OK && !end)
        ++frames;
    size_t count = kt_video_reader_info(r).frame_count;
    kt_image_destroy(img);
    kt_video_close(r);
    printf("truncated video: %d frames decoded of %zu announced, status %s: %s\n", frames, count,
           kt_status_name(s), s == KT_OK ? "" : kt_status_detail());
    /* Either the container announced only what is left, or the read fails naming a frame. */
    if (count == 20) {
        KT_ASSERT_STATUS(KT_ERR_PARSE, s);
        KT_ASSERT(strstr(kt_status_detail(), "frame") != NULL);
    } else {
        KT_ASSERT(s == KT_OK && (size_t)frames + 1 >= count);
    }
}

KT_TEST(abort_leaves_no_file_and_keeps_an_existing_one)
{
    char path[512];
    tmp_path(path, sizeof path, "keep.avi");
    KT_ASSERT_OK(write_video(path, 2, 0));
    char *before = NULL, *after = NULL;
    size_t nb = 0, na = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &before, &nb));

    kt_video_writer_options o = {0};
    o.width = W;
    o.height = H;
    o.frame_rate = RATE;
    kt_video_writer *w = NULL;
    /* Temporaries an earlier crashed run left behind are not this run's. */
    int leftovers = count_prefixed(".video_keep");
    KT_ASSERT_OK(kt_video_writer_open(path, &o, &w));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    fill(img, 5);
    KT_ASSERT_OK(kt_video_writer_write_gray(w, img));
    KT_ASSERT(count_prefixed(".video_keep") == leftovers + 1);
    kt_video_writer_abort(w);
    kt_image_destroy(img);
    KT_ASSERT(count_prefixed(".video_keep") == leftovers);
    KT_ASSERT_OK(kt_file_read_all(path, &after, &na));
    int same = na == nb && memcmp(before, after, na) == 0;
    free(before);
    free(after);
    KT_ASSERT(same);

    char fresh[512];
    tmp_path(fresh, sizeof fresh, "never.avi");
    remove(fresh);
    KT_ASSERT_OK(kt_video_writer_open(fresh, &o, &w));
    kt_video_writer_abort(w);
    KT_ASSERT(!file_exists(fresh));
    KT_ASSERT(count_prefixed(".video_never") == 0);
    /* A commit without frames fails and leaves nothing. */
    KT_ASSERT_OK(kt_video_writer_open(fresh, &o, &w));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_commit(w));
    KT_ASSERT(!file_exists(fresh));
    KT_ASSERT(count_prefixed(".video_never") == 0);
}

KT_TEST(writer_rejects_bad_options_and_folders)
{
    kt_video_writer_options o = {0};
    o.width = W;
    o.height = H;
    o.frame_rate = RATE;
    kt_video_writer *w = NULL;
    KT_ASSERT_STATUS(KT_ERR_IO, kt_video_writer_open(KT_TEST_TMP "/no_such_folder/x.avi", &o, &w));
    KT_ASSERT(strstr(kt_status_detail(), "no_such_folder") != NULL);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_open(KT_TEST_TMP "/noext", &o, &w));
    o.width = 0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_open(KT_TEST_TMP "/x.avi", &o, &w));
    o.width = W;
    o.frame_rate = 0.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_open(KT_TEST_TMP "/x.avi", &o, &w));
    o.frame_rate = RATE;
    o.quality = 101;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_open(KT_TEST_TMP "/x.avi", &o, &w));
    o.quality = 0;
    /* A frame of the wrong size is rejected and the writer stays usable. */
    char path[512];
    tmp_path(path, sizeof path, "sizes.avi");
    KT_ASSERT_OK(kt_video_writer_open(path, &o, &w));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W + 1, H, &img));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_video_writer_write_gray(w, img));
    kt_image_destroy(img);
    kt_video_writer_abort(w);
    KT_ASSERT(w != NULL);
}

KT_TEST(color_writer_round_trips_bgr)
{
    char path[512];
    tmp_path(path, sizeof path, "color.avi");
    kt_video_writer_options o = {0};
    o.width = W;
    o.height = H;
    o.frame_rate = RATE;
    o.is_color = 1;
    kt_video_writer *w = NULL;
    KT_ASSERT_OK(kt_video_writer_open(path, &o, &w));
    static uint8_t bgr[H][W * 3];
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            bgr[y][3 * x + 0] = 100;
            bgr[y][3 * x + 1] = 150;
            bgr[y][3 * x + 2] = 200;
        }
    KT_ASSERT_OK(kt_video_writer_write_bgr(w, &bgr[0][0], W * 3));
    KT_ASSERT_OK(kt_video_writer_write_bgr(w, &bgr[0][0], W * 3));
    KT_ASSERT(kt_video_writer_frame_count(w) == 2);
    KT_ASSERT_OK(kt_video_writer_commit(w));
    kt_video_reader *r = NULL;
    KT_ASSERT_OK(kt_video_open(path, &r));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    int end = 0;
    KT_ASSERT_OK(kt_video_read_gray(r, img, NULL, &end));
    /* BT.601 luma of (R 200, G 150, B 100): 0.299 R + 0.587 G + 0.114 B = 159.2. */
    KT_ASSERT_NEAR(img->buf[(size_t)60 * img->stride + 80], 159.2, 0.02);
    kt_image_destroy(img);
    kt_video_close(r);
}

KT_TEST_MAIN(mjpg_round_trip_keeps_size_count_rate_and_pixels, mp4v_round_trip_keeps_size_count_rate_and_order,
             identical_frames_give_identical_files,
             missing_and_garbage_files_are_errors, truncated_file_fails_naming_the_frame,
             abort_leaves_no_file_and_keeps_an_existing_one, writer_rejects_bad_options_and_folders,
             color_writer_round_trips_bgr)
