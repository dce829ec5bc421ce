/*
 * test_files.h — a scratch folder for a test binary that writes files:
 * "$SKIN_TEST_TMP/<name>.<pid>" (SKIN_TEST_TMP unset or empty: /tmp), paths inside it,
 * whether a file exists, how many names contain a part (temporaries: "skinvdb-tmp"),
 * and its removal with every file in it (one level; sub-folders must be empty).
 *
 * One folder per binary (test_dir_, set by test_dir_init); header-only, for tests/.
 */
#ifndef SKIN_TEST_FILES_H
#define SKIN_TEST_FILES_H

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char test_dir_[1024];

static inline void test_dir_init(const char *name)
{
    const char *base = getenv("SKIN_TEST_TMP");
    if (!base || !base[0])
        base = "/tmp";
    mkdir(base, 0755);
    snprintf(test_dir_, sizeof test_dir_, "%s/%s.%ld", base, name, (long)getpid());
    mkdir(test_dir_, 0755);
}

static inline const char *test_file(const char *name, char *out, size_t size)
{
    snprintf(out, size, "%s/%s", test_dir_, name);
    return out;
}

static inline int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Files in the test folder whose name contains `part`. */
static inline int count_files_with(const char *part)
{
    DIR *d = opendir(test_dir_);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL)
        n += strstr(e->d_name, part) != NULL;
    if (d)
        closedir(d);
    return n;
}

static inline void test_dir_remove(void)
{
    DIR *d = opendir(test_dir_);
    struct dirent *e;
    char path[2048];
    while (d && (e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", test_dir_, e->d_name);
        if (unlink(path) != 0)
            rmdir(path);
    }
    if (d)
        closedir(d);
    rmdir(test_dir_);
}

#endif
