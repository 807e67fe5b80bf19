name: tune_dubins_wind
description: >
  Baseline tuning (training set, docs/tuning.md): four waypoint poses joined by Dubins
  words of radius 60 m in a 4 m/s wind from 160 deg, 150 s.
duration_s: 150
initial: {north_m: -20, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 4, from_deg: 160}
mission:
  type: dubins
  waypoints:
    - [0, 0, 0]
    - [350, 150, 120]
    - [100, 450, 270]
    - [-200, 200, 180]
  turn_radius_m: 60
  loop: false
guidance: {controller: l1}
metrics: {settle_s: 30}
