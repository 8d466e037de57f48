# Held out: a triangle (corners 60-120 deg) flown 3 times with DO_JUMP (repeat 2), then a last leg.
origin: {lat_deg: -33.86, lon_deg: 151.21, alt_m: 20.0}
start: {north_m: -100.0, east_m: -100.0, course_deg: 45.0}
items:
  - {command: NAV_WAYPOINT, north_m: 300.0, east_m: 300.0, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: 300.0, east_m: 1100.0, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -400.0, east_m: 700.0, alt_m: 120.0}
  - {command: DO_JUMP, target: 1, repeat: 2}
  - {command: NAV_WAYPOINT, north_m: 800.0, east_m: 0.0, alt_m: 120.0}
