kind: pile
media: pile.jpg
px_per_m: 2483.652
cranberry:
  id: povray-pile-60016
