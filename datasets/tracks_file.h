/* datasets/tracks_file.h: marker tracks on disk, as TRC (for OpenSim and other tools)
 * plus the kinetag tracks sidecar, which keeps everything TRC cannot.
 *
 * The sidecar ("kinetag-tracks 1", docs/formats.md) is a line-oriented text file: a
 * header (frame rate, start time, counts, one line per marker with its tag id and name),
 * then one line per frame, then "end". It is complete on its own: positions are in it too,
 * printed with the fewest digits that read back to the same double (at most 17), so
 * kt_tracks_sidecar_read(kt_tracks_sidecar_write(t)) gives t exactly: every flag, every
 * valid sample's position, orientation, confidence and std_dev bit for bit. Invalid
 * samples are written as a bare "0" and read back as kt_marker_tracks_create makes them
 * (flags 0, position 0, identity, confidence 0, std_dev 0), so stray bits on an invalid
 * sample are not kept. Text rather than JSON: it streams (hours of footage are written and
 * read one frame line at a time without a document tree), a truncated file is told by the
 * frame count and the "end" trailer, and errors name a line and column.
 */
#ifndef KT_DATASETS_TRACKS_FILE_H
#define KT_DATASETS_TRACKS_FILE_H

#include <stddef.h>

#include "capture/tracks.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TRACKS_MAGIC "kinetag-tracks"
#define KT_TRACKS_VERSION 1
/* Upper bounds on the header counts, checked before anything is allocated (besides the
 * check that the text is long enough to hold that many frames and markers). */
#define KT_TRACKS_MAX_MARKERS 100000u
#define KT_TRACKS_MAX_FRAMES 1000000000u

/* Writes the sidecar atomically (core/atomic_file.h, streamed: no copy of the file in
 * memory), so a failure leaves an existing file as it was. KT_ERR_INVALID_ARG, before
 * anything is written, for a name holding CR or LF, a valid sample with a non-finite value,
 * a confidence outside [0, 1], a negative std_dev or an orientation whose norm is outside
 * [0.5, 2], a frame rate or start time that is not finite; KT_ERR_IO when the file
 * cannot be written. */
kt_status kt_tracks_sidecar_write(const char *path, const kt_marker_tracks *tracks);

/* Reads a sidecar. *out is owned by the caller (kt_marker_tracks_destroy), untouched on
 * failure. KT_ERR_IO when the file cannot be read; KT_ERR_PARSE "file:line:column: what
 * was expected" for anything malformed: bad magic or version, missing or repeated header
 * keys, counts over the limits or larger than the text could hold, wrong marker or frame
 * numbering, missing or extra fields, NaN, infinity or out-of-range values, a missing
 * "end", text after it. */
kt_status kt_tracks_sidecar_read(const char *path, kt_marker_tracks **out);

/* The same from memory (`text` borrowed, `size` bytes, need not be NUL-terminated); `name`
 * stands for the file in messages. For fuzzing. */
kt_status kt_tracks_sidecar_read_string(const char *name, const char *text, size_t size, kt_marker_tracks **out);

/* Writes the tracks as TRC (datasets/trc.h: metres, tag centres, unnamed markers called
 * "tag<id>") to trc_path and as the sidecar to sidecar_path; either path may be NULL to
 * skip that file (not both). Everything is validated before either file is written; each
 * file is atomic on its own, so a failure on the second (the sidecar) leaves the new TRC
 * in place and an old sidecar as it was. */
kt_status kt_tracks_write(const kt_marker_tracks *tracks, const char *trc_path, const char *sidecar_path);

/* Reads a sidecar, or a TRC file alone (told apart by the sidecar's magic on the first
 * line). From a TRC: positions only (confidence 1, std_dev 0, no orientation), tag ids
 * from markers named "tag<id>" (else -1), the first row's time as start_time. */
kt_status kt_tracks_read(const char *path, kt_marker_tracks **out);

#ifdef __cplusplus
}
#endif

#endif
