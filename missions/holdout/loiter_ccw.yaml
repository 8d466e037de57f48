# Held out: a counter-clockwise LOITER_TURNS (2 turns, r 95 m) between waypoints, then a LOITER_TIME clockwise.
origin: {lat_deg: -33.86, lon_deg: 151.21, alt_m: 20.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 90.0}
items:
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 600.0, alt_m: 120.0}
  - {command: LOITER_TURNS, north_m: 500.0, east_m: 1100.0, alt_m: 120.0, turns: 2, radius_m: 95, direction: ccw}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 300.0, alt_m: 120.0}
  - {command: LOITER_TIME, north_m: 1200.0, east_m: -200.0, alt_m: 120.0, time_s: 60, radius_m: 140}
