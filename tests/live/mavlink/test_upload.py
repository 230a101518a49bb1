"""The mission upload state machine: against MAVSDK's MissionRawServer (a FakeVehicle on
127.0.0.1), and alone with hand-made pymavlink messages and a fake clock."""

from __future__ import annotations

import math
import time
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mav

from aheadcover.errors import ParameterError
from aheadcover.io.missions.build import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_MISSION,
    MissionItem,
)
from aheadcover.live.mavlink.upload import (
    UPLOAD_RETRIES,
    UPLOAD_TIMEOUT_S,
    MissionUpload,
    hold_items,
)
from live.mavlink.vehicle import wait_until

NAN = math.nan


def _mission(n: int) -> list[MissionItem]:
    """Take-off, a speed change, then waypoints with holds: n items, all fields varied."""
    items = [MissionItem(MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, NAN),
                         47.3977419, 8.5455938, 30.0, kind="takeoff"),
             MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, (1.0, 12.5, -1.0, 0.0),
                         kind="speed")]
    for k in range(n - 2):
        items.append(MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                 (float(k % 3), 0.0, 0.0, NAN), 47.3977419 + 1.234567e-5 * k,
                                 8.5455938 - 2.345678e-5 * k, 30.0 + 0.5 * k, kind="waypoint",
                                 autocontinue=k % 7 != 3))
    return items[:n]


def _same_float(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-6, abs=1e-6)


def _check_arrived(items: list[MissionItem], got: list[dict[str, Any]]) -> None:
    assert len(got) == len(items)
    for seq, (it, g) in enumerate(zip(items, got, strict=True)):
        assert (g["seq"], g["command"], g["frame"]) == (seq, it.command, it.frame)
        assert (g["x"], g["y"]) == (round(it.lat_deg * 1e7), round(it.lon_deg * 1e7))
        assert g["z"] == pytest.approx(it.alt_m)
        assert (g["current"], g["autocontinue"], g["mission_type"]) == (0, int(it.autocontinue), 0)
        for k in range(4):
            assert _same_float(g[f"param{k + 1}"], it.params[k]), (seq, k, g, it.params)


def _run(upload: MissionUpload, conn: Any, timeout_s: float = 10.0) -> list[str]:
    """Drive ``upload`` on a pymavlink connection until it ends; the types it took part in."""
    send = conn.mav.send
    upload.start(send, time.monotonic())
    taken, deadline = [], time.monotonic() + timeout_s
    while upload.state == "sending" and time.monotonic() < deadline:
        msg = conn.recv_match(blocking=True, timeout=0.01)
        now = time.monotonic()
        if msg is not None and upload.on_message(msg, send, now):
            taken.append(msg.get_type())
        upload.poll(send, now)
    return taken


# ---------------------------------------------------------------------- against MAVSDK
@pytest.mark.parametrize("n", [3, 60])
def test_a_mission_arrives_item_for_item(vehicle_link, n):
    vehicle, conn = vehicle_link(7)
    items = _mission(n)
    upload = MissionUpload(items, 7)
    taken = _run(upload, conn)
    assert upload.state == "done" and upload.done and not upload.failed, upload.error
    assert upload.error is None and upload.resends == 0
    assert taken == ["MISSION_REQUEST_INT"] * n + ["MISSION_ACK"]   # MAVSDK asks with _INT
    assert wait_until(lambda: vehicle.missions, 2.0)
    (got,) = vehicle.missions
    _check_arrived(items, got)
    assert wait_until(lambda: vehicle.messages("MISSION_SET_CURRENT"), 2.0)
    assert wait_until(lambda: vehicle.current_items, 2.0)
    assert vehicle.current_items[-1] == 0
    assert [m["seq"] for m in vehicle.messages("MISSION_SET_CURRENT")] == [0]
    assert vehicle.mission_errors == []


def test_set_current_picks_the_first_item_and_none_sends_none(vehicle_link):
    vehicle, conn = vehicle_link(7)
    assert _run(MissionUpload(_mission(3), 7, set_current=2), conn)[-1] == "MISSION_ACK"
    assert wait_until(lambda: 2 in vehicle.current_items, 2.0), vehicle.current_items
    upload = MissionUpload(hold_items(47.4, 8.55, 25.0), 7, set_current=None)
    _run(upload, conn)
    assert upload.done
    assert wait_until(lambda: len(vehicle.missions) == 2, 2.0)
    time.sleep(0.1)
    assert [m["seq"] for m in vehicle.messages("MISSION_SET_CURRENT")] == [2]
    (hold,) = vehicle.missions[1]
    assert (hold["command"], hold["frame"], hold["x"], hold["y"]) == (17, 6, 474000000, 85500000)
    assert hold["z"] == 25.0 and math.isnan(hold["param4"])


