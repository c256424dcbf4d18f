// SPDX-License-Identifier: MIT
#pragma once
// Driver status -> protocol ErrorCode + detail word (protocol/README.md, enum error_code).

#include <stdint.h>

#include "tmf8820.h"
#include "tofproto_generated.h"

namespace tofapp {

struct ErrorReport {
  tofproto::ErrorCode code;
  uint32_t detail;
};

/// Translate a failed driver status; uses the driver's diagnostics for the detail word.
ErrorReport toErrorReport(tmf8820::Status status, const tmf8820::Diagnostics& diag);

}  // namespace tofapp
