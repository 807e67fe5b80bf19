name: loiter_excess_wind
description: >
  Clockwise loiter R = 60 m about the origin in 16 m/s of wind from the east, faster than
  the 14 m/s airspeed: no controller can hold the circle. The NMPC heads into the wind
  and drifts downwind at the least possible ground speed (wind minus airspeed, about
  2 m/s) with a smooth bank reference; L1 drifts (docs/results.md, wind stronger
  than the airspeed).
duration_s: 60
initial: {north_m: 100, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
setpoints: {airspeed_mps: 14, alt_m: 100}
wind:
  steady: {speed_mps: 16, from_deg: 90}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 60
  direction: cw
guidance: {controller: nmpc, bank_limit_deg: 35}
metrics: {settle_s: 20}
