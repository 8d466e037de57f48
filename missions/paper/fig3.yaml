# Paper reproduction, figure 3: K = 3.5 on the listing's geometry (line of sight 21 deg, under 45)
# The paper works in x-y with angles counter-clockwise from x; here x -> east, y -> north,
# so its heading psi = 0.9 rad becomes course pi/2 - 0.9 rad = 38.43 deg.
# W_i = (x 6, y 12), W_i+1 = (x 65.0, y 35.0), start P = (x 10, y 28), V = 25 m/s, delta = 5 m,
# dt = 0.05 s, instant turn model (bank_tau_s 0), 45 deg bank limit; 60 s along the line.
origin: {lat_deg: 32.2319, lon_deg: -110.9501, alt_m: 728.0}
start: {north_m: 28.0, east_m: 10.0, course_deg: 38.43380617, alt_m: 100.0, airspeed_m_s: 25.0}
first_item_is_leg_start: true
hold_last_leg: true
duration_s: 60.0
config:
  guidance: {law: carrot-paper, k1: 3.5, k2: 0.0, lookahead_m: 5.0, bank_limit_deg: 45.0}
  model: {bank_tau_s: 0.0, cruise_airspeed_m_s: 25.0}
  simulation: {dt_s: 0.05, law_inputs: truth}
items:
  - {command: NAV_WAYPOINT, north_m: 12.0, east_m: 6.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 35.0, east_m: 65.0, alt_m: 100.0}
