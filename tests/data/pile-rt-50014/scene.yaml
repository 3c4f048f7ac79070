kind: pile
media: pile.png
px_per_m: 2568.94
cranberry:
  id: povray-pile-50014
