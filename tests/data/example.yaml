# A small mission in local metres about the origin (see missions/README.md).
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: -100.0, east_m: 0.0, course_deg: 45.0, alt_m: 60.0, airspeed_m_s: 18.0}
hold_last_leg: false
duration_s: 600
config:
  guidance: {lookahead_m: 30.0}
items:
  - {command: DO_CHANGE_SPEED, speed_m_s: 20}
  - {command: waypoint, north_m: 400.0, east_m: 0.0, alt_m: 60.0, acceptance_radius_m: 25}
  - {command: NAV_WAYPOINT, lat_deg: 47.4013, lon_deg: 8.5509, alt_m: 70.0}
  - {command: LOITER_TURNS, north_m: 0.0, east_m: 400.0, alt_m: 80.0, turns: 2, radius_m: 80, direction: ccw}
  - {command: DO_JUMP, target: 2, repeat: 1}
  - command: loiter_unlim
    north_m: 0.0
    east_m: 0.0
    alt_m: 80.0
    radius_m: 100.0
