/* commands: the subcommands of `buckle`. Each takes argv with argv[0] the
 * subcommand's name and returns the process exit status:
 * 0 success, 1 a run that failed part-way, 2 bad input, 130 interrupted. */
#ifndef BK_APP_COMMANDS_H
#define BK_APP_COMMANDS_H

#include "base/error.h"   /* BK_EXIT_*: the exit statuses */

int bk_cmd_run(int argc, char **argv);
int bk_cmd_theory(int argc, char **argv);
int bk_cmd_track(int argc, char **argv);
int bk_cmd_ensemble(int argc, char **argv);
int bk_cmd_figures(int argc, char **argv);

#endif
