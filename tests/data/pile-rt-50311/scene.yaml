kind: pile
media: pile.jpg
px_per_m: 2344.599
cranberry:
  id: povray-pile-50311
