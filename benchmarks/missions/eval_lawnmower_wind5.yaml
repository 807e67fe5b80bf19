name: eval_lawnmower_wind5
description: >
  Lawnmower survey: four 400 m lines north and south, 120 m apart, joined by 180-degree
  turns of radius 60 m (alternately clockwise and counter-clockwise), 5 m/s crosswind from
  the west. Start 30 m before the first line and 20 m right of it.
duration_s: 175
initial: {north_m: -30, east_m: 20, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 5, from_deg: 270}
mission:
  type: segments
  items:
    - {type: line, start_m: [0, 0], end_m: [400, 0]}
    - {type: arc, center_m: [400, 60], radius_m: 60, direction: cw, start_deg: 270, sweep_deg: 180}
    - {type: line, start_m: [400, 120], end_m: [0, 120]}
    - {type: arc, center_m: [0, 180], radius_m: 60, direction: ccw, start_deg: 270, sweep_deg: 180}
    - {type: line, start_m: [0, 240], end_m: [400, 240]}
    - {type: arc, center_m: [400, 300], radius_m: 60, direction: cw, start_deg: 270, sweep_deg: 180}
    - {type: line, start_m: [400, 360], end_m: [0, 360]}
metrics: {settle_s: 20}
