// SPDX-License-Identifier: MIT
// Shared doctest main for suites that do not bring their own. doctest prints its summary line
// ("test cases: N | N passed | N failed | N skipped"), which tools/check.d/30-cpp-tests parses.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>
