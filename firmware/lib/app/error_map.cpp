// SPDX-License-Identifier: MIT
#include "error_map.h"

namespace tofapp {

using tmf8820::Status;
using tofproto::ErrorCode;

ErrorReport toErrorReport(Status status, const tmf8820::Diagnostics& d) {
  const uint32_t cmd_detail = (static_cast<uint32_t>(d.command) << 8) | d.command_status;
  switch (status) {
    case Status::kOk: return {ErrorCode::NONE, 0};
    case Status::kI2cNack: return {ErrorCode::I2C_NACK, d.reg};
    case Status::kI2cTimeout: return {ErrorCode::I2C_TIMEOUT, d.reg};
    // Wire's "other error" (4): reported as a bus timeout, marked by bit 16 of the detail.
    case Status::kI2cBusError: return {ErrorCode::I2C_TIMEOUT, 0x10000u | d.reg};
    case Status::kCpuReadyTimeout: return {ErrorCode::CPU_NOT_READY, d.enable};
    case Status::kUnknownApp: return {ErrorCode::WRONG_APP_ID, d.app_id};
    case Status::kNoImage: return {ErrorCode::IMAGE_MISSING, 0};
    case Status::kImageInvalid: return {ErrorCode::IMAGE_DOWNLOAD_FAILED, 0xFFFFFFFFu};
    case Status::kBootloaderTimeout:
    case Status::kBootloaderError: return {ErrorCode::IMAGE_DOWNLOAD_FAILED, d.chunk_offset};
    case Status::kBootloaderChecksum: return {ErrorCode::BOOTLOADER_CHECKSUM, 0x02};
    case Status::kAppStartTimeout: return {ErrorCode::WRONG_APP_ID, d.app_id};
    case Status::kCommandTimeout: return {ErrorCode::COMMAND_TIMEOUT, d.command};
    case Status::kCommandError: return {ErrorCode::COMMAND_REJECTED, cmd_detail};
    case Status::kConfigPageInvalid: return {ErrorCode::CONFIG_REJECTED, d.rid};
    case Status::kShortRangeUnsupported: return {ErrorCode::COMMAND_REJECTED, (0x6Eu << 8) | d.command_status};
    case Status::kCalibrationFailed: return {ErrorCode::CALIBRATION_FAILED, d.command_status};
    case Status::kNotAccepted: return {ErrorCode::MEASURE_NOT_ACCEPTED, d.command_status};
    case Status::kWrongState: return {ErrorCode::NOT_CONFIGURED, 0};
    // No data interrupt: the spec has no dedicated code yet (requested); reported as the
    // MEASURE command timing out, bit 16 set, low byte = the INT_STATUS bit waited for.
    case Status::kInterruptTimeout: return {ErrorCode::COMMAND_TIMEOUT, 0x10000u | d.int_mask};
    case Status::kPacketInvalid: return {ErrorCode::HISTOGRAM_SEQUENCE, 0x10000u | d.rid};
    case Status::kPacketOrder:
      return {ErrorCode::HISTOGRAM_SEQUENCE, (static_cast<uint32_t>(d.expected_packet) << 8) | d.packet};
    case Status::kResultInvalid: return {ErrorCode::RESULT_INVALID, static_cast<uint32_t>(d.rid) << 16};
    case Status::kBufferTooSmall: return {ErrorCode::BAD_CONFIG_VALUE, 7};
  }
  return {ErrorCode::SENSOR_STATUS, static_cast<uint32_t>(status)};
}

}  // namespace tofapp
