// SPDX-License-Identifier: MIT
// The C++ codec against protocol/vectors/vectors.json (rendered into golden_vectors_generated.h);
// pytest checks the Python side against the same bytes.
#include <doctest/doctest.h>

#include "tofproto.h"
#include "test_support.h"
#include "golden_vectors_generated.h"

using testing::RecordingSink;
using testing::sameBytes;

TEST_CASE("crc32 check value matches zlib") {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(tofproto::crc32(check, sizeof check) == 0xCBF43926UL);
  CHECK(tofproto::crc32(check, 0) == 0UL);
}

TEST_CASE("cobs vectors: encode and decode byte for byte like Python's cobs") {
  for (const golden::CobsVector& v : golden::kCobs) {
    CAPTURE(v.name);
    uint8_t enc[1024];
    const size_t n = tofproto::cobsEncode(v.raw, v.raw_len, enc, sizeof enc);
    CHECK(sameBytes(enc, n, v.encoded, v.encoded_len));
    CHECK(n <= tofproto::cobsMaxEncodedLen(v.raw_len));
    uint8_t dec[1024];
    size_t m = 0;
    REQUIRE(tofproto::cobsDecode(v.encoded, v.encoded_len, dec, sizeof dec, &m));
    CHECK(sameBytes(dec, m, v.raw, v.raw_len));
  }
}

TEST_CASE("cobs encode refuses a too small output buffer") {
  const uint8_t raw[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  uint8_t out[10];
  CHECK(tofproto::cobsEncode(raw, sizeof raw, out, sizeof out) == 0);
  CHECK(tofproto::cobsEncode(raw, sizeof raw, out, 0) == 0);
}

TEST_CASE("message vectors: decode fields, re-encode payload and frame exactly") {
  CHECK(sizeof golden::kMessages / sizeof golden::kMessages[0] >= 13);
  for (const golden::MessageVector& v : golden::kMessages) {
    CAPTURE(v.name);
    // 1. The decoder accepts the frame and yields id, seq and payload.
    tofproto::FrameDecoder dec;
    size_t frames = 0;
    for (size_t i = 0; i < v.frame_len; ++i) {
      if (dec.feed(v.frame[i]) == tofproto::FeedStatus::kFrame) {
        ++frames;
        CHECK(dec.msgId() == v.msg_id);
        CHECK(dec.seq() == v.seq);
        CHECK(sameBytes(dec.payload(), dec.payloadLen(), v.payload, v.payload_len));
      }
    }
    CHECK(frames == 1);
    CHECK(testing::dropped(dec.counters()) == 0);
    // 2. Every field has the value the vector states.
    v.check_fields(v.payload, v.payload_len);
    // 3. Decode into the struct, encode again: the same frame, byte for byte.
    RecordingSink sink;
    tofproto::FrameEncoder enc(sink);
    CHECK(tofproto::reencodeMessage(enc, v.msg_id, v.seq, v.payload, v.payload_len) == tofproto::DecodeFailure::OK);
    CHECK(sameBytes(sink.data(), sink.size(), v.frame, v.frame_len));
    CHECK(enc.frameLength() == v.frame_len);
    CHECK(v.frame_len <= tofproto::kMaxFrameLen);
  }
}

TEST_CASE("stream vectors: exactly the named counter moves") {
  for (const golden::StreamVector& v : golden::kStreams) {
    CAPTURE(v.name);
    tofproto::FrameDecoder dec;
    size_t frames = 0;
    size_t drops = 0;
    for (size_t i = 0; i < v.len; ++i) {
      const tofproto::FeedStatus s = dec.feed(v.bytes[i]);
      if (s == tofproto::FeedStatus::kFrame) ++frames;
      if (s == tofproto::FeedStatus::kDropped) ++drops;
    }
    CHECK(frames == v.frames);
    CHECK(dec.counters().frames == v.frames);
    if (v.counter[0] == '\0') {
      CHECK(testing::dropped(dec.counters()) == 0);
      CHECK(drops == 0);
    } else {
      CHECK(testing::counterByName(dec.counters(), v.counter) == 1);
      CHECK(testing::dropped(dec.counters()) == 1);
      CHECK(drops == 1);
    }
  }
}
