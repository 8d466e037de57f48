# Held out (issue 13): corners of about 40 R, 140 L, 110 R, 165 L; legs 350-700 m.
origin: {lat_deg: 51.47, lon_deg: -0.45, alt_m: 30.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 10.0}
items:
  - {command: NAV_WAYPOINT, north_m: 690.0, east_m: 120.0, alt_m: 110.0}
  - {command: NAV_WAYPOINT, north_m: 960.0, east_m: 560.0, alt_m: 110.0}
  - {command: NAV_WAYPOINT, north_m: 560.0, east_m: 360.0, alt_m: 110.0}
  - {command: NAV_WAYPOINT, north_m: 520.0, east_m: 900.0, alt_m: 110.0}
  - {command: NAV_WAYPOINT, north_m: 980.0, east_m: 1000.0, alt_m: 110.0}
