cranberry:
  id: povray-float-50016
kind: float
media: photo.jpg
reference:
  a:
  - 36.38
  - 124.54
  b:
  - 36.74
  - 69.71
  length_m: 0.01
water:
  temperature_c: 20.0
