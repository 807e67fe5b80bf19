name: calm_box
description: >
  Flight-test-like box in still air on the JSBSim Techpod: counter-clockwise rounded
  rectangle 300 m x 200 m with 60 m corner turns, started off the path, 120 s.
duration_s: 120
initial: {north_m: -60, east_m: 80, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: box
  center_m: [0, 0]
  size_m: [300, 200]
  turn_radius_m: 60
  direction: ccw
guidance: {controller: nmpc}
metrics: {settle_s: 30}
