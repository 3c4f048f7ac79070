cranberry:
  id: povray-float-60016
kind: float
media: photo.jpg
reference:
  a:
  - 36.39
  - 124.89
  b:
  - 36.58
  - 70.03
  length_m: 0.01
water:
  temperature_c: 20.0
