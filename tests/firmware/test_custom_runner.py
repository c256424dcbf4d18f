# SPDX-License-Identifier: MIT
"""PlatformIO test runner for `test_framework = custom` (toolchain.md §3.4): PlatformIO's doctest
output parser, with doctest from Debian's doctest-dev instead of a registry dependency. Passing
assertions must be printed (doctest `--success`, set by test_testing_command in platformio.ini),
else PlatformIO reports the cases as skipped.

PlatformIO loads this file by path; pytest also imports it (its name matches test_*.py), so the
import is guarded for venvs without PlatformIO. It holds no pytest tests.
"""

try:
    from platformio.test.runners.doctest import DoctestTestRunner
except ImportError:  # plain pytest without the [firmware] extra: nothing to run here
    DoctestTestRunner = object  # type: ignore[assignment,misc]

__all__ = ["CustomTestRunner"]


class CustomTestRunner(DoctestTestRunner):  # type: ignore[misc,valid-type]
    EXTRA_LIB_DEPS = None
