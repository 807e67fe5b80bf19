name: calm_loiter
description: >
  Flight-test-like loiter in still air on the JSBSim Techpod: clockwise R = 60 m about
  the origin, start 100 m north heading north, 14 m/s, 80 s. The paper reports about
  1 m of steady-state cross-track in its calm-air flights.
duration_s: 80
initial: {north_m: 100, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 60
  direction: cw
guidance: {controller: nmpc}
metrics: {settle_s: 30}
