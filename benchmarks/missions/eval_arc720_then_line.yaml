name: eval_arc720_then_line
description: >
  A 720-degree clockwise arc of radius 80 m about the origin (two full turns, starting
  at its southernmost point [-80, 0] heading west) followed by a 1200 m line west, 4 m/s wind
  from 200 deg. Start 30 m outside the arc's start heading west.
duration_s: 170
initial: {north_m: -110, east_m: 20, alt_m: 100, airspeed_mps: 14, heading_deg: 270}
wind:
  steady: {speed_mps: 4, from_deg: 200}
mission:
  type: segments
  items:
    - {type: arc, center_m: [0, 0], radius_m: 80, direction: cw, start_deg: 180, sweep_deg: 720}
    - {type: line, start_m: [-80, 0], end_m: [-80, -1200]}
metrics: {settle_s: 20}
