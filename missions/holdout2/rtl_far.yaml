# Held out (issue 13): a long outbound leg at 28 m/s, a 95-degree corner, 16 m/s, then RTL (line home, orbit at home).
origin: {lat_deg: 51.47, lon_deg: -0.45, alt_m: 30.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 160.0}
items:
  - {command: DO_CHANGE_SPEED, speed_m_s: 28}
  - {command: NAV_WAYPOINT, north_m: -1200.0, east_m: 450.0, alt_m: 130.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 16}
  - {command: NAV_WAYPOINT, north_m: -1500.0, east_m: -350.0, alt_m: 130.0}
  - {command: NAV_RETURN_TO_LAUNCH}
