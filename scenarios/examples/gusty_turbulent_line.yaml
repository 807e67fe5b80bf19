name: gusty_turbulent_line
description: Line east in a 5 m/s wind from the north-west with light Dryden turbulence, a 1-cosine side gust at 30 s and a wind shift at 50 s.
duration_s: 80
seed: 7
initial: {north_m: 20, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 5, from_deg: 315}
  turbulence: {model: dryden, severity: light}
  gusts: [{start_s: 30, duration_s: 4, north_mps: 5, east_mps: 0, down_mps: 0}]
  schedule: [{at_s: 50, steady: {speed_mps: 7, from_deg: 0}}]
mission:
  type: line
  start_m: [0, 0]
  end_m: [0, 1300]
guidance: {controller: l1}
metrics: {settle_s: 20}
