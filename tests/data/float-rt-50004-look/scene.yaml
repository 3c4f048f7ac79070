cranberry:
  id: povray-float-50004
kind: float
media: photo.jpg
reference:
  a:
  - 36.39
  - 124.81
  b:
  - 36.65
  - 69.96
  length_m: 0.01
water:
  temperature_c: 20.0
