/* interrupt: signal handlers that only raise a flag (see include/cli/interrupt.h). */
#include "cli/interrupt.h"

#include <string.h>

static volatile sig_atomic_t flag;

static void on_signal(int sig)
{
    if (!flag) flag = sig;
}

volatile sig_atomic_t *bk_interrupt_install(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sa.sa_flags = SA_RESTART; /* a signal landing in a write of the main thread must not fail it with EINTR */
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++) sigaction(sigs[i], &sa, NULL);
    return &flag;
}
