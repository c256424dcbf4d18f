# SPDX-License-Identifier: MIT
"""PlatformIO test runner for `test_framework = custom` (toolchain.md §3.4): PlatformIO's doctest
output parser, with doctest from Debian's doctest-dev instead of a registry dependency. Passing
assertions must be printed (doctest `--success`, set by test_testing_command in platformio.ini),
else PlatformIO reports the cases as skipped."""

from platformio.test.runners.doctest import DoctestTestRunner


class CustomTestRunner(DoctestTestRunner):
    EXTRA_LIB_DEPS = None

