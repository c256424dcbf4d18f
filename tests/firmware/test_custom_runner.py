# SPDX-License-Identifier: MIT
"""PlatformIO test runner for `test_framework = custom` (toolchain.md §3.4): PlatformIO's doctest
output parser, with doctest from Debian's doctest-dev instead of a registry dependency."""

from platformio.test.runners.doctest import DoctestTestRunner


class CustomTestRunner(DoctestTestRunner):
    EXTRA_LIB_DEPS = None
