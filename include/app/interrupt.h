/* interrupt: the SIGINT flag the commands hand to the integrator and the
 * pipeline; checked between steps, so an interrupted run closes its files
 * whole. */
#ifndef BK_APP_INTERRUPT_H
#define BK_APP_INTERRUPT_H

#include <signal.h>

/* Installs the handler (once) and returns the flag it raises. */
volatile sig_atomic_t *bk_interrupt_install(void);

#endif
