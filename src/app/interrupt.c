/* interrupt: a SIGINT handler that only raises a flag (async-signal-safe). */
#include "app/interrupt.h"

#include <string.h>

static volatile sig_atomic_t flag;

static void on_sigint(int sig)
{
    (void)sig;
    flag = 1;
}

volatile sig_atomic_t *bk_interrupt_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigaction(SIGINT, &sa, NULL);
    return &flag;
}
