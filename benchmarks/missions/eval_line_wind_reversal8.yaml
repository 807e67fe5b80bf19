name: eval_line_wind_reversal8
description: Line north in an 8 m/s crosswind from the east that reverses at once at 50 s (8 m/s from the west; a 16 m/s change of the wind vector). Start 30 m right of the path.
duration_s: 100
initial: {north_m: 0, east_m: 30, alt_m: 100, airspeed_mps: 14, heading_deg: 0}
wind:
  steady: {speed_mps: 8, from_deg: 90}
  schedule:
    - {at_s: 50, steady: {speed_mps: 8, from_deg: 270}}
mission:
  type: line
  start_m: [0, 0]
  end_m: [1500, 0]
metrics: {settle_s: 30}
