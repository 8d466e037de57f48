"""A hostile link against the fake vehicle's server object, in this process over
loopback UDP: random datagrams, and well-formed frames (good CRC) of every message the
vehicle handles, filled with extreme values (NaN, inf, huge, out of range). The vehicle
must count the garbage, never raise, never fly NaN, and still answer afterwards."""

import math
import random

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.modes import ArduPlaneMode
from sitl.autopilot import Autopilot
from sitl.params import ParamStore, Tuning
from sitl.personality import ARDUPLANE, GENERIC
from sitl.server import SitlServer
from sitl.vehicle import Vehicle
from tests.sitl_helpers import Gcs, M

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
HANDLED = ["COMMAND_LONG", "COMMAND_INT", "SET_MODE", "SET_POSITION_TARGET_LOCAL_NED",
           "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET", "MISSION_COUNT", "MISSION_ITEM_INT",
           "MISSION_ITEM", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL",
           "MISSION_SET_CURRENT", "MISSION_ACK", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
           "REQUEST_DATA_STREAM", "HEARTBEAT"]
FLOATS = [math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 0.0, -1.0, 1.0, 360.0, 1e-40, 21196.0]
COMMANDS = [176, 178, 192, 224, 400, 410, 510, 511, 512, 520, 43000, 43001, 43002, 0, 65535]


def _value(rng, kind, name):
    if kind in ("float", "double"):
        return rng.choice(FLOATS) if rng.random() < 0.7 else rng.uniform(-1e6, 1e6)
    if kind == "char":
        return bytes(rng.randrange(1, 128) for _ in range(rng.randrange(0, 16)))
    if name == "command":
        return rng.choice(COMMANDS)
    if name in ("target_system",):
        return rng.choice([0, 1])
    if name in ("target_component",):
        return rng.choice([0, 1])
    bits = int(kind.replace("uint", "").replace("int", "").replace("_t", "") or 8)
    if kind.startswith("u"):
        return rng.randrange(0, 2**bits)
    return rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))


def _random_message(rng, name):
    cls = getattr(M, f"MAVLink_{name.lower()}_message")
    args = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))  # array_lengths is in wire order
    for field, kind in zip(cls.fieldnames, cls.fieldtypes):
        length = lengths[field]
        if length and kind != "char":
            args.append([_value(rng, kind, field) for _ in range(length)])
        else:
            args.append(_value(rng, kind, field))
    return cls(*args)


def _server(personality):
    store = ParamStore({"SIM_TURN_EFF": personality.turn_efficiency})
    vehicle = Vehicle(home=HOME, personality=personality, tuning=Tuning.from_params(store))
    ap = Autopilot(vehicle=vehicle, params=store, personality=personality, sysid=1)
    gcs = Gcs()
    server = SitlServer(ap, [f"udpout:127.0.0.1:{gcs.port}"], speedup=1.0)
    return server, gcs


def test_given_garbage_and_extreme_well_formed_frames_then_nothing_breaks_and_the_vehicle_still_answers():
    rng = random.Random(11)
    for personality in (GENERIC, ARDUPLANE):
        server, gcs = _server(personality)
        try:
            ap = server.autopilot
            for _ in range(3):
                server._send(ap.step())  # the vehicle speaks first: the Gcs learns its address
            gcs.wait("HEARTBEAT", timeout_s=2.0)
            ap.vehicle.set_mode(ArduPlaneMode.GUIDED)
            client = M.MAVLink(None, srcSystem=255, srcComponent=190)
            garbage = 0
            for i in range(1500):
                if i % 3 == 0:
                    gcs.conn.write(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 280))))
                    garbage += 1
                else:
                    gcs.conn.write(bytes(_random_message(rng, rng.choice(HANDLED)).pack(client)))
                if i % 20 == 0:
                    server.poll_input(0.01)
                    for _ in range(5):
                        server._send(ap.step())
            for _ in range(50):
                server.poll_input(0.01)
            assert server.handler_errors == 0
            assert garbage * 0.9 <= server.stats.malformed <= garbage
            v = ap.vehicle.state
            assert all(math.isfinite(x) for x in (v.north_m, v.east_m, v.alt_m, v.heading_rad, v.airspeed_m_s))
            gcs.flush()
            ping = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
            gcs.conn.write(bytes(ping.pack(client)))
            server.poll_input(0.2)
            gcs.wait("AUTOPILOT_VERSION", timeout_s=2.0)
        finally:
            server.close()
            gcs.close()


def test_given_the_server_in_a_thread_then_a_test_can_see_when_setpoints_last_arrived():
    from tests.sitl_helpers import threaded_sitl

    gcs = Gcs()
    try:
        with threaded_sitl(f"udpout:127.0.0.1:{gcs.port}", speedup=20.0) as server:
            gcs.wait("HEARTBEAT", timeout_s=5.0)
            gcs.set_mode(ArduPlaneMode.GUIDED)
            msg = M.MAVLink_set_attitude_target_message(0, 1, 1, 0xC6, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0)
            for _ in range(5):
                gcs.conn.mav.send(msg)
            gcs.run_for(1.0)
            ap = server.autopilot
            assert ap.received["SET_ATTITUDE_TARGET"] == 5
            assert 0.0 < ap.vehicle.time_s - ap.last_received_s["SET_ATTITUDE_TARGET"] < 5.0
    finally:
        gcs.close()
