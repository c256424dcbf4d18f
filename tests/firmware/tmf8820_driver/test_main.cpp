// SPDX-License-Identifier: MIT
// doctest main. Passing assertions are printed only with `-s` (PlatformIO's doctest parser
// needs them: the native env passes it via its test runner).
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

int main(int argc, char** argv) {
  doctest::Context ctx;
  ctx.applyCommandLine(argc, argv);
  return ctx.run();
}
