# Held out: out along two legs (a 100-degree corner), a speed change, then RTL (line home, orbit at home).
origin: {lat_deg: -33.86, lon_deg: 151.21, alt_m: 20.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 300.0}
items:
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: -850.0, alt_m: 120.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 19}
  - {command: NAV_WAYPOINT, north_m: -300.0, east_m: -1300.0, alt_m: 120.0}
  - {command: NAV_RETURN_TO_LAUNCH}
