kind: pile
media: pile.jpg
px_per_m: 2389.173
cranberry:
  id: povray-pile-60001
