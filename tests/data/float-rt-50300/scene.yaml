kind: float
media: float.png
reference:
  a:
  - 36.38
  - 124.54
  b:
  - 36.74
  - 69.71
  length_m: 0.01
cranberry:
  id: povray-float-50300
water:
  temperature_c: 20.0
