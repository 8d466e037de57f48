"""A reversal the adaptive carrot law commits to on a line keeps its side until the turn is clearly
under way (carrot_mav.core.pilot, REVERSAL_RELEASE_RAD): on the model as the grid flies it, the RTL
line home of ArduPilot's DO_CHANGE_SPEED test mission."""

from __future__ import annotations

from pathlib import Path

from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean

# ArduPilot's DO_CHANGE_SPEED test mission (Tools/autotest/ArduPlane_Tests/DO_CHANGE_SPEED/mission.txt):
# its last waypoint lies 163 m north of home on the line flown north, so RTL's line home reverses it.
DO_CHANGE_SPEED = """\
QGC WPL 110
0\t0\t0\t16\t0\t0\t0\t0\t-35.363262\t149.165237\t584.089966\t1
1\t0\t3\t16\t0\t0\t0\t0\t-35.366949\t149.172570\t50\t1
2\t0\t0\t178\t0\t10\t0\t0\t0\t0\t0\t1
3\t0\t3\t16\t0\t0\t0\t0\t-35.361489\t149.166778\t50\t1
4\t0\t0\t178\t0\t20\t0\t0\t0\t0\t0\t1
5\t0\t3\t16\t0\t0\t0\t0\t-35.362949\t149.162221\t50\t1
6\t0\t0\t178\t0\t15\t0\t0\t0\t0\t0\t1
7\t0\t3\t16\t0\t0\t0\t0\t-35.364969\t149.165044\t50\t1
8\t0\t3\t16\t0\t0\t0\t0\t-35.361791\t149.165045\t50\t1
"""


def test_the_reversal_onto_the_line_home_keeps_its_side(tmp_path: Path):
    """Grid cell 466 (seed 0): 14.2 m/s, bank limit 30 degrees, turn radius about 43 m. The last line
    ends at its cap, 82 m before the waypoint, too late for a bulb; the reversal onto the 164 m line
    home began turning right, its course error fell just under 150 degrees and rose again, and the
    turn was chosen afresh, to the left: the loop ran 56 m past the waypoint, 73 m off the path
    (end phase 1.92 x L1's path RMS, the flight 1.32 x). Kept to the right it stays near the line."""
    mission = tmp_path / "do_change_speed.txt"
    mission.write_text(DO_CHANGE_SPEED)
    cell = Cell(index=466, suite="public", mission=str(mission), airspeed_m_s=14.226957, bank_deg=29.838739,
                tau_s=0.507811, efficiency=0.834038, wind_m_s=1.288550, wind_from_deg=180.0, seed=466)
    record = fly_clean(cell)
    assert record["l1_completed"]
    assert record["law_path_rms_end_m"] <= 1.2 * record["l1_path_rms_end_m"]
    assert record["law_path_rms_m"] <= 1.0 * record["l1_path_rms_m"]
