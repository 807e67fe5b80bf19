<?xml version="1.0"?>
<!-- Electric motor: shaft power = throttle x 300 W (see ../README.md) -->
<electric_engine name="techpod_motor">
  <power unit="WATTS">300.0</power>
</electric_engine>
