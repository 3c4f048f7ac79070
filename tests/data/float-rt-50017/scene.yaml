kind: float
media: float.jpg
reference:
  a:
  - 36.39
  - 124.54
  b:
  - 36.75
  - 69.71
  length_m: 0.01
cranberry:
  id: povray-float-50017
water:
  temperature_c: 20.0
