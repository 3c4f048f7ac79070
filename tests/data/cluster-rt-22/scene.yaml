kind: cluster
media: cluster.mp4
px_per_m: 2242.991
cranberry:
  id: povray-cluster-22
  radius_m: 0.006339948546346922
