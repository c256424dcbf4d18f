# SPDX-License-Identifier: MIT
"""A framed link to the device over a serial port (path or pyserial URL).

:class:`SerialLink` sends and receives protocol messages (:mod:`tofprox.protocol`), with read
and write timeouts, a clear :class:`~tofprox.errors.DeviceError` when the port does not exist,
is busy or is not allowed, and automatic reconnection when the device disappears (USB unplug)
and comes back, reported through logging and an optional callback.
"""

from __future__ import annotations

import dataclasses
import errno
import logging
import time
from collections import deque
from typing import Callable, Iterator

import serial
import serial.tools.list_ports

from .errors import DeviceError
from .protocol import FrameDecoder, Message, encode

__all__ = ["SerialLink", "open_port"]

_log = logging.getLogger(__name__)

_BUSY_ERRNOS = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}


def _available_ports() -> str:
    ports = sorted(p.device for p in serial.tools.list_ports.comports())
    return ", ".join(ports) if ports else "none found"


def _errno_of(exc: BaseException) -> int | None:
    """The errno behind a pyserial error (pyserial wraps OSError and sometimes keeps only text)."""
    for e in (exc, exc.__cause__, exc.__context__):
        if isinstance(e, OSError) and e.errno is not None:
            return e.errno
    text = str(exc)
    for code in (errno.ENOENT, errno.EACCES, errno.EBUSY, errno.EAGAIN):
        if f"[Errno {code}]" in text:
            return code
    return None


def open_port(port: str, *, baudrate: int = 115200, read_timeout_s: float = 0.05,
              write_timeout_s: float = 1.0, exclusive: bool = True) -> serial.SerialBase:
    """Open a serial port by path (``/dev/ttyACM0``) or pyserial URL (``loop://``, ``spy://...``).

    Raises
    ------
    DeviceError
        The port does not exist, is busy (opened by another program), is not permitted, or the
        URL is invalid; the message names the port and the fix.
    """
    try:
        return serial.serial_for_url(port, baudrate=baudrate, timeout=read_timeout_s,
                                     write_timeout=write_timeout_s, exclusive=exclusive)
    except (serial.SerialException, OSError) as exc:
        code = _errno_of(exc)
        if code == errno.ENOENT:
            raise DeviceError(f"serial port {port} does not exist",
                              hint=f"plug the sensor board in and check the path; available ports: "
                                   f"{_available_ports()}") from exc
        if code in _BUSY_ERRNOS or "exclusively lock" in str(exc):
            raise DeviceError(f"serial port {port} is busy: another program has it open ({exc})",
                              hint="close the other program (serial monitor, another tofprox, "
                                   "ModemManager) and try again") from exc
        if code == errno.EACCES:
            raise DeviceError(f"no permission to open serial port {port}",
                              hint="add your user to the 'dialout' group (then log in again)") from exc
        raise DeviceError(f"cannot open serial port {port}: {exc}",
                          hint=f"check the path or URL; available ports: {_available_ports()}") from exc
    except ValueError as exc:
        raise DeviceError(f"invalid serial port or URL {port!r}: {exc}",
                          hint="use a device path like /dev/ttyACM0 or a pyserial URL like loop://") from exc


