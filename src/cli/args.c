/*
 * args.c — option parsing for every subcommand (see cli.h).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"

static skin_result_t parse_double(skin_cli_t *cli, const char *name, const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected a number, got '%s'", name, text);
    *out = v;
    return SKIN_OK;
}

static skin_result_t parse_int(skin_cli_t *cli, const char *name, const char *text, long long *out)
{
    char *end = NULL;
    errno = 0;
    long long v = strtoll(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected an integer, got '%s'", name, text);
    *out = v;
    return SKIN_OK;
}

static skin_result_t parse_rgb(skin_cli_t *cli, const char *name, const char *text, double out[3])
{
    char buf[256];
    if (strlen(text) >= sizeof buf)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: value too long", name);
    strcpy(buf, text);
    char *save = NULL, *tok = strtok_r(buf, ",", &save);
    int n = 0;
    for (; tok && n < 3; tok = strtok_r(NULL, ",", &save), ++n) {
        if (parse_double(cli, name, tok, &out[n]) != SKIN_OK)
            return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected r,g,b numbers, got '%s'", name, text);
    }
    if (n != 3 || tok)
        return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: expected three numbers r,g,b, got '%s'", name, text);
    return SKIN_OK;
}

static const skin_option_t *find_option(const skin_option_t *options, const char *name, size_t len)
{
    for (const skin_option_t *o = options; o && o->name; ++o)
        if (strlen(o->name) == len && strncmp(o->name, name, len) == 0)
            return o;
    return NULL;
}

skin_result_t skin_cli_parse(skin_cli_t *cli, const skin_option_t *options, int argc, char **argv,
                             const char **positional, int max_positional, int *positional_count)
{
    int npos = 0;
    for (int i = 0; i < argc; ++i) {
        const char *arg = argv[i];
        if (arg[0] != '-' || arg[1] == '\0' || (arg[1] != '-' && !(arg[1] >= 'a' && arg[1] <= 'z'))) {
            if (npos >= max_positional)
                return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: unexpected argument", arg);
            positional[npos++] = arg;
            continue;
        }
        const char *eq = strchr(arg, '=');
        size_t len = eq ? (size_t)(eq - arg) : strlen(arg);
        if (len == 6 && strncmp(arg, "--json", 6) == 0 && !eq) {
            cli->json = 1;
            continue;
        }
        const skin_option_t *o = find_option(options, arg, len);
        if (!o)
            return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%.*s: unknown option (see 'skinvdb help')", (int)len, arg);
        if (o->seen)
            *o->seen = 1;
        if (o->type == SKIN_OPT_FLAG) {
            if (eq)
                return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: takes no value", o->name);
            *(int *)o->dest = 1;
            continue;
        }
        const char *value = eq ? eq + 1 : NULL;
        if (!value) {
            if (i + 1 >= argc)
                return skin_error(&cli->ctx, SKIN_ERR_USAGE, "%s: missing value", o->name);
            value = argv[++i];
        }
        skin_result_t r = SKIN_OK;
        switch (o->type) {
        case SKIN_OPT_DOUBLE: r = parse_double(cli, o->name, value, (double *)o->dest); break;
        case SKIN_OPT_INT: r = parse_int(cli, o->name, value, (long long *)o->dest); break;
        case SKIN_OPT_STRING: *(const char **)o->dest = value; break;
        case SKIN_OPT_RGB: r = parse_rgb(cli, o->name, value, (double *)o->dest); break;
        case SKIN_OPT_FLAG: break;
        }
        if (r != SKIN_OK)
            return r;
    }
    if (positional_count)
        *positional_count = npos;
    return SKIN_OK;
}