def test_a_vehicle_without_a_mission_server_makes_the_upload_fail(vehicle_link):
    vehicle, conn = vehicle_link(9, mission_server=False)
    upload = MissionUpload(_mission(3), 9, timeout_s=0.1, retries=2)
    t0 = time.monotonic()
    assert _run(upload, conn) == []
    elapsed = time.monotonic() - t0
    assert upload.failed
    assert upload.error == "no MISSION_REQUEST_INT from system 9 after 2 retries of MISSION_COUNT"
    assert 0.3 <= elapsed < 0.3 + 0.5
    assert wait_until(lambda: len(vehicle.messages("MISSION_COUNT")) == 3, 2.0)   # 1 + 2 resends


# ---------------------------------------------------------------------- the state machine alone
class _Sink:
    def write(self, _b: bytes) -> None:
        pass


def _from(msg: Any, system: int = 7, component: int = 1) -> Any:
    """``msg`` as received from (system, component): packed and parsed as MAVLink 2."""
    link = mav.MAVLink(_Sink(), srcSystem=system, srcComponent=component)
    return link.decode(bytearray(msg.pack(link)))


def _request(seq: int, legacy: bool = False, system: int = 7, mission_type: int = 0) -> Any:
    cls = mav.MAVLink_mission_request_message if legacy else mav.MAVLink_mission_request_int_message
    return _from(cls(255, 190, seq, mission_type), system)


def _ack(result: int = mav.MAV_MISSION_ACCEPTED, system: int = 7, mission_type: int = 0) -> Any:
    return _from(mav.MAVLink_mission_ack_message(255, 190, result, mission_type), system)


def _started(n: int = 3, **kwargs: Any) -> tuple[MissionUpload, list[Any]]:
    sent: list[Any] = []
    upload = MissionUpload(_mission(n), 7, **kwargs)
    upload.start(sent.append, 0.0)
    return upload, sent


def _names(sent: list[Any]) -> list[str]:
    return [m.get_type() + (f" {m.seq}" if m.get_type() == "MISSION_ITEM_INT" else "") for m in sent]


def test_defaults():
    assert (UPLOAD_TIMEOUT_S, UPLOAD_RETRIES) == (1.0, 5)
    upload = MissionUpload(_mission(3), 7)
    assert upload.state == "idle" and upload.error is None
    assert (upload.timeout_s, upload.retries, upload.target_component, upload.set_current) == (
        1.0, 5, 1, 0)


def test_start_sends_a_mavlink2_mission_count():
    upload, sent = _started(3)
    (count,) = sent
    assert upload.state == "sending"
    assert isinstance(count, mav.MAVLink_mission_count_message)
    assert (count.target_system, count.target_component, count.count, count.mission_type) == (
        7, 1, 3, 0)
    # packed by a MAVLink 2 link it is a MAVLink 2 frame (magic 0xFD) carrying mission_type
    link = mav.MAVLink(_Sink(), srcSystem=255, srcComponent=190)
    count.mission_type = 1
    frame = count.pack(link)
    assert frame[0] == 0xFD and link.decode(bytearray(frame)).mission_type == 1


def test_items_are_sent_as_mission_item_int():
    upload, sent = _started(3)
    for seq in range(3):
        assert upload.on_message(_request(seq), sent.append, 0.1 * seq)
    items = sent[1:]
    assert all(isinstance(m, mav.MAVLink_mission_item_int_message) for m in items)
    for seq, (m, it) in enumerate(zip(items, _mission(3), strict=True)):
        assert (m.seq, m.command, m.frame, m.current, m.mission_type) == (seq, it.command,
                                                                         it.frame, 0, 0)
        assert (m.x, m.y, m.z) == (round(it.lat_deg * 1e7), round(it.lon_deg * 1e7), it.alt_m)
        assert (m.target_system, m.target_component, m.autocontinue) == (7, 1, 1)
        for k in range(4):
            assert _same_float(getattr(m, f"param{k + 1}"), it.params[k])
    assert math.isnan(items[0].param4)   # a NaN param goes out as NaN
    assert upload.on_message(_ack(), sent.append, 0.5) and upload.done
    assert _names(sent[4:]) == ["MISSION_SET_CURRENT"] and sent[4].seq == 0


