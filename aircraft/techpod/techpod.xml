<?xml version="1.0"?>
<!--
  Techpod (ETH Zurich / Stastny et al. 2017), a 2.6 m glider-style UAV with an electric
  pusher propeller. Whole-aircraft coefficients; every number's origin is listed in
  README.md beside this file. Structural frame: x aft, y right, z up; CG at the origin.
  No <output> elements: they write files, open sockets and cost step rate.
-->
<fdm_config name="techpod" version="2.0" release="BETA">
  <fileheader>
    <author>fw-nmpc-harness</author>
    <description>Techpod small UAV for path-following research</description>
    <note>Parameters and provenance: aircraft/techpod/README.md</note>
  </fileheader>

  <metrics>
    <wingarea unit="M2">0.418</wingarea>
    <wingspan unit="M">2.6</wingspan>
    <chord unit="M">0.165</chord>
    <htailarea unit="M2">0.095</htailarea>
    <htailarm unit="M">0.644</htailarm>
    <vtailarea unit="M2">0.044</vtailarea>
    <vtailarm unit="M">0.573</vtailarm>
    <location name="AERORP" unit="M"><x>0.0</x><y>0.0</y><z>0.0</z></location>
    <location name="EYEPOINT" unit="M"><x>-0.3</x><y>0.0</y><z>0.05</z></location>
    <location name="VRP" unit="M"><x>0.0</x><y>0.0</y><z>0.0</z></location>
  </metrics>

  <mass_balance>
    <!-- ETH sysid inertia (3.124 kg build) scaled by 2.65/3.124 -->
    <ixx unit="KG*M2">0.5673</ixx>
    <iyy unit="KG*M2">0.1377</iyy>
    <izz unit="KG*M2">0.5884</izz>
    <ixz unit="KG*M2">0.0238</ixz>
    <emptywt unit="KG">2.65</emptywt>
    <location name="CG" unit="M"><x>0.0</x><y>0.0</y><z>0.0</z></location>
  </mass_balance>

  <ground_reactions>
    <!-- minimal skids: the harness starts airborne -->
    <contact type="BOGEY" name="NOSE_SKID">
      <location unit="M"><x>-0.45</x><y>0.0</y><z>-0.12</z></location>
      <static_friction>0.5</static_friction>
      <dynamic_friction>0.4</dynamic_friction>
      <rolling_friction>0.1</rolling_friction>
      <spring_coeff unit="N/M">600</spring_coeff>
      <damping_coeff unit="N/M/SEC">60</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_SKID">
      <location unit="M"><x>0.08</x><y>-0.15</y><z>-0.12</z></location>
      <static_friction>0.5</static_friction>
      <dynamic_friction>0.4</dynamic_friction>
      <rolling_friction>0.1</rolling_friction>
      <spring_coeff unit="N/M">600</spring_coeff>
      <damping_coeff unit="N/M/SEC">60</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_SKID">
      <location unit="M"><x>0.08</x><y>0.15</y><z>-0.12</z></location>
      <static_friction>0.5</static_friction>
      <dynamic_friction>0.4</dynamic_friction>
      <rolling_friction>0.1</rolling_friction>
      <spring_coeff unit="N/M">600</spring_coeff>
      <damping_coeff unit="N/M/SEC">60</damping_coeff>
      <max_steer unit="DEG">0</max_steer>
      <brake_group>NONE</brake_group>
      <retractable>0</retractable>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="techpod_motor">
      <location unit="M"><x>0.33</x><y>0.0</y><z>0.06</z></location>
      <orient unit="DEG"><pitch>2.0</pitch><roll>0.0</roll><yaw>0.0</yaw></orient>
      <thruster file="techpod_prop">
        <sense>1</sense>
        <location unit="M"><x>0.35</x><y>0.0</y><z>0.06</z></location>
        <orient unit="DEG"><pitch>2.0</pitch><roll>0.0</roll><yaw>0.0</yaw></orient>
      </thruster>
    </engine>
  </propulsion>

  <flight_control name="techpod_fcs">
    <!-- normalised commands + trim, 0.05 s first-order actuators, ETH sysid config limits -->
    <channel name="Roll">
      <summer name="fcs/roll-sum">
        <input>fcs/aileron-cmd-norm</input>
        <input>fcs/roll-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <lag_filter name="fcs/aileron-act">
        <input>fcs/roll-sum</input>
        <c1>20.0</c1>
      </lag_filter>
      <aerosurface_scale name="fcs/aileron-scale">
        <input>fcs/aileron-act</input>
        <range><min>-0.3491</min><max>0.3491</max></range>
        <output>fcs/aileron-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Pitch">
      <summer name="fcs/pitch-sum">
        <input>fcs/elevator-cmd-norm</input>
        <input>fcs/pitch-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <lag_filter name="fcs/elevator-act">
        <input>fcs/pitch-sum</input>
        <c1>20.0</c1>
      </lag_filter>
      <aerosurface_scale name="fcs/elevator-scale">
        <input>fcs/elevator-act</input>
        <range><min>-0.2618</min><max>0.2618</max></range>
        <output>fcs/elevator-pos-rad</output>
      </aerosurface_scale>
    </channel>
    <channel name="Yaw">
      <summer name="fcs/yaw-sum">
        <input>fcs/rudder-cmd-norm</input>
        <input>fcs/yaw-trim-cmd-norm</input>
        <clipto><min>-1</min><max>1</max></clipto>
      </summer>
      <lag_filter name="fcs/rudder-act">
        <input>fcs/yaw-sum</input>
        <c1>20.0</c1>
      </lag_filter>
      <aerosurface_scale name="fcs/rudder-scale">
        <input>fcs/rudder-act</input>
        <range><min>-0.3491</min><max>0.3491</max></range>
        <output>fcs/rudder-pos-rad</output>
      </aerosurface_scale>
    </channel>
  </flight_control>

  <aerodynamics>
    <alphalimits unit="DEG"><min>-8</min><max>14</max></alphalimits>

    <axis name="LIFT">
      <function name="aero/force/Lift_alpha">
        <description>Lift: CL(alpha), linear CL0 0.522 + 2.85 alpha to the 0.24 rad break, then stalled</description>
        <product>
          <property>aero/qbar-area</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
              -0.35  -0.2905
              -0.25  -0.1905
               0.00   0.5220
               0.24   1.2060
               0.27   1.1500
               0.30   1.0200
               0.35   0.9000
               0.45   0.8500
               0.60   0.8500
               0.90   0.5500
               1.57   0.0000
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/force/Lift_elevator">
        <description>Lift due to elevator, CL_de 0.3 /rad</description>
        <product>
          <property>aero/qbar-area</property>
          <property>fcs/elevator-pos-rad</property>
          <value>0.30</value>
        </product>
      </function>
      <function name="aero/force/Lift_q">
        <description>Lift due to pitch rate, CL_q 5.0</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>5.0</value>
        </product>
      </function>
    </axis>

    <axis name="DRAG">
      <function name="aero/force/Drag_alpha">
        <description>Drag: CD0 0.0536 + CL^2/(pi e AR), e 0.8, AR 16.2; stall drag rise past 0.24 rad</description>
        <product>
          <property>aero/qbar-area</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
              -0.35   0.0557
              -0.25   0.0545
              -0.15   0.0538
              -0.05   0.0571
               0.00   0.0603
               0.05   0.0645
               0.10   0.0696
               0.15   0.0758
               0.20   0.0829
               0.24   0.0894
               0.27   0.0962
               0.30   0.1015
               0.35   0.1210
               0.45   0.1865
               0.60   0.3283
               0.90   0.7101
               1.57   1.5844
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/force/Drag_beta">
        <description>Drag due to sideslip, 0.15 beta^2</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/beta-rad</property>
          <property>aero/beta-rad</property>
          <value>0.15</value>
        </product>
      </function>
      <function name="aero/force/Drag_elevator">
        <description>Drag due to elevator deflection, 0.05 |de|</description>
        <product>
          <property>aero/qbar-area</property>
          <abs><property>fcs/elevator-pos-rad</property></abs>
          <value>0.05</value>
        </product>
      </function>
    </axis>

    <axis name="SIDE">
      <function name="aero/force/Side_beta">
        <description>Side force due to sideslip, CY_beta -0.45 (vertical tail -0.32, pod fuselage -0.13)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/beta-rad</property>
          <value>-0.45</value>
        </product>
      </function>
      <function name="aero/force/Side_r">
        <description>Side force due to yaw rate (vertical tail), CY_r 0.14</description>
        <product>
          <property>aero/qbar-area</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.14</value>
        </product>
      </function>
      <function name="aero/force/Side_rudder">
        <description>Side force due to rudder, CY_dr 0.18</description>
        <product>
          <property>aero/qbar-area</property>
          <property>fcs/rudder-pos-rad</property>
          <value>0.18</value>
        </product>
      </function>
    </axis>

    <axis name="ROLL">
      <function name="aero/moment/Roll_beta">
        <description>Roll due to sideslip, Cl_beta -0.0296 (ETH sysid)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>-0.0296</value>
        </product>
      </function>
      <function name="aero/moment/Roll_p">
        <description>Roll damping, Cl_p -0.640 (ETH sysid)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.640</value>
        </product>
      </function>
      <function name="aero/moment/Roll_r">
        <description>Roll due to yaw rate, Cl_r 0.211 (ETH sysid)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>0.211</value>
        </product>
      </function>
      <function name="aero/moment/Roll_aileron">
        <description>Roll due to aileron, Cl_da 0.25 /rad (strip-theory estimate)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>0.25</value>
        </product>
      </function>
      <function name="aero/moment/Roll_rudder">
        <description>Roll due to rudder, Cl_dr 0.005</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>0.005</value>
        </product>
      </function>
    </axis>

    <axis name="PITCH">
      <function name="aero/moment/Pitch_alpha">
        <description>Cm(alpha): Cm0 0.02, Cm_alpha -0.5, nose-down break past the stall</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <table>
            <independentVar lookup="row">aero/alpha-rad</independentVar>
            <tableData>
              -0.35   0.195
               0.00   0.020
               0.24  -0.100
               0.30  -0.230
               0.45  -0.400
               1.57  -0.900
            </tableData>
          </table>
        </product>
      </function>
      <function name="aero/moment/Pitch_q">
        <description>Pitch damping, Cm_q -20 (tail volume estimate)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>velocities/q-aero-rad_sec</property>
          <value>-20.0</value>
        </product>
      </function>
      <function name="aero/moment/Pitch_alphadot">
        <description>Pitch due to alpha rate, Cm_alphadot -6</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>aero/ci2vel</property>
          <property>aero/alphadot-rad_sec</property>
          <value>-6.0</value>
        </product>
      </function>
      <function name="aero/moment/Pitch_elevator">
        <description>Pitch due to elevator, Cm_de -1.2 /rad (tail volume estimate)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/cbarw-ft</property>
          <property>fcs/elevator-pos-rad</property>
          <value>-1.2</value>
        </product>
      </function>
    </axis>

    <axis name="YAW">
      <function name="aero/moment/Yaw_beta">
        <description>Weathercock stability, Cn_beta 0.06 (vertical-tail volume estimate)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/beta-rad</property>
          <value>0.06</value>
        </product>
      </function>
      <function name="aero/moment/Yaw_p">
        <description>Yaw due to roll rate, Cn_p -0.127 (ETH sysid)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/p-aero-rad_sec</property>
          <value>-0.127</value>
        </product>
      </function>
      <function name="aero/moment/Yaw_r">
        <description>Yaw damping, Cn_r -0.115 (ETH sysid)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>aero/bi2vel</property>
          <property>velocities/r-aero-rad_sec</property>
          <value>-0.115</value>
        </product>
      </function>
      <function name="aero/moment/Yaw_aileron">
        <description>Adverse yaw, Cn_da -0.015</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/aileron-pos-rad</property>
          <value>-0.015</value>
        </product>
      </function>
      <function name="aero/moment/Yaw_rudder">
        <description>Yaw due to rudder, Cn_dr -0.045 (positive rudder yaws left)</description>
        <product>
          <property>aero/qbar-area</property>
          <property>metrics/bw-ft</property>
          <property>fcs/rudder-pos-rad</property>
          <value>-0.045</value>
        </product>
      </function>
    </axis>
  </aerodynamics>
</fdm_config>
