# A single corner of 90 degrees (right): 800 m north, then 800 m on course 90 deg.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: 800.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 800.0, east_m: 800.0, alt_m: 100.0}
