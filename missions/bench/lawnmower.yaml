# A lawnmower survey: six 900 m passes 130 m apart (two 90-degree corners per end).
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: -300.0, east_m: 0.0, course_deg: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 130.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 130.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 260.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 260.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 390.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 390.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 520.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 520.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 900.0, east_m: 650.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 650.0, alt_m: 100.0}
