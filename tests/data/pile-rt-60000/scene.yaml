kind: pile
media: pile.jpg
px_per_m: 2517.542
cranberry:
  id: povray-pile-60000
