# SPDX-License-Identifier: MIT
"""The pack/unpack engine of the generated protocol messages (hand-written, not generated).

``_generated.py`` (rendered from protocol/spec.yaml) holds one layout table per message;
:func:`_pack` and :func:`_unpack` walk those tables. Kept here, once, so the generated module
carries only what the spec determines.
"""

from __future__ import annotations

import struct

__all__ = ["PayloadError"]

class PayloadError(ValueError):
    """A payload does not decode; ``kind`` is ``"wrong_length"`` or ``"bad_value"``."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


_RANGES = {
    "u8": (0, 0xFF), "u16": (0, 0xFFFF), "u24": (0, 0xFFFFFF), "u32": (0, 0xFFFFFFFF),
    "i8": (-0x80, 0x7F), "i16": (-0x8000, 0x7FFF), "i32": (-0x80000000, 0x7FFFFFFF),
}


def _check_int(where: str, type_: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{where} must be an int ({type_}), got {value!r}")
    lo, hi = _RANGES[type_]
    if not lo <= value <= hi:
        raise ValueError(f"{where} = {value} is outside {type_} ({lo}..{hi})")


def _check_struct(msg: str, fields: tuple, values: list) -> None:
    # Only called after struct.pack failed: find the field that broke it and say which.
    i = 0
    for name, type_, n in fields:
        for k in range(n or 1):
            v = values[i]
            i += 1
            where = f"{msg}.{name}" + (f"[{k}]" if n else "")
            if type_ == "f32":
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    raise TypeError(f"{where} must be a float, got {v!r}")
            else:
                _check_int(where, type_, v)
    raise ValueError(f"{msg}: cannot pack {values!r}")


def _char_bytes(where: str, text: object, limit: int) -> bytes:
    if not isinstance(text, str):
        raise TypeError(f"{where} must be a str, got {text!r}")
    try:
        raw = text.encode("ascii")
    except UnicodeEncodeError:
        raise ValueError(f"{where} must be ASCII, got {text!r}") from None
    if len(raw) > limit:
        raise ValueError(f"{where} is {len(raw)} bytes long; at most {limit} fit")
    if b"\0" in raw:
        raise ValueError(f"{where} must not contain NUL characters")
    return raw


def _u24_bytes(where: str, values: object, n: int | None) -> bytes:
    vals = list(values)  # type: ignore[call-overload]
    if n is not None and len(vals) != n:
        raise ValueError(f"{where} needs exactly {n} values, got {len(vals)}")
    try:
        raw = struct.pack(f"<{len(vals)}I", *vals)
        ok = not vals or max(vals) <= 0xFFFFFF
    except struct.error:
        ok = False
    if not ok or any(isinstance(v, bool) for v in vals):
        for k, v in enumerate(vals):  # name the first bad value
            _check_int(f"{where}[{k}]", "u24", v)
    # Drop every 4th (most significant, always zero) byte.
    out = bytearray(3 * len(vals))
    out[0::3] = raw[0::4]
    out[1::3] = raw[1::4]
    out[2::3] = raw[2::4]
    return bytes(out)


def _u24_values(data: bytes) -> tuple[int, ...]:
    n = len(data) // 3
    wide = bytearray(4 * n)
    wide[0::4] = data[0::3]
    wide[1::4] = data[1::3]
    wide[2::4] = data[2::3]
    return struct.unpack(f"<{n}I", wide)


def _pack(cls: type, msg: object) -> bytes:
    name = cls.NAME
    out = []
    var = cls._VAR
    var_len = 0
    if var is not None:
        attr, type_, limit = var
        items = getattr(msg, attr)
        if type_ == "char":
            var_raw = _char_bytes(f"{name}.{attr}", items, limit)
            var_len = len(var_raw)
        else:
            var_len = len(items)
            if var_len > limit:
                raise ValueError(f"{name}.{attr} has {var_len} values; at most {limit} fit")
    for seg in cls._LAYOUT:
        kind = seg[0]
        if kind == "struct":
            _, st, fields = seg
            values = []
            for fname, ftype, n in fields:
                if fname is None:  # the count of the variable array
                    values.append(var_len)
                elif n:
                    vals = tuple(getattr(msg, fname))
                    if len(vals) != n:
                        raise ValueError(f"{name}.{fname} needs exactly {n} values, got {len(vals)}")
                    values.extend(vals)
                else:
                    values.append(getattr(msg, fname))
            try:
                out.append(st.pack(*values))
            except struct.error:
                _check_struct(name, tuple((f or "count", t, n) for f, t, n in fields), values)
        elif kind == "u24":
            _, fname, n = seg
            value = getattr(msg, fname)
            out.append(_u24_bytes(f"{name}.{fname}", [value] if n is None else value, n or 1))
        elif kind == "char":
            _, fname, n = seg
            out.append(_char_bytes(f"{name}.{fname}", getattr(msg, fname), n).ljust(n, b"\0"))
    if var is not None:
        attr, type_, limit = var
        items = getattr(msg, attr)
        if type_ == "char":
            out.append(var_raw)
        elif type_ == "u24":
            out.append(_u24_bytes(f"{name}.{attr}", items, None))
        else:
            fmt = "<%d%s" % (var_len, _STRUCT_CODES[type_])
            vals = list(items)
            try:
                out.append(struct.pack(fmt, *vals))
            except struct.error:
                _check_struct(name, ((attr, type_, var_len),), vals)
    return b"".join(out)


def _unpack(cls: type, payload: bytes, seq: int) -> object:
    name = cls.NAME
    n = len(payload)
    fixed = cls.FIXED_SIZE
    var = cls._VAR
    if var is None:
        if n != fixed:
            raise PayloadError("wrong_length", f"{name}: payload is {n} bytes, expected {fixed}")
    else:
        attr, type_, limit = var
        if n < fixed:
            raise PayloadError("wrong_length", f"{name}: payload is {n} bytes, expected at least {fixed}")
        count = cls._COUNT.unpack_from(payload, cls._COUNT_OFFSET)[0]
        if count > limit:
            raise PayloadError("wrong_length", f"{name}: {attr} count {count} exceeds {limit}")
        want = fixed + count * _SIZES[type_]
        if n != want:
            raise PayloadError("wrong_length", f"{name}: payload is {n} bytes, expected {want} for {count} {attr}")
    kwargs = {}
    pos = 0
    for seg in cls._LAYOUT:
        kind = seg[0]
        if kind == "struct":
            _, st, fields = seg
            values = st.unpack_from(payload, pos)
            pos += st.size
            i = 0
            for fname, _ftype, k in fields:
                if k:
                    kwargs[fname] = values[i:i + k]
                    i += k
                else:
                    if fname is not None:
                        kwargs[fname] = values[i]
                    i += 1
        elif kind == "u24":
            _, fname, k = seg
            vals = _u24_values(payload[pos:pos + 3 * (k or 1)])
            pos += 3 * (k or 1)
            kwargs[fname] = vals if k else vals[0]
        elif kind == "char":
            _, fname, k = seg
            kwargs[fname] = payload[pos:pos + k].split(b"\0", 1)[0].decode("ascii", "replace")
            pos += k
    if var is not None:
        attr, type_, limit = var
        rest = payload[pos:]
        if type_ == "char":
            kwargs[attr] = rest.decode("ascii", "replace")
        elif type_ == "u24":
            kwargs[attr] = _u24_values(rest)
        else:
            kwargs[attr] = struct.unpack("<%d%s" % (count, _STRUCT_CODES[type_]), rest)
    for fname, enum_cls in cls._ENUMS:
        try:
            kwargs[fname] = enum_cls(kwargs[fname])
        except ValueError:
            raise PayloadError("bad_value", f"{name}.{fname} = {kwargs[fname]} is not a {enum_cls.__name__}") from None
    return cls(**kwargs, seq=seq)


_STRUCT_CODES = {"u8": "B", "i8": "b", "u16": "H", "i16": "h", "u32": "I", "i32": "i", "f32": "f"}
_SIZES = {"u8": 1, "i8": 1, "char": 1, "u16": 2, "i16": 2, "u24": 3, "u32": 4, "i32": 4, "f32": 4}
