name: eval_loiter_windstep5_turb
description: Clockwise loiter R = 80 m in light Dryden turbulence; the mean wind steps from 2 m/s from 180 deg to 7 m/s from 180 deg (5 m/s step) at 60 s. Start 40 m outside heading east.
duration_s: 130
initial: {north_m: 120, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 90}
wind:
  steady: {speed_mps: 2, from_deg: 180}
  turbulence: {model: dryden, severity: light}
  schedule:
    - {at_s: 60, steady: {speed_mps: 7, from_deg: 180}}
mission:
  type: circle
  center_m: [0, 0]
  radius_m: 80
  direction: cw
metrics: {settle_s: 30}
