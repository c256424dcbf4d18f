# SPDX-License-Identifier: MIT
"""Render host/tofprox/protocol/_generated.py from the spec model."""

from __future__ import annotations

from spec_model import Field, Message, Spec

__all__ = ["render_python", "BANNER"]

BANNER = "generated from protocol/spec.yaml — do not edit; regenerate with python tools/protogen.py"

_STRUCT_CODE = {"u8": "B", "i8": "b", "u16": "H", "i16": "h", "u32": "I", "i32": "i", "f32": "f"}
_PY_TYPE = {"f32": "float", "char": "str"}

# The pack/unpack engine, driven by the per-message layout tables rendered below.
_ENGINE = '''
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
    if b"\\0" in raw:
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
            out.append(_char_bytes(f"{name}.{fname}", getattr(msg, fname), n).ljust(n, b"\\0"))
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
            kwargs[fname] = payload[pos:pos + k].split(b"\\0", 1)[0].decode("ascii", "replace")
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
'''


def _py_type(f: Field, spec: Spec) -> str:
    base = spec.enum(f.enum).class_name if f.enum else _PY_TYPE.get(f.type, "int")
    if f.is_array and f.type != "char":
        return f"tuple[{base}, ...]"
    return base


def _default_literal(f: Field, spec: Spec) -> str:
    if f.enum and isinstance(f.default, str):
        return f"{spec.enum(f.enum).class_name}.{f.default}"
    if f.enum:
        name = next(v[0] for v in spec.enum(f.enum).values if v[1] == f.default)
        return f"{spec.enum(f.enum).class_name}.{name}"
    if f.type == "f32":
        return repr(float(f.default))
    return repr(f.default)


def _layout(m: Message) -> list[str]:
    """Python source of the message's segment table."""
    segs: list[str] = []
    run: list[Field] = []

    def flush() -> None:
        if not run:
            return
        fmt = "<" + "".join(
            (str(f.length) if f.length else "") + _STRUCT_CODE[f.type] for f in run
        )
        fields = ", ".join(
            f"({None if f.is_count else repr(f.name)}, {f.type!r}, {f.length or 0})" for f in run
        )
        segs.append(f'("struct", struct.Struct({fmt!r}), ({fields},))')
        run.clear()

    for f in m.fields:
        if f.is_variable:
            continue
        if f.type in _STRUCT_CODE:
            run.append(f)
        else:
            flush()
            segs.append(f"({f.type!r}, {f.name!r}, {f.length if f.length else None})")
    flush()
    return segs


def _docstring(m: Message, spec: Spec) -> list[str]:
    lines = [f'    """{m.const_name} (id 0x{m.id:02X}, {m.direction.replace("_", " ")}): {m.doc}', ""]
    shown = [f for f in m.fields if not f.is_count]
    if shown:
        lines += ["    Attributes", "    ----------"]
        for f in shown:
            unit = f" [{f.unit}]" if f.unit else ""
            size = f" (at most {f.max_length})" if f.is_variable else (f" ({f.length})" if f.length and f.type != "char" else "")
            lines += [f"    {f.name} : {_py_type(f, spec)}{size}", f"        {f.doc}{unit}"]
    lines += ["    seq : int", "        Frame sequence number (keyword only; 0..255).", '    """']
    return lines


def _message_class(m: Message, spec: Spec) -> list[str]:
    out = ["", "", "@dataclass(frozen=True)", f"class {m.class_name}:"]
    out += _docstring(m, spec)
    out += [
        "",
        f"    MSG_ID: ClassVar[int] = 0x{m.id:02X}",
        f"    NAME: ClassVar[str] = {m.const_name!r}",
        f"    DIRECTION: ClassVar[str] = {m.direction!r}",
        f"    FIXED_SIZE: ClassVar[int] = {m.fixed_size}",
        f"    MAX_SIZE: ClassVar[int] = {m.max_size}",
    ]
    for f in m.fields:
        if f.is_count:
            continue
        default = f" = {_default_literal(f, spec)}" if f.default is not None else ""
        out.append(f"    {f.name}: {_py_type(f, spec)}{default}")
    out.append("    seq: int = field(default=0, kw_only=True)")
    cnt = m.count
    if cnt is not None:
        var = m.variable
        assert var is not None
        out += [
            "",
            "    @property",
            f"    def {cnt.name}(self) -> int:",
            f'        """Number of {var.name} elements (the wire field {cnt.name})."""',
            f"        return len(self.{var.name}" + (".encode('ascii'))" if var.type == "char" else ")"),
        ]
    out += [
        "",
        "    def pack(self) -> bytes:",
        '        """The little-endian payload (no id, seq or CRC); raises ValueError/TypeError on bad values."""',
        "        return _pack(type(self), self)",
        "",
        "    @classmethod",
        f"    def unpack(cls, payload: bytes, seq: int = 0) -> {m.class_name!r}:",
        '        """Decode a payload; raises PayloadError (kind wrong_length or bad_value)."""',
        "        return _unpack(cls, payload, seq)  # type: ignore[return-value]",
    ]
    return out


