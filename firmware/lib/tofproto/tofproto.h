// SPDX-License-Identifier: MIT
#pragma once
/// @file
/// Everything of the tofprox wire protocol for firmware: generated messages
/// (tofproto_generated.h), CRC-32, COBS and the streaming FrameEncoder / FrameDecoder.

#include "cobs.h"
#include "crc32.h"
#include "frame.h"
#include "tofproto_generated.h"
#include "tofproto_wire.h"
