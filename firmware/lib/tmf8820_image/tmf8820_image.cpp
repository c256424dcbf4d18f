// SPDX-License-Identifier: MIT
#include "tmf8820_image.h"

#if defined(__has_include)
#if __has_include("tmf8820_image_data.h")
#define TOFPROX_HAVE_IMAGE_DATA 1
#endif
#endif

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define TMF8820_IMAGE_PROGMEM PROGMEM
#else
#define TMF8820_IMAGE_PROGMEM
#endif

#if defined(TOFPROX_HAVE_IMAGE_DATA)
#include "tmf8820_image_data.h"
#else
#if defined(__AVR__)
#error "No ams TMF8820 image header. Run: python tools/ams_image.py <the file ams ships: .hex, .bin or a C array> (writes the git-ignored firmware/lib/tmf8820_image/tmf8820_image_data.h; see README 'Real hardware'). For a build without hardware (CI) use: python tools/ams_image.py --synthetic"
#endif
// Host build without a generated header: no image (tests bring their own synthetic image). On
// the AVR the #error above stops the build; these definitions only avoid follow-on errors.
static const uint8_t kTmf8820Image[1] = {0};
static const uint32_t kTmf8820ImageSize = 0;
static const uint16_t kTmf8820ImageLoadAddress = 0;
static const bool kTmf8820ImageSynthetic = false;
#endif

namespace tmf8820 {

namespace {
class FlashImage : public ImageSource {
 public:
  uint32_t size() const override { return kTmf8820ImageSize; }
  uint16_t loadAddress() const override { return kTmf8820ImageLoadAddress; }
  bool synthetic() const override { return kTmf8820ImageSynthetic; }
  void read(uint32_t offset, uint8_t* out, uint8_t len) const override {
#if defined(__AVR__)
    memcpy_P(out, kTmf8820Image + offset, len);
#else
    for (uint8_t i = 0; i < len; ++i) out[i] = kTmf8820Image[offset + i];
#endif
  }
};
const FlashImage kImage;
}  // namespace

const ImageSource& firmwareImage() { return kImage; }

}  // namespace tmf8820
