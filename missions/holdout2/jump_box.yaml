# Held out (issue 13): a 600 x 400 m box flown twice (DO_JUMP repeat 1), a speed change inside the loop, then out.
origin: {lat_deg: 51.47, lon_deg: -0.45, alt_m: 30.0}
start: {north_m: -200.0, east_m: 0.0, course_deg: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 0.0, alt_m: 100.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 18}
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 600.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 600.0, alt_m: 100.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 24}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
  - {command: DO_JUMP, target: 1, repeat: 1}
  - {command: NAV_WAYPOINT, north_m: 700.0, east_m: -400.0, alt_m: 100.0}
