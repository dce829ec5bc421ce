/*
 * main.c — the `skinvdb` binary: subcommand dispatch, help, --version, SIGINT.
 *
 * The only place (with the other files of src/cli/) that parses arguments and decides
 * exit codes. SIGINT sets a flag long-running commands poll through the context; a
 * second SIGINT restores the default action so a stuck run can still be killed.
 */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"

static volatile sig_atomic_t interrupted_flag;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted_flag = 1;
    signal(SIGINT, SIG_DFL);
}

static const skin_command_t *const commands[] = {
    &skin_cmd_bio,
    &skin_cmd_slab,
    &skin_cmd_render,
    &skin_cmd_envmap,
    &skin_cmd_compare,
    &skin_cmd_merge,
    &skin_cmd_voxelize,
    &skin_cmd_info,
    &skin_cmd_edit,

    &skin_cmd_lut,

    &skin_cmd_compare_modes,
};
#define COMMAND_COUNT ((int)(sizeof commands / sizeof commands[0]))

static void print_overview(FILE *out)
{
    fprintf(out,
            "skinvdb %s — biophysical skin rendering with sparse voxel grids\n\n"
            "usage: skinvdb <command> [options]\n"
            "       skinvdb help <command>     full help for one command\n"
            "       skinvdb --version\n\n"
            "commands:\n",
            SKIN_VERSION);
    for (int i = 0; i < COMMAND_COUNT; ++i)
        fprintf(out, "  %-14s %s\n", commands[i]->name, commands[i]->summary);
    fprintf(out, "\nEvery command accepts --json (a machine-readable summary on stdout).\n"
                 "Errors: one line on stderr; exit 2 for bad input or usage, 1 for runtime failures.\n");
}

/* Match argv against command names, which may be two words ("lut build"). */
static const skin_command_t *find_command(int argc, char **argv, int *words)
{
    for (int i = 0; i < COMMAND_COUNT; ++i) {
        const char *name = commands[i]->name;
        const char *space = strchr(name, ' ');
        if (!space) {
            if (argc >= 1 && strcmp(argv[0], name) == 0) {
                *words = 1;
                return commands[i];
            }
        } else if (argc >= 2 && strncmp(argv[0], name, (size_t)(space - name)) == 0 &&
                   argv[0][space - name] == '\0' && strcmp(argv[1], space + 1) == 0) {
            *words = 2;
            return commands[i];
        }
    }
    return NULL;
}

static int cmd_help(skin_cli_t *cli, int argc, char **argv)
{
    if (argc == 0) {
        print_overview(stdout);
        return 0;
    }
    /* `lut forward`, `lut invert` and `lut train-mlp` are parts of the lut command */
    static const struct {
        const char *name;
        const char *usage;
    } lut_parts[] = {{"forward", skin_cmd_lut_forward_usage},
                     {"invert", skin_cmd_lut_invert_usage},
                     {"train-mlp", skin_cmd_lut_train_mlp_usage}};
    if (argc == 2 && strcmp(argv[0], "lut") == 0)
        for (size_t i = 0; i < sizeof lut_parts / sizeof lut_parts[0]; ++i)
            if (strcmp(argv[1], lut_parts[i].name) == 0) {
                fputs(lut_parts[i].usage, stdout);
                return 0;
            }
    int words = 0;
    const skin_command_t *cmd = find_command(argc, argv, &words);
    if (!cmd || words != argc)
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_USAGE, "help %s: no such command", argv[0]));
    fputs(cmd->usage, stdout);
    return 0;
}

int main(int argc, char **argv)
{
    skin_cli_t cli;
    memset(&cli, 0, sizeof cli);
    skin_progress_init(&cli.progress, stderr, 1);
    cli.ctx.progress = &cli.progress;
    cli.ctx.interrupted = &interrupted_flag;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, NULL);

    if (argc < 2) {
        print_overview(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--version") == 0 || strcmp(argv[1], "version") == 0) {
        printf("skinvdb %s\n", SKIN_VERSION);
        return 0;
    }
    if (strcmp(argv[1], "help") == 0 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)
        return cmd_help(&cli, argc - 2, argv + 2);

    int words = 0;
    const skin_command_t *cmd = find_command(argc - 1, argv + 1, &words);
    if (!cmd)
        return skin_cli_fail(&cli, skin_error(&cli.ctx, SKIN_ERR_USAGE, "%s: unknown command (see 'skinvdb help')",
                                              argv[1]));
    int sub_argc = argc - 1 - words;
    char **sub_argv = argv + 1 + words;
    for (int i = 0; i < sub_argc; ++i)
        if (strcmp(sub_argv[i], "--help") == 0 || strcmp(sub_argv[i], "-h") == 0) {
            fputs(cmd->usage, stdout);
            return 0;
        }
    return cmd->run(&cli, sub_argc, sub_argv);
}
