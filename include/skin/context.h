/*
 * context.h — result codes, the one-message error convention and the host context.
 *
 * Every host function takes a skin_context_t * and returns a skin_result_t. On failure
 * it records one message, "<file or option>: <what>", through skin_error(); the CLI
 * prints it as "skinvdb: error: <message>" and exits with skin_result_exit_code():
 * 2 for bad input or usage, 1 for a runtime failure (SPEC §8). Library code never
 * calls exit().
 *
 * Ownership: the context does not own the progress reporter or the interrupt flag; it
 * only points at them. A zero-initialised context is valid (no progress, no interrupt).
 */
#ifndef SKIN_CONTEXT_H
#define SKIN_CONTEXT_H

#include <signal.h>

#include "skin/compat.h"

SKIN_EXTERN_C_BEGIN

typedef enum skin_result {
    SKIN_OK = 0,
    SKIN_ERR_USAGE,       /* bad command line: unknown flag, missing value (exit 2) */
    SKIN_ERR_BAD_VALUE,   /* a parameter outside its range, NaN (exit 2) */
    SKIN_ERR_BAD_INPUT,   /* a file that exists but is malformed (exit 2) */
    SKIN_ERR_NOT_FOUND,   /* a file that does not exist or cannot be opened (exit 2) */
    SKIN_ERR_IO,          /* a read or write failed at run time: disk full, EIO (exit 1) */
    SKIN_ERR_NOMEM,       /* an allocation failed (exit 1) */
    SKIN_ERR_INTERRUPTED, /* the user asked us to stop (exit 1; partial results saved) */
    SKIN_ERR_RUNTIME      /* anything else that went wrong at run time (exit 1) */
} skin_result_t;

typedef struct skin_progress skin_progress_t;

typedef struct skin_context {
    skin_result_t last;                    /* code of the last recorded error */
    char message[1024];                    /* "<file or option>: <what>" */
    skin_progress_t *progress;             /* optional progress reporter (not owned) */
    volatile sig_atomic_t *interrupted;    /* optional: non-zero asks long work to stop */
    int quiet;                             /* non-zero: no informational lines on stderr */
} skin_context_t;

/* Record an error and return its code. printf-style message without a trailing newline. */
skin_result_t skin_error(skin_context_t *ctx, skin_result_t code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* A short name for a result code ("bad value", "i/o error", ...). */
const char *skin_result_string(skin_result_t code);

/* Process exit code for a result: 0 ok, 2 bad input or usage, 1 runtime failure. */
int skin_result_exit_code(skin_result_t code);

/* Non-zero once the user asked long-running work to stop (SIGINT). */
int skin_context_interrupted(const skin_context_t *ctx);

/* An informational line on stderr ("skinvdb: <message>") unless ctx->quiet. */
void skin_note(const skin_context_t *ctx, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Monotonic wall-clock seconds (for timings and progress). */
double skin_seconds(void);

SKIN_EXTERN_C_END

#endif
