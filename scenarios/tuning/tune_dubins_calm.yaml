name: tune_dubins_calm
description: >
  Baseline tuning (training set, docs/tuning.md): five waypoint poses joined by Dubins
  words of radius 55 m in still air (turns of both senses), 150 s.
duration_s: 150
initial: {north_m: 0, east_m: -30, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
mission:
  type: dubins
  waypoints:
    - [0, 0, 90]
    - [120, 380, 0]
    - [430, 300, 250]
    - [300, -50, 160]
    - [-50, 150, 120]
  turn_radius_m: 55
  loop: false
guidance: {controller: l1}
metrics: {settle_s: 30}
