/* cmd_theory: the `buckle theory` subcommand, normal-mode rates and
 * wavenumbers of the clamped-clamped filament as CSV. */
#ifndef BK_APP_CMD_THEORY_H
#define BK_APP_CMD_THEORY_H

/* argv[0] is "theory". Returns the process exit status: 0 success, 1 a
 * failure while computing or writing, 2 bad arguments (message on stderr). */
int bk_cmd_theory(int argc, char **argv);

#endif
