/*
 * json_out.c — errors and --json output shared by the subcommands (see cli.h).
 * JSON is built and printed with jansson.
 */
#include <stdio.h>
#include <stdlib.h>

#include "cli/cli.h"

int skin_cli_fail(skin_cli_t *cli, skin_result_t code)
{
    if (code == SKIN_OK)
        return 0;
    const char *msg = cli->ctx.message[0] ? cli->ctx.message : skin_result_string(code);
    fflush(stdout);
    fprintf(stderr, "skinvdb: error: %s\n", msg);
    return skin_result_exit_code(code);
}

json_t *skin_json_array(const double *values, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; ++i)
        json_array_append_new(a, json_real(values[i]));
    return a;
}

int skin_json_emit(skin_cli_t *cli, json_t *obj)
{
    char *text = json_dumps(obj, JSON_INDENT(2) | JSON_REAL_PRECISION(10) | JSON_PRESERVE_ORDER);
    json_decref(obj);
    if (!text) {
        return skin_cli_fail(cli, skin_error(&cli->ctx, SKIN_ERR_NOMEM, "json: cannot format the summary"));
    }
    fputs(text, stdout);
    fputc('\n', stdout);
    free(text);
    return 0;
}
