/* cmd_compare: the two commands that set the simulation against the camera
 * frames: `buckle compare` (per-frame distance and kappa, composed frames)
 * and `buckle fit-drag` (the drag coefficient from relaxation frames). Same
 * calling convention and exit statuses as app/commands.h. */
#ifndef BK_APP_CMD_COMPARE_H
#define BK_APP_CMD_COMPARE_H

int bk_cmd_compare(int argc, char **argv);
int bk_cmd_fit_drag(int argc, char **argv);

#endif
