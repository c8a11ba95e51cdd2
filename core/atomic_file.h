/* core/atomic_file.h: output files that appear complete or not at all.
 *
 * Writers put their bytes into a temporary file in the target's folder
 * (".<name>.XXXXXX.tmp", mode 0666 minus the umask) and commit renames it over the
 * target, so a crash or an error never leaves a truncated file and never destroys
 * a good one (DESIGN.md, "Errors and bad input"). The rename is atomic because the
 * temporary lives on the same file system; the file and then the folder are fsynced
 * so the new content survives a power loss once commit returns.
 *
 * A writer killed before commit (SIGKILL, power loss) leaves its temporary behind. The
 * writer holds a POSIX record lock (fcntl) on it, which ends with the process, so the
 * next open of the same target removes every unlocked ".<name>.XXXXXX.tmp" beside it.
 */
#ifndef KT_CORE_ATOMIC_FILE_H
#define KT_CORE_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_atomic_file kt_atomic_file;

/* Creates the temporary next to `path` (copied). Fails with KT_ERR_IO naming the
 * folder and the reason when it cannot be created. */
kt_status kt_atomic_file_open(const char *path, kt_atomic_file **out);

/* The temporary's stream (owned by `f`; do not fclose it). */
FILE *kt_atomic_file_stream(kt_atomic_file *f);

/* The target path given to open. */
const char *kt_atomic_file_path(const kt_atomic_file *f);

/* Flushes, checks for write errors, syncs, closes and renames over the target.
 * On any failure the temporary is removed, an existing target is left as it was, and
 * KT_ERR_IO names the path and the reason. The one failure after the rename, a folder
 * fsync error, is reported as KT_ERR_IO saying the new content is in place.
 * Frees `f` either way (NULL: KT_ERR_INVALID_ARG). */
kt_status kt_atomic_file_commit(kt_atomic_file *f);

/* Closes and removes the temporary; the target is untouched. Frees `f`; NULL is fine. */
void kt_atomic_file_abort(kt_atomic_file *f);

/* For a writer whose stream reported an error (ferror): aborts as above and returns
 * KT_ERR_IO "<path>: cannot write the file: <reason>", the reason as commit gives it (a
 * file size limit, a full file system, else an I/O error). */
kt_status kt_atomic_file_fail_write(kt_atomic_file *f);

/* Writes `size` bytes of `data` to `path` atomically (open, write, commit). */
kt_status kt_file_write_atomic(const char *path, const void *data, size_t size);

/* Reads the whole file. On success *data (malloc'd, owned by the caller, free() it)
 * holds the bytes plus a terminating NUL not counted in *size. Outputs are untouched
 * on failure; KT_ERR_IO names the path and the reason. */
kt_status kt_file_read_all(const char *path, char **data, size_t *size);

#ifdef __cplusplus
}
#endif

#endif
