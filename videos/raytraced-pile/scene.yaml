kind: pile
media: pile.png
px_per_m: 2337.646
cranberry:
  id: povray-pile-2
