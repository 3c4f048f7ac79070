kind: float
media: float.jpg
reference:
  a:
  - 36.39
  - 124.81
  b:
  - 36.65
  - 69.96
  length_m: 0.01
cranberry:
  id: povray-float-60000
water:
  temperature_c: 20.0
