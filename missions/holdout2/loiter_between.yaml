# Held out (issue 13): a waypoint, a clockwise LOITER_TURNS (1.5 turns, r 120 m) whose next waypoint is behind it, then on.
origin: {lat_deg: 51.47, lon_deg: -0.45, alt_m: 30.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 45.0}
items:
  - {command: NAV_WAYPOINT, north_m: 450.0, east_m: 450.0, alt_m: 110.0}
  - {command: LOITER_TURNS, north_m: 900.0, east_m: 1300.0, alt_m: 110.0, turns: 1.5, radius_m: 120}
  - {command: NAV_WAYPOINT, north_m: 300.0, east_m: 1500.0, alt_m: 110.0}
  - {command: NAV_WAYPOINT, north_m: -100.0, east_m: 900.0, alt_m: 110.0}
