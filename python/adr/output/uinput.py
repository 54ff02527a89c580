"""`UInputSink`: a Linux virtual joystick that any program (SDL, a game, ROS's joy node) reads.

The device is made through the kernel's uinput module with python-evdev (``pip install
'adr[drive]'``). Its axes are ABS_X, ABS_Y and ABS_RZ over [-32767, 32767] with fuzz 0 and flat
0: a non-zero fuzz makes the kernel drop small changes, and SDL turns ``flat`` into a deadzone of
its own, and either would cut the small commands the map works to deliver. An axis value is
``round(command * 32767)``.

Signs follow the Linux joystick convention, so that adr's own :class:`~adr.input.JoystickSource`
(and any SDL program) reads back what was sent: ABS_X is +x (right), ABS_Y is -y (pushing
forward gives negative ABS_Y, as on a physical stick), ABS_RZ is +z.

Buttons: the device has ``buttons`` buttons, BTN_TRIGGER (0x120) upwards then BTN_TRIGGER_HAPPY1
(0x2c0) upwards, in this order; button i of the source is passed through as the i-th of them
(pyglet and SDL number a device's buttons by code, so index i reads back as i).
"""

from __future__ import annotations

import os
import time
from typing import Any, Protocol

from adr.output.base import Sink

__all__ = ["AXIS_MAX", "UInputSink", "UInputUnavailable", "button_codes"]

AXIS_MAX = 32767
#: pid.codes, the open-source vendor ID; 0x0001 is its test product ID.
PID_CODES_VENDOR = 0x1209
PID_CODES_TEST_PRODUCT = 0x0001
BUS_USB = 0x03
EV_SYN, EV_KEY, EV_ABS = 0x00, 0x01, 0x03
ABS_X, ABS_Y, ABS_RZ = 0x00, 0x01, 0x05
AXES = (ABS_X, ABS_Y, ABS_RZ)
SIGNS = (1, -1, 1)  # x right, forward is -ABS_Y, twist
BTN_JOYSTICK, BTN_TRIGGER_HAPPY1 = 0x120, 0x2C0
MAX_BUTTONS = 16 + 40

UDEV_HELP = (
    "load the module with `sudo modprobe uinput` (to load it at every boot: "
    "`echo uinput | sudo tee /etc/modules-load.d/uinput.conf`), and to let your user write it "
    'without root add the udev rule KERNEL=="uinput", TAG+="uaccess": '
    '`echo \'KERNEL=="uinput", TAG+="uaccess"\' | sudo tee /etc/udev/rules.d/60-uinput.rules '
    "&& sudo udevadm control --reload && sudo udevadm trigger`"
)


class UInputUnavailable(RuntimeError):
    """The virtual joystick cannot be made (no uinput, no permission, no python-evdev)."""


class Writer(Protocol):
    """The part of :class:`evdev.UInput` the sink uses (a fake one in tests)."""

    def write(self, etype: int, code: int, value: int) -> None: ...

    def syn(self) -> None: ...

    def close(self) -> None: ...


def button_codes(n: int) -> tuple[int, ...]:
    """The key codes of a device with n buttons, in button order."""
    if not 1 <= n <= MAX_BUTTONS:
        raise ValueError(f"buttons must be 1 to {MAX_BUTTONS}, got {n}")
    return tuple(BTN_JOYSTICK + i if i < 16 else BTN_TRIGGER_HAPPY1 + i - 16 for i in range(n))


def axis_value(c: float, sign: int) -> int:
    """The device value of command component c in [-1, 1]."""
    return sign * int(round(c * AXIS_MAX))