def test_a_silent_peer_fails_after_exactly_retries_resends_of_mission_count():
    upload, sent = _started(3, timeout_s=0.2, retries=5)
    failed_at = None
    for k in range(1, 301):   # a 10 ms clock for 3 s
        now = k * 0.01
        upload.poll(sent.append, now)
        if upload.failed:
            failed_at = now
            break
    assert failed_at is not None and (5 + 1) * 0.2 <= failed_at <= (5 + 1) * 0.2 + 0.011
    assert _names(sent) == ["MISSION_COUNT"] * 6 and all(m is sent[0] for m in sent)
    assert upload.resends == 5
    assert upload.error == "no MISSION_REQUEST_INT from system 7 after 5 retries of MISSION_COUNT"
    assert "\n" not in upload.error
    upload.poll(sent.append, 100.0)   # over: nothing more goes out
    assert len(sent) == 6 and not upload.on_message(_request(0), sent.append, 100.0)


def test_resends_are_spaced_by_the_timeout():
    upload, sent = _started(3, timeout_s=1.0, retries=2)
    upload.poll(sent.append, 0.999)
    assert len(sent) == 1
    upload.poll(sent.append, 1.0)
    upload.poll(sent.append, 1.5)
    assert len(sent) == 2
    upload.poll(sent.append, 2.0)
    assert len(sent) == 3 and upload.state == "sending"
    upload.poll(sent.append, 3.0)
    assert upload.failed and len(sent) == 3


def test_an_answer_resets_the_retry_count():
    upload, sent = _started(3, timeout_s=1.0, retries=1)
    upload.poll(sent.append, 1.0)                        # MISSION_COUNT again
    assert upload.on_message(_request(0), sent.append, 1.5)
    upload.poll(sent.append, 2.5)                        # item 0 again: its first resend
    assert upload.state == "sending"
    assert _names(sent) == ["MISSION_COUNT", "MISSION_COUNT", "MISSION_ITEM_INT 0",
                            "MISSION_ITEM_INT 0"]
    upload.poll(sent.append, 3.5)
    assert upload.failed
    assert upload.error == "no MISSION_REQUEST_INT from system 7 after 1 retries of MISSION_ITEM_INT 0"


def test_a_peer_that_never_acks_fails_naming_mission_ack():
    upload, sent = _started(3, timeout_s=0.2, retries=3)
    for seq in range(3):
        assert upload.on_message(_request(seq), sent.append, 0.01 * seq)
    for k in range(1, 200):
        upload.poll(sent.append, 0.02 + k * 0.01)
    assert upload.failed
    assert upload.error == "no MISSION_ACK from system 7 after 3 retries of MISSION_ITEM_INT 2"
    assert _names(sent) == ["MISSION_COUNT", "MISSION_ITEM_INT 0", "MISSION_ITEM_INT 1"] + [
        "MISSION_ITEM_INT 2"] * 4


@pytest.mark.parametrize("result, name", [(mav.MAV_MISSION_NO_SPACE, "MAV_MISSION_NO_SPACE"),
                                          (mav.MAV_MISSION_INVALID_SEQUENCE,
                                           "MAV_MISSION_INVALID_SEQUENCE"),
                                          (200, "MAV_MISSION_RESULT 200")])
def test_a_nack_fails_with_the_result_name(result, name):
    upload, sent = _started(3)
    assert upload.on_message(_request(0), sent.append, 0.1)
    assert upload.on_message(_ack(result), sent.append, 0.2)
    assert upload.failed and upload.error == f"system 7 rejected the mission: {name}"
    upload.poll(sent.append, 10.0)
    assert _names(sent) == ["MISSION_COUNT", "MISSION_ITEM_INT 0"]   # no resend, no SET_CURRENT


def test_a_nack_right_after_mission_count_fails():
    upload, sent = _started(3)
    assert upload.on_message(_ack(mav.MAV_MISSION_NO_SPACE), sent.append, 0.1)
    assert upload.error == "system 7 rejected the mission: MAV_MISSION_NO_SPACE"


def test_a_duplicated_request_resends_the_item_and_the_upload_still_ends_done():
    upload, sent = _started(3)
    for seq in (0, 0, 1, 2, 1, 2):
        assert upload.on_message(_request(seq), sent.append, 0.1)
    assert upload.on_message(_ack(), sent.append, 0.2)
    assert upload.done
    assert _names(sent) == ["MISSION_COUNT"] + [f"MISSION_ITEM_INT {s}" for s in (0, 0, 1, 2, 1, 2)] + [
        "MISSION_SET_CURRENT"]


