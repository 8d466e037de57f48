# Held out (never tuned on): a route with corners of 45 R, 105 L, 135 R, 75 L, 150 L, legs 450-900 m.
origin: {lat_deg: -33.86, lon_deg: 151.21, alt_m: 20.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 200.0}
items:
  - {command: NAV_WAYPOINT, north_m: -657.8, east_m: -239.4, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -911.4, east_m: -783.2, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -1600.8, east_m: -204.7, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -1557.2, east_m: -702.8, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -2168.0, east_m: -925.1, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -1878.8, east_m: -580.4, alt_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: -1493.1, east_m: -120.8, alt_m: 120.0}
