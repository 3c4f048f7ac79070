kind: float
media: float.jpg
reference:
  a:
  - 36.52
  - 124.4
  b:
  - 36.97
  - 69.64
  length_m: 0.01
cranberry:
  id: povray-float-60008
water:
  temperature_c: 20.0