def test_messages_that_are_not_this_uploads_are_ignored():
    upload, sent = _started(3)
    ignored = [_request(3), _request(65535), _request(0, system=8), _ack(system=8),
               _ack(mav.MAV_MISSION_NO_SPACE, system=8), _request(0, mission_type=1),
               _ack(mav.MAV_MISSION_ERROR, mission_type=2),
               _from(mav.MAVLink_mission_request_int_message(255, 190, 0, 0), 7, 100),
               _from(mav.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)),
               _from(mav.MAVLink_mission_current_message(0, 3, 0, 0)), None]
    for msg in ignored:
        assert not upload.on_message(msg, sent.append, 0.1)
    assert upload.state == "sending" and _names(sent) == ["MISSION_COUNT"]


def test_an_accepted_ack_before_the_last_item_is_a_stale_one():
    upload, sent = _started(3)
    assert not upload.on_message(_ack(), sent.append, 0.1)
    assert upload.on_message(_request(0), sent.append, 0.2)
    assert not upload.on_message(_ack(), sent.append, 0.3)
    assert upload.state == "sending"


def test_target_component_0_takes_any_component():
    sent: list[Any] = []
    upload = MissionUpload(_mission(1), 7, 0)
    upload.start(sent.append, 0.0)
    assert upload.on_message(_from(mav.MAVLink_mission_request_int_message(255, 190, 0, 0), 7, 100),
                             sent.append, 0.1)


def test_the_legacy_mission_request_works_like_mission_request_int():
    upload, sent = _started(3)
    for seq in range(3):
        assert upload.on_message(_request(seq, legacy=True), sent.append, 0.1)
    assert upload.on_message(_ack(), sent.append, 0.2) and upload.done
    assert _names(sent) == ["MISSION_COUNT", "MISSION_ITEM_INT 0", "MISSION_ITEM_INT 1",
                            "MISSION_ITEM_INT 2", "MISSION_SET_CURRENT"]


def test_messages_before_start_and_after_done_are_not_taken():
    sent: list[Any] = []
    upload = MissionUpload(_mission(1), 7, set_current=None)
    assert not upload.on_message(_request(0), sent.append, 0.0)
    upload.poll(sent.append, 100.0)
    assert sent == []
    upload.start(sent.append, 0.0)
    assert upload.on_message(_request(0), sent.append, 0.1)
    assert upload.on_message(_ack(), sent.append, 0.2) and upload.done
    assert not upload.on_message(_ack(), sent.append, 0.3)
    assert not upload.on_message(_request(0), sent.append, 0.3)
    upload.poll(sent.append, 100.0)
    assert _names(sent) == ["MISSION_COUNT", "MISSION_ITEM_INT 0"]   # set_current=None: no SET_CURRENT
    with pytest.raises(ParameterError, match="started already"):
        upload.start(sent.append, 200.0)


def test_an_empty_mission_is_a_parameter_error():
    upload = MissionUpload([], 7)
    with pytest.raises(ParameterError, match="empty mission"):
        upload.start([].append, 0.0)
    assert upload.state == "idle"


@pytest.mark.parametrize("kwargs, match", [
    ({"target_system": 0}, "target_system"), ({"target_system": 256}, "target_system"),
    ({"target_component": -1}, "target_component"), ({"timeout_s": 0.0}, "timeout_s"),
    ({"timeout_s": math.inf}, "timeout_s"), ({"retries": -1}, "retries"),
    ({"retries": 1.5}, "retries"), ({"set_current": 3}, "set_current"),
    ({"set_current": -1}, "set_current")])
def test_bad_arguments_are_parameter_errors(kwargs, match):
    args = {"items": _mission(3), "target_system": 7, **kwargs}
    with pytest.raises(ParameterError, match=match) as info:
        MissionUpload(**args)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("field, value", [("lat_deg", NAN), ("lat_deg", 91.0), ("lon_deg", -181.0),
                                          ("alt_m", math.inf)])
def test_an_item_off_the_globe_is_a_parameter_error(field, value):
    bad = MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL_RELATIVE_ALT, (0.0, 0.0, 0.0, 0.0),
                      **{"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 30.0, field: value})
    with pytest.raises(ParameterError, match="mission item 1"):
        MissionUpload([*_mission(1), bad], 7)


def test_hold_items():
    (item,) = hold_items(47.5, -8.25, 40.0)
    assert (item.command, item.frame, item.lat_deg, item.lon_deg, item.alt_m) == (
        17, 6, 47.5, -8.25, 40.0)
    assert item.params[:3] == (0.0, 0.0, 0.0) and math.isnan(item.params[3])
    assert item.autocontinue and item.kind == "hold"
    with pytest.raises(ParameterError, match="latitude"):
        hold_items(NAN, 8.0, 40.0)
