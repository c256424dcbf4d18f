// SPDX-License-Identifier: MIT
// echo_device: a stand-in device for the cross-language round trip. Reads frames from stdin
// (in tests: the master side of a pseudo-terminal), decodes each with the C++ FrameDecoder and
// the generated decode*(), encodes it again with the generated encode*() and the streaming
// FrameEncoder, and writes it to stdout. Exits at end of input; prints its counters to stderr.
// program-libs: tofproto
#include <errno.h>
#include <stdio.h>
#include <unistd.h>

#include "tofproto.h"

namespace {

class FdSink : public tofproto::ByteSink {
 public:
  explicit FdSink(int fd) : fd_(fd), failed_(false) {}
  void write(const uint8_t* data, size_t len) override {
    while (len > 0 && !failed_) {
      const ssize_t n = ::write(fd_, data, len);
      if (n < 0) {
        if (errno == EINTR) continue;
        failed_ = true;
        return;
      }
      data += n;
      len -= static_cast<size_t>(n);
    }
  }
  bool failed() const { return failed_; }

 private:
  int fd_;
  bool failed_;
};

}  // namespace

int main() {
  FdSink sink(1);
  tofproto::FrameEncoder enc(sink);
  tofproto::FrameDecoder dec;
  unsigned echoed = 0;
  uint8_t buf[512];
  for (;;) {
    const ssize_t n = ::read(0, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      break;  // EIO: the other side of the pty closed
    }
    for (ssize_t i = 0; i < n; ++i) {
      if (dec.feed(buf[i]) != tofproto::FeedStatus::kFrame) continue;
      if (tofproto::reencodeMessage(enc, dec.msgId(), dec.seq(), dec.payload(), dec.payloadLen()) ==
          tofproto::DecodeFailure::OK) {
        ++echoed;
      }
    }
    if (sink.failed()) break;
  }
  const tofproto::DecoderCounters& c = dec.counters();
  fprintf(stderr,
          "echo_device: echoed=%u frames=%u bad_cobs=%u too_short=%u bad_crc=%u unknown_id=%u "
          "wrong_length=%u bad_value=%u oversize=%u\n",
          echoed, c.frames, c.bad_cobs, c.too_short, c.bad_crc, c.unknown_id, c.wrong_length, c.bad_value,
          c.oversize);
  return 0;
}
