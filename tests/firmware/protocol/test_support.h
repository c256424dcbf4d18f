// SPDX-License-Identifier: MIT
#pragma once
// Test helpers for the protocol suite: a ByteSink that records into a fixed array.

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "tofproto.h"

namespace testing {

/// Records everything written, up to 4 KiB (plenty for a few frames).
class RecordingSink : public tofproto::ByteSink {
 public:
  RecordingSink() : len_(0), writes_(0), max_write_(0) {}
  void write(const uint8_t* data, size_t len) override {
    REQUIRE(len_ + len <= sizeof buf_);
    memcpy(buf_ + len_, data, len);
    len_ += len;
    ++writes_;
    if (len > max_write_) max_write_ = len;
  }
  const uint8_t* data() const { return buf_; }
  size_t size() const { return len_; }
  size_t writes() const { return writes_; }
  size_t maxWrite() const { return max_write_; }
  void clear() { len_ = 0; writes_ = 0; max_write_ = 0; }

 private:
  uint8_t buf_[4096];
  size_t len_;
  size_t writes_;
  size_t max_write_;
};

inline bool sameBytes(const uint8_t* a, size_t na, const uint8_t* b, size_t nb) {
  return na == nb && (na == 0 || memcmp(a, b, na) == 0);
}

/// Total of every drop counter.
inline unsigned dropped(const tofproto::DecoderCounters& c) {
  return c.bad_cobs + c.too_short + c.bad_crc + c.unknown_id + c.wrong_length + c.bad_value + c.oversize;
}

/// Value of a counter by its name ("" -> total of drops, for "nothing moved").
inline unsigned counterByName(const tofproto::DecoderCounters& c, const char* name) {
  if (strcmp(name, "bad_cobs") == 0) return c.bad_cobs;
  if (strcmp(name, "too_short") == 0) return c.too_short;
  if (strcmp(name, "bad_crc") == 0) return c.bad_crc;
  if (strcmp(name, "unknown_id") == 0) return c.unknown_id;
  if (strcmp(name, "wrong_length") == 0) return c.wrong_length;
  if (strcmp(name, "bad_value") == 0) return c.bad_value;
  if (strcmp(name, "oversize") == 0) return c.oversize;
  return 0xFFFFFFFFu;
}

}  // namespace testing
