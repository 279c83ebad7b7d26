name: wall
description: A 260 m wall across the way, far wider than the sensor's view; the queue passes it on the side toward the destination.
seed: 1
arena: {width: 700, height: 500}
duration: 400
destination: [650, 330]
swarm:
  count: 5
  spawn: {region: [[20, 180], [140, 320]], min_separation: 8}
obstacles:
  - {polygon: [[395, 100], [410, 100], [410, 380], [395, 380]]}