def _tables(m: Message, spec: Spec) -> list[str]:
    c = m.class_name
    out = [f"{c}._LAYOUT = ("] + [f"    {s}," for s in _layout(m)] + [")"]
    var = m.variable
    if var is None:
        out.append(f"{c}._VAR = None")
    else:
        cnt = m.count
        assert cnt is not None
        out += [
            f"{c}._VAR = ({var.name!r}, {var.type!r}, {var.max_length})",
            f"{c}._COUNT = struct.Struct('<{_STRUCT_CODE[cnt.type]}')",
            f"{c}._COUNT_OFFSET = {cnt.offset}",
        ]
    enums = ", ".join(f"({f.name!r}, {spec.enum(f.enum).class_name})" for f in m.fields if f.enum)
    out.append(f"{c}._ENUMS = ({enums}{',' if enums else ''})")
    return out


def render_python(spec: Spec) -> str:
    major, minor = spec.version
    classes = [m.class_name for m in spec.messages]
    enum_classes = [e.class_name for e in spec.enums]
    names = (["SCHEMA_HASH", "PROTOCOL_VERSION", "MAX_FRAME_LEN", "MAX_PAYLOAD_LEN", "MAX_RAW_FRAME_LEN",
              "FRAME_OVERHEAD", "MessageId", "PayloadError", "Message", "MESSAGES", "MESSAGE_BY_ID", "LIMITS"]
             + enum_classes + classes)
    out = [
        "# SPDX-License-Identifier: MIT",
        f'"""{BANNER}.',
        "",
        f"Message classes and constants of protocol {spec.name} {major}.{minor}. Use them through",
        ":mod:`tofprox.protocol`, which adds framing (encode, FrameDecoder) and the compatibility check.",
        '"""',
        "",
        "from __future__ import annotations",
        "",
        "import struct",
        "from dataclasses import dataclass, field",
        "from enum import IntEnum",
        "from typing import ClassVar, Union",
        "",
        "__all__ = [",
    ]
    out += [f"    {n!r}," for n in names] + ["]", ""]
    out += [
        f"#: CRC-32 of the canonical spec (everything but doc texts); travels in HELLO.",
        f"SCHEMA_HASH = 0x{spec.hash:08X}",
        f"#: (major, minor) of protocol/spec.yaml.",
        f"PROTOCOL_VERSION = ({major}, {minor})",
        "#: Longest frame on the wire, COBS overhead and 0x00 delimiter included, in bytes.",
        f"MAX_FRAME_LEN = {spec.max_frame_len}",
        "#: Longest payload of any message, in bytes.",
        f"MAX_PAYLOAD_LEN = {spec.max_payload_len}",
        "#: msg_id + seq + CRC-32 around the payload, in bytes.",
        "FRAME_OVERHEAD = 6",
        "#: Longest decoded frame (id, seq, payload, CRC), in bytes.",
        f"MAX_RAW_FRAME_LEN = {spec.max_payload_len} + FRAME_OVERHEAD",
    ]
    out += _ENGINE.split("\n")
    for e in spec.enums:
        out += ["", "", f"class {e.class_name}(IntEnum):", f'    """{e.doc}"""', ""]
        for vname, value, vdoc in e.values:
            out += [f"    #: {vdoc}", f"    {vname} = {value}"]
    out += ["", "", "class MessageId(IntEnum):", '    """Message ids of the spec."""', ""]
    for m in spec.messages:
        out.append(f"    {m.const_name} = 0x{m.id:02X}")
    for m in spec.messages:
        out += _message_class(m, spec)
    out += ["", ""]
    for m in spec.messages:
        out += _tables(m, spec)
    out += ["", "#: Every message class, in spec order.", "MESSAGES = (" + ", ".join(classes) + ",)"]
    out += ["#: Message class by id.", "MESSAGE_BY_ID = {cls.MSG_ID: cls for cls in MESSAGES}"]
    out += ["#: Any message of the spec.", "Message = Union[" + ", ".join(classes) + "]"]
    out += ["#: (min, max) limits of fields that have them: {(message, field): (min, max)}.", "LIMITS = {"]
    for m in spec.messages:
        for f in m.fields:
            if f.min is not None or f.max is not None:
                out.append(f"    ({m.const_name!r}, {f.name!r}): ({f.min!r}, {f.max!r}),")
    out += ["}", ""]
    return "\n".join(out)
