/*
 * cli.h — what every subcommand of the `skinvdb` binary shares: the command table,
 * the per-run state (context, progress, --json), option parsing and JSON output.
 *
 * Conventions (SPEC §8): an error is one line "skinvdb: error: <file or option>: <what>"
 * on stderr with exit 2 for bad input or usage and 1 for a runtime failure; --json
 * prints one JSON object on stdout and nothing else goes to stdout.
 */
#ifndef SKIN_CLI_H
#define SKIN_CLI_H

#include <jansson.h>

#include "skin/context.h"
#include "skin/progress.h"

typedef struct skin_cli {
    skin_context_t ctx;       /* errors, interrupt flag, progress */
    skin_progress_t progress; /* stderr reporter */
    int json;                 /* --json: machine-readable summary on stdout */
} skin_cli_t;

typedef struct skin_command {
    const char *name;    /* "bio", "lut build", ... (two words for grouped commands) */
    const char *summary; /* one line for `skinvdb help` */
    const char *usage;   /* the full text of `skinvdb help NAME` */
    int (*run)(skin_cli_t *cli, int argc, char **argv); /* argv[0] is the first argument after the name */
} skin_command_t;

/* ---------------------------------------------------------------- options */
typedef enum skin_opt_type {
    SKIN_OPT_FLAG,   /* no value: sets *(int *)dest = 1 */
    SKIN_OPT_DOUBLE, /* finite or not: range checks belong to the command */
    SKIN_OPT_INT,    /* long long, decimal */
    SKIN_OPT_STRING, /* const char * into argv */
    SKIN_OPT_RGB     /* "r,g,b" into double[3] */
} skin_opt_type_t;

typedef struct skin_option {
    const char *name;     /* "--melanin" */
    skin_opt_type_t type;
    void *dest;           /* int *, double *, long long *, const char **, double[3] */
    int *seen;            /* optional: set to 1 when given */
} skin_option_t;

/* Parse argv against a table ending in {NULL}. Positional arguments go to positional[]
 * (at most max_positional). "--name=value" and "--name value" both work; "--json" is
 * always accepted and sets cli->json. Errors name the option. */
skin_result_t skin_cli_parse(skin_cli_t *cli, const skin_option_t *options, int argc, char **argv,
                             const char **positional, int max_positional, int *positional_count);

/* ---------------------------------------------------------------- output */
/* Print an error line for the context's last error and return its exit code. */
int skin_cli_fail(skin_cli_t *cli, skin_result_t code);

/* A JSON array of n doubles. */
json_t *skin_json_array(const double *values, int n);

/* Print obj to stdout (2-space indent, 10 significant digits) and release it. */
int skin_json_emit(skin_cli_t *cli, json_t *obj);

/* ---------------------------------------------------------------- commands */
extern const skin_command_t skin_cmd_bio;
extern const skin_command_t skin_cmd_slab;
extern const skin_command_t skin_cmd_merge;
extern const skin_command_t skin_cmd_render;
extern const skin_command_t skin_cmd_envmap;
extern const skin_command_t skin_cmd_compare;
extern const skin_command_t skin_cmd_voxelize;
extern const skin_command_t skin_cmd_info;
extern const skin_command_t skin_cmd_edit;

extern const skin_command_t skin_cmd_lut;
/* `lut info` and `info FILE.lut`: print (or --json) what a .lut file holds. */
int skin_cli_lut_describe(skin_cli_t *cli, const char *path);
/* `lut forward` / `lut invert` / `lut train-mlp` (cmd_lut_invert.c), run by the `lut`
 * dispatcher with the arguments after the subcommand; their `help` texts. */
int skin_cmd_lut_forward(skin_cli_t *cli, int argc, char **argv);
int skin_cmd_lut_invert(skin_cli_t *cli, int argc, char **argv);
int skin_cmd_lut_train_mlp(skin_cli_t *cli, int argc, char **argv);
extern const char skin_cmd_lut_forward_usage[];
extern const char skin_cmd_lut_invert_usage[];
extern const char skin_cmd_lut_train_mlp_usage[];

extern const skin_command_t skin_cmd_compare_modes;

#endif
