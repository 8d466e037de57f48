# carrot_mav defaults: every setting, with its unit in its name. A user config file
# (--config F) or a YAML mission's `config:` overrides any subset of these keys.

guidance:
  law: carrot                 # carrot | carrot-paper | l1 (ArduPilot's L1, section l1)
  lookahead_m: 20.0           # delta: VTP distance ahead of the projection [m] (minimum)
  lookahead_time_s: 1.8       # delta >= this many seconds of ground speed [s]; 0 = fixed delta
  k1: 1.0                     # heading-error gain [1/s]
  k2: 0.0                     # cross-track gain [1/s^2]; 0 = basic law
  orbit_lookahead_deg: 30.0   # lambda: VTP angle ahead on a loiter circle [deg]
  bank_limit_deg: 45.0        # |u| <= g tan(bank) [deg]
  intercept_limit_deg: 60.0   # largest desired angle to the track [deg]; 180 = none
  curvature_feedforward: true # add V^2/r on orbits
  min_ground_speed_m_s: 1.5   # below this, steer the heading instead of the course [m/s]
  orbit_tangent: true         # orbits: tangent course + atan(e_r/delta) within the intercept limit
  wind_rate_correction: true  # turn rate u/(V_air cos crab) instead of u/V_ground
  reversal_upwind: false      # beyond 150 deg of course error, turn toward the wind's side

l1:                           # the L1 baseline (guidance.law l1), ArduPlane's defaults
  period_s: 17.0              # NAVL1_PERIOD [s]
  damping: 0.75               # NAVL1_DAMPING
  xtrack_i_gain: 0.02         # NAVL1_XTRACK_I [1/s]
  wp_radius_m: 90.0           # WP_RADIUS: the largest turn distance [m]

sequencer:
  acceptance_radius_m: 30.0   # waypoint acceptance radius when the item gives none [m]
  loiter_radius_m: 80.0       # loiter radius when an item gives 0, and the final orbit [m]
  turn_anticipation: true     # start turns r*tan(dchi/2) before the corner
  max_jump_repeats: 1         # cap on DO_JUMP "repeat forever" (-1) in simulation; null = no cap
  alt_tolerance_m: 5.0        # LOITER_TO_ALT is done within this of its altitude [m]
  orbit_entry_anticipation: true   # end a line into a loiter / RTL orbit within r + turn radius
  loiter_exit_alignment: true      # leave a loiter where the next line leaves the circle
  anticipation_max_turn_deg: 150.0 # turn anticipation r*tan(min(turn, this)/2) [deg]
  anticipation_wind: true          # anticipation for the turn through the estimated wind
  anticipation_lead_s: 0.5         # start anticipated turns this many seconds earlier (roll-in) [s]

model:
  cruise_airspeed_m_s: 22.0   # airspeed at start and without DO_CHANGE_SPEED [m/s]
  bank_tau_s: 0.5             # bank response time constant [s]; 0 = instant (the paper)
  turn_efficiency: 1.0        # achieved / ideal coordinated turn rate
  alt_tau_s: 3.0              # altitude response time constant [s]
  climb_rate_max_m_s: 5.0     # climb and sink limit [m/s]
  airspeed_tau_s: 2.0         # airspeed response time constant [s]

simulation:
  dt_s: 0.05                  # control and integration step [s]
  max_time_s: 3600.0          # a simulation stops here if not complete [s]
  settle_time_s: 30.0         # time flown on the final endless leg before stopping [s]

companion:
  rate_hz: 20.0               # control rate: telemetry requested and setpoints sent [Hz]
  stale_timeout_s: 1.0        # never command from telemetry older than this [s]
  output: auto                # auto | yaw-rate | attitude | heading
  resume_after_pilot: false   # resume following when GUIDED comes back after a pilot's mode change
  on_exit: none               # mode handed back on exit: none | loiter | rtl
  component_id: 191           # our MAVLink component id
  heartbeat_timeout_s: 10.0   # give up waiting for the autopilot after this [s]
  turn_rate_gain: 0.5         # attitude profile: integral gain on the course-rate error [1/s]
  turn_trim_limit: 0.6        # attitude profile: largest fractional correction of the bank
  planning_turn_efficiency: null  # achieved / ideal turn rate the law plans its turns with;
                              # null = by autopilot: 0.74 for ArduPilot (measured on a real
                              # ArduPlane at a held bank), 1.0 otherwise
