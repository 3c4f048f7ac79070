kind: rise
media: rise.mp4
reference:
  a:
  - 54.42
  - 285.52
  b:
  - 54.12
  - 109.09
  length_m: 0.15
frame_rate: 60.0
cranberry:
  id: povray-rise-5
water:
  temperature_c: 20.0
