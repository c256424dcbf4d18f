#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Generate both sides of the tofprox wire protocol from protocol/spec.yaml.

Usage::

    python tools/protogen.py            # validate the spec, (re)write every generated file
    python tools/protogen.py --check    # regenerate in memory; exit 1 naming each file that differs
    python tools/protogen.py --hash     # print the schema hash and exit

Outputs (all committed): firmware/lib/tofproto/tofproto_generated.h,
host/tofprox/protocol/_generated.py, the message tables in protocol/README.md and
tests/firmware/protocol/golden_vectors_generated.h (from protocol/vectors/vectors.json).
Needs only pyyaml and jsonschema.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent / "protogen"))

from render_cpp import render_cpp  # noqa: E402
from render_docs import render_readme  # noqa: E402
from render_python import render_python  # noqa: E402
from render_vectors import render_vectors  # noqa: E402
from spec_model import SpecError, load_spec  # noqa: E402

__all__ = ["main", "outputs"]

SPEC = ROOT / "protocol" / "spec.yaml"
SCHEMA = ROOT / "protocol" / "spec.schema.json"
CPP_OUT = ROOT / "firmware" / "lib" / "tofproto" / "tofproto_generated.h"
PY_OUT = ROOT / "host" / "tofprox" / "protocol" / "_generated.py"
README = ROOT / "protocol" / "README.md"
VECTORS = ROOT / "protocol" / "vectors" / "vectors.json"
VECTORS_OUT = ROOT / "tests" / "firmware" / "protocol" / "golden_vectors_generated.h"


def outputs(spec_path: Path = SPEC) -> dict[Path, str]:
    """Every generated file and its content, rendered in memory."""
    spec = load_spec(spec_path, SCHEMA)
    files = {CPP_OUT: render_cpp(spec), PY_OUT: render_python(spec)}
    if README.exists():
        files[README] = render_readme(spec, README.read_text(encoding="utf-8"))
    if VECTORS.exists():
        files[VECTORS_OUT] = render_vectors(spec, VECTORS.read_text(encoding="utf-8"))
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail if a generated file is stale")
    parser.add_argument("--hash", action="store_true", help="print the schema hash")
    args = parser.parse_args(argv)
    try:
        files = outputs()
    except SpecError as exc:
        print(f"protogen: invalid spec: {exc}", file=sys.stderr)
        return 2
    if args.hash:
        print(f"0x{load_spec(SPEC, SCHEMA).hash:08X}")
        return 0
    stale = []
    for path, text in files.items():
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current == text:
            continue
        if args.check:
            stale.append(path)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"protogen: wrote {path.relative_to(ROOT)}")
    if stale:
        for path in stale:
            what = "missing" if not path.exists() else "differs from the spec"
            print(f"protogen: {path.relative_to(ROOT)} {what}; run `python tools/protogen.py` and commit",
                  file=sys.stderr)
        return 1
    if args.check:
        print(f"protogen: {len(files)} generated files are up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
