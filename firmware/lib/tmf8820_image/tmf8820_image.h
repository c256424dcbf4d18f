// SPDX-License-Identifier: MIT
#pragma once
// The ams TMF8820 application image compiled into the firmware. The image may not be
// redistributed, so it is never committed: tools/ams_image.py turns the file ams ships into the
// git-ignored header tmf8820_image_data.h next to this file. Without that header the AVR build
// stops with an #error saying what to run; host builds get an empty image (size 0).

#include "image_source.h"

namespace tmf8820 {

/// The compiled-in image (flash on AVR). size() == 0 if none was generated (host builds only).
const ImageSource& firmwareImage();

}  // namespace tmf8820
