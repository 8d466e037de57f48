"""The Link's operations: its methods that hand the link, as a port, to the operations
above it (``commands``, ``streams``, ``home``) or send what ``encode`` builds.

``LinkOperations`` is a mixin of ``carrot_mav.mavlink.link.Link``: it needs of its class
what a ``port.VehiclePort`` offers (``send``, ``recv``, ``now``, ``time_boot_ms``, the
target ids), and gives it its ``target`` address. It keeps the link module to opening, state and
packets; nothing here imports pymavlink's mavutil.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.modes import Px4MainMode
from carrot_mav.mavlink import commands, encode, home, port, streams
from carrot_mav.mavlink.decoders import CommandAck


class _AddressedPort(port.VehiclePort, Protocol):
    """A VehiclePort with its ``target`` address (what the setpoints and guided changes need of ``self``)."""

    @property
    def target(self) -> encode.Target:
        """The autopilot as a message address."""
        ...


class LinkOperations:
    """Commands with ACK, stream requests, home, setpoints and guided changes of one link.

    The methods that hand the link on as a port declare ``self`` as that port (a Protocol), so the
    type checker holds the class that mixes this in to what the port needs."""

    @property
    def target(self: port.MessagePort) -> encode.Target:
        """The autopilot as a message address; LinkTimeout before its heartbeat."""
        return port.target_of(self)

    # -- operations (carrot_mav.mavlink.commands, streams, home) -------------------------

    def set_mode(self: port.VehiclePort, custom_mode: int, *, timeout_s: float = 3.0) -> CommandAck:
        """Switch to ArduPlane mode ``custom_mode`` (see ``commands.set_mode``)."""
        return commands.set_mode(self, custom_mode, timeout_s=timeout_s)

    def set_px4_mode(self: port.VehiclePort, main: Px4MainMode, sub: int = 0, *, timeout_s: float = 3.0) -> CommandAck:
        """Switch a PX4 autopilot to main mode ``main``, sub-mode ``sub`` (see ``commands.set_px4_mode``)."""
        return commands.set_px4_mode(self, main, sub, timeout_s=timeout_s)

    def set_mission_current(self: port.MessagePort, seq: int, *, timeout_s: float = 3.0) -> CommandAck:
        """Make item ``seq`` the autopilot's current mission item (see ``commands.set_mission_current``)."""
        return commands.set_mission_current(self, seq, timeout_s=timeout_s)

    def request_streams(
        self: port.MessagePort, rate_hz: float, messages: Iterable[str] = ("GLOBAL_POSITION_INT", "ATTITUDE"), *,
        timeout_s: float = 1.0, measure_s: float = 2.0,
    ) -> streams.StreamReport:
        """Ask for ``messages`` at ``rate_hz`` and measure them (see ``streams.request_streams``)."""
        return streams.request_streams(self, rate_hz, messages, timeout_s=timeout_s, measure_s=measure_s)

    def read_home(self: port.VehiclePort, timeout_s: float = 3.0) -> GeoPoint | None:
        """The vehicle's home, asked for if needed (see ``home.read_home``)."""
        return home.read_home(self, timeout_s)

    # -- setpoints (streamed: no ACK expected) and guided changes -------------------------

    def send_yaw_rate(self: _AddressedPort, yaw_rate_rad_s: float, alt_above_origin_m: float) -> None:
        """``yaw-rate`` profile setpoint (SET_POSITION_TARGET_LOCAL_NED, frame 1, 0x5FB)."""
        self.send(encode.yaw_rate_setpoint(
            self.target, time_boot_ms=self.time_boot_ms(), yaw_rate_rad_s=yaw_rate_rad_s,
            alt_above_origin_m=alt_above_origin_m,
        ))

    def send_bank(self: _AddressedPort, roll_rad: float, yaw_rad: float) -> None:
        """``attitude`` profile setpoint (SET_ATTITUDE_TARGET, mask 0xC6, roll only)."""
        self.send(encode.attitude_setpoint(
            self.target, time_boot_ms=self.time_boot_ms(), roll_rad=roll_rad, yaw_rad=yaw_rad
        ))

    def send_position(self: _AddressedPort, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        """``course`` profile setpoint (SET_POSITION_TARGET_GLOBAL_INT, position only, altitude above home)."""
        self.send(encode.position_setpoint(self.target, time_boot_ms=self.time_boot_ms(), lat_deg=lat_deg,
                                           lon_deg=lon_deg, alt_m=alt_m))

    def send_altitude(self: _AddressedPort, alt_m: float, *, frame: int = encode.FRAME_GLOBAL_RELATIVE_ALT_INT) -> None:
        """Altitude target through SET_POSITION_TARGET_GLOBAL_INT (ArduPlane reads only it)."""
        self.send(encode.altitude_setpoint(self.target, time_boot_ms=self.time_boot_ms(), alt_m=alt_m, frame=frame))

    def change_altitude(
        self: _AddressedPort, alt_m: float, *, frame: int = encode.FRAME_GLOBAL_RELATIVE_ALT_INT,
        wait_s: float | None = None,
    ) -> CommandAck | None:
        """MAV_CMD_GUIDED_CHANGE_ALTITUDE; with ``wait_s`` waits for (and returns) the ACK."""
        msg = encode.change_altitude_command(self.target, alt_m, frame=frame)
        return commands.send_maybe_wait(self, msg, wait_s)

    def change_speed(self: _AddressedPort, airspeed_m_s: float, *, wait_s: float | None = None) -> CommandAck | None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (airspeed)."""
        return commands.send_maybe_wait(self, encode.change_speed_command(self.target, airspeed_m_s), wait_s)

    def change_heading(
        self: _AddressedPort, course_rad: float, max_lateral_accel_m_s2: float, *, wait_s: float | None = None
    ) -> CommandAck | None:
        """``heading`` profile: MAV_CMD_GUIDED_CHANGE_HEADING (course over ground)."""
        msg = encode.change_heading_command(self.target, course_rad, max_lateral_accel_m_s2)
        return commands.send_maybe_wait(self, msg, wait_s)
