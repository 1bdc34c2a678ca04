/* interrupt: the stop flag the commands hand to the integrator and the
 * pipeline. SIGINT, SIGTERM and SIGHUP (Ctrl-C, a batch scheduler's stop, a
 * closed terminal) only raise it, with the signal's number (async-signal-
 * safe); the loops check it between steps and frames, so a stopped run
 * closes its files whole and exits 128 + the signal. */
#ifndef BK_CLI_INTERRUPT_H
#define BK_CLI_INTERRUPT_H

#include <signal.h>

/* Installs the handlers (once) and returns the flag they raise: 0 while
 * running, else the signal number. */
volatile sig_atomic_t *bk_interrupt_install(void);

#endif
