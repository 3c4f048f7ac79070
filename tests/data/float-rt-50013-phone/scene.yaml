cranberry:
  id: povray-float-50013
kind: float
media: photo.jpg
reference:
  a:
  - 36.39
  - 124.87
  b:
  - 36.61
  - 70.01
  length_m: 0.01
water:
  temperature_c: 20.0
