// SPDX-License-Identifier: MIT
#include "uart_bridge.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>

#include "avr_uart.h"
#include "sim_io.h"

namespace {
const char* kIrqNames[2] = {"8>pty.to_avr", "8<pty.from_avr"};
}

UartBridge::UartBridge(avr_t* avr, char uart, uint16_t rx_enable_reg, uint8_t rx_enable_bit)
    : avr_(avr), uart_(uart), rx_enable_reg_(rx_enable_reg), rx_enable_bit_(rx_enable_bit) {
  irq_ = avr_alloc_irq(&avr->irq_pool, 0, 2, kIrqNames);
  avr_irq_register_notify(irq_ + 1, &UartBridge::onOutput, this);
}

bool UartBridge::open(const std::string& link_path, std::string* error) {
  char name[128] = {};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) < 0) {
    *error = std::string("openpty failed: ") + strerror(errno);
    return false;
  }
  struct termios tio;
  tcgetattr(slave_, &tio);
  cfmakeraw(&tio);  // no echo: firmware output must never come back as input
  tcsetattr(slave_, TCSANOW, &tio);
  fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  slave_name_ = name;
  if (!link_path.empty()) {
    unlink(link_path.c_str());
    if (symlink(name, link_path.c_str()) != 0) {
      *error = "cannot create the symlink " + link_path + ": " + strerror(errno);
      return false;
    }
  }
  avr_connect_irq(irq_ + 0, avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ(uart_), UART_IRQ_INPUT));
  avr_connect_irq(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ(uart_), UART_IRQ_OUTPUT), irq_ + 1);
  avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ(uart_), UART_IRQ_OUT_XON),
                          &UartBridge::onXon, this);
  avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_UART_GETIRQ(uart_), UART_IRQ_OUT_XOFF),
                          &UartBridge::onXoff, this);
  afterReset();
  return true;
}

void UartBridge::afterReset() {
  uint32_t f = 0;
  avr_ioctl(avr_, AVR_IOCTL_UART_GET_FLAGS(uart_), &f);
  f &= ~AVR_UART_FLAG_STDIO;
  avr_ioctl(avr_, AVR_IOCTL_UART_SET_FLAGS(uart_), &f);
  xon_ = true;
}

void UartBridge::onOutput(struct avr_irq_t*, uint32_t value, void* param) {
  auto* self = static_cast<UartBridge*>(param);
  const uint8_t b = static_cast<uint8_t>(value);
  self->out_.push_back(b);
  ++self->tx_total_;
  self->sniff(b);
}

void UartBridge::onXon(struct avr_irq_t*, uint32_t, void* param) {
  auto* self = static_cast<UartBridge*>(param);
  self->xon_ = true;
  self->feedAvr();
}

void UartBridge::onXoff(struct avr_irq_t*, uint32_t, void* param) {
  static_cast<UartBridge*>(param)->xon_ = false;
}

void UartBridge::feedAvr() {
  // One byte at a time: the UART's input fifo raises XOFF synchronously when it fills.
  if (!(avr_->data[rx_enable_reg_] & (1u << rx_enable_bit_))) return;  // receiver still off
  while (xon_ && !in_.empty()) {
    const uint8_t b = in_.front();
    in_.pop_front();
    avr_raise_irq(irq_ + 0, b);
  }
}

// COBS frame = code byte, then the first data byte (the message id) unless the code is 1.
void UartBridge::sniff(uint8_t b) {
  if (b == 0x00) {
    if (frame_pos_ > 0) frames_.push_back(SentFrame{frame_id_, avr_->cycle, tx_total_, twi_ ? *twi_ : TwiCounters()});
    frame_pos_ = 0;
    return;
  }
  if (frame_pos_ == 0) frame_id_ = 0;  // code byte 1 would mean id 0x00 (not a valid id)
  if (frame_pos_ == 1) frame_id_ = b;
  ++frame_pos_;
}

std::vector<SentFrame> UartBridge::takeFrames() {
  std::vector<SentFrame> f;
  f.swap(frames_);
  return f;
}

void UartBridge::service(int wait_ms) {
  if (wait_ms > 0) {
    struct pollfd p = {master_, static_cast<short>(POLLIN | (out_.empty() ? 0 : POLLOUT)), 0};
    poll(&p, 1, wait_ms);
  }
  uint8_t buf[512];
  while (!out_.empty()) {
    size_t n = 0;
    while (n < sizeof(buf) && n < out_.size()) {
      buf[n] = out_[n];
      ++n;
    }
    const ssize_t w = write(master_, buf, n);
    if (w <= 0) break;  // EAGAIN: the host is not reading; keep the bytes
    out_.erase(out_.begin(), out_.begin() + w);
  }
  for (;;) {
    const ssize_t r = read(master_, buf, sizeof(buf));
    if (r <= 0) break;
    in_.insert(in_.end(), buf, buf + r);
    rx_total_ += static_cast<uint64_t>(r);
  }
  feedAvr();
}
