name: calm_dubins
description: >
  Flight-test-like Dubins sequence in still air on the JSBSim Techpod: six waypoint
  poses joined by Dubins words of radius 50 m (turns of both senses, S-turns), 180 s.
duration_s: 180
initial: {north_m: -20, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: dubins
  waypoints:
    - [0, 0, 0]
    - [300, 50, 60]
    - [250, 350, 200]
    - [0, 250, 250]
    - [-100, 400, 90]
    - [-250, 150, 270]
  turn_radius_m: 50
  loop: false
guidance: {controller: nmpc}
metrics: {settle_s: 30}
