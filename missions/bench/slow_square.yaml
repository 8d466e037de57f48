# Slow flight: DO_CHANGE_SPEED to 12 m/s, then a 500 m square; in a 10 m/s wind the upwind leg's ground speed is about 2 m/s.
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 0.0, airspeed_m_s: 12.0}
items:
  - {command: DO_CHANGE_SPEED, speed_m_s: 12}
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
