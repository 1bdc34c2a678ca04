/* support_gsl: the test program, like buckle's main, turns GSL's aborting
 * error handler off once for the process: failures come back as codes. */
#include <gsl/gsl_errno.h>

__attribute__((constructor)) static void gsl_handler_off(void) { gsl_set_error_handler_off(); }
