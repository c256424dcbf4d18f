# SPDX-License-Identifier: MIT
"""``tofprox info``: the device's HELLO, its versions, and the schema-hash check."""

from __future__ import annotations

import argparse

from tofprox.commands._common import Settings, add_config_arg, load_config

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info", help="show the device's HELLO (versions, boot counter) and check compatibility",
        description="Ask the sensor board for its HELLO and print firmware, protocol and sensor "
                    "versions, the sensor serial number and the boot counter. Exits 1 when the "
                    "device's protocol schema hash differs from this host's (then reflash the "
                    "firmware from this checkout).")
    p.add_argument("--port", "--sensor", dest="port", metavar="P",
                   help="serial port (/dev/ttyACM0), pyserial URL, or 'sim' [sensor].spec")
    add_config_arg(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tofprox.backends import open_backends
    from tofprox.protocol import PROTOCOL_VERSION, SCHEMA_HASH

    s = Settings(args, load_config(args.config))
    spec = s.get("sensor.spec", flag="port", required=True)
    with open_backends(None, spec) as b:
        hello = b.sensor.hello(check=False) if spec != "sim" else b.sensor.hello()
        print(f"device:            {spec}")
        print(f"board:             {hello.board}")
        print(f"firmware version:  {hello.firmware_version}")
        print(f"protocol version:  {hello.protocol_version} (host "
              f"{PROTOCOL_VERSION[0]}.{PROTOCOL_VERSION[1]})")
        print(f"schema hash:       0x{hello.schema_hash:08X} (host 0x{SCHEMA_HASH:08X})")
        print(f"sensor app:        {hello.sensor_app_version}")
        print(f"sensor serial:     {hello.sensor_serial}")
        print(f"boot counter:      {hello.boot_counter}")
        if spec != "sim":
            b.sensor.check_compatible()
        elif hello.schema_hash != SCHEMA_HASH:
            from tofprox.errors import DeviceError

            raise DeviceError("the simulator reports a different schema hash than the host")
        print("compatible:        yes")
    return 0
