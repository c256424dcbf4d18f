// SPDX-License-Identifier: MIT
#pragma once
// Private to firmware/lib/app: log and HELLO texts live in flash on the AVR (RAM is scarce).
// APP_TEXT("...") marks such a text (only inside functions); textByte() reads one character.

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define APP_TEXT(s) PSTR(s)
static inline char textByte(const char* p) { return static_cast<char>(pgm_read_byte(p)); }
#else
#define APP_TEXT(s) (s)
static inline char textByte(const char* p) { return *p; }
#endif
