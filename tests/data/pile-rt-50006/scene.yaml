kind: pile
media: pile.jpg
px_per_m: 2303.213
cranberry:
  id: povray-pile-50006