class SerialLink:
    """Protocol messages over a serial port, reconnecting after an unplug.

    Parameters
    ----------
    port:
        Device path or pyserial URL.
    baudrate:
        Baud rate (ignored by USB CDC devices).
    read_timeout_s:
        Longest a single low-level read blocks, in s; bounds how late a timeout is noticed.
    write_timeout_s:
        Longest a write may block, in s; a blocked write counts as a disconnect.
    reconnect:
        Reopen the port after the device disappears. If false, a disconnect raises DeviceError.
    reconnect_timeout_s:
        How long to wait for the device to come back, in s, before raising DeviceError.
    reconnect_interval_s:
        Pause between reopen attempts, in s.
    on_event:
        Called with a one-line text for every disconnect and reconnect (they are logged too).
    exclusive:
        Lock the port so that a second program cannot open it at the same time.

    Examples
    --------
    >>> from tofprox.protocol import Ping
    >>> with SerialLink("loop://") as link:   # a loopback: what is sent comes back
    ...     sent = link.send(Ping())
    ...     link.receive(timeout_s=1.0) == sent
    True
    """

    def __init__(self, port: str, *, baudrate: int = 115200, read_timeout_s: float = 0.05,
                 write_timeout_s: float = 1.0, reconnect: bool = True, reconnect_timeout_s: float = 10.0,
                 reconnect_interval_s: float = 0.1, on_event: Callable[[str], None] | None = None,
                 exclusive: bool = True) -> None:
        self.port = port
        self.baudrate = baudrate
        self.read_timeout_s = read_timeout_s
        self.write_timeout_s = write_timeout_s
        self.reconnect = reconnect
        self.reconnect_timeout_s = reconnect_timeout_s
        self.reconnect_interval_s = reconnect_interval_s
        self.on_event = on_event
        self.exclusive = exclusive
        self.decoder = FrameDecoder()
        #: Number of times the device disappeared / came back since open().
        self.disconnects = 0
        self.reconnects = 0
        self._serial: serial.SerialBase | None = None
        self._queue: deque[Message] = deque()
        self._seq = 0

    # -- lifetime -------------------------------------------------------------------------
    def open(self) -> "SerialLink":
        """Open the port (raises DeviceError naming the problem if it cannot)."""
        if self._serial is None:
            self._serial = self._open()
        return self

    def close(self) -> None:
        if self._serial is not None:
            try:
                self._serial.close()
            finally:
                self._serial = None

    @property
    def is_open(self) -> bool:
        return self._serial is not None

    def __enter__(self) -> "SerialLink":
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- traffic --------------------------------------------------------------------------
    def send(self, message: Message) -> Message:
        """Send a message with the link's next sequence number; returns the message as sent."""
        self._require_open()
        sent = dataclasses.replace(message, seq=self._seq)
        frame = encode(sent)
        self._seq = (self._seq + 1) & 0xFF
        try:
            self._write(frame)
        except (serial.SerialException, OSError) as exc:
            self._recover(exc)
            self._write(frame)  # once more on the reopened port; a second failure propagates
        return sent

    def receive(self, timeout_s: float | None = None) -> Message | None:
        """The next message, or None if none arrived within ``timeout_s`` s (None = wait forever).

        Time spent waiting for an unplugged device to come back is not counted in ``timeout_s``.
        """
        self._require_open()
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not self._queue:
            if deadline is not None and time.monotonic() >= deadline:
                return None
            reconnects_before, t_poll = self.reconnects, time.monotonic()
            self._poll()
            if deadline is not None and self.reconnects != reconnects_before:
                deadline += time.monotonic() - t_poll  # the time unplugged does not count
        return self._queue.popleft()

    def messages(self, idle_timeout_s: float | None = None) -> Iterator[Message]:
        """Yield messages as they arrive.

        Raises
        ------
        DeviceError
            No message arrived for ``idle_timeout_s`` s (if given).
        """
        while True:
            msg = self.receive(idle_timeout_s)
            if msg is None:
                raise DeviceError(f"no message from the device on {self.port} for {idle_timeout_s} s",
                                  hint="check that the firmware runs (tofprox info) and is measuring")
            yield msg

    # -- internals ------------------------------------------------------------------------
    def _open(self) -> serial.SerialBase:
        return open_port(self.port, baudrate=self.baudrate, read_timeout_s=self.read_timeout_s,
                         write_timeout_s=self.write_timeout_s, exclusive=self.exclusive)

    def _require_open(self) -> None:
        if self._serial is None:
            raise DeviceError(f"link to {self.port} is not open", hint="call open() or use `with SerialLink(...)`")

    def _write(self, frame: bytes) -> None:
        assert self._serial is not None
        self._serial.write(frame)

    def _poll(self) -> None:
        assert self._serial is not None
        try:
            data = self._serial.read(max(1, self._serial.in_waiting))
        except (serial.SerialException, OSError) as exc:
            self._recover(exc)
            return
        if data:
            self._queue.extend(self.decoder.feed(data))

    def _event(self, text: str) -> None:
        _log.warning("%s", text)
        if self.on_event is not None:
            self.on_event(text)

    def _recover(self, exc: BaseException) -> None:
        """The port failed: report it, reopen it when the device is back, or raise DeviceError."""
        self.disconnects += 1
        self._event(f"device on {self.port} disconnected ({exc}); "
                    + (f"waiting up to {self.reconnect_timeout_s} s for it to come back" if self.reconnect
                       else "not reconnecting"))
        if self._serial is not None:
            try:
                self._serial.close()
            except (serial.SerialException, OSError):
                pass  # the device is gone; closing what is left cannot fail in a way that matters
            self._serial = None
        self.decoder.reset()  # a partial frame from before the unplug must not join the next one
        if not self.reconnect:
            raise DeviceError(f"device on {self.port} disconnected: {exc}",
                              hint="check the USB cable; pass reconnect=True to wait for it") from exc
        t0 = time.monotonic()
        last: DeviceError | None = None
        while time.monotonic() - t0 < self.reconnect_timeout_s:
            try:
                self._serial = self._open()
            except DeviceError as err:
                last = err
                time.sleep(self.reconnect_interval_s)
                continue
            self.reconnects += 1
            self._event(f"reconnected to {self.port} after {time.monotonic() - t0:.1f} s")
            return
        raise DeviceError(f"device on {self.port} disconnected and did not come back within "
                          f"{self.reconnect_timeout_s} s (last error: {last.message if last else exc})",
                          hint="plug the board back in and restart the command")
