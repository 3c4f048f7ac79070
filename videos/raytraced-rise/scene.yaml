kind: rise
media: rise.mp4
reference:
  a:
  - 81.88
  - 428.45
  b:
  - 81.42
  - 163.81
  length_m: 0.15
frame_rate: 60.0
cranberry:
  id: povray-rise-1
water:
  temperature_c: 20.0
