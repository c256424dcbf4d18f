// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Little-endian put/get helpers used by the generated codec (tofproto_generated.h).
/// `Out` is anything with `void put(uint8_t)`: a FrameEncoder, or a BufferWriter.

#include <stddef.h>
#include <stdint.h>
#include <string.h>

namespace tofproto {

template <class Out> inline void putU8(Out& out, uint8_t v) { out.put(v); }
template <class Out> inline void putU16(Out& out, uint16_t v) {
  out.put(static_cast<uint8_t>(v));
  out.put(static_cast<uint8_t>(v >> 8));
}
template <class Out> inline void putU24(Out& out, uint32_t v) {
  out.put(static_cast<uint8_t>(v));
  out.put(static_cast<uint8_t>(v >> 8));
  out.put(static_cast<uint8_t>(v >> 16));
}
template <class Out> inline void putU32(Out& out, uint32_t v) {
  out.put(static_cast<uint8_t>(v));
  out.put(static_cast<uint8_t>(v >> 8));
  out.put(static_cast<uint8_t>(v >> 16));
  out.put(static_cast<uint8_t>(v >> 24));
}
template <class Out> inline void putI8(Out& out, int8_t v) { putU8(out, static_cast<uint8_t>(v)); }
template <class Out> inline void putI16(Out& out, int16_t v) { putU16(out, static_cast<uint16_t>(v)); }
template <class Out> inline void putI32(Out& out, int32_t v) { putU32(out, static_cast<uint32_t>(v)); }
template <class Out> inline void putF32(Out& out, float v) {
  uint32_t bits;
  memcpy(&bits, &v, sizeof bits);  // a scalar's bits, not a packed struct
  putU32(out, bits);
}

inline uint8_t getU8(const uint8_t* p) { return p[0]; }
inline uint16_t getU16(const uint8_t* p) {
  return static_cast<uint16_t>(p[0] | (static_cast<uint16_t>(p[1]) << 8));
}
inline uint32_t getU24(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16);
}
inline uint32_t getU32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline int8_t getI8(const uint8_t* p) { return static_cast<int8_t>(p[0]); }
inline int16_t getI16(const uint8_t* p) { return static_cast<int16_t>(getU16(p)); }
inline int32_t getI32(const uint8_t* p) { return static_cast<int32_t>(getU32(p)); }
inline float getF32(const uint8_t* p) {
  uint32_t bits = getU32(p);
  float v;
  memcpy(&v, &bits, sizeof v);
  return v;
}

/// Writes bytes into a caller-owned array; counts what did not fit instead of overrunning.
class BufferWriter {
 public:
  BufferWriter(uint8_t* buf, size_t capacity) : buf_(buf), capacity_(capacity), len_(0), overflow_(0) {}
  void put(uint8_t b) {
    if (len_ < capacity_) {
      buf_[len_++] = b;
    } else {
      ++overflow_;
    }
  }
  void write(const uint8_t* data, size_t len) {
    for (size_t i = 0; i < len; ++i) put(data[i]);
  }
  size_t length() const { return len_; }
  /// Bytes that did not fit (0 when everything was written).
  size_t overflow() const { return overflow_; }

 private:
  uint8_t* buf_;
  size_t capacity_;
  size_t len_;
  size_t overflow_;
};

}  // namespace tofproto
