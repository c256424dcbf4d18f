// SPDX-License-Identifier: MIT
#include "histogram_assembler.h"

namespace tmf8820 {

namespace {
uint8_t popcount10(uint16_t mask) {
  uint8_t n = 0;
  for (uint8_t c = 0; c < hist::kChannels; ++c) n += (mask >> c) & 1u;
  return n;
}
}  // namespace

uint16_t HistogramAssembler::bytesNeeded(uint8_t n_bins, uint16_t channel_mask) {
  return static_cast<uint16_t>(2u * n_bins * popcount10(channel_mask));
}

Status HistogramAssembler::setTrim(uint8_t first_bin, uint8_t n_bins, uint16_t channel_mask) {
  if (n_bins == 0 || first_bin >= hist::kBins || n_bins > hist::kBins - first_bin) {
    return Status::kWrongState;
  }
  if (channel_mask == 0 || (channel_mask >> hist::kChannels) != 0) return Status::kWrongState;
  if (bytesNeeded(n_bins, channel_mask) > buf_bytes_) return Status::kBufferTooSmall;
  first_bin_ = first_bin;
  n_bins_ = n_bins;
  mask_ = channel_mask;
  return Status::kOk;
}

uint8_t HistogramAssembler::slotOf(uint8_t channel) const {
  uint8_t slot = 0;
  for (uint8_t c = 0; c < channel; ++c) slot += (mask_ >> c) & 1u;
  return slot;
}

void HistogramAssembler::addPacket(uint8_t packet, const uint8_t* bins128, HistogramSink& sink) {
  if (packet >= hist::kPackets || n_bins_ == 0) return;
  const uint8_t channel = packet % hist::kChannels;
  const uint8_t plane = packet / hist::kChannels;
  if (((mask_ >> channel) & 1u) == 0) return;
  uint8_t* lsb = buf_ + static_cast<uint16_t>(slotOf(channel)) * 2u * n_bins_;
  uint8_t* mid = lsb + n_bins_;
  const uint8_t* kept = bins128 + first_bin_;
  if (plane < 2) {
    uint8_t* dst = plane == 0 ? lsb : mid;
    for (uint8_t i = 0; i < n_bins_; ++i) dst[i] = kept[i];
    return;
  }
  sink.onChannel(channel, first_bin_, ChannelCounts(lsb, mid, kept, n_bins_));
}

}  // namespace tmf8820
