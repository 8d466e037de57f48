# End-to-end test mission: corners, a counter-clockwise loiter and a DO_JUMP, about home
# (the fake vehicle's default home). Flown twice (the jump repeats once), then RTL.
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 350.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 350.0, east_m: 400.0, alt_m: 100.0}
  - {command: NAV_LOITER_TURNS, north_m: 0.0, east_m: 450.0, alt_m: 110.0, turns: 1, radius_m: -70.0}
  - {command: NAV_WAYPOINT, north_m: -150.0, east_m: 100.0, alt_m: 100.0}
  - {command: DO_JUMP, target: 1, repeat: 1}
  - {command: NAV_RETURN_TO_LAUNCH}
