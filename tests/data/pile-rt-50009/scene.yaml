kind: pile
media: pile.png
px_per_m: 2287.074
cranberry:
  id: povray-pile-50009
