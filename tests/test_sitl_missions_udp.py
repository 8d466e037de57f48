"""Mission upload and download over loopback UDP for every conformance-like mission file
(tests/data/conformance-like, read with carrot_mav.files.mission_files) and, when
CARROT_MAV_CONFORMANCE_DIR names it, every file of the public corpus, with both item
encodings and both personalities (the arduplane one gives back only the params ArduPlane
keeps, as it keeps them); and an upload abandoned half way keeps the old mission."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.mission import FRAME_CANONICAL
from carrot_mav.files.mission_files import load_mission
from carrot_mav.mavlink.kept_params import ardupilot_read_back
from sitl.mission_server import STORED_IN_LOCATION
from tests.corpus import own_files, own_name
from tests.sitl_helpers import M, running_sitl

FILES = own_files()
HOME = (-35.363261, 149.165230, 584.0)


def _f32(value: float) -> float:
    return float(np.float32(value))


def _same(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


def assert_carried(sent, got, *, legacy_up: bool, legacy_down: bool, canonical_frames: bool) -> None:
    """``got`` is ``sent`` as the wire carries it: float32 params; degE7 positions (float32
    degrees when a legacy MISSION_ITEM carried them)."""
    assert len(got) == len(sent)
    for s, g in zip(sent, got):
        frame = FRAME_CANONICAL.get(s.frame, s.frame) if canonical_frames else s.frame
        if canonical_frames and s.command not in STORED_IN_LOCATION:
            frame = 0  # ArduPlane keeps no frame for a command without a location
        where = f"item {s.seq}"
        assert (g.seq, g.command, g.frame, g.autocontinue) == (s.seq, s.command, frame, s.autocontinue), where
        for a, b in zip(s.params, g.params):
            assert _same(_f32(a), b, 0.0), where
        for a, b in ((s.lat_deg, g.lat_deg), (s.lon_deg, g.lon_deg)):
            expected = _f32(a) if legacy_up else a
            if legacy_down:
                assert _same(_f32(round(expected * 1e7) * 1e-7), b, 2e-5), where
            else:
                assert _same(expected, b, 0.51e-7), where
        assert _same(_f32(s.alt_m), g.alt_m, 0.0), where


@pytest.fixture(scope="module")
def generic():
    with running_sitl("--home", ",".join(map(str, HOME))) as (gcs, _):
        yield gcs


@pytest.fixture(scope="module")
def arduplane():
    with running_sitl("--home", ",".join(map(str, HOME)), personality="arduplane") as (gcs, _):
        yield gcs


def _round_trip_with_int_items(path: Path, generic) -> None:
    generic.flush()
    items = list(load_mission(path).items)
    assert generic.upload(items) == M.MAV_MISSION_ACCEPTED
    assert_carried(items, generic.download(), legacy_up=False, legacy_down=False, canonical_frames=False)


def _round_trip_with_legacy_items_keeping_home(path: Path, arduplane) -> None:
    arduplane.flush()
    items = list(load_mission(path).items)
    assert arduplane.upload(items, use_int=False) == M.MAV_MISSION_ACCEPTED
    arduplane.wait("STATUSTEXT", lambda m: m.text == "Flight plan received")
    for legacy_down in (False, True):
        back = arduplane.download(use_int=not legacy_down)
        assert (back[0].frame, back[0].command) == (0, 16)
        assert back[0].lat_deg == pytest.approx(HOME[0], abs=2e-5) and back[0].alt_m == HOME[2]
        kept = [_as_arduplane_keeps(item) for item in items[1:]]
        assert_carried(kept, back[1:], legacy_up=True, legacy_down=legacy_down, canonical_frames=True)


def _as_arduplane_keeps(item):
    """The item as ArduPlane gives it back: only the params it keeps, as it keeps them, of
    the float32 values the wire carried (kept_params)."""
    carried = replace(item, param1=_f32(item.param1), param2=_f32(item.param2), param3=_f32(item.param3),
                      param4=_f32(item.param4), alt_m=_f32(item.alt_m))
    return ardupilot_read_back(carried)


@pytest.mark.parametrize("path", FILES, ids=own_name)
def test_given_a_mission_then_generic_round_trips_it_with_int_items(path: Path, generic):
    _round_trip_with_int_items(path, generic)


@pytest.mark.parametrize("path", FILES, ids=own_name)
def test_given_a_mission_then_arduplane_round_trips_it_with_legacy_items_and_keeps_its_home(
        path: Path, arduplane):
    _round_trip_with_legacy_items_keeping_home(path, arduplane)


def test_given_a_public_mission_then_generic_round_trips_it_with_int_items(public_mission: Path, generic):
    _round_trip_with_int_items(public_mission, generic)


def test_given_a_public_mission_then_arduplane_round_trips_it_with_legacy_items_and_keeps_its_home(
        public_mission: Path, arduplane):
    _round_trip_with_legacy_items_keeping_home(public_mission, arduplane)


def test_given_an_upload_abandoned_half_way_then_the_vehicle_cancels_it_and_keeps_the_old_mission(generic):
    generic.flush()
    old = list(load_mission(FILES[0]).items)
    assert generic.upload(old) == M.MAV_MISSION_ACCEPTED
    new = list(load_mission(FILES[1]).items)
    assert generic.upload(new, stop_after=3) == -1  # then silence
    start = generic.sim_time_s
    ack = generic.wait("MISSION_ACK", timeout_s=10.0)
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED
    assert 7.0 <= generic.sim_time_s - start <= 10.0
    assert_carried(old, generic.download(), legacy_up=False, legacy_down=False, canonical_frames=False)
