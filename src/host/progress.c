/*
 * progress.c — bar on a terminal, plain lines otherwise (see progress.h).
 */
#define _POSIX_C_SOURCE 200809L
#include "skin/progress.h"

#include <string.h>
#include <unistd.h>

void skin_progress_init(skin_progress_t *p, FILE *stream, int enabled)
{
    memset(p, 0, sizeof *p);
    p->stream = stream;
    p->enabled = enabled && stream;
    p->tty = stream && isatty(fileno(stream));
    p->interval = p->tty ? 0.1 : 5.0;
}

static void progress_print(skin_progress_t *p, uint64_t done, int final)
{
    double elapsed = skin_seconds() - p->t_start;
    double frac = p->total ? (double)done / (double)p->total : 1.0;
    if (frac > 1.0)
        frac = 1.0;
    double eta = frac > 0.0 ? elapsed * (1.0 - frac) / frac : 0.0;
    if (p->tty) {
        char bar[31];
        int filled = (int)(frac * 30.0);
        for (int i = 0; i < 30; ++i)
            bar[i] = i < filled ? '#' : '.';
        bar[30] = '\0';
        if (final)
            fprintf(p->stream, "\r%s [%s] 100%% %.1fs\033[K\n", p->label, bar, elapsed);
        else
            fprintf(p->stream, "\r%s [%s] %3.0f%% %.1fs, eta %.1fs\033[K", p->label, bar, 100.0 * frac, elapsed,
                    eta);
    } else if (final) {
        fprintf(p->stream, "%s: done in %.1fs\n", p->label, elapsed);
    } else {
        fprintf(p->stream, "%s: %.0f%% (%.1fs, eta %.1fs)\n", p->label, 100.0 * frac, elapsed, eta);
    }
    fflush(p->stream);
}

void skin_progress_begin(skin_progress_t *p, const char *label, uint64_t total)
{
    if (!p)
        return;
    snprintf(p->label, sizeof p->label, "%s", label);
    p->total = total;
    atomic_store(&p->done, 0);
    p->t_start = skin_seconds();
    atomic_store(&p->next_print_ms, (int64_t)(1000.0 * (p->tty ? p->interval : 2.0)));
}

void skin_progress_add(skin_progress_t *p, uint64_t units)
{
    if (!p)
        return;
    uint64_t done = atomic_fetch_add(&p->done, units) + units;
    if (!p->enabled)
        return;
    int64_t now_ms = (int64_t)(1000.0 * (skin_seconds() - p->t_start));
    int64_t due = atomic_load(&p->next_print_ms);
    if (now_ms < due)
        return;
    /* One thread wins the right to print this interval. */
    if (atomic_compare_exchange_strong(&p->next_print_ms, &due, now_ms + (int64_t)(1000.0 * p->interval)))
        progress_print(p, done, 0);
}

void skin_progress_end(skin_progress_t *p)
{
    if (!p || !p->enabled)
        return;
    /* Short stages stay silent on plain streams; a terminal always closes its bar. */
    if (p->tty || skin_seconds() - p->t_start >= 1.0)
        progress_print(p, atomic_load(&p->done), 1);
}
