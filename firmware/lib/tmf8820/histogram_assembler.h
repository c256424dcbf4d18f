// SPDX-License-Identifier: MIT
#pragma once
// Turns the 30 byte-plane packets of one TMF8820 measurement into 24-bit counts for the kept
// bins and channels only.
//
// RAM design: the planes arrive LSB-first for all channels (packets 0-9 LSB, 10-19 middle,
// 20-29 MSB; tmf8820.md §9.3), so a channel's counts exist only once its MSB packet arrives.
// The LSB and middle planes of the KEPT bins of the KEPT channels are buffered in a caller-owned
// plane buffer of fixed size (2 bytes x bins x channels); the MSB packet is combined on the fly
// and the finished channel goes straight to a HistogramSink. A bin range x channel count that does
// not fit the buffer is refused by setTrim() (the app answers CONFIGURE with a NACK).

#include <stdint.h>

#include "tmf8820_regs.h"
#include "tmf8820_status.h"

namespace tmf8820 {

/// The 24-bit counts of the kept bins of one channel (valid only during the sink callback).
class ChannelCounts {
 public:
  ChannelCounts(const uint8_t* lsb, const uint8_t* mid, const uint8_t* msb, uint8_t n_bins)
      : lsb_(lsb), mid_(mid), msb_(msb), n_bins_(n_bins) {}
  /// Number of kept bins.
  uint8_t size() const { return n_bins_; }
  /// Count of kept bin i (0 = first kept bin).
  uint32_t operator[](uint8_t i) const {
    return static_cast<uint32_t>(lsb_[i]) | (static_cast<uint32_t>(mid_[i]) << 8) |
           (static_cast<uint32_t>(msb_[i]) << 16);
  }

 private:
  const uint8_t* lsb_;
  const uint8_t* mid_;
  const uint8_t* msb_;
  uint8_t n_bins_;
};

/// Receives finished channels, in the order their MSB packets arrive (channel 0 first).
class HistogramSink {
 public:
  virtual void onChannel(uint8_t channel, uint8_t first_bin, const ChannelCounts& counts) = 0;

 protected:
  ~HistogramSink() = default;
};

class HistogramAssembler {
 public:
  /// `buffer` must live as long as the assembler; `buffer_bytes` is its size.
  HistogramAssembler(uint8_t* buffer, uint16_t buffer_bytes)
      : buf_(buffer), buf_bytes_(buffer_bytes) {}

  /// Plane-buffer bytes needed for `n_bins` bins of the channels in `channel_mask`.
  static uint16_t bytesNeeded(uint8_t n_bins, uint16_t channel_mask);

  /// Keep bins first_bin .. first_bin + n_bins - 1 (0..127) of the channels in channel_mask
  /// (bit c = channel c, 0..9). kBufferTooSmall if it does not fit, kWrongState if empty or out
  /// of range. On failure the previous trim stays.
  Status setTrim(uint8_t first_bin, uint8_t n_bins, uint16_t channel_mask);

  uint8_t firstBin() const { return first_bin_; }
  uint8_t binCount() const { return n_bins_; }
  uint16_t channelMask() const { return mask_; }

  /// Feed the 128 data bytes of sub-packet `packet` (0..29). Calls sink.onChannel() when a kept
  /// channel's MSB plane arrives.
  void addPacket(uint8_t packet, const uint8_t* bins128, HistogramSink& sink);

 private:
  uint8_t slotOf(uint8_t channel) const;  // rank of channel among kept channels
  uint8_t* buf_;
  uint16_t buf_bytes_;
  uint8_t first_bin_ = 1;
  uint8_t n_bins_ = 0;
  uint16_t mask_ = 0;
};

}  // namespace tmf8820
