// SPDX-License-Identifier: MIT
#include "twi_bridge.h"

#include "avr_twi.h"
#include "sim_io.h"

namespace {
const char* kIrqNames[2] = {"8>tmf8820.to_avr", "32<tmf8820.from_avr"};
}

TwiBridge::TwiBridge(avr_t* avr, tmf8820_emu* emu) : avr_(avr), emu_(emu) {
  irq_ = avr_alloc_irq(&avr->irq_pool, 0, 2, kIrqNames);
  avr_irq_register_notify(irq_ + 1, &TwiBridge::onMessage, this);
}

void TwiBridge::attach() {
  avr_connect_irq(irq_ + 0, avr_io_getirq(avr_, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT));
  avr_connect_irq(avr_io_getirq(avr_, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), irq_ + 1);
}

void TwiBridge::syncTime() {
  const uint64_t now_us = avr_->cycle / (avr_->frequency / 1000000u);
  if (now_us > synced_us_) {
    uint64_t d = now_us - synced_us_;
    while (d > 0) {  // the C API takes 32-bit steps
      const uint32_t step = d > 0x7FFFFFFFu ? 0x7FFFFFFFu : static_cast<uint32_t>(d);
      tmf8820_emu_advance_us(emu_, step);
      d -= step;
    }
    synced_us_ = now_us;
  }
}

void TwiBridge::onMessage(struct avr_irq_t*, uint32_t value, void* param) {
  static_cast<TwiBridge*>(param)->handle(value);
}

void TwiBridge::reply(uint8_t msg, uint8_t addr, uint8_t data) {
  avr_raise_irq(irq_ + 0, avr_twi_irq_msg(msg, addr, data));
}

// simavr's master raises START (with the 8-bit address byte once it is written to TWDR), WRITE
// (a data byte), READ (the master wants a byte; ACK flag = it will ACK it) and STOP. The slave
// must answer synchronously: an ACK message for address/written bytes, a READ message carrying
// the byte for reads. No answer = NACK.
void TwiBridge::handle(uint32_t value) {
  avr_twi_msg_irq_t m;
  m.u.v = value;
  const uint8_t msg = m.u.twi.msg;
  const uint8_t addr = m.u.twi.addr;
  syncTime();
  if (msg & TWI_COND_STOP) {
    ++counters_.stops;
    endTransaction();
    if (selected_) tmf8820_emu_i2c_stop(emu_);
    selected_ = false;
  }
  if (msg & TWI_COND_START) {
    ++counters_.starts;
    // A repeated START (no STOP since the last one) is passed on as such: the emulator keeps
    // its register pointer for the write-then-read pattern.
    endTransaction();
    if (after_idle_poll_) {
      counters_.wait_cycles += avr_->cycle - poll_start_cycle_;
      after_idle_poll_ = false;
    }
    reading_ = (addr & 1) != 0;
    if (!reading_) write_start_cycle_ = avr_->cycle;
    read_start_cycle_ = avr_->cycle;
    first_write_byte_ = !reading_;
    read_count_ = 0;
    selected_ = tmf8820_emu_i2c_start(emu_, static_cast<uint8_t>(addr >> 1), addr & 1) != 0;
    if (selected_) {
      reply(TWI_COND_ACK, addr, 1);
    } else {
      ++counters_.nacks;
    }
    return;
  }
  if (!selected_) return;
  if (msg & TWI_COND_WRITE) {
    ++counters_.data_bytes;
    if (first_write_byte_) pointer_ = m.u.twi.data;
    first_write_byte_ = false;
    if (tmf8820_emu_i2c_write(emu_, m.u.twi.data)) {
      reply(TWI_COND_ACK, addr, 1);
    } else {
      ++counters_.nacks;
      reply(TWI_COND_ACK, addr, 0);
    }
  } else if (msg & TWI_COND_READ) {
    ++counters_.data_bytes;
    last_read_ = tmf8820_emu_i2c_read(emu_);
    ++read_count_;
    reply(TWI_COND_READ, addr, last_read_);
  }
}

void TwiBridge::endTransaction() {
  if (reading_ && read_count_ == 1 && pointer_ == 0xE1 && last_read_ == 0) {
    ++counters_.idle_polls;
    poll_start_cycle_ = write_start_cycle_;
    after_idle_poll_ = true;
  }
  if (reading_ && read_count_ >= 16) {
    counters_.bulk_read_cycles += avr_->cycle - read_start_cycle_;
    counters_.bulk_read_bytes += read_count_;
  }
  reading_ = false;
  read_count_ = 0;
}
