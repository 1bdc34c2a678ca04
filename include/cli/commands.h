/* commands: the subcommands of `buckle`, one thin file each (cli/cmd_*.c):
 * its flag table and a call into app/. Each takes argv with argv[0] the
 * subcommand's name and returns the process exit status (base/error.h). */
#ifndef BK_CLI_COMMANDS_H
#define BK_CLI_COMMANDS_H

int bk_cmd_run(int argc, char **argv);
int bk_cmd_theory(int argc, char **argv);
int bk_cmd_track(int argc, char **argv);
int bk_cmd_calibrate(int argc, char **argv);
int bk_cmd_compare(int argc, char **argv);
int bk_cmd_fit_drag(int argc, char **argv);
int bk_cmd_ensemble(int argc, char **argv);
int bk_cmd_figures(int argc, char **argv);

#endif
