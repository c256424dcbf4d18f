# SPDX-License-Identifier: MIT
"""Render protocol/vectors/vectors.json into a C++ header for the doctest suite."""

from __future__ import annotations

import json

from render_cpp import pascal
from spec_model import Spec

__all__ = ["render_vectors"]

BANNER = "generated from protocol/vectors/vectors.json — do not edit; regenerate with python tools/protogen.py"


def _bytes(hexstr: str) -> str:
    data = bytes.fromhex(hexstr)
    if not data:
        return "{0}"
    return "{" + ", ".join(f"0x{b:02X}" for b in data) + "}"


def _value(v, f, spec) -> str:
    if f.enum:
        return f"{pascal(f.enum)}::{v}" if isinstance(v, str) else f"static_cast<{pascal(f.enum)}>({v})"
    if f.type == "f32":
        return f"{float(v)!r}f"
    if f.type in ("u32", "u24"):
        return f"{v}UL"
    if f.type == "i32":
        return f"{v}L"
    return str(v)


def _checks(msg, fields: dict, spec: Spec) -> list[str]:
    out = []
    for f in msg.fields:
        if f.is_count:
            var = msg.variable
            n = len(fields[var.name]) if var.type != "char" else len(fields[var.name].encode("ascii"))
            out.append(f"  CHECK(m.{f.name} == {n});")
            continue
        v = fields[f.name]
        if f.type == "char":
            raw = v.encode("ascii")
            size = f.length or f.max_length
            lit = "".join(f"\\x{b:02x}" for b in raw)
            out.append(f'  CHECK(memcmp(m.{f.name}, "{lit}", {len(raw)}) == 0);')
            if f.length and len(raw) < size:
                out.append(f"  CHECK(m.{f.name}[{len(raw)}] == 0);")
        elif f.is_array:
            for i, x in enumerate(v):
                out.append(f"  CHECK(m.{f.name}[{i}] == {_value(x, f, spec)});")
        else:
            out.append(f"  CHECK(m.{f.name} == {_value(v, f, spec)});")
    return out


def render_vectors(spec: Spec, text: str) -> str:
    doc = json.loads(text)
    by_name = {m.const_name: m for m in spec.messages}
    out = [
        "// SPDX-License-Identifier: MIT",
        f"// {BANNER}",
        "#pragma once",
        "// Include after doctest.h and tofproto.h.",
        "",
        "#include <stddef.h>",
        "#include <stdint.h>",
        "#include <string.h>",
        "",
        "namespace golden {",
        "",
        "struct MessageVector {",
        "  const char* name;",
        "  uint8_t msg_id;",
        "  uint8_t seq;",
        "  const uint8_t* payload;",
        "  size_t payload_len;",
        "  const uint8_t* frame;  // whole frame incl. the 0x00 delimiter",
        "  size_t frame_len;",
        "  void (*check_fields)(const uint8_t* payload, size_t len);",
        "};",
        "",
        "struct StreamVector {",
        "  const char* name;",
        "  const uint8_t* bytes;",
        "  size_t len;",
        "  const char* counter;  // the only counter that must move (\"\" = none)",
        "  size_t frames;        // valid frames delivered",
        "};",
        "",
        "struct CobsVector {",
        "  const char* name;",
        "  const uint8_t* raw;",
        "  size_t raw_len;",
        "  const uint8_t* encoded;",
        "  size_t encoded_len;",
        "};",
        "",
    ]
    msg_rows = []
    for i, v in enumerate(doc["messages"]):
        m = by_name[v["message"]]
        P = pascal(m.name)
        out.append(f"static const uint8_t kPayload{i}[] = {_bytes(v['payload_hex'])};")
        out.append(f"static const uint8_t kFrame{i}[] = {_bytes(v['frame_hex'])};")
        out += [f"inline void checkFields{i}(const uint8_t* p, size_t n) {{", f"  tofproto::{P}Msg m;",
                f"  REQUIRE(tofproto::decode{P}(p, n, &m) == tofproto::DecodeFailure::OK);"]
        out += ["  using namespace tofproto;"] + _checks(m, v["fields"], spec) + ["}", ""]
        msg_rows.append(
            f'    {{"{v["name"]}", 0x{m.id:02X}, {v["seq"]}, kPayload{i}, {len(v["payload_hex"]) // 2}, '
            f'kFrame{i}, {len(v["frame_hex"]) // 2}, checkFields{i}}},'
        )
    out += ["static const MessageVector kMessages[] = {"] + msg_rows + ["};", ""]
    rows = []
    for i, v in enumerate(doc["streams"]):
        out.append(f"static const uint8_t kStream{i}[] = {_bytes(v['bytes_hex'])};")
        rows.append(f'    {{"{v["name"]}", kStream{i}, {len(v["bytes_hex"]) // 2}, "{v["counter"]}", {v["frames"]}}},')
    out += ["", "static const StreamVector kStreams[] = {"] + rows + ["};", ""]
    rows = []
    for i, v in enumerate(doc["cobs"]):
        out.append(f"static const uint8_t kCobsRaw{i}[] = {_bytes(v['raw_hex'])};")
        out.append(f"static const uint8_t kCobsEnc{i}[] = {_bytes(v['encoded_hex'])};")
        rows.append(f'    {{"{v["name"]}", kCobsRaw{i}, {len(v["raw_hex"]) // 2}, kCobsEnc{i}, {len(v["encoded_hex"]) // 2}}},')
    out += ["", "static const CobsVector kCobs[] = {"] + rows + ["};", "", "}  // namespace golden", ""]
    return "\n".join(out)
