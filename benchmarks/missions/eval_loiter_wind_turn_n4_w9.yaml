name: eval_loiter_wind_turn_n4_w9
description: Clockwise loiter R = 80 m; the wind turns at 60 s from 4 m/s from the north to 9 m/s from the west (a 9.8 m/s change of the wind vector). Start 40 m outside heading east.
duration_s: 150
initial: {north_m: 120, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 4, from_deg: 0}
  schedule:
    - {at_s: 60, steady: {speed_mps: 9, from_deg: 270}}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 80
  direction: cw
metrics: {settle_s: 30}
