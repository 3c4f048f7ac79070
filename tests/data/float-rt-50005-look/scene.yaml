cranberry:
  id: povray-float-50005
kind: float
media: photo.jpg
reference:
  a:
  - 36.39
  - 124.54
  b:
  - 36.74
  - 69.71
  length_m: 0.01
water:
  temperature_c: 20.0
