# A 700 m x 450 m rectangle flown clockwise from its south-west corner, back to the start.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: 700.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 700.0, east_m: 450.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 450.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 700.0, east_m: 0.0, alt_m: 100.0}
