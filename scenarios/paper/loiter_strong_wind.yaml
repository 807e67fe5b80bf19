name: loiter_strong_wind
description: >
  Stastny et al. 2017 simulation study: clockwise loiter R = 60 m about the origin,
  start 100 m north heading north, airspeed 14 m/s, wind 10 m/s toward the west
  (from the east), bank limit 35 deg. The downwind side needs about 44 deg of bank.
duration_s: 50
initial: {north_m: 100, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
setpoints: {airspeed_mps: 14, alt_m: 100}
wind:
  steady: {north_mps: 0, east_mps: -10, down_mps: 0}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 60
  direction: cw
guidance:
  controller: nmpc
  rate_hz: 20
  bank_limit_deg: 35
  nmpc: {horizon: 40, dt_s: 0.1, deviation_penalty: true}
metrics: {settle_s: 20}
