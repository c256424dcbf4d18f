// SPDX-License-Identifier: MIT
#include "frame.h"

namespace tofproto {

void FrameEncoder::raw(uint8_t b) {
  crc_ = crc32Update(crc_, b);
  cobs_.put(b);
}

void FrameEncoder::begin(uint8_t msg_id, uint8_t seq) {
  cobs_.begin();
  crc_ = kCrc32Init;
  payload_len_ = 0;
  overflow_ = false;
  open_ = true;
  raw(msg_id);
  raw(seq);
}

void FrameEncoder::put(uint8_t b) {
  if (!open_ || payload_len_ >= kMaxPayloadLen) {
    overflow_ = true;  // stop emitting: what was sent already is finished without a CRC in end()
    return;
  }
  ++payload_len_;
  raw(b);
}

bool FrameEncoder::end() {
  const bool ok = open_ && !overflow_;
  if (ok) {
    const uint32_t crc = crc32Final(crc_);
    for (uint8_t i = 0; i < 4; ++i) cobs_.put(static_cast<uint8_t>(crc >> (8 * i)));
  }
  if (open_) cobs_.end();
  static const uint8_t kDelimiter = 0;
  sink_.write(&kDelimiter, 1);
  frame_len_ = (open_ ? cobs_.written() : 0) + 1;
  open_ = false;
  return ok;
}

}  // namespace tofproto
