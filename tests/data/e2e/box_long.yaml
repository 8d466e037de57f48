# Heading-output test mission: five long legs (780-950 m) with corners of 90-147 degrees both
# ways, about the fake vehicle's default home, so a weave after each corner has room to show.
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 800.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 800.0, east_m: 800.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 100.0, east_m: 250.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: -100.0, east_m: 1000.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: -400.0, east_m: 100.0, alt_m: 100.0}
