# Held out (issue 13): a polyline whose legs alternate 14, 26 and 20 m/s; corners of about 60-130 degrees.
origin: {lat_deg: 51.47, lon_deg: -0.45, alt_m: 30.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 270.0}
items:
  - {command: DO_CHANGE_SPEED, speed_m_s: 14}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: -600.0, alt_m: 100.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 26}
  - {command: NAV_WAYPOINT, north_m: 520.0, east_m: -900.0, alt_m: 100.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 20}
  - {command: NAV_WAYPOINT, north_m: 380.0, east_m: -300.0, alt_m: 100.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 14}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: -100.0, alt_m: 100.0}
