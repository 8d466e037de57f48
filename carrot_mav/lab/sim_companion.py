"""The simulated companion's side of the closed loop (carrot_mav.lab.simulate): what the law and
the sequencer are given each step (``LawInputs``: the model's truth, or noisy measurements and
the companion's wind estimate on them) and, with the turn-rate loop, the bank it commands
(``BankOutput``). Simulated time only.
"""

from __future__ import annotations

import math

from carrot_mav.core.follower import TurnRateLoop
from carrot_mav.core.model import AircraftState, Wind
from carrot_mav.core.wind_estimate import WindEstimator
from carrot_mav.files.config import Config
from carrot_mav.lab.sensors import Measured, SensorNoise, Sensors


class LawInputs:
    """What the law and the sequencer are given each step (``simulation.law_inputs``):
    ``read(time_s, state, wind)`` -> (the measurements, the wind estimate or None).

    ``truth``: the model's exact velocity, airspeed and heading and the exact wind;
    ``estimated``: carrot_mav.lab.sensors' measurements and the companion's wind estimator
    (carrot_mav.core.wind_estimate) on them. ``sensors``: None in truth mode.
    """

    def __init__(self, mode: str, noise: SensorNoise, seed: int) -> None:
        if mode not in ("estimated", "truth"):
            raise ValueError(f"law inputs must be estimated or truth, got {mode!r}")
        self.mode = mode
        self.sensors = Sensors(noise, seed) if mode == "estimated" else None
        self.estimator = WindEstimator()

    def read(self, time_s: float, state: AircraftState, wind: Wind) -> tuple[Measured, tuple[float, float] | None]:
        """This step's measurements and wind estimate [m/s] (north, east)."""
        if self.sensors is None:
            vn, ve = state.ground_velocity(wind)
            exact = Measured(ground_north_m_s=vn, ground_east_m_s=ve, airspeed_m_s=state.airspeed_m_s,
                             heading_rad=state.heading_rad)
            return exact, (vn - state.airspeed_m_s * math.cos(state.heading_rad),
                           ve - state.airspeed_m_s * math.sin(state.heading_rad))
        m = self.sensors.measure(state, wind)
        return m, self.estimator.update(time_s, m.ground_north_m_s, m.ground_east_m_s, m.airspeed_m_s, m.heading_rad)

    def summary(self) -> dict:
        """``law_inputs`` and, when estimated, ``sensors``: the noise model and this flight's biases."""
        if self.sensors is None:
            return {"law_inputs": self.mode, "sensors": None}
        return {"law_inputs": self.mode, "sensors": {
            **self.sensors.noise.as_dict(), "airspeed_bias_m_s": round(self.sensors.airspeed_bias_m_s, 6),
            "heading_bias_deg": round(math.degrees(self.sensors.heading_bias_rad), 6)}}


class BankOutput:
    """The companion's attitude profile in the loop: the law's turn rate becomes a bank command
    through carrot_mav.core.follower.TurnRateLoop (the ``companion`` section's gain and trim
    limit), which learns the airframe's turn efficiency from the measured heading and roll."""

    def __init__(self, config: Config) -> None:
        c = config.companion
        self.loop = TurnRateLoop(gain_per_s=c.turn_rate_gain, trim_limit=c.turn_trim_limit,
                                 bank_limit_rad=config.bank_limit_rad)

    def bank_rad(self, time_s: float, measured: Measured, roll_rad: float, rate_rad_s: float) -> float:
        """The bank to command [rad] for the law's ``rate_rad_s`` after this step's measurements."""
        self.loop.observe(time_s, measured.heading_rad, roll_rad=roll_rad, airspeed_m_s=measured.airspeed_m_s)
        return self.loop.bank_for(rate_rad_s, measured.airspeed_m_s)
