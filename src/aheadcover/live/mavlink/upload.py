"""The MAVLink mission upload protocol, ground-station side, as a non-blocking state machine.

The protocol (mavlink.io, *Mission Protocol*, "Upload a Mission to the Vehicle"):

1. the ground station sends ``MISSION_COUNT`` (``mission_type`` = ``MAV_MISSION_TYPE_MISSION``);
2. the vehicle asks for every item in turn with ``MISSION_REQUEST_INT`` (older firmware:
   the deprecated ``MISSION_REQUEST``), and each request is answered with ``MISSION_ITEM_INT``;
3. after the last item the vehicle sends ``MISSION_ACK``: ``MAV_MISSION_ACCEPTED``, or an
   error (which it may also send at any earlier point, ending the upload);
4. here, optionally, ``MISSION_SET_CURRENT`` then tells the vehicle which item to fly first.

:class:`MissionUpload` does no I/O and keeps no clock: the caller's loop hands it the messages
it received (:meth:`MissionUpload.on_message`), its monotonic time, and a ``send`` function
that packs a pymavlink message on the caller's connection. A message that gets no answer for
``timeout_s`` is sent again (:meth:`MissionUpload.poll`), at most ``retries`` times, after
which the upload fails with a one-line reason. The messages are built with pymavlink's
MAVLink 2 ``common`` dialect (the module ``mavutil.mavlink`` is when ``MAVLINK20=1``), so the
ones that have it carry ``mission_type``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from aheadcover.errors import ParameterError, check_positive
from aheadcover.io.missions.build import MissionItem

#: No answer for this long → the last message is sent again [s].
UPLOAD_TIMEOUT_S = 1.0
#: Resends of one message before the upload fails.
UPLOAD_RETRIES = 5

MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_MISSION_TYPE_MISSION = 0
MAV_MISSION_ACCEPTED = 0

#: The upload's states, in order.
STATES = ("idle", "sending", "done", "failed")

_REQUESTS = ("MISSION_REQUEST_INT", "MISSION_REQUEST")
Send = Callable[[Any], None]


def _check_position(what: str, lat_deg: float, lon_deg: float, alt_m: float) -> None:
    """Raise :class:`ParameterError` unless the position is finite and on the globe."""
    if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
        raise ParameterError(f"{what}: latitude {lat_deg!r} is not a finite number in [-90, 90]")
    if not (math.isfinite(lon_deg) and -180.0 <= lon_deg <= 180.0):
        raise ParameterError(f"{what}: longitude {lon_deg!r} is not a finite number in [-180, 180]")
    if not math.isfinite(alt_m):
        raise ParameterError(f"{what}: altitude {alt_m!r} is not a finite number")


def _check_item(seq: int, item: MissionItem) -> None:
    """Raise :class:`ParameterError` unless ``item`` fits in a ``MISSION_ITEM_INT``."""
    what = f"mission item {seq}"
    if not 0 <= int(item.command) <= 65535:
        raise ParameterError(f"{what}: command {item.command} is outside 0–65535")
    if not 0 <= int(item.frame) <= 255:
        raise ParameterError(f"{what}: frame {item.frame} is outside 0–255")
    if len(item.params) != 4:
        raise ParameterError(f"{what}: {len(item.params)} params, must be 4 (param1–param4)")
    _check_position(what, item.lat_deg, item.lon_deg, item.alt_m)


def _check_id(name: str, value: int, low: int) -> int:
    """``value`` if it is an integer in ``[low, 255]``, else a :class:`ParameterError`."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= 255:
        raise ParameterError(f"{name} must be an integer in {low}–255, got {value!r}")
    return value


def hold_items(lat_deg: float, lon_deg: float, alt_m: float) -> list[MissionItem]:
    """A one-item mission that holds the vehicle at a point ("hold here").

    Parameters
    ----------
    lat_deg, lon_deg : float
        Where to hold [deg, WGS84].
    alt_m : float
        Altitude above home [m].

    Returns
    -------
    list of MissionItem
        One ``MAV_CMD_NAV_LOITER_UNLIM`` (17) item in ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``
        (6), loiter radius 0 (the autopilot's default) and yaw NaN (its current heading mode).

    Raises
    ------
    ParameterError
        If the point is not finite or not on the globe.
    """
    _check_position("hold point", lat_deg, lon_deg, alt_m)
    return [MissionItem(MAV_CMD_NAV_LOITER_UNLIM, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                        (0.0, 0.0, 0.0, math.nan), float(lat_deg), float(lon_deg), float(alt_m),
                        kind="hold")]


