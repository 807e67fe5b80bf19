name: eval_racetrack_windshift
description: >
  Clockwise racetrack (two 400 m legs north and south, 80 m half-circle ends), wind 5 m/s
  from the north shifting at 70 s to 8 m/s from 98 deg: an instantaneous ~10 m/s change of
  the wind vector. Start 30 m left of the west leg's start.
duration_s: 160
initial: {north_m: 0, east_m: -30, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 5, from_deg: 0}
  schedule:
    - {at_s: 70, steady: {speed_mps: 8, from_deg: 98}}
mission:
  type: segments
  loop: true
  items:
    - {type: line, start_m: [0, 0], end_m: [400, 0]}
    - {type: arc, center_m: [400, 80], radius_m: 80, direction: cw, start_deg: 270, sweep_deg: 180}
    - {type: line, start_m: [400, 160], end_m: [0, 160]}
    - {type: arc, center_m: [0, 80], radius_m: 80, direction: cw, start_deg: 90, sweep_deg: 180}
metrics: {settle_s: 30}
