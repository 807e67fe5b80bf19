<?xml version="1.0"?>
<!--
  0.28 m (11 in) two-blade pusher propeller. Generic fixed-pitch coefficients:
  CT(J) = 0.10 - 0.12 J (zero thrust at J = 0.83), CP(J) = 0.045 - 0.035 J^2
  (negative past J = 1.13 so the propeller can windmill with the throttle cut).
  ixx 3e-4 kg m^2 is about twice a real 11 in prop: JSBSim's trimmer diverges below
  about 0.75 P_max / omega_max^2 (found building this model); see ../README.md for the lag it causes.
-->
<propeller name="techpod_prop">
  <ixx unit="KG*M2">0.0012</ixx>
  <diameter unit="M">0.28</diameter>
  <numblades>2</numblades>
  <gearratio>1.0</gearratio>
  <table name="C_THRUST" type="internal">
    <tableData>
      0.00   0.1000
      0.20   0.0760
      0.40   0.0520
      0.60   0.0280
      0.80   0.0040
      1.00  -0.0200
      1.20  -0.0440
      1.60  -0.0920
      2.00  -0.1400
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
      0.00   0.0450
      0.20   0.0436
      0.40   0.0394
      0.60   0.0324
      0.80   0.0226
      1.00   0.0100
      1.20  -0.0054
      1.60  -0.0446
      2.00  -0.0950
    </tableData>
  </table>
</propeller>
