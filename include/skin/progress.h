/*
 * progress.h — progress on stderr for long work (SPEC §8).
 *
 * A bar with rate and ETA when stderr is a terminal, plain lines ("label: 40% ...")
 * at most every few seconds otherwise, nothing when disabled. skin_progress_add() is
 * lock-free and may be called from any worker thread (call it per tile or per batch,
 * not per sample); whichever thread crosses the print interval prints.
 *
 * Ownership: the caller owns the struct (usually on the stack of a CLI command) and
 * points ctx->progress at it.
 */
#ifndef SKIN_PROGRESS_H
#define SKIN_PROGRESS_H

#include <stdint.h>
#include <stdio.h>

#include "skin/context.h"

SKIN_EXTERN_C_BEGIN

/* C++ adapters only pass the reporter through (its layout uses C11 atomics). */
#ifndef __cplusplus
#include <stdatomic.h>

struct skin_progress {
    FILE *stream;                  /* where to print (stderr) */
    int enabled;                   /* 0: print nothing */
    int tty;                       /* 1: redraw a bar in place; 0: plain lines */
    char label[64];                /* what is running ("render", "lut build") */
    uint64_t total;                /* units of work in this stage */
    _Atomic uint64_t done;         /* units finished so far */
    _Atomic int64_t next_print_ms; /* earliest time of the next print, ms since start */
    double t_start;                /* skin_seconds() at begin */
    double interval;               /* seconds between prints */
};
#endif

/* Set up a reporter on `stream`; tty detection from the stream's descriptor. */
void skin_progress_init(skin_progress_t *p, FILE *stream, int enabled);

/* Start a stage of `total` units (resets the count). NULL p is a no-op. */
void skin_progress_begin(skin_progress_t *p, const char *label, uint64_t total);

/* Add finished units; thread-safe and lock-free. NULL p is a no-op. */
void skin_progress_add(skin_progress_t *p, uint64_t units);

/* Finish the stage: a last line with the elapsed time. NULL p is a no-op. */
void skin_progress_end(skin_progress_t *p);

SKIN_EXTERN_C_END

#endif
