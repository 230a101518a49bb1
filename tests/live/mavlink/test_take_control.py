"""``--take-control`` (issue 20): arm and the flying mode, checked by MAVSDK's ActionServer.

MAVSDK's ActionServer is an independent implementation of the PX4 side of these commands: it
decodes our DO_SET_MODE's custom modes into its own FlightMode names.
"""

from __future__ import annotations

import time
from typing import Any

import pytest
from mavsdk.plugins.action_server.action_server import (
    FlightMode,
)
from mavsdk.plugins.telemetry_server.telemetry_server import (
    Heading,
    Position,
    VelocityNed,
)

from aheadcover.errors import ParameterError
from aheadcover.live.mavlink.commands import CMD_ARM, CMD_SET_MODE, CONTROL_MODES, TakeControl
from aheadcover.live.mavlink.endpoint import Endpoint, mavlink2


def _drive(ep: Endpoint, tele: Any, tc: TakeControl, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end and tc.state not in ("done", "failed"):
        tele.publish_position(Position(47.39, 8.54, 500.0, 100.0), VelocityNed(0, 0, 0),
                              Heading(0))
        ep.heartbeat()
        for m in ep.poll():
            tc.on_message(m, time.monotonic())
        tc.step(time.monotonic())
        time.sleep(0.02)


@pytest.mark.parametrize(("command", "mode"), [("setpoints", FlightMode.OFFBOARD),
                                               ("mission", FlightMode.MISSION)])
def test_px4_modes_are_what_mavsdk_reads_them_as(px4_like: Any, command: str,
                                                 mode: FlightMode) -> None:
    ep, got, tele = px4_like
    tc = TakeControl(ep, 2, "px4", command, "multirotor", time.monotonic(), after_s=0.3)
    _drive(ep, tele, tc, 8.0)
    assert tc.state == "done", tc.error
    assert got == [("arm", True), ("mode", mode)]
    assert [k for k, _ in tc.events] == ["control", "control"]


class _Ack:
    def __init__(self, command: int, result: int) -> None:
        self.command, self.result = command, result

    def get_type(self) -> str:
        return "COMMAND_ACK"


class _Sent:
    """An endpoint stand-in that records COMMAND_LONGs."""

    def __init__(self) -> None:
        with mavlink2() as mavutil:
            self.mav = mavutil.mavlink
        self.sent: list[Any] = []

    def send(self, msg: Any) -> bool:
        self.sent.append(msg)
        return True


def test_a_refused_arm_fails_with_the_result() -> None:
    ep = _Sent()
    tc = TakeControl(ep, 7, "ardupilot", "setpoints", "multirotor", 0.0, after_s=0.0)  # type: ignore[arg-type]
    tc.step(0.0)
    assert [m.command for m in ep.sent] == [CMD_ARM]
    tc.on_message(_Ack(CMD_ARM, 4), 0.1)  # MAV_RESULT_FAILED
    assert tc.state == "failed" and "system 7 refused to arm" in (tc.error or "")


def test_no_ack_is_retried_then_fails() -> None:
    ep = _Sent()
    tc = TakeControl(ep, 7, "ardupilot", "mission", "fixed-wing", 0.0, after_s=0.0,  # type: ignore[arg-type]
                     timeout_s=0.5, retries=2)
    tc.step(0.0)
    tc.on_message(_Ack(CMD_ARM, 0), 0.1)
    for k in range(10):
        tc.step(0.1 + 0.5 * k)
    assert tc.state == "failed" and "no COMMAND_ACK" in (tc.error or "")
    modes = [m for m in ep.sent if m.command == CMD_SET_MODE]
    assert len(modes) == 3  # the first and two retries
    assert (modes[0].param1, modes[0].param2) == CONTROL_MODES[("ardupilot", "mission",
                                                                  "fixed-wing")][:2]
    assert [m.confirmation for m in modes] == [0, 1, 2]


def test_an_unknown_autopilot_is_refused() -> None:
    with pytest.raises(ParameterError, match="PX4 and ArduPilot"):
        TakeControl(_Sent(), 7, "MAV_AUTOPILOT 0", "setpoints", "multirotor", 0.0)  # type: ignore[arg-type]
