# A straight line with a 100 m initial offset: start 100 m east of the track, flying along it.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 0.0, east_m: 100.0, course_deg: 0.0}
first_item_is_leg_start: true
items:
  - {command: NAV_WAYPOINT, north_m: -200.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 2500.0, east_m: 0.0, alt_m: 100.0}
