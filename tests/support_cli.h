/* support_cli: the tests that run the program find it through BUCKLE_BIN
 * (the sanitized build, set by make test); without it they are skipped. */
#ifndef BK_TESTS_SUPPORT_CLI_H
#define BK_TESTS_SUPPORT_CLI_H

#include <criterion/criterion.h>
#include <stdlib.h>

static inline const char *bin(void)
{
    const char *b = getenv("BUCKLE_BIN");
    if (!b) cr_skip_test("BUCKLE_BIN is not set (run through make test)");
    return b;
}

#endif
