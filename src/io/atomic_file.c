/*
 * atomic_file.c — temporary + rename output (see atomic_file.h).
 */
#define _DEFAULT_SOURCE
#include "skin/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define TMP_MARK ".skinvdb-tmp-"

/* Split `path` into directory (with trailing slash, or "") and base name. */
static void split_path(const char *path, char *dir, size_t dir_size, const char **base)
{
    const char *slash = strrchr(path, '/');
    if (!slash) {
        dir[0] = '\0';
        *base = path;
        return;
    }
    size_t n = (size_t)(slash - path) + 1;
    if (n >= dir_size)
        n = dir_size - 1;
    memcpy(dir, path, n);
    dir[n] = '\0';
    *base = slash + 1;
}

/* Remove temporaries of earlier, killed runs: ours by name, older than an hour. */
static void sweep_stale(const char *dir)
{
    DIR *d = opendir(dir[0] ? dir : ".");
    if (!d)
        return;
    time_t now = time(NULL);
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] != '.' || !strstr(e->d_name, TMP_MARK))
            continue;
        char full[4096];
        snprintf(full, sizeof full, "%s%s", dir, e->d_name);
        struct stat st;
        if (stat(full, &st) == 0 && S_ISREG(st.st_mode) && now - st.st_mtime > 3600)
            unlink(full);
    }
    closedir(d);
}

skin_result_t skin_atomic_begin(skin_context_t *ctx, skin_atomic_file_t *f, const char *path)
{
    memset(f, 0, sizeof *f);
    if (!path || !path[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "output path: empty");
    if (strlen(path) >= sizeof f->final_path - 64)
        return skin_error(ctx, SKIN_ERR_USAGE, "%s: path too long", path);
    char dir[4096];
    const char *base;
    split_path(path, dir, sizeof dir, &base);
    if (!base[0])
        return skin_error(ctx, SKIN_ERR_USAGE, "%s: names a directory, not a file", path);
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return skin_error(ctx, SKIN_ERR_USAGE, "%s: is a directory", path);
    if (dir[0] && (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)))
        return skin_error(ctx, SKIN_ERR_NOT_FOUND, "%s: directory %s does not exist", path, dir);
    sweep_stale(dir);

    const char *ext = strrchr(base, '.');
    if (!ext || ext == base)
        ext = "";
    snprintf(f->final_path, sizeof f->final_path, "%s", path);
    snprintf(f->tmp_path, sizeof f->tmp_path, "%s.%.*s%sXXXXXX%s", dir, (int)(strlen(base) - strlen(ext)), base,
             TMP_MARK, ext);
    int fd = mkstemps(f->tmp_path, (int)strlen(ext));
    if (fd < 0)
        return skin_error(ctx, SKIN_ERR_IO, "%s: cannot create a file here: %s", path, strerror(errno));
    fchmod(fd, 0644);
    close(fd);
    f->active = 1;
    return SKIN_OK;
}

skin_result_t skin_atomic_commit(skin_context_t *ctx, skin_atomic_file_t *f)
{
    if (!f->active)
        return skin_error(ctx, SKIN_ERR_RUNTIME, "%s: commit without begin", f->final_path);
    int fd = open(f->tmp_path, O_RDONLY);
    if (fd < 0 || fsync(fd) != 0) {
        int err = errno;
        if (fd >= 0)
            close(fd);
        skin_atomic_abort(f);
        return skin_error(ctx, SKIN_ERR_IO, "%s: cannot flush: %s", f->final_path, strerror(err));
    }
    close(fd);
    if (rename(f->tmp_path, f->final_path) != 0) {
        int err = errno;
        skin_atomic_abort(f);
        return skin_error(ctx, SKIN_ERR_IO, "%s: cannot rename into place: %s", f->final_path, strerror(err));
    }
    f->active = 0;
    return SKIN_OK;
}

void skin_atomic_abort(skin_atomic_file_t *f)
{
    if (f && f->active) {
        unlink(f->tmp_path);
        f->active = 0;
    }
}

int skin_file_readable(const char *path)
{
    struct stat st;
    if (!path || stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        return 0;
    return access(path, R_OK) == 0;
}
