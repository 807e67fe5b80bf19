name: dubins_5wp
description: Dubins path through five waypoint poses (turn radius 45 m), calm.
duration_s: 150
initial: {north_m: 0, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: dubins
  waypoints:
    - [0, 0, 0]
    - [250, 100, 90]
    - [150, 350, 180]
    - [-100, 300, 270]
    - [-150, 50, 0]
  turn_radius_m: 45
  loop: false
guidance: {controller: l1}
metrics: {settle_s: 20}
