# Orbit entry from inside: start 30 m from the centre, 150 s counter-clockwise at 130 m, then a waypoint.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 30.0, east_m: 0.0, course_deg: 90.0}
items:
  - {command: LOITER_TIME, north_m: 0.0, east_m: 0.0, alt_m: 100.0, time_s: 150, radius_m: 130, direction: ccw}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 300.0, alt_m: 100.0}
