# A hairpin: 700 m out, a 170-degree turn, 600 m back (legs far shorter than in a survey would be no harder).
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 30.0}
items:
  - {command: NAV_WAYPOINT, north_m: 606.2, east_m: 350.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 28.5, east_m: 185.2, alt_m: 100.0}
