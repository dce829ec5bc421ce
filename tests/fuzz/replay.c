/*
 * replay.c — runs a fuzz target over files, for compilers without libFuzzer (fuzz.h).
 *   fuzz_<name>_replay FILE_OR_DIR...
 * LLVMFuzzerInitialize runs first where the target defines one; then every regular file is
 * fed to LLVMFuzzerTestOneInput once; a crash or sanitizer report
 * fails the run. Prints "N passed, 0 failed" like the unit tests.
 */
#define _DEFAULT_SOURCE /* DT_*, mkstemps */
#include <dirent.h>
#include <sys/stat.h>

#include "fuzz.h"

static int replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "replay: %s: cannot open\n", path);
        return -1;
    }
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    uint8_t *data = malloc(size > 0 ? (size_t)size : 1);
    size_t got = data ? fread(data, 1, (size_t)(size > 0 ? size : 0), f) : 0;
    fclose(f);
    if (!data || got != (size_t)(size > 0 ? size : 0)) {
        free(data);
        fprintf(stderr, "replay: %s: cannot read\n", path);
        return -1;
    }
    LLVMFuzzerTestOneInput(data, got);
    free(data);
    return 0;
}

static int replay_path(const char *path, int *count)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        fprintf(stderr, "replay: %s: no such file or folder\n", path);
        return -1;
    }
    if (!S_ISDIR(st.st_mode)) {
        ++*count;
        return replay_file(path);
    }
    DIR *d = opendir(path);
    if (!d)
        return -1;
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        char child[4096];
        snprintf(child, sizeof child, "%s/%s", path, e->d_name);
        if (replay_path(child, count) != 0)
            rc = -1;
    }
    closedir(d);
    return rc;
}

/* Defined by the targets that need a set-up before the first input (fuzz_oiio.h), as libFuzzer
 * would call it. */
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

int main(int argc, char **argv)
{
    int count = 0, rc = 0;
    if (LLVMFuzzerInitialize)
        LLVMFuzzerInitialize(&argc, &argv);
    for (int i = 1; i < argc; ++i)
        if (replay_path(argv[i], &count) != 0)
            rc = 1;
    if (count == 0) {
        fprintf(stderr, "replay: no inputs\n");
        rc = 1;
    }
    printf("%d passed, %d failed\n", rc ? 0 : count, rc ? 1 : 0);
    return rc;
}
