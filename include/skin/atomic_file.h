/*
 * atomic_file.h — write-to-temporary-then-rename output (SPEC §8: no partial files).
 *
 * skin_atomic_begin() picks a temporary path in the destination's directory,
 * "<dir>/.<name>.skinvdb-tmp-XXXXXX<ext>" (the extension is kept so libraries that
 * choose a format by extension still do), and creates it empty. The writer writes to
 * tmp_path; skin_atomic_commit() flushes it to disk and renames it over the final path;
 * skin_atomic_abort() removes it. A crash leaves at most an obviously temporary file,
 * which skin_atomic_begin() sweeps when it is older than an hour.
 */
#ifndef SKIN_ATOMIC_FILE_H
#define SKIN_ATOMIC_FILE_H

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

typedef struct skin_atomic_file {
    char final_path[4096]; /* where the file lands on commit */
    char tmp_path[4096];   /* where the writer writes meanwhile */
    int active;            /* 1 between begin and commit/abort */
} skin_atomic_file_t;

/* Reserve a temporary next to `path`. Errors: directory missing or not writable. */
skin_result_t skin_atomic_begin(skin_context_t *ctx, skin_atomic_file_t *f, const char *path);

/* fsync the temporary and rename it to the final path. On failure the temporary is removed. */
skin_result_t skin_atomic_commit(skin_context_t *ctx, skin_atomic_file_t *f);

/* Remove the temporary (safe to call twice, or after commit). */
void skin_atomic_abort(skin_atomic_file_t *f);

/* Non-zero when `path` names an existing regular file that can be opened for reading. */
int skin_file_readable(const char *path);

SKIN_EXTERN_C_END

#endif
