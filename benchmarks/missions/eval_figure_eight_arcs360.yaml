name: eval_figure_eight_arcs360
description: >
  Figure eight of two 70 m circles, each written as one 360-degree arc (clockwise about
  [0, -70], then counter-clockwise about [0, 70], joined at the origin heading south),
  looped, 5 m/s wind from 45 deg. Start 40 m north of the junction heading south.
duration_s: 180
initial: {north_m: 40, east_m: 0, alt_m: 100, airspeed_mps: 14, heading_deg: 180}
wind:
  steady: {speed_mps: 5, from_deg: 45}
mission:
  type: segments
  loop: true
  items:
    - {type: arc, center_m: [0, -70], radius_m: 70, direction: cw, start_deg: 90, sweep_deg: 360}
    - {type: arc, center_m: [0, 70], radius_m: 70, direction: ccw, start_deg: 270, sweep_deg: 360}
metrics: {settle_s: 30}