class UInputSink(Sink):
    """A virtual joystick fed with the commands.

    Args:
        name: the device name programs show.
        buttons: how many buttons the device has (1 to 56; at least one so that pyglet, SDL
            and udev take it for a joystick).
        deadman: index of the source button that must be held for commands to pass.
        vendor, product, version, bustype: the device's IDs (default: pid.codes' vendor
            0x1209 and its test product 0x0001).
        path: the uinput device node.
        linger: seconds the device stays after the final neutral on close, so that programs
            polling it (a game at 60 Hz) read the neutral before the device disappears.
        writer: write to this instead of creating a device (tests).

    Raises:
        UInputUnavailable: python-evdev is missing, or ``path`` is missing or not writable;
            the message says how to enable uinput.
    """

    def __init__(
        self,
        *,
        name: str = "adr remapped joystick",
        buttons: int = 16,
        deadman: int | None = None,
        vendor: int = PID_CODES_VENDOR,
        product: int = PID_CODES_TEST_PRODUCT,
        version: int = 1,
        bustype: int = BUS_USB,
        path: str = "/dev/uinput",
        linger: float = 0.1,
        writer: Writer | None = None,
    ) -> None:
        self.codes = button_codes(buttons)
        self.name = name
        self.device: Any = None  # the evdev UInput, when a real device was made
        if writer is None:
            writer = self.device = _create(
                name=name,
                codes=self.codes,
                vendor=vendor,
                product=product,
                version=version,
                bustype=bustype,
                path=path,
            )
        self._writer = writer
        self.linger = float(linger) if self.device is not None else 0.0
        self._axes = [0, 0, 0]
        self._buttons = [False] * len(self.codes)
        super().__init__(deadman=deadman)

    @property
    def devnode(self) -> str | None:
        """The /dev/input/event* node of the virtual joystick (None with a test writer)."""
        return getattr(getattr(self.device, "device", None), "path", None)

    def _emit(self, command: tuple[float, float, float], t: float, buttons: tuple[bool, ...]):
        w = self._writer
        changed = False
        for i, (code, sign) in enumerate(zip(AXES, SIGNS)):
            v = axis_value(command[i], sign)
            if v != self._axes[i]:
                w.write(EV_ABS, code, v)
                self._axes[i] = v
                changed = True
        for i, code in enumerate(self.codes):
            pressed = i < len(buttons) and bool(buttons[i])
            if pressed != self._buttons[i]:
                w.write(EV_KEY, code, int(pressed))
                self._buttons[i] = pressed
                changed = True
        if changed:
            w.syn()

    def _release(self) -> None:
        if self.linger > 0:
            time.sleep(self.linger)
        self._writer.close()

    def __repr__(self) -> str:
        return f"UInputSink({self.name!r}, devnode={self.devnode!r}, sent={self.sent})"


def _create(
    *,
    name: str,
    codes: tuple[int, ...],
    vendor: int,
    product: int,
    version: int,
    bustype: int,
    path: str,
) -> Any:
    try:
        import evdev
    except ImportError as e:
        raise UInputUnavailable(
            f"the virtual joystick needs python-evdev: pip install 'adr[drive]' ({e})"
        ) from e
    if not os.path.exists(path):
        raise UInputUnavailable(
            f"{path} does not exist: the uinput module is not loaded; " + UDEV_HELP
        )
    if not os.access(path, os.W_OK):
        raise UInputUnavailable(f"{path} is not writable by this user; " + UDEV_HELP)
    info = evdev.AbsInfo(value=0, min=-AXIS_MAX, max=AXIS_MAX, fuzz=0, flat=0, resolution=0)
    events: dict[int, Any] = {  # evdev's hints omit the (code, AbsInfo) pairs it takes
        evdev.ecodes.EV_ABS: [(code, info) for code in AXES],
        evdev.ecodes.EV_KEY: list(codes),
    }
    try:
        return evdev.UInput(
            events,
            name=name,
            vendor=vendor,
            product=product,
            version=version,
            bustype=bustype,
            devnode=path,
        )
    except (OSError, evdev.UInputError) as e:
        raise UInputUnavailable(
            f"cannot create the virtual joystick through {path}: {e}; " + UDEV_HELP
        ) from e