def mission_result_name(value: int) -> str:
    """The ``MAV_MISSION_RESULT`` name of ``value`` (e.g. ``MAV_MISSION_NO_SPACE``)."""
    entry = mavlink2.enums["MAV_MISSION_RESULT"].get(int(value))
    return str(entry.name) if entry is not None else f"MAV_MISSION_RESULT {int(value)}"


class MissionUpload:
    """One upload of a mission to (target_system, target_component), driven by the caller's loop.

    Parameters
    ----------
    items : sequence of MissionItem
        The mission, item 0 first.
    target_system : int
        The vehicle's MAVLink system id (1–255).
    target_component : int, optional
        Its component (default 1, the autopilot; 0 = any component answers).
    timeout_s : float, optional
        Silence after which the last message is sent again [s].
    retries : int, optional
        Resends of one message before the upload fails.
    set_current : int or None, optional
        The item sent in ``MISSION_SET_CURRENT`` once the vehicle accepted the mission (default
        0, start at the first item); None sends none.

    Attributes
    ----------
    state : str
        ``'idle'`` → ``'sending'`` → ``'done'`` or ``'failed'``.
    error : str or None
        Why the upload failed, in one line (None unless it did).
    resends : int
        Messages sent again after a timeout, over the whole upload.

    Notes
    -----
    Only messages from ``target_system`` (and from ``target_component`` unless it is 0) with
    ``mission_type`` MISSION take part. A ``MISSION_ACK`` of ``MAV_MISSION_ACCEPTED`` that
    arrives before the last item was sent is taken as a late answer to an earlier upload and
    ignored; any other ``MISSION_ACK`` ends the upload as failed.

    Raises
    ------
    ParameterError
        For an id out of range, a timeout that is not > 0, a negative retry count, a
        ``set_current`` outside the mission, or an item that does not fit in a
        ``MISSION_ITEM_INT`` (position not finite or off the globe).
    """

    def __init__(self, items: Sequence[MissionItem], target_system: int, target_component: int = 1,
                 *, timeout_s: float = UPLOAD_TIMEOUT_S, retries: int = UPLOAD_RETRIES,
                 set_current: int | None = 0) -> None:
        self.items: tuple[MissionItem, ...] = tuple(items)
        for seq, item in enumerate(self.items):
            _check_item(seq, item)
        self.target_system = _check_id("target_system", target_system, 1)
        self.target_component = _check_id("target_component", target_component, 0)
        self.timeout_s = check_positive("timeout_s", timeout_s)
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ParameterError(f"retries must be an integer >= 0, got {retries!r}")
        self.retries = retries
        if set_current is not None and self.items and not 0 <= set_current < len(self.items):
            raise ParameterError(f"set_current {set_current!r} is outside the mission's items "
                                 f"0–{len(self.items) - 1}")
        self.set_current = set_current
        self.state = "idle"
        self.error: str | None = None
        self.resends = 0
        self._last: Any = None
        self._last_name = ""
        self._expect = ""
        self._deadline_s = math.inf
        self._tries = 0
        self._last_item_sent = False

    # ------------------------------------------------------------------ states
    @property
    def done(self) -> bool:
        """Whether the vehicle accepted the mission."""
        return self.state == "done"

    @property
    def failed(self) -> bool:
        """Whether the upload failed (:attr:`error` says why)."""
        return self.state == "failed"

    def start(self, send: Send, now_s: float) -> None:
        """Begin the upload: send ``MISSION_COUNT``.

        Parameters
        ----------
        send : callable
            Sends one pymavlink message on the caller's connection.
        now_s : float
            The caller's monotonic time [s].

        Raises
        ------
        ParameterError
            If the mission has no items, or the upload was started before.
        """
        if not self.items:
            raise ParameterError("cannot upload an empty mission (no items)")
        if self.state != "idle":
            raise ParameterError(f"this upload was started already (it is {self.state!r})")
        self.state = "sending"
        msg = mavlink2.MAVLink_mission_count_message(
            self.target_system, self.target_component, len(self.items), MAV_MISSION_TYPE_MISSION)
        self._transmit(msg, "MISSION_COUNT", "MISSION_REQUEST_INT", send, now_s)

    def on_message(self, msg: Any, send: Send, now_s: float) -> bool:
        """Take one received message; answer it if it belongs to this upload.

        Parameters
        ----------
        msg : pymavlink message
            Any message the caller's connection received.
        send : callable
            Sends one pymavlink message on the caller's connection.
        now_s : float
            The caller's monotonic time [s].

        Returns
        -------
        bool
            True if the message was part of this upload: a ``MISSION_REQUEST_INT`` or
            ``MISSION_REQUEST`` for an item of the mission (answered with its
            ``MISSION_ITEM_INT``, again if it is asked for again), or the ``MISSION_ACK`` that
            ends it. False for anything else, and once the upload is over.
        """
        if self.state != "sending" or msg is None:
            return False
        kind = msg.get_type()
        if kind not in (*_REQUESTS, "MISSION_ACK"):
            return False
        if msg.get_srcSystem() != self.target_system:
            return False
        if self.target_component and msg.get_srcComponent() != self.target_component:
            return False
        if int(getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION)) != MAV_MISSION_TYPE_MISSION:
            return False
        if kind == "MISSION_ACK":
            return self._on_ack(int(msg.type), send)
        seq = int(msg.seq)
        if not 0 <= seq < len(self.items):
            return False
        last = seq == len(self.items) - 1
        self._last_item_sent = self._last_item_sent or last
        self._transmit(self.item_message(seq), f"MISSION_ITEM_INT {seq}",
                       "MISSION_ACK" if last else "MISSION_REQUEST_INT", send, now_s)
        return True

    def poll(self, send: Send, now_s: float) -> None:
        """Send the last message again after ``timeout_s`` of silence; fail after ``retries``.

        Parameters
        ----------
        send : callable
            Sends one pymavlink message on the caller's connection.
        now_s : float
            The caller's monotonic time [s].
        """
        if self.state != "sending" or now_s < self._deadline_s:
            return
        if self._tries >= self.retries:
            self._fail(f"no {self._expect} from system {self.target_system} after {self.retries} "
                       f"retries of {self._last_name}")
            return
        self._tries += 1
        self.resends += 1
        self._deadline_s = now_s + self.timeout_s
        send(self._last)

    # ------------------------------------------------------------------ messages
    def item_message(self, seq: int) -> Any:
        """The ``MISSION_ITEM_INT`` of item ``seq`` (NaN params stay NaN, ``current`` = 0).

        Parameters
        ----------
        seq : int
            The item's index in the mission.

        Returns
        -------
        pymavlink message
            ``MAVLink_mission_item_int_message`` with x/y = latitude/longitude × 1e7
            (rounded) and z = altitude [m].
        """
        it = self.items[seq]
        p1, p2, p3, p4 = (float(v) for v in it.params)
        return mavlink2.MAVLink_mission_item_int_message(
            self.target_system, self.target_component, seq, int(it.frame), int(it.command), 0,
            int(bool(it.autocontinue)), p1, p2, p3, p4, round(it.lat_deg * 1e7),
            round(it.lon_deg * 1e7), float(it.alt_m), MAV_MISSION_TYPE_MISSION)

    def _transmit(self, msg: Any, name: str, expect: str, send: Send, now_s: float) -> None:
        """Send a new message (not a resend): it is the one a timeout sends again."""
        self._last, self._last_name, self._expect = msg, name, expect
        self._tries = 0
        self._deadline_s = now_s + self.timeout_s
        send(msg)

    def _on_ack(self, result: int, send: Send) -> bool:
        """The vehicle's ``MISSION_ACK``: done if accepted, else failed with the result's name."""
        if result != MAV_MISSION_ACCEPTED:
            self._fail(f"system {self.target_system} rejected the mission: "
                       f"{mission_result_name(result)}")
            return True
        if not self._last_item_sent:
            return False  # a late ACK of an earlier upload: this one has not sent its last item
        self.state = "done"
        self._last = None
        self._deadline_s = math.inf
        if self.set_current is not None:
            send(mavlink2.MAVLink_mission_set_current_message(
                self.target_system, self.target_component, self.set_current))
        return True

    def _fail(self, error: str) -> None:
        self.state = "failed"
        self.error = error
        self._last = None
        self._deadline_s = math.inf
