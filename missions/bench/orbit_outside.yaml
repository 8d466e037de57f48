# Orbit entry from outside: 600 m out, 3 clockwise turns of radius 110 m, then on to a waypoint.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: -600.0, east_m: 150.0, course_deg: 20.0}
items:
  - {command: LOITER_TURNS, north_m: 0.0, east_m: 0.0, alt_m: 100.0, turns: 3, radius_m: 110}
  - {command: NAV_WAYPOINT, north_m: -200.0, east_m: 900.0, alt_m: 100.0}
