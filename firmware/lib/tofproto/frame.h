// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Frames: COBS( msg_id u8 · seq u8 · payload · CRC-32 LE ) · 0x00.
///
/// Sending (streaming; holds one 254-byte COBS block, never the frame):
/// @code
///   SerialSink sink;                       // your ByteSink over Serial
///   tofproto::FrameEncoder enc(sink);
///   tofproto::encodeAck(enc, seq++, ack);  // generated helper = begin + payload + end
/// @endcode
/// Receiving (fixed buffer, no heap):
/// @code
///   tofproto::CommandDecoder dec;          // sized for host->device messages
///   if (dec.feed(byte) == tofproto::FeedStatus::kFrame) { dec.msgId(); dec.payload(); ... }
/// @endcode

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cobs.h"
#include "crc32.h"
#include "tofproto_generated.h"

namespace tofproto {

/// Streaming frame encoder. begin(), put() the payload bytes (generated put*Payload helpers do
/// this), end(). Bytes go to the sink as soon as a COBS block is complete.
class FrameEncoder {
 public:
  explicit FrameEncoder(ByteSink& sink) : sink_(sink), cobs_(sink), crc_(kCrc32Init), payload_len_(0), frame_len_(0), open_(false), overflow_(false) {}
  /// Start a frame with its message id and sequence number.
  void begin(uint8_t msg_id, uint8_t seq);
  /// Append one payload byte (little-endian fields come from the generated code).
  void put(uint8_t b);
  /// Append CRC-32, finish COBS, write the 0x00 delimiter.
  /// @return false if the payload exceeded kMaxPayloadLen or begin() was missing; the frame is then
  ///         deliberately sent without its CRC so the receiver drops it (it is never truncated
  ///         into something that decodes).
  bool end();
  /// Bytes on the wire of the last finished frame, delimiter included.
  size_t frameLength() const { return frame_len_; }

 private:
  void raw(uint8_t b);
  ByteSink& sink_;
  CobsEncoder cobs_;
  uint32_t crc_;
  size_t payload_len_;
  size_t frame_len_;
  bool open_;
  bool overflow_;
};

/// Outcome of feeding one byte to a FrameDecoder.
enum class FeedStatus : uint8_t {
  kPending = 0,  ///< nothing finished (inside a frame, or an empty frame)
  kFrame = 1,    ///< a valid frame is ready: msgId(), seq(), payload(), payloadLen()
  kDropped = 2,  ///< a frame was dropped; lastFailure() says why and its counter moved
};

/// Per-failure-kind counters (saturate at 65535). Names match the host's FrameDecoder counters.
struct DecoderCounters {
  uint16_t frames;        ///< valid frames delivered
  uint16_t bad_cobs;      ///< broken COBS encoding
  uint16_t too_short;     ///< fewer than 6 decoded bytes
  uint16_t bad_crc;       ///< CRC mismatch
  uint16_t unknown_id;    ///< message id not in the spec
  uint16_t wrong_length;  ///< payload length does not fit the message
  uint16_t bad_value;     ///< undefined enum value
  uint16_t oversize;      ///< longer than the frame limit: dropped, never truncated
};

/// Streaming frame decoder over a fixed buffer. `kFrameLimit` is the longest frame accepted on the
/// wire (COBS overhead and delimiter included); longer frames are dropped and counted as oversize.
/// Delivers only frames whose COBS, CRC, id, length and enum values are all valid.
template <size_t kFrameLimit>
class FrameDecoderT {
 public:
  FrameDecoderT() : len_(0), frame_len_(0), encoded_(0), discarding_(false), last_failure_(DecodeFailure::OK) {
    memset(&counters_, 0, sizeof counters_);
  }

  /// Forget any partial frame (e.g. after the port was reopened). Counters are kept.
  void reset() {
    cobs_.begin();
    len_ = 0;
    encoded_ = 0;
    discarding_ = false;
  }

  /// Feed one received byte. After kFrame, the frame accessors stay valid until the next feed().
  FeedStatus feed(uint8_t byte) {
    if (byte == 0) return finish();
    if (discarding_) return FeedStatus::kPending;
    if (++encoded_ > kFrameLimit - 1) {
      discarding_ = true;  // counted once, at the delimiter
      return FeedStatus::kPending;
    }
    uint8_t out[2];
    uint8_t n = cobs_.put(byte, out);
    for (uint8_t i = 0; i < n; ++i) buf_[len_++] = out[i];  // fits: decoded length < encoded length
    return FeedStatus::kPending;
  }

  uint8_t msgId() const { return buf_[0]; }
  uint8_t seq() const { return buf_[1]; }
  const uint8_t* payload() const { return buf_ + 2; }
  size_t payloadLen() const { return frame_len_ - kFrameOverhead; }
  /// Why the last dropped frame was dropped.
  DecodeFailure lastFailure() const { return last_failure_; }
  const DecoderCounters& counters() const { return counters_; }

 private:
  static void bump(uint16_t& c) {
    if (c != 0xFFFF) ++c;
  }
  FeedStatus drop(DecodeFailure why, uint16_t& counter) {
    bump(counter);
    last_failure_ = why;
    reset();
    return FeedStatus::kDropped;
  }
  FeedStatus finish() {
    if (discarding_) return drop(DecodeFailure::OVERSIZE, counters_.oversize);
    if (encoded_ == 0) return FeedStatus::kPending;  // empty frame: idle delimiter, not an error
    if (!cobs_.complete()) return drop(DecodeFailure::BAD_COBS, counters_.bad_cobs);
    if (len_ < kFrameOverhead) return drop(DecodeFailure::TOO_SHORT, counters_.too_short);
    const size_t body = len_ - 4;
    if (crc32(buf_, body) != getU32(buf_ + body)) return drop(DecodeFailure::BAD_CRC, counters_.bad_crc);
    DecodeFailure f = checkPayload(buf_[0], buf_ + 2, body - 2);
    if (f == DecodeFailure::UNKNOWN_ID) return drop(f, counters_.unknown_id);
    if (f == DecodeFailure::WRONG_LENGTH) return drop(f, counters_.wrong_length);
    if (f == DecodeFailure::BAD_VALUE) return drop(f, counters_.bad_value);
    bump(counters_.frames);
    frame_len_ = len_;
    reset();
    return FeedStatus::kFrame;
  }

  uint8_t buf_[kFrameLimit - 2];  // longest decoding of kFrameLimit - 1 encoded bytes
  CobsDecoder cobs_;
  size_t len_;
  size_t frame_len_;
  size_t encoded_;
  bool discarding_;
  DecodeFailure last_failure_;
  DecoderCounters counters_;
};

/// Decoder for any message of the spec (host-side tools, tests): kMaxFrameLen - 2 bytes of buffer.
typedef FrameDecoderT<kMaxFrameLen> FrameDecoder;
/// Decoder sized for host->device messages only (the firmware's choice: small RAM).
typedef FrameDecoderT<kMaxCommandFrameLen> CommandDecoder;

}  // namespace tofproto
