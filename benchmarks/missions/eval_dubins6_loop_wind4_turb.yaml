name: eval_dubins6_loop_wind4_turb
description: Six-waypoint Dubins loop (turn radius 50 m, turns of both senses), 4 m/s wind from 300 deg with light Dryden turbulence, start 20 m behind the first waypoint.
duration_s: 200
initial: {north_m: -20, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 4, from_deg: 300}
  turbulence: {model: dryden, severity: light}
mission:
  type: dubins
  waypoints:
    - [0, 0, 0]
    - [250, 100, 60]
    - [300, 350, 150]
    - [100, 450, 200]
    - [-150, 350, 250]
    - [-150, 100, 330]
  turn_radius_m: 50
  loop: true
metrics: {settle_s: 30}
